"""Twin real-time factor headless, and the cost of one 50 Hz tick of the low-level path.

    python bench/bench_twin.py [--seconds 10]

The low-level tick (first-order hold, filter and clipping for 12 substeps plus
the actuator model's torque and measurement) is timed without physics, with
the onboard loop's one-robot fast path against the shared vectorised
controller at N = 1 (the baseline, same run); the twin's real-time factor is
against the physics alone (mj_step with constant torques).
"""

from __future__ import annotations

import argparse
import platform
import time

import mujoco
import numpy as np

from puppet.control.lowlevel import LowLevelController
from puppet.onboard.fastpath import SingleLowLevel
from puppet.onboard.twin import MujocoTwin
from puppet.robot import ROBOT, SUBSTEPS


def twin_rtf(seconds: float) -> float:
    twin = MujocoTwin(seed=0)
    ll = SingleLowLevel()
    ll.reset(ROBOT.nominal)
    steps = int(seconds * 600)
    start = time.perf_counter()
    for i in range(steps):
        if i % SUBSTEPS == 0:
            ll.set_target(ROBOT.nominal[None])
        twin.write_setpoints(ll.setpoint(twin.read_joint_positions()[None])[0])
        twin.step()
    return seconds / (time.perf_counter() - start)


def physics_only_rtf(seconds: float) -> float:
    twin = MujocoTwin(seed=0)
    steps = int(seconds * 600)
    start = time.perf_counter()
    for _ in range(steps):
        mujoco.mj_step(twin.model, twin.data)
    return seconds / (time.perf_counter() - start)


def lowlevel_tick_us(ll: LowLevelController, ticks: int = 2000) -> float:
    twin = MujocoTwin(seed=0)
    ll.reset(ROBOT.nominal)
    act = twin.actuators
    q = ROBOT.nominal[None].copy()
    qdot = np.zeros_like(q)
    start = time.perf_counter()
    for _ in range(ticks):
        ll.set_target(ROBOT.nominal[None])
        for _ in range(SUBSTEPS):
            sp = ll.setpoint(q)
            _, tau_m = act.joint_torque(sp, q, qdot, 1 / 600)
            act.measure(q, qdot, tau_m)
    return (time.perf_counter() - start) / ticks * 1e6


def measure(quick: bool = False) -> list:
    """Twin real-time factor against physics alone, and the low-level tick (for bench/run.py)."""
    from metric import Metric

    seconds = 3.0 if quick else 10.0
    phys, full = physics_only_rtf(seconds), twin_rtf(seconds)
    vectorised, tick = lowlevel_tick_us(LowLevelController(1)), lowlevel_tick_us(SingleLowLevel())
    return [Metric("twin real-time factor, actuator model + low-level path (no policy)", full, "x",
                   baseline=phys, baseline_name="physics only", better="higher"),
            Metric("low-level 50 Hz tick without physics (12 substeps, fast path)", tick, "us",
                   baseline=vectorised, baseline_name="vectorised controller, N = 1",
                   note=f"{tick / 20000 * 100:.2f} % of 20 ms")]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seconds", type=float, default=10.0)
    a = p.parse_args()
    phys = physics_only_rtf(a.seconds)
    full = twin_rtf(a.seconds)
    vectorised, tick = lowlevel_tick_us(LowLevelController(1)), lowlevel_tick_us(SingleLowLevel())
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}")
    print(f"physics only (baseline)        : {phys:7.1f} x real time")
    print(f"twin with actuator model + path: {full:7.1f} x real time  ({full / phys:.2f} of baseline)")
    print(f"low-level 50 Hz tick, no physics: {tick:7.1f} us  ({tick / 20000 * 100:.2f} % of 20 ms; "
          f"vectorised controller {vectorised:.1f} us)")


if __name__ == "__main__":
    main()
