"""The soak (puppet/reliability/soak.py) and its random puppeteer: a short soak on the real twin
with the paper's disturbances, its report, determinism, valid inputs, clamp counting, the CLI.
The one-hour soak is marked slow."""

from __future__ import annotations

import json
import shutil
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from puppet.cli import main
from puppet.input.frame import AXES, BUTTONS, PADDLES
from puppet.input.mapping import TOUCH_INPUTS, load_mapping
from puppet.operator.outbox import ROBOT_ON
from puppet.policy import PolicyLibrary
from puppet.reliability.puppeteer import RandomPuppeteer
from puppet.reliability.soak import ClampCounter, soak
from test_policy import make_policy

DT = 0.02
TRAINED = Path(__file__).resolve().parents[1] / "policies"


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    d = tmp_path_factory.mktemp("soak_policies")
    make_policy(d, "perpetual", seed=1)
    make_policy(d, "periodic", seed=2)
    make_policy(d, "episodic", "wave", seed=3, duration=2.0)
    return d


@pytest.fixture(scope="module")
def short(policies):
    """Two simulated minutes, every disturbance category on, the torso hung in the air (the
    generated test policies cannot balance; hung, every activity gets its turn)."""
    lines: list[str] = []
    report = soak(2 / 60, seed=5, policies=PolicyLibrary.load(policies), fixed_base=True,
                  progress=lines.append, progress_every_s=30.0, memory_every_s=10.0)
    return report, lines


@pytest.fixture(scope="module")
def falling(tmp_path_factory):
    """Forty simulated seconds on the ground, with the disturbances: the trained standing
    policy balances, the generated walking policy cannot, so the robot falls soon after each
    switch to walking, with that switch on record."""
    d = tmp_path_factory.mktemp("falling_policies")
    shutil.copy(TRAINED / "standing.onnx", d)
    make_policy(d, "periodic", seed=2)
    make_policy(d, "episodic", "wave", seed=3, duration=2.0)
    lines = []
    return soak(40 / 3600, seed=5, policies=PolicyLibrary.load(d), progress=lines.append), lines


def test_short_soak_accounts_for_every_tick(short):
    report, lines = short
    assert report["ticks"] == 6000 and report["disturbances"] == ["short_small", "long_small",
                                                                   "short_large"]
    assert sum(report["time_per_policy_s"].values()) == pytest.approx(120.0, abs=1e-6)
    assert report["speed_sim_per_wall"] > 0 and report["wall_s"] > 0
    assert sum(1 for line in lines if "min  " in line and "real time" in line) == 3
    assert not report["target_met"]  # two minutes are not the hour, whatever happened


def test_short_soak_puppeteers_everything_and_the_robot_acts(short):
    report, _ = short
    acts = report["activities"]
    assert acts.get("robot_on", 0) >= 1
    assert {"sweep", "clip", "walk", "motion_stop"} <= set(acts), acts
    times = report["time_per_policy_s"]
    assert times.get("stand", 0) > 30 and times.get("walk", 0) > 5, times
    assert "motion_stop" in times and not report["falls"]
    for policy, err in report["tracking_error_rad"].items():
        assert err["ticks"] > 0 and 0 <= err["all_rms"] <= err["all_rms_max"]
    assert report["command_clamps"]["ticks_with_policy_command"] > 1000
    assert report["policies"]["available"] == ["episodic:wave", "stand", "walk"]


def test_falls_are_counted_and_the_robot_is_picked_up(falling):
    report, lines = falling
    falls = report["falls"]
    # The generated walking policy cannot balance: it falls, and each fall is followed by a
    # restart and "robot on", so the soak goes on to the end.
    assert len(falls) >= 2, "the tiny test walking policy is expected to fall"
    assert all({"t_s", "policy", "safety", "activity", "pushes", "cause", "tilt_rad", "lean_xy"} <= set(f)
               for f in falls)
    # A fall is ground contact or the safety's tilt limit (0.8 rad): the tilt says which.
    assert all(f["cause"] == "ground contact" or f["tilt_rad"] > 0.8 for f in falls)
    # The state the robot fell from: one that moves it (a fallen robot does not fall again).
    assert {f["safety"] for f in falls} <= {"startup", "active", "link_loss", "stopping", "motion_stop"}
    assert report["falls_in_motion_stop"] == sum(f["safety"] in ("stopping", "motion_stop") for f in falls)
    large = [f for f in falls if any(q["category"] == "short_large" for q in f["pushes"])]
    assert report["falls_after_large_push"] == len(large)
    for push in (q for f in falls for q in f["pushes"]):
        assert push["category"] in report["disturbances"] and push["held_s"] >= 0.0
    assert [f["t_s"] for f in falls] == sorted(f["t_s"] for f in falls)
    assert report["falls_per_hour"] == pytest.approx(len(falls) / (40 / 3600), rel=1e-3)
    assert report["time_per_policy_s"]["fall"] >= 2.0 * (len(falls) - 1)
    assert report["activities"]["robot_on"] >= len(falls)
    assert "fall" in report["faults_seen"]
    for f in falls:  # the last switch since the robot was last picked up, if any
        switch = f["last_switch"]
        assert switch is None or (switch["from"] != switch["to"] and 0.0 <= switch["s_before"] <= f["t_s"]
                                  and 0.0 <= switch["tilt_rad"] <= np.pi and len(switch["lean_xy"]) == 2)
    # The posture is the one at the switch, not at the fall: upright when standing handed over.
    into_walk = [f for f in falls if f["policy"] == "walk" and f["last_switch"]
                 and f["last_switch"]["from"] == "stand"]
    assert into_walk, [(f["policy"], f["last_switch"]) for f in falls]
    assert all(f["last_switch"]["tilt_rad"] < 0.3 < f["tilt_rad"] for f in into_walk)
    handovers = [f for f in falls if f["last_switch"] and (f["last_switch"]["from"], f["last_switch"]["to"])
                 == ("walk", "stand") and f["last_switch"]["s_before"] <= 2.0]
    assert report["falls_after_walk_to_stand"] == len(handovers)
    # One progress line per fall, naming the switch before it and the tilt at that moment.
    said = [line for line in lines if "FALL during" in line]
    assert len(said) == len(falls)
    for f, line in zip(falls, said):
        switch = f["last_switch"]
        assert switch is None or f"(torso tilt {switch['tilt_rad']:.2f} rad then)" in line


def test_walk_to_stand_switches_are_counted(short):
    report, lines = short
    # The hung robot walks for a while (see above), and its walks end in standing.
    assert report["walk_to_stand_switches"] >= 1
    assert report["falls_after_walk_to_stand"] == 0 and not report["falls"]


def test_memory_is_sampled(short):
    mem = short[0]["memory"]
    assert len(mem["samples"]) >= 12 and all(s["rss_mb"] > 0 for s in mem["samples"])
    assert "rss_mb_growth" in mem and "rss_mb_growth_per_hour" in mem


def test_a_seed_repeats_the_same_soak(policies):
    runs = [soak(20 / 3600, seed=9, policies=PolicyLibrary.load(policies)) for _ in range(2)]
    for key in ("falls", "time_per_policy_s", "activities", "command_clamps",
                "tracking_error_rad"):
        assert runs[0][key] == runs[1][key], key


def test_puppeteer_uses_only_the_maps_inputs_in_range():
    mapping = load_mapping("steamdeck")
    bound = {b.input for b in mapping.bindings}
    for a in mapping.axes:
        bound |= {x for x in (a.input, a.positive, a.negative) if x}
    p = RandomPuppeteer(mapping, np.random.default_rng(0))
    policy, pressed_on, seen = "startup", 0, Counter()
    for k in range(int(20 * 60 / DT)):  # twenty minutes, with a crude robot that obeys
        frame, buttons = p.step(k * DT, policy)
        used = set(frame.buttons) | set(frame.paddles) | set(frame.axes)
        used |= {f"pad{tc.pad}_{tc.quadrant()}" for tc in frame.touches}
        assert used <= bound, used - bound
        assert set(frame.buttons) <= set(BUTTONS) and set(frame.paddles) <= set(PADDLES)
        assert all(name in AXES and -1 <= v <= 1 for name, v in frame.axes.items())
        assert all(f"pad{tc.pad}_{tc.quadrant()}" in TOUCH_INPUTS for tc in frame.touches)
        assert set(buttons) <= {ROBOT_ON}
        if ROBOT_ON in buttons:
            pressed_on += 1
            policy = "stand"
        elif "start" in frame.buttons:  # the map's motion stop
            policy = "motion_stop"
        seen[p.activity] += 1
    assert pressed_on >= 2  # at startup and after motion stops
    assert {"sweep", "clip", "walk", "episodic", "motion_stop", "other", "robot_on"} <= set(seen)


def test_puppeteer_abandons_an_activity_when_the_robot_stops():
    p = RandomPuppeteer(load_mapping("steamdeck"), np.random.default_rng(1),
                        weights={"walk": 1.0})
    _, buttons = p.step(0.0, "startup")
    assert buttons == (ROBOT_ON,)
    t = DT
    while p.activity != "walk":
        p.step(t, "stand")
        t += DT
    p.step(t + DT, "fall")
    assert p.activity == "wait"  # lying down: hands off until picked up
    _, buttons = p.step(t + 2.0, "startup")
    assert p.activity == "robot_on" and buttons == (ROBOT_ON,)


def test_clamp_counter_counts_commands_outside_the_trained_ranges(policies):
    from puppet.clock import SimClock
    from puppet.control.feet import FeetKinematics
    from puppet.model import load_model
    from puppet.onboard.loop import OnboardLoop
    from puppet.onboard.ports import LocalPort
    from puppet.onboard.twin import MujocoTwin
    from puppet.transport.messages import PolicyMsg

    clock = SimClock()
    port = LocalPort(clock)
    loop = OnboardLoop(MujocoTwin(load_model(fixed_base=True)), PolicyLibrary.load(policies),
                       port, clock, feet=FeetKinematics())
    counter = ClampCounter()
    counter.observe(loop)
    assert counter.ticks == 0  # frozen at startup: no policy command
    port.send(PolicyMsg(resume=True))
    loop.tick()
    counter.observe(loop)
    assert counter.ticks == 1 and counter.clamped_ticks == 0
    lo, hi, _ = loop.library.get("stand").metadata.command_bounds()
    loop.switcher.stand_command = np.where(np.arange(lo.size) == 0, hi + 1.0, lo)
    loop.switcher.stand_command[-1] = np.nan
    counter.observe(loop)
    res = counter.result()
    assert res["clamped_ticks"] == 1 and len(res["by_field"]) == 2
    assert all(k.startswith("perpetual.") for k in res["by_field"])


def test_cli_writes_the_report(policies, tmp_path, capsys):
    rc = main(["soak", "--sim-hours", "0.002", "--policies", str(policies), "--out",
               str(tmp_path), "--seed", "2", "--progress-every", "0.05"])
    assert rc == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["ticks"] == 360 and report["seed"] == 2
    out = capsys.readouterr().out
    assert "soak: 0.002 simulated hours" in out and "done:" in out
    assert main(["soak", "--sim-hours", "0", "--policies", str(policies), "--out",
                 str(tmp_path)]) == 2


@pytest.mark.parametrize("flags, name, categories", [
    (["--disturbances", "small"], "small", ["short_small", "long_small"]),
    (["--disturbances", "off"], "off", []),
    (["--no-disturbances"], "off", [])])
def test_cli_picks_the_disturbance_categories(policies, tmp_path, capsys, flags, name, categories):
    rc = main(["soak", "--sim-hours", "0.001", "--policies", str(policies), "--out", str(tmp_path),
               "--fixed-base", *flags])
    assert rc == 0
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["disturbances"] == categories
    assert f"disturbances {name}" in capsys.readouterr().out


def test_an_unknown_disturbance_set_is_refused(policies, tmp_path, capsys):
    with pytest.raises(SystemExit):
        main(["soak", "--sim-hours", "0.001", "--policies", str(policies), "--out", str(tmp_path),
              "--disturbances", "large"])
    assert "invalid choice: 'large'" in capsys.readouterr().err
    with pytest.raises(ValueError, match="--disturbances must be one of all, small, off"):
        soak(0.001, policies=PolicyLibrary.load(policies), disturbances="large")
    assert not (tmp_path / "report.json").exists()


@pytest.mark.slow
def test_one_simulated_hour(policies):
    """The issue's soak length, with whatever policies/ holds (tiny ones when it is empty)."""
    lib = PolicyLibrary.load()
    if "stand" not in lib:
        lib = PolicyLibrary.load(policies)
    report = soak(1.0, seed=0, policies=lib)
    assert report["ticks"] == 180000
    assert sum(report["time_per_policy_s"].values()) == pytest.approx(3600.0, abs=1e-3)
    assert report["memory"]["rss_mb_growth"] < 100.0
