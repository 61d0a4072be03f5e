"""Keeping Python's garbage collector out of the real-time loops."""

from __future__ import annotations

import gc


def freeze_startup_heap() -> None:
    """Collect once, then exempt every object alive now from later collections (``gc.freeze``).

    Call it when a real-time process has built its models, policies and libraries, just
    before its loop starts. A full collection scans every tracked object; over the onboard
    process's startup heap that took 11-38 ms on a 2-core machine, up to two 50 Hz
    periods. Frozen, those objects are skipped, and collections scan only what the loop has
    allocated since."""
    gc.collect()
    gc.freeze()
