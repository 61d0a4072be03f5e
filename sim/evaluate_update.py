"""Which policy files an evaluation's results were measured with, and updating part of one.

Every entry of results.json (a task's trials, the figures, push survival) depends on the
policy files its trials ran: each trial stands before and after whatever it tests, so every
entry depends on standing. ``policies`` in results.json holds, per entry, the SHA-256 of each
of those files. ``python -m sim.evaluate --only TASK --update`` re-runs TASK alone (a section,
"figures" or "push_survival", is named like a task) and keeps the other entries of the
results already in ``--out``, but only where every file they were measured with is still the
one in ``--policies``: a kept entry is then what a whole run would write again (trials are
seeded), and otherwise the update is refused, naming the entry and the file that changed.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

from puppet.control.modes import episodic_mode

# The sections of results.json beside the tasks' (sim.evaluate_figures), and the modes each
# one runs: the velocity figure walks, the switching figure walks and jumps.
SECTION_MODES = {"figures": ("stand", "walk", episodic_mode("jump")), "push_survival": ("stand",)}
# Top-level entries that are neither a task nor a section.
META = ("policies", "disturbances")


def trial_modes(task: str) -> tuple[str, ...]:
    """The policy modes a task's trials run."""
    if task == "standing":
        return ("stand",)
    if task in ("walking", "handover"):
        return ("stand", "walk")
    return ("stand", episodic_mode(task))


def policy_hashes(library) -> dict[str, str]:
    """{mode: SHA-256 of its policy file} for a puppet PolicyLibrary."""
    return {mode: hashlib.sha256(p.path.read_bytes()).hexdigest() for mode, p in library.policies.items()}


def provenance(entries, hashes: dict[str, str]) -> dict[str, dict[str, str]]:
    """{entry: {mode: hash}} for result entries (task names or sections), of the modes they ran."""
    return {e: {m: hashes[m] for m in SECTION_MODES.get(e) or trial_modes(e) if m in hashes} for e in entries}


class UpdateRefused(ValueError):
    """An update that would keep results the policy files no longer give: file, field, reason."""

    def __init__(self, path, field_name: str, reason: str):
        super().__init__(f"{path}: {field_name}: {reason}")


def merged(path: Path, fresh: dict, hashes: dict[str, str], disturbances: str) -> dict:
    """The results in ``path`` (an earlier run's results.json) with ``fresh``'s tasks in place
    of theirs (in their order; new tasks after), ``policies`` updated. Raises UpdateRefused
    before anything is written when a kept entry was measured with another policy file or
    other disturbances, or ``path`` is no results file."""
    if not path.is_file():
        raise UpdateRefused(path, "file", "not found (--update adds to an earlier run's results)")
    try:
        old = json.loads(path.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as e:
        raise UpdateRefused(path, "file", f"not a results file: {e}") from None
    if not isinstance(old, dict):
        raise UpdateRefused(path, "file", "not a results file: not a JSON object")
    recorded = old.get("policies")
    if not isinstance(recorded, dict):
        raise UpdateRefused(path, "policies", "not recorded (written before evaluations recorded their policy "
                            "files); run the whole evaluation once")
    if old.get("disturbances") != disturbances:
        raise UpdateRefused(path, "disturbances", f"{old.get('disturbances')!r}, this run's {disturbances!r}")
    kept = [e for e in old if e not in META and e not in fresh]
    for entry in kept:
        if entry not in recorded:
            raise UpdateRefused(path, f"policies.{entry}", "not recorded; run the whole evaluation once")
        for mode, digest in recorded[entry].items():
            if hashes.get(mode) != digest:
                now = "missing" if mode not in hashes else "another file"
                raise UpdateRefused(path, entry, f"measured with a {mode} policy that is now {now}; "
                                    f"re-run --only {entry}")
    out = {e: (fresh[e] if e in fresh else old[e]) for e in old if e not in META}
    out |= {e: r for e, r in fresh.items() if e not in out}
    out["policies"] = {**{e: recorded[e] for e in kept}, **provenance(fresh, hashes)}
    out["disturbances"] = disturbances
    return out
