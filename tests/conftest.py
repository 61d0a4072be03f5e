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


@pytest.fixture(autouse=True)
def subnormal_floats_restored():
    """sim.train's Trainer turns on flushing subnormal floats to zero for the whole process (CPU
    arithmetic on them is many times slower). Turned off again after each test: with it on, the
    smallest subnormal compares equal to zero and hypothesis's float strategies fail."""
    yield
    import sys

    torch = sys.modules.get("torch")
    if torch is not None:
        torch.set_flush_denormal(False)
