"""Export a trained actor to one self-describing ONNX policy file.

    python -m sim.export runs/standing/checkpoint.pt --task standing --out policies/standing.onnx
    python -m sim.export runs/walking/checkpoint.pt --task walking --out policies/walking.onnx
    python -m sim.export runs/wave/checkpoint.pt --task wave --duration 3.2 --out policies/wave.onnx

The checkpoint is what ``sim.train.Trainer.save`` writes (rsl_rl ``PPO.save()``:
``actor_state_dict`` ... plus ``config``, ``iteration``, ``samples``,
``wall_seconds``, ``commit``). The actor is rebuilt from the saved
configuration, loaded, and exported deterministically (the Gaussian head's
mean) with its weights inside the file; the metadata of
``puppet.policy.metadata`` is attached as ONNX ``metadata_props``. Walking
files also carry the walk timing read from the walking reference
(sim/reference/walking.py): the phase rate over (vx, vy, yaw_rate), the
double-support windows and the step-start phases.

``export_module`` exports any torch module mapping obs (1, D) -> action (1, J).
"""

from __future__ import annotations

import argparse
import io
import logging
import warnings
from pathlib import Path
from typing import Protocol

import numpy as np

from puppet.control.commands import WalkCommand
from puppet.control.observation import ObservationLayout
from puppet.control.phase import PhaseRateTable
from puppet.policy.metadata import PolicyMetadata, WalkTiming
from puppet.policy.policy import Policy
from puppet.robot import ROBOT

log = logging.getLogger("sim.export")

# Grid of the exported phase-rate table over the walk command's velocity ranges.
RATE_GRID_POINTS = {"vx": 21, "vy": 17, "yaw_rate": 25}


class WalkReference(Protocol):
    """What export reads of the walking reference (sim.reference.walking.WalkingReference)."""

    def phase_rate(self, cmd: np.ndarray) -> np.ndarray:
        """(N,) cycles/s for WalkCommand rows (N, 7)."""

    def double_support_windows(self, cmd: np.ndarray) -> np.ndarray:
        """(N, 2, 2) [start, end) phase windows for WalkCommand rows (N, 7)."""


def task_kind(task: str) -> str:
    """standing -> perpetual, walking -> periodic, anything else (a motion id) -> episodic."""
    from sim.envs.tasks import EpisodicTask, StandTask, WalkTask

    return {"standing": StandTask.kind, "walking": WalkTask.kind}.get(task, EpisodicTask.kind)


def walk_timing(reference: WalkReference, left_step_phase: float, right_step_phase: float,
                grid: dict[str, int] | None = None) -> WalkTiming:
    """Sample the reference's phase rate on a grid and its double-support windows.

    The windows written are the intersection over the grid (both feet are down
    in them for every command), so stopping inside one is always safe.
    """
    grid = grid or RATE_GRID_POINTS
    names = WalkCommand.names()
    lo, hi = WalkCommand.lower(), WalkCommand.upper()
    axes = tuple(grid)
    points = tuple(np.linspace(lo[names.index(a)], hi[names.index(a)], grid[a]) for a in axes)
    mesh = np.stack(np.meshgrid(*points, indexing="ij"), axis=-1).reshape(-1, len(axes))
    cmd = np.tile(WalkCommand.default().to_array(), (mesh.shape[0], 1))
    for k, a in enumerate(axes):
        cmd[:, names.index(a)] = mesh[:, k]
    rates = np.asarray(reference.phase_rate(cmd), dtype=float)
    table = PhaseRateTable(axes, points, rates.reshape(tuple(len(p) for p in points)))
    windows = np.asarray(reference.double_support_windows(cmd), dtype=float)  # (N, W, 2)
    starts, ends = windows[:, :, 0].max(axis=0), windows[:, :, 1].min(axis=0)
    ds = tuple((float(s), float(e)) for s, e in zip(starts, ends) if e > s)
    return WalkTiming(table, ds, float(left_step_phase), float(right_step_phase))


def reference_walk_timing() -> WalkTiming:
    """The walk timing of the project's walking reference (builds or loads its cached table)."""
    from sim.reference.walking import LEFT_STEP_PHASE, RIGHT_STEP_PHASE, WalkingReference

    return walk_timing(WalkingReference(), LEFT_STEP_PHASE, RIGHT_STEP_PHASE)


def export_module(module, metadata: PolicyMetadata, out: Path | str) -> Path:
    """Export ``module`` (obs (1, D) -> action (1, J)) with ``metadata`` to ``out``; the file is
    then loaded back through the runtime's own checks before this returns."""
    import onnx
    import torch

    out = Path(out)
    size = ObservationLayout.for_kind(metadata.kind).size
    module = module.eval()
    buf = io.BytesIO()
    with torch.no_grad(), warnings.catch_warnings():
        # The TorchScript exporter is deprecated but exact and fast for a plain MLP.
        warnings.simplefilter("ignore", DeprecationWarning)
        torch.onnx.export(module, (torch.zeros(1, size),), buf, input_names=["obs"],
                          output_names=["actions"], dynamic_axes={"obs": {0: "batch"},
                                                                  "actions": {0: "batch"}},
                          opset_version=17, dynamo=False)
    model = onnx.load_from_string(buf.getvalue())
    del model.metadata_props[:]
    for key, value in metadata.to_props().items():
        entry = model.metadata_props.add()
        entry.key, entry.value = key, value
    model.producer_name = "puppet sim.export"
    onnx.checker.check_model(model)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".tmp")
    onnx.save_model(model, str(tmp))  # weights inside: no external data for networks this small
    tmp.replace(out)
    Policy(out)  # refuse to leave behind a file the runtime would not load
    log.info("wrote %s (%s, %s, %d bytes)", out, metadata.kind, metadata.name, out.stat().st_size)
    return out


def build_actor(cfg):
    """The rsl_rl actor exactly as sim.train builds it for ``cfg`` (a TrainConfig), untrained."""
    import torch
    from rsl_rl.utils import resolve_class
    from tensordict import TensorDict

    from sim.train import rsl_config

    actor_class, actor_cfg = resolve_class(rsl_config(cfg)["actor"])
    size = ObservationLayout.for_kind(task_kind(cfg.task)).size
    obs = TensorDict({"policy": torch.zeros(1, size)}, batch_size=[1])
    return actor_class(obs, {"actor": ["policy"]}, "actor", ROBOT.num_joints, **actor_cfg)


def checkpoint_config(state: dict):
    """The TrainConfig a sim.train checkpoint was trained with."""
    from sim.train import TrainConfig

    saved = dict(state["config"])
    saved["hidden"] = tuple(saved.get("hidden", TrainConfig.hidden))
    return TrainConfig(**saved)


def checkpoint_actor(state: dict):
    """The rsl_rl actor of a sim.train checkpoint, with its weights (Gaussian head included)."""
    actor = build_actor(checkpoint_config(state))
    actor.load_state_dict(state["actor_state_dict"])
    return actor


def actor_from_checkpoint(state: dict):
    """Rebuild the rsl_rl actor of a sim.train checkpoint and load its weights; returns the
    deterministic ONNX-ready module (the Gaussian head's mean)."""
    return checkpoint_actor(state).as_onnx()


def load_checkpoint(checkpoint: Path | str) -> dict:
    """The state of a sim.train checkpoint file, refused (SystemExit naming the file) when it is
    missing or lacks the actor or the config."""
    import torch

    checkpoint = Path(checkpoint)
    if not checkpoint.is_file():
        raise SystemExit(f"{checkpoint}: no such checkpoint")
    state = torch.load(checkpoint, weights_only=False, map_location="cpu")
    for key in ("actor_state_dict", "config"):
        if key not in state:
            raise SystemExit(f"{checkpoint}: field {key!r} missing: not a sim.train checkpoint")
    return state


def export_checkpoint(checkpoint: Path | str, task: str, out: Path | str, *,
                      duration: float | None = None, walk: WalkTiming | None = None) -> Path:
    """Export the actor of a sim.train checkpoint for ``task``."""
    checkpoint = Path(checkpoint)
    state = load_checkpoint(checkpoint)
    saved_task = state["config"].get("task")
    if saved_task != task:
        raise SystemExit(f"{checkpoint}: field 'config.task' is {saved_task!r}, not {task!r}")
    kind = task_kind(task)
    if kind == "periodic" and walk is None:
        walk = reference_walk_timing()
    if kind == "episodic" and duration is None:
        duration = _motion_duration(task)
    provenance = {"task": task, "checkpoint": checkpoint.name,
                  "iterations": int(state.get("iteration", 0)), "samples": int(state.get("samples", 0)),
                  "wall_seconds": float(state.get("wall_seconds", 0.0)),
                  "commit": str(state.get("commit", "unknown"))}
    name = task
    metadata = PolicyMetadata.for_robot(kind, name, provenance, duration=duration, walk=walk)
    return export_module(actor_from_checkpoint(state), metadata, out)


def _motion_duration(task: str) -> float:
    try:
        from sim.reference.episodic import EpisodicMotion
    except ImportError:
        raise SystemExit(f"episodic task {task!r}: no sim.reference.episodic here to read the "
                         "motion's duration from; pass --duration SECONDS") from None
    try:
        return float(EpisodicMotion.load(task).duration)
    except FileNotFoundError as e:
        raise SystemExit(f"{e}; or pass --duration SECONDS") from None


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    p = argparse.ArgumentParser(prog="python -m sim.export", description=__doc__.splitlines()[0])
    p.add_argument("checkpoint", help="runs/<task>/checkpoint.pt written by sim.train")
    p.add_argument("--task", required=True, help="standing, walking or an episodic motion id")
    p.add_argument("--out", required=True, help="the .onnx file to write (e.g. policies/standing.onnx)")
    p.add_argument("--duration", type=float, help="episodic: motion duration in s "
                   "(default: read from the motion)")
    a = p.parse_args(argv)
    export_checkpoint(a.checkpoint, a.task, a.out, duration=a.duration)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
