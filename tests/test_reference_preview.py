"""The preview tool renders a reference kinematically into a video and plots it."""

import imageio.v2 as imageio
import numpy as np

from sim.reference import preview


def test_preview_writes_a_video_and_a_plot(tmp_path):
    out, png = tmp_path / "bow.mp4", tmp_path / "bow.png"
    args = ["bow", "--out", str(out), "--plot", str(png), "--rate", "30", "--size", "160x120",
            "--fps", "5"]  # software GL here renders a frame in about 0.2 s
    assert preview.main(args) == 0
    frames = imageio.get_reader(out)
    first = frames.get_data(0)
    mid = frames.get_data(frames.count_frames() // 2)
    assert frames.count_frames() >= 15  # 3 s at 5 fps
    assert np.abs(first.astype(int) - mid.astype(int)).mean() > 1.0  # the robot moved
    assert png.stat().st_size > 10_000


def test_walking_timeline_follows_the_path(tmp_path):
    t, state = preview.walking_timeline(50.0, (0.5, 0.0, 0.0), 2.0)
    speed = (state.torso_pos[-1, 0] - state.torso_pos[0, 0]) / (t[-1] - t[0])
    assert abs(speed - 0.5) < 0.05
