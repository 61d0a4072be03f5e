"""Onboard loop costs: one 50 Hz tick without physics, and the twin's real-time factor.

    python bench/bench_onboard.py --ticks 1000

* tick cost without physics: the full OnboardLoop tick (poll, safety, switcher,
  observation, onnxruntime, 12 low-level setpoints, path frame and phase,
  telemetry, models) against a backend that returns a fixed state, for the
  standing and walking policies; budget 20 ms, target under 2 % (0.4 ms);
* twin real-time factor: the same loop on the MuJoCo twin, simulated clock: with
  the untrained benchmark policies on a fixed base (so that they keep running),
  and with the trained policies in policies/preliminary on the free robot,
  standing on the floor and walking, under the small disturbances (contacts
  and pushes included: what evaluation and the soak run).

Policies are generated at the training network size (3 x 256 ELU) and exported
with sim.export. Command latency operator -> onboard: run bench/bench_transport.py.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

from puppet.clock import SimClock
from puppet.control.commands import ShowCommand, WalkCommand
from puppet.control.disturbance import SMALL
from puppet.control.feet import FeetKinematics
from puppet.control.observation import ObservationLayout
from puppet.model import load_model
from puppet.onboard.backend import RobotBackend, RobotState
from puppet.onboard.loop import OnboardLoop
from puppet.onboard.ports import LocalPort
from puppet.onboard.twin import MujocoTwin
from puppet.policy import PolicyLibrary, PolicyMetadata
from puppet.robot import ROBOT
from puppet.transport.messages import PolicyMsg
from sim.export import export_module, walk_timing
from sim.reference.gait import DEFAULT_GAIT, GaitSamples
from sim.reference.walking import LEFT_STEP_PHASE, RIGHT_STEP_PHASE, WalkingReference

TRAINED = Path(__file__).resolve().parents[1] / "policies" / "preliminary"


class FixedBackend(RobotBackend):
    """No physics: the nominal standing state, always."""

    def __init__(self):
        J = ROBOT.num_joints
        self._state = RobotState(
            t=0.0, q=ROBOT.nominal.copy(), qdot=np.zeros(J), torso_pos=np.array([0, 0, 0.34]),
            torso_quat=np.array([1.0, 0, 0, 0]), torso_linvel=np.zeros(3), torso_angvel=np.zeros(3),
            tau=np.zeros(J), tau_lower=-np.ones(J), tau_upper=np.ones(J),
            foot_contact=np.ones(2, bool), body_ground_contact=False, self_collision=False)

    def reset(self, qpos=None): pass
    def write_setpoints(self, setpoints, gain_scale=1.0): pass
    def step(self): pass
    def read_state(self): return self._state
    def apply_show(self, show: ShowCommand): pass


class _Gait:
    def __init__(self):
        self.gait = GaitSamples.load(DEFAULT_GAIT)

    phase_rate = WalkingReference.phase_rate
    double_support_windows = WalkingReference.double_support_windows


def make_policies(folder: Path) -> None:
    timing = walk_timing(_Gait(), LEFT_STEP_PHASE, RIGHT_STEP_PHASE)
    for kind, name in (("perpetual", "standing"), ("periodic", "walking")):
        size = ObservationLayout.for_kind(kind).size
        net = torch.nn.Sequential(torch.nn.Linear(size, 256), torch.nn.ELU(), torch.nn.Linear(256, 256),
                                  torch.nn.ELU(), torch.nn.Linear(256, 256), torch.nn.ELU(),
                                  torch.nn.Linear(256, ROBOT.num_joints))
        with torch.no_grad():
            for p in net.parameters():
                p.mul_(0.05)
        meta = PolicyMetadata.for_robot(kind, name, {}, walk=timing if kind == "periodic" else None)
        export_module(net, meta, folder / f"{name}.onnx")


def time_loop(backend, folder: Path, mode: str, ticks: int, feet: FeetKinematics) -> float:
    clock = SimClock()
    port = LocalPort(clock)
    loop = OnboardLoop(backend, PolicyLibrary.load(folder), port, clock, feet=feet)
    port.send(PolicyMsg(resume=True))
    msg = PolicyMsg(mode=mode, walk=WalkCommand(vx=0.3, yaw_rate=0.3))
    for _ in range(20):
        port.send(msg)
        loop.tick()
    start = time.perf_counter()
    for _ in range(ticks):
        port.send(msg)
        loop.tick()
    elapsed = time.perf_counter() - start
    assert loop.policy_name == mode, loop.policy_name
    return elapsed / ticks


def twin_cases(folder: Path):
    """(label, twin factory, policy folder) for each twin real-time factor measured."""
    cases = [("untrained policies, fixed base", lambda: MujocoTwin(load_model(fixed_base=True), seed=0),
              folder)]
    if (TRAINED / "standing.onnx").exists() and (TRAINED / "walking.onnx").exists():
        cases.append(("trained policies, free base, small pushes",
                      lambda: MujocoTwin(seed=0, disturbances=SMALL), TRAINED))
    return cases


def measure(quick: bool = False) -> list:
    """Onboard tick without physics (% of 20 ms), twin real-time factor with each policy and
    onnxruntime inference per policy (for bench/run.py)."""
    from metric import Metric

    torch.set_num_threads(1)
    ticks = 200 if quick else 1000
    feet = FeetKinematics()
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        make_policies(folder)
        for policy in PolicyLibrary.load(folder).policies.values():
            obs = np.zeros(policy.layout.size, dtype=np.float32)
            for _ in range(20):
                policy.act(obs)
            start = time.perf_counter()
            for _ in range(ticks):
                policy.act(obs)
            out.append(Metric(f"onnx inference, {policy.metadata.name} (3 x 256 ELU)",
                              (time.perf_counter() - start) / ticks * 1e6, "us"))
        for mode in ("stand", "walk"):
            t = time_loop(FixedBackend(), folder, mode, ticks, feet)
            out.append(Metric(f"onboard tick without physics, {mode}", 100 * t / 0.02, "% of 20 ms",
                              target=2.0, note=f"{t * 1e3:.3f} ms"))
        for label, make_twin, policies in twin_cases(folder):
            for mode in ("stand", "walk"):
                t = time_loop(make_twin(), policies, mode, ticks, feet)
                out.append(Metric(f"twin real-time factor with the {mode} policy, {label}", 0.02 / t,
                                  "x", target=10.0, better="higher", note="headless"))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--ticks", type=int, default=1000)
    args = p.parse_args()
    torch.set_num_threads(1)
    feet = FeetKinematics()
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        make_policies(folder)
        for mode in ("stand", "walk"):
            t = time_loop(FixedBackend(), folder, mode, args.ticks, feet)
            print(f"tick without physics, {mode}: {t * 1e3:.3f} ms = {100 * t / 0.02:.2f} % "
                  "of the 20 ms budget")
        for label, make_twin, policies in twin_cases(folder):
            for mode in ("stand", "walk"):
                t = time_loop(make_twin(), policies, mode, args.ticks, feet)
                print(f"twin with the {mode} policy ({label}): {t * 1e3:.3f} ms per 20 ms tick, "
                      f"real-time factor {0.02 / t:.1f}")


if __name__ == "__main__":
    main()
