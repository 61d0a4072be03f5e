"""Test-wide environment: headless SDL and offscreen MuJoCo rendering; a fixture for tests that
send in real time."""

import gc
import os

import pytest

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")


@pytest.fixture
def no_gc_pauses():
    """For tests in which this process stands in for a real-time operator, sending at 50 Hz
    against the onboard's 0.25 s link timeout. Late in the suite a full collection of this
    process's heap (about half a million objects) has taken 0.48 s, and the onboard rightly
    took the silence for a lost link. Collect once before the test, then keep the collector
    off until it ends."""
    gc.collect()
    gc.disable()
    try:
        yield
    finally:
        gc.enable()
