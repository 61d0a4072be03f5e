"""The evaluation harness runs trials through the onboard loop and detects falls."""

import numpy as np
import pytest

from sim.evaluate import markdown, run_trial
from test_policy import make_policy


def test_an_untrained_standing_policy_falls_and_the_trial_says_so(tmp_path):
    make_policy(tmp_path, "perpetual", seed=4)
    trial = run_trial("standing", seed=0, policies=tmp_path)
    assert not trial.survived and not trial.completed
    assert 0.0 < trial.seconds < 10.0  # ended at the fall, not after the full 60 s
    assert np.isfinite(trial.mae) and trial.mae > 0.0


def test_a_fall_is_recorded_with_its_cause_mode_command_and_pushes(tmp_path):
    from puppet.control.commands import StandCommand

    make_policy(tmp_path, "perpetual", seed=4)
    trial = run_trial("standing", seed=0, policies=tmp_path, track=False)
    fall = trial.fall
    assert not trial.survived and fall is not None
    assert fall["t"] == round(trial.seconds, 2) and fall["mode"] == "stand"
    assert fall["cause"] in ("ground contact", "tilt") and fall["tilt_rad"] >= 0.0
    assert list(fall["command"]) == list(StandCommand.names())
    for push in fall["pushes"]:  # the small categories only: at most 5 N and 0.25 N m per axis
        assert push["category"] in ("short_small", "long_small")
        assert 0.0 <= push["force_n"] <= 5.0 * 3 ** 0.5 and 0.0 <= push["torque_nm"] <= 0.25 * 3 ** 0.5
        assert push["held_s"] >= 0.0 and np.linalg.norm(push["force_xyz"]) == pytest.approx(push["force_n"], abs=0.02)
    on = [q["force_xyz"][:2] for q in fall["pushes"] if q["still_on"]]
    net = np.linalg.norm(np.sum(on, axis=0)) if on else 0.0  # the path frame turns it, keeps its size
    assert np.linalg.norm(fall["net_force_xy_n"]) == pytest.approx(net, abs=0.05)
    assert np.linalg.norm(fall["lean_xy"]) == pytest.approx(np.sin(fall["tilt_rad"]), abs=2e-3)
    calm = run_trial("standing", seed=0, policies=tmp_path, track=False, seconds=0.2, disturbances=())
    assert calm.survived and calm.fall is None


def test_results_table_sums_up_the_falls():
    push = {"category": "long_small", "body": "torso", "force_n": 4.0, "torque_nm": 0.1, "still_on": True}
    seeds = [{"seed": 0, "completed": True, "seconds": 60.0},
             {"seed": 1, "completed": False, "seconds": 3.5,
              "fall": {"cause": "ground contact", "lean_xy": [-0.6, 0.2],
                       "pushes": [{**push, "held_s": 2.0}, {**push, "held_s": 4.0}]}},
             {"seed": 2, "completed": False, "seconds": 9.0,
              "fall": {"cause": "tilt", "lean_xy": [0.1, -0.7], "pushes": [{**push, "held_s": 6.0},
                                                   {**push, "body": "head", "held_s": 1.0}]}},
             {"seed": 3, "completed": False, "seconds": 20.0,
              "fall": {"cause": "tilt", "lean_xy": [-0.7, -0.1], "pushes": []}}]
    table = markdown({"standing": {"trials": 4, "completed": 0.25, "target": 0.99, "mae_rad": 0.05,
                                   "paper_mae_rad": 0.035, "mean_velocity_error": None, "per_seed": seeds}})
    assert ("- standing: 3 falls (1 ground contact, 2 tilt; leaning backward 2, right 1). Pushes on at the fall or ended in the 1 s "
            "before: torso (long_small) in 2, held 5.0 s median; head (long_small) in 1, held 1.0 s median. "
            "Falls with no push around them: 1.") in table


def test_the_control_run_without_disturbances_says_so(tmp_path):
    from sim.evaluate import main

    make_policy(tmp_path / "p", "perpetual", seed=4)
    main(["--policies", str(tmp_path / "p"), "--only", "standing", "--trials", "2", "--workers", "1",
          "--no-figures", "--no-disturbances", "--out", str(tmp_path / "out")])
    assert "Disturbances: none" in (tmp_path / "out" / "results.md").read_text()
    main(["--policies", str(tmp_path / "p"), "--only", "standing", "--trials", "1", "--workers", "1",
          "--no-figures", "--out", str(tmp_path / "out")])
    assert "Disturbances: short/small and long/small" in (tmp_path / "out" / "results.md").read_text()
    per_seed = json.loads((tmp_path / "out" / "results.json").read_text())["standing"]["per_seed"]
    assert [r["seed"] for r in per_seed] == [0] and not per_seed[0]["completed"]
    assert 0.0 < per_seed[0]["seconds"] < 60.0  # the untrained policy falls
    seen = []
    run_trial("standing", 0, tmp_path / "p", seconds=0.1, disturbances=(),
              observe=lambda loop, twin, t: seen.append(twin.disturbances))
    assert seen and all(d is None for d in seen)


def test_first_seed_runs_a_fresh_set_of_seeds(tmp_path):
    from sim.evaluate import main

    make_policy(tmp_path / "p", "perpetual", seed=4)
    main(["--policies", str(tmp_path / "p"), "--only", "standing", "--trials", "2", "--workers", "1",
          "--first-seed", "200", "--no-figures", "--out", str(tmp_path / "out")])
    assert "Seeds 200-201 " in (tmp_path / "out" / "results.md").read_text()
    result = json.loads((tmp_path / "out" / "results.json").read_text())["standing"]
    assert result["first_seed"] == 200 and [r["seed"] for r in result["per_seed"]] == [200, 201]
    assert result["per_seed"][0]["seconds"] == round(run_trial("standing", 200, tmp_path / "p", track=False).seconds, 2)


def test_a_handover_trial_walks_and_stands_by_turns_through_the_switcher():
    """With the preliminary policies, so that the robot stays up long enough to switch."""
    from sim.evaluate import REPO

    modes = []
    trial = run_trial("handover", 3, REPO / "policies" / "preliminary", seconds=12.0, disturbances=(),
                      track=False, observe=lambda loop, twin, t: modes.append(loop.switcher.mode))
    switches = [i for i in range(1, len(modes)) if modes[i] != modes[i - 1]]
    assert modes[0] == "stand" and len(switches) >= 2  # stand, walk, stand at least
    assert {modes[i] for i in switches} <= {"stand", "walk"}
    held = np.diff(switches) * 0.02  # 2-5 s each, the walk's end waiting for double support
    assert np.all((held > 1.9) & (held < 5.6))
    assert trial.seconds == pytest.approx(12.0, abs=0.03) or not trial.survived


def test_an_episodic_trial_watches_the_standing_handover_after_the_motion():
    """Lead-in, the motion, then EPISODIC_TAIL of standing: a fall soon after the end is the
    motion's (the preliminary jump, without pushes, survives it)."""
    from sim.evaluate import EPISODIC_TAIL, REPO

    modes = []
    trial = run_trial("jump", 0, REPO / "policies" / "preliminary", disturbances=(), track=False,
                      observe=lambda loop, twin, t: modes.append(loop.switcher.mode))
    motion_ticks = sum(m == "episodic:jump" for m in modes)
    after = len(modes) - modes.index("episodic:jump") - motion_ticks
    assert trial.completed and motion_ticks > 0
    assert after * 0.02 == pytest.approx(EPISODIC_TAIL, abs=0.05)  # to the tick, give or take two
    assert set(modes[-after:]) == {"stand"}


def test_a_handover_evaluation_needs_standing_and_walking(tmp_path):
    from sim.evaluate import main

    make_policy(tmp_path, "perpetual", seed=4)
    with pytest.raises(SystemExit, match="handover needs standing and walking"):
        main(["--policies", str(tmp_path), "--only", "handover", "--trials", "1", "--no-figures",
              "--out", str(tmp_path / "out")])


def test_the_standing_reference_is_solved_once_per_command_and_never_goes_stale(monkeypatch):
    from types import SimpleNamespace

    from puppet.control.commands import StandCommand
    from sim.evaluate import _reference
    from sim.reference.standing import StandingReference

    rng = np.random.default_rng(3)
    direct = StandingReference()
    commands = [rng.uniform(StandCommand.lower(), StandCommand.upper()) for _ in range(3)]
    sequence = [commands[k] for k in (0, 0, 1, 2, 0)]
    frames = rng.uniform(-2.0, 2.0, (len(sequence), 3))  # the path frame moves on; the joints must not care
    fresh = [direct.evaluate(f[None], c[None]).q[0] for f, c in zip(frames, sequence)]

    solves = []
    solve = StandingReference.evaluate
    monkeypatch.setattr(StandingReference, "evaluate",
                        lambda self, *a, **kw: solves.append(1) or solve(self, *a, **kw))
    expected = _reference("standing")
    solves.clear()  # building the reference solves the nominal pose once
    for frame, command, pose in zip(frames, sequence, fresh):
        sw = SimpleNamespace(mode="stand", path_frame=frame, stand_command=command.copy())
        np.testing.assert_allclose(expected(sw), pose, atol=1e-12)
    assert len(solves) == 4  # the repeated command is not solved again; a new one always is


def test_results_table_lists_each_policy_beside_the_paper():
    table = markdown({"standing": {"trials": 5, "completed": 0.4, "target": 0.99, "mae_rad": 0.05,
                                   "paper_mae_rad": 0.035, "mean_velocity_error": None}})
    assert "| standing | 5 | 40.0 % | 99 % | 0.050 | 0.035 | - | - |" in table
    assert "Seeds 0-4 " in table


def test_results_table_says_when_the_failed_trials_ended():
    seeds = [{"seed": 0, "completed": True, "seconds": 6.0}, {"seed": 1, "completed": False, "seconds": 3.5},
             {"seed": 2, "completed": False, "seconds": 2.0}, {"seed": 3, "completed": False, "seconds": 4.1}]
    table = markdown({"jump": {"trials": 4, "completed": 0.25, "target": 0.95, "mae_rad": 0.05,
                               "paper_mae_rad": 0.043, "mean_velocity_error": None, "per_seed": seeds}})
    assert "| jump | 4 | 25.0 % | 95 % | 0.050 | 0.043 | - | 3.5 (2.0-4.1) |" in table


# -- figures and push survival (sim.evaluate_figures) ---------------------------------------
# Untrained policies fall within about half a second, so the parts run with short lead-ins
# and a short switching script; the outputs must still be complete and consistent.

import csv
import json
import logging
from dataclasses import replace

from puppet.control.disturbance import SHORT_LARGE, SHORT_SMALL
from puppet.policy.library import PolicyLibrary
from puppet.onboard.switcher import Switcher
from sim import evaluate_figures as ef
from sim.evaluate import main

SHORT_SCRIPT = (("stand", 0.1), ("walk", 0.1), ("stand", 0.02), ("episodic", None), ("stand", 0.2))


@pytest.fixture(scope="module")
def policies(tmp_path_factory):
    """Standing, walking and a jump exported with sim.export; the jump's weights are large
    enough that its actions saturate the drives (torques at their limits)."""
    folder = tmp_path_factory.mktemp("policies")
    make_policy(folder, "perpetual", seed=4)
    make_policy(folder, "periodic", seed=5)
    make_policy(folder, "episodic", "jump", seed=6, duration=2.4, scale=1.0)
    return folder


def rows(path):
    with path.open() as f:
        return list(csv.DictReader(f))


def test_velocity_figure_records_commanded_and_measured_path_velocity(policies, tmp_path):
    r = ef.velocity(PolicyLibrary.load(policies), policies, tmp_path, lead_in=0.1)
    assert (tmp_path / "velocity.png").stat().st_size > 10_000
    series = rows(tmp_path / "velocity.csv")
    assert list(series[0]) == ["t", "mode", "cmd_vx", "cmd_vy", "cmd_yaw_rate", "vx", "vy", "yaw_rate"]
    walking = [s for s in series if s["mode"] == "walk"]
    assert len(walking) == r["walking_samples"] > 5
    values = np.array([[float(s[k]) for k in list(s)[2:]] for s in walking])
    assert np.isfinite(values).all() and np.abs(values[:, :3]).max() > 0.0  # the commands sweep out
    assert all(np.isfinite(v) for v in r["mean_abs_error"].values())


def test_jump_torque_stays_within_the_velocity_dependent_limits(policies, tmp_path):
    r = ef.jump_torque(PolicyLibrary.load(policies), policies, tmp_path, lead_in=0.1)
    assert (tmp_path / "jump_torque.png").stat().st_size > 10_000
    series = rows(tmp_path / "jump_torque.csv")
    assert sum(s["mode"] == "episodic:jump" for s in series) == r["motion_samples"] > 0
    for joint in ef.TORQUE_JOINTS:
        tau, lo, hi = (np.array([float(s[f"{joint}_{q}"]) for s in series]) for q in ("tau", "lower", "upper"))
        tol = 1e-5 * np.abs(hi - lo).max()  # the CSV's 6 significant digits
        assert np.all(lo - tol <= tau) and np.all(tau <= hi + tol)
    assert r["max_limit_excess"] <= 1e-12
    assert max(r["at_limit"].values()) > 0.0  # the saturating jump reaches its limits


def test_action_continuity_is_measured_at_the_switch_ticks(policies, tmp_path, monkeypatch):
    # The paper's rule alone: these test policies fall within a second, before a walk settles.
    monkeypatch.setitem(Switcher.__init__.__kwdefaults__, "settle_timeout", 0.0)
    r = ef.switching(PolicyLibrary.load(policies), policies, tmp_path, script=SHORT_SCRIPT)
    assert (tmp_path / "switching.png").stat().st_size > 10_000
    series = rows(tmp_path / "switching.csv")
    modes = [s["mode"] for s in series]
    actions = np.array([[float(s[f"a_{n}"]) for n in ef.ROBOT.joint_names] for s in series])
    ticks = [i for i in range(1, len(modes)) if modes[i] != modes[i - 1]]
    assert len(ticks) >= 2 and modes[ticks[0]] == "walk"
    assert [s["tick"] for s in r["switches"]] == ticks and r["switches_logged"] == len(ticks)
    for s in r["switches"]:
        i = s["tick"]
        assert (s["from"], s["to"]) == (modes[i - 1], modes[i])
        assert s["max_change"] == pytest.approx(np.abs(actions[i] - actions[i - 1]).max(), rel=1e-4, abs=1e-6)
        assert np.isfinite(s["ratio"]) and s["ratio"] > 0.0
    assert np.isfinite(r["median_change"]) and r["median_change"] > 0.0


def test_switch_metric_compares_each_switch_with_the_median_change_elsewhere():
    actions = np.zeros((6, 3))
    actions[:, 0] = [0.0, 0.1, 0.2, 1.2, 1.3, 1.4]  # steps of 0.1, a jump of 1.0 at tick 3
    m = ef.switch_metric(actions, ["stand", "stand", "stand", "walk", "walk", "walk"])
    assert m["median_change"] == pytest.approx(0.1)
    [s] = m["switches"]
    assert (s["tick"], s["from"], s["to"]) == (3, "stand", "walk")
    assert s["max_change"] == pytest.approx(1.0) and s["ratio"] == pytest.approx(10.0)


def test_large_pushes_are_counted_and_a_fall_after_one_is_not_survived(policies):
    fast = replace(SHORT_LARGE, off=(0.05, 0.1))  # a large push every 0.15-0.2 s
    r = ef.push_trial(0, policies, seconds=5.0, categories=(SHORT_SMALL, fast))
    assert not r["survived"] and r["seconds"] < 5.0
    assert r["large_pushes"] >= 1 and r["large_pushes_survived"] == 0


def test_a_missing_policy_skips_its_part_with_a_line_naming_the_file(policies, tmp_path, caplog):
    only_standing = tmp_path / "standing_only"
    only_standing.mkdir()
    (only_standing / "standing.onnx").write_bytes((policies / "standing.onnx").read_bytes())
    with caplog.at_level(logging.WARNING, logger="sim.evaluate"):
        extra = ef.run(only_standing, tmp_path / "out", push_trials=1, workers=1, push_seconds=1.0)
    figs = extra["figures"]
    assert "walking.onnx is missing" in figs["velocity"]["skipped"]
    assert "jump.onnx is missing" in figs["jump_torque"]["skipped"]
    assert "no policy switch is possible" in figs["switching"]["skipped"]
    assert extra["push_survival"]["trials"] == 1  # standing is there: the push trials ran
    assert "velocity figure skipped" in caplog.text and "jump torque figure skipped" in caplog.text
    empty = tmp_path / "none"
    empty.mkdir()
    extra = ef.run(empty, tmp_path / "out2", push_trials=1, workers=1)
    assert "standing.onnx is missing" in extra["push_survival"]["skipped"]
    assert "standing.onnx is missing" in ef.markdown(extra)
    assert not list((tmp_path / "out2").glob("*.png"))


def test_the_cli_writes_figures_and_push_survival_beside_the_table(policies, tmp_path):
    out = tmp_path / "eval"
    main(["--policies", str(policies), "--only", "standing", "--trials", "1", "--workers", "1",
          "--push-trials", "2", "--push-seconds", "2", "--out", str(out)])
    results = json.loads((out / "results.json").read_text())
    assert results["standing"]["trials"] == 1
    assert set(results["figures"]) == {"velocity", "jump_torque", "switching"}
    assert results["push_survival"]["trials"] == 2 and 0.0 <= results["push_survival"]["survival"] <= 1.0
    md = (out / "results.md").read_text()
    assert "| standing | 1 |" in md and "## Figures" in md and "## Push survival" in md
    for name in ("velocity.png", "velocity.csv", "jump_torque.png", "switching.png"):
        assert (out / name).stat().st_size > 0
    main(["--policies", str(policies), "--only", "standing", "--trials", "1", "--workers", "1",
          "--no-figures", "--out", str(tmp_path / "plain")])
    assert "figures" not in json.loads((tmp_path / "plain" / "results.json").read_text())


def test_an_update_reruns_one_task_and_keeps_the_rest_only_while_their_policy_files_are_unchanged(policies, tmp_path):
    import hashlib
    import json
    import shutil

    folder = tmp_path / "policies"
    shutil.copytree(policies, folder)
    out = tmp_path / "eval"
    base = ["--policies", str(folder), "--workers", "1", "--no-figures", "--out", str(out)]
    main(base + ["--only", "walking", "jump", "--trials", "2"])
    first = json.loads((out / "results.json").read_text())

    def sha(name):
        return hashlib.sha256((folder / name).read_bytes()).hexdigest()

    assert first["policies"] == {"walking": {"stand": sha("standing.onnx"), "walk": sha("walking.onnx")},
                                 "jump": {"stand": sha("standing.onnx"), "episodic:jump": sha("jump.onnx")}}
    assert first["disturbances"] == "small"
    # A new jump: its entry is measured again, walking's is kept as it was.
    make_policy(folder, "episodic", "jump", seed=7, duration=2.4, scale=1.0)
    main(base + ["--only", "jump", "--trials", "3", "--update"])
    second = json.loads((out / "results.json").read_text())
    assert second["walking"] == first["walking"] and second["jump"]["trials"] == 3
    assert second["policies"]["jump"]["episodic:jump"] == sha("jump.onnx") != first["policies"]["jump"]["episodic:jump"]
    assert second["policies"]["walking"] == first["policies"]["walking"]
    md = (out / "results.md").read_text()
    assert "| walking | 2 |" in md and "| jump | 3 |" in md
    # A new walking policy: keeping walking's entry would be stale, so nothing is written.
    written = (out / "results.json").read_bytes()
    make_policy(folder, "periodic", seed=8)
    with pytest.raises(SystemExit, match="walking: measured with a walk policy that is now another file; "
                                         "re-run --only walking"):
        main(base + ["--only", "jump", "--trials", "1", "--update"])
    assert (out / "results.json").read_bytes() == written
    main(base + ["--only", "walking", "--trials", "1", "--update"])  # re-run it: accepted
    assert json.loads((out / "results.json").read_text())["policies"]["walking"]["walk"] == sha("walking.onnx")
    # Other disturbances, a file written before policies were recorded, or no --only: refused.
    with pytest.raises(SystemExit, match="disturbances: 'small', this run's 'none'"):
        main(base + ["--only", "jump", "--trials", "1", "--update", "--no-disturbances"])
    legacy = json.loads((out / "results.json").read_text())
    del legacy["policies"]
    (out / "results.json").write_text(json.dumps(legacy))
    with pytest.raises(SystemExit, match="policies: not recorded"):
        main(base + ["--only", "jump", "--trials", "1", "--update"])
    with pytest.raises(SystemExit):
        main(base + ["--update"])
    with pytest.raises(SystemExit, match="results.json: file: not found"):
        main(base[:-1] + [str(tmp_path / "elsewhere"), "--only", "jump", "--update"])


def test_an_update_reruns_a_section_named_in_only_and_keeps_the_other(policies, tmp_path):
    import json
    import shutil

    folder = tmp_path / "policies"
    shutil.copytree(policies, folder)
    out = tmp_path / "eval"
    base = ["--policies", str(folder), "--workers", "1", "--push-trials", "1", "--push-seconds", "2",
            "--out", str(out)]
    main(base + ["--only", "jump", "--trials", "1"])
    first = json.loads((out / "results.json").read_text())
    assert {"jump", "figures", "push_survival"} <= set(first)
    # The figures jump, so a new jump leaves them stale: refused until they are named too.
    make_policy(folder, "episodic", "jump", seed=7, duration=2.4, scale=1.0)
    written = (out / "results.json").read_bytes()
    with pytest.raises(SystemExit, match="figures: measured with a episodic:jump policy that is now another "
                                         "file; re-run --only figures"):
        main(base + ["--only", "jump", "--trials", "1", "--update"])
    assert (out / "results.json").read_bytes() == written
    main(base + ["--only", "jump", "figures", "--trials", "2", "--update"])
    second = json.loads((out / "results.json").read_text())
    assert second["jump"]["trials"] == 2 and second["push_survival"] == first["push_survival"]
    assert second["policies"]["figures"]["episodic:jump"] == second["policies"]["jump"]["episodic:jump"] \
        != first["policies"]["figures"]["episodic:jump"]
    assert second["figures"]["jump_torque"]["file"] == "jump_torque.png"
    assert "## Figures" in (out / "results.md").read_text()
    # Sections alone run and nothing else; a section with --no-figures is a contradiction.
    main(base[:-1] + [str(tmp_path / "sections"), "--only", "push_survival"])
    alone = json.loads((tmp_path / "sections" / "results.json").read_text())
    assert set(alone) == {"push_survival", "policies", "disturbances"}
    assert (tmp_path / "sections" / "results.md").read_text().startswith("## ")  # no trials table above it
    with pytest.raises(SystemExit):
        main(base + ["--only", "figures", "--no-figures"])


def test_an_episodic_motion_ends_facing_its_own_end_heading():
    from sim.evaluate import HEADING_TOLERANCE, end_heading_error

    frame = np.array([0.2, -0.1, 0.3])
    # The spin ends turned by pi from its start frame; the bow where it started.
    assert end_heading_error("spin", frame, 0.3 + np.pi) == pytest.approx(0.0, abs=1e-6)
    assert abs(end_heading_error("spin", frame, 0.3)) == pytest.approx(np.pi, abs=1e-6)  # never turned
    assert end_heading_error("bow", frame, 0.5) == pytest.approx(0.2, abs=1e-6)
    assert HEADING_TOLERANCE < np.pi / 2


def test_results_table_sums_up_the_heading_at_the_motions_end():
    seeds = [{"seed": 0, "completed": True, "seconds": 6.0, "heading_error": 0.1},
             {"seed": 1, "completed": False, "seconds": 6.0, "heading_error": -2.9},
             {"seed": 2, "completed": True, "seconds": 6.0, "heading_error": -0.3},
             {"seed": 3, "completed": False, "seconds": 2.0}]  # fell before the end
    table = markdown({"spin": {"trials": 4, "completed": 0.5, "target": 0.95, "mae_rad": 0.05,
                               "paper_mae_rad": None, "mean_velocity_error": None, "per_seed": seeds}})
    assert ("- spin: 3 motions ended, heading error at the end 0.30 rad median, 2.90 max; "
            "1 more than 0.5 rad off (not completed).") in table
