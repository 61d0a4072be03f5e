"""sim.push_limit: the held-push probe on the committed standing checkpoint, and the criterion's push sums."""

from pathlib import Path

import numpy as np
import pytest
import torch

from sim.push_limit import DIRECTIONS, criterion_push_share, held_push_survival, main

STANDING = Path(__file__).resolve().parents[1] / "policies" / "checkpoints" / "standing" / "checkpoint.pt"


def test_a_trained_stander_holds_no_push_and_falls_to_a_shove_in_every_direction():
    table = held_push_survival(STANDING, forces=(0.0, 150.0), repeats=1, seconds=1.0, onset=0.2)
    assert table.forces == (0.0, 150.0)
    assert set(table.share) == set(DIRECTIONS)
    assert all(values == [1.0, 0.0] for values in table.share.values()), table.share
    # It stands balanced: its centre of mass over its soles (they reach 50 mm either way of the reference's).
    assert abs(table.com_ahead_mm) < 20.0, table.com_ahead_mm


def test_the_criterion_pushes_sum_to_at_most_their_physical_total():
    # Every small push at its maximum, aligned, is about 27 N torso-equivalent: 30 N is never
    # reached; 1 N, with pushes on most of the time, in most 20 s trials.
    table = criterion_push_share(forces=(1.0, 10.0, 14.0, 30.0), trials=200, seconds=20.0)
    for direction, share in table.share.items():
        assert share[0] > 0.85, direction
        assert share[0] >= share[1] >= share[2] >= share[3] == 0.0, (direction, share)
    # The table is symmetric: no direction is pushed harder than another.
    at_10 = np.array([share[1] for share in table.share.values()])
    assert at_10.max() - at_10.min() < 0.15, table.share


def test_the_table_prints_one_row_per_direction():
    table = criterion_push_share(forces=(5.0, 50.0), trials=20, seconds=2.0)
    lines = table.lines("force [N]")
    assert lines[0].split() == ["force", "[N]", "5", "50"]
    assert [line.split()[0] for line in lines[1:]] == list(DIRECTIONS)


def test_a_missing_or_episodic_checkpoint_is_refused(tmp_path):
    with pytest.raises(SystemExit, match="no such checkpoint"):
        held_push_survival(tmp_path / "none.pt")
    torch.save({"config": {"task": "jump"}, "actor_state_dict": {}}, tmp_path / "jump.pt")
    with pytest.raises(SystemExit, match="'config.task' is 'jump'"):
        held_push_survival(tmp_path / "jump.pt")
    with pytest.raises(SystemExit):
        main([str(tmp_path / "jump.pt"), "--repeats", "0"])


def test_a_posture_is_held_through_the_probe():
    # Torso pitched back to its range's end puts the centre of mass well behind where it stands
    # at the default command.
    upright = held_push_survival(STANDING, forces=(0.0,), repeats=1, seconds=0.2, onset=0.3)
    leaning = held_push_survival(STANDING, forces=(0.0,), repeats=1, seconds=0.2, onset=0.3,
                                 command={"torso_pitch": -0.25})
    assert leaning.com_ahead_mm < upright.com_ahead_mm - 8.0, (leaning.com_ahead_mm, upright.com_ahead_mm)


def test_a_bad_posture_is_refused_with_the_field_and_the_reason():
    with pytest.raises(SystemExit, match="no command field 'vx' in StandCommand"):
        held_push_survival(STANDING, command={"vx": 0.3})
    with pytest.raises(SystemExit, match=r"head_pitch=0.9 is outside its range \[-0.7, 0.7\]"):
        held_push_survival(STANDING, command={"head_pitch": 0.9})
    with pytest.raises(SystemExit):
        main([str(STANDING), "--command", "head_pitch"])  # no value: argparse's usage error
