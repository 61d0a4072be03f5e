"""Motion-stop trials (sim.frozen_trials): the stop, the freeze at the gain under
test, the resume, and a fall reported with the state it came from."""

from __future__ import annotations

from puppet.onboard.loop import OnboardLoop
from puppet.onboard.safety import SafetyState
from sim import frozen_trials
from sim.evaluate import REPO
from sim.frozen_trials import trial

PRELIMINARY = REPO / "policies" / "preliminary"


def test_a_trial_stops_freezes_at_its_gain_and_resumes(monkeypatch):
    seen = []
    real_tick = OnboardLoop.tick

    def tick(loop):
        real_tick(loop)
        seen.append((loop.safety.state, loop.safety.gain))

    monkeypatch.setattr(OnboardLoop, "tick", tick)
    assert trial(PRELIMINARY, 0, 20.0, stand_s=1.0, hold_s=2.0, after_s=1.0, disturbances=()) is None
    states = [s for s, _ in seen]
    assert states[0] == SafetyState.ACTIVE and states[-1] == SafetyState.ACTIVE
    frozen = [g for s, g in seen if s == SafetyState.STOPPED]
    assert frozen and set(frozen) == {20.0}
    assert len(frozen) == round((2.0 - 0.5) / 0.02)  # the hold less the 0.5 s of forced standing


def test_a_fall_is_reported_with_the_state_it_came_from():
    # At a gain of 0.5 the frozen statue cannot hold itself up: it folds within the hold.
    fall = trial(PRELIMINARY, 0, 0.5, stand_s=1.0, hold_s=6.0, disturbances=())
    assert fall is not None and fall.seed == 0 and fall.safety == "motion_stop"
    assert 1.5 < fall.t_s <= 7.0 and fall.direction in ("forward", "backward", "left", "right")


def test_the_cli_prints_one_row_per_gain(capsys):
    frozen_trials.main(["--policies", str(PRELIMINARY), "--gains", "0.5", "20",
                        "--trials", "1", "--stand", "1", "--hold", "3", "--no-disturbances"])
    rows = capsys.readouterr().out.strip().splitlines()[2:]
    assert [r.split("|")[1].strip() for r in rows] == ["0.5x", "20x"]
    assert [r.split("|")[3].strip() for r in rows] == ["1", "0"]
