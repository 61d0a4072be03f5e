"""Offscreen rendering of the twin: still images and MP4 videos.

Uses MuJoCo's renderer with whatever GL backend MUJOCO_GL selects (egl or
osmesa on a machine without a display; ``puppet/__init__`` picks egl if unset).
"""

from __future__ import annotations

from pathlib import Path

import imageio.v2 as imageio
import mujoco
import numpy as np

DEFAULT_CAMERA = "follow"


class Renderer:
    """Renders frames of ``model``/``data`` from the model's framing camera."""

    def __init__(self, model: mujoco.MjModel, width: int = 640, height: int = 480,
                 camera: str | int = DEFAULT_CAMERA):
        self._renderer = mujoco.Renderer(model, height=height, width=width)
        self.camera = camera
        self._option = mujoco.MjvOption()

    def frame(self, data: mujoco.MjData) -> np.ndarray:
        """(H, W, 3) uint8 image of the current state."""
        self._renderer.update_scene(data, camera=self.camera, scene_option=self._option)
        return self._renderer.render().copy()

    def close(self) -> None:
        self._renderer.close()


def save_still(image: np.ndarray, path: Path | str) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    imageio.imwrite(path, image)
    return path


class VideoWriter:
    """MP4 (H.264) writer; use as a context manager and ``append`` frames."""

    def __init__(self, path: Path | str, fps: float = 30.0):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._writer = imageio.get_writer(self.path, fps=fps, codec="libx264", quality=7,
                                          macro_block_size=8, ffmpeg_log_level="error")
        self.frames = 0

    def append(self, image: np.ndarray) -> None:
        self._writer.append_data(image)
        self.frames += 1

    def close(self) -> None:
        self._writer.close()

    def __enter__(self) -> "VideoWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
