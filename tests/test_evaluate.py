"""The evaluation harness runs trials through the onboard loop and detects falls."""

import numpy as np

from sim.evaluate import markdown, run_trial
from test_policy import make_policy


def test_an_untrained_standing_policy_falls_and_the_trial_says_so(tmp_path):
    make_policy(tmp_path, "perpetual", seed=4)
    trial = run_trial("standing", seed=0, policies=tmp_path)
    assert not trial.survived and not trial.completed
    assert 0.0 < trial.seconds < 10.0  # ended at the fall, not after the full 60 s
    assert np.isfinite(trial.mae) and trial.mae > 0.0


def test_results_table_lists_each_policy_beside_the_paper():
    table = markdown({"standing": {"trials": 5, "completed": 0.4, "target": 0.99, "mae_rad": 0.05,
                                   "paper_mae_rad": 0.035, "mean_velocity_error": None}})
    assert "| standing | 5 | 40.0 % | 99 % | 0.050 | 0.035 | - |" in table
