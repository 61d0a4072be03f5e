"""puppet: puppeteering and show control for a bipedal robot character."""

import os as _os

# MuJoCo picks its GL backend at import time; without a display, render offscreen with EGL.
if not (_os.environ.get("DISPLAY") or _os.environ.get("WAYLAND_DISPLAY")):
    _os.environ.setdefault("MUJOCO_GL", "egl")

__version__ = "0.1.0"
