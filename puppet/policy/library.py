"""All policy files of a folder (policies/*.onnx), loaded and checked, keyed by mode.

Modes: ``stand`` (the perpetual policy), ``walk`` (the periodic one) and
``episodic:<name>``. A file that fails to load is refused with its reason and
left out; it never stops the others from loading, and the runtime asks
``missing(mode)`` for a clear message when a mode has no usable policy.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field
from pathlib import Path

from puppet.policy.metadata import PolicyFileError
from puppet.policy.policy import Policy
from puppet.robot import ROBOT, RobotDescription

log = logging.getLogger(__name__)

DEFAULT_DIR = Path(__file__).resolve().parents[2] / "policies"


@dataclass
class PolicyLibrary:
    policies: dict[str, Policy] = field(default_factory=dict)  # mode -> policy
    refused: dict[str, str] = field(default_factory=dict)  # file -> reason
    folder: Path | None = None

    @classmethod
    def load(cls, folder: Path | str = DEFAULT_DIR, robot: RobotDescription = ROBOT) -> "PolicyLibrary":
        """Load every ``*.onnx`` in ``folder`` (sorted); refusals are logged and kept."""
        folder = Path(folder)
        lib = cls(folder=folder)
        if not folder.is_dir():
            log.warning("%s: no policy folder; every mode is unavailable", folder)
            return lib
        for path in sorted(folder.glob("*.onnx")):
            try:
                policy = Policy(path, robot)
            except PolicyFileError as e:
                lib.refused[str(path)] = str(e)
                log.error("refused policy %s", e)
                continue
            lib.add(policy)
        log.info("policies: %s", ", ".join(f"{m} <- {p.path.name}" for m, p in lib.policies.items())
                 or "none")
        return lib

    def add(self, policy: Policy) -> None:
        mode = policy.mode
        if mode in self.policies:
            reason = f"{policy.path}: a second policy for mode {mode!r} " \
                     f"(already {self.policies[mode].path.name}); left out"
            self.refused[str(policy.path)] = reason
            log.error("%s", reason)
            return
        self.policies[mode] = policy

    def disable(self, mode: str, reason: str) -> None:
        """Take ``mode``'s policy out of service (it failed at runtime) until a restart."""
        policy = self.policies.pop(mode, None)
        if policy is not None:
            self.refused[str(policy.path)] = f"{policy.path}: {reason}"

    def get(self, mode: str) -> Policy | None:
        return self.policies.get(mode)

    def __contains__(self, mode: str) -> bool:
        return mode in self.policies

    @property
    def modes(self) -> tuple[str, ...]:
        return tuple(self.policies)

    def missing(self, mode: str) -> str:
        """A sentence for the operator on why ``mode`` cannot run."""
        where = self.folder or "the policy folder"
        refused = "; ".join(self.refused.values())
        return (f"no usable policy for mode {mode!r} in {where} (available: "
                f"{', '.join(self.modes) or 'none'})" + (f"; refused: {refused}" if refused else ""))
