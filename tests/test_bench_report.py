"""bench/run.py's machine load: CPU use sampled over a window, so a paused process reads idle."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
import run as bench_run  # noqa: E402


def _use(pid: int, window_s: float) -> float:
    before = bench_run.cpu_seconds()
    time.sleep(window_s)
    return bench_run.cpu_seconds()[pid] - before[pid]


def test_cpu_use_is_sampled_over_the_window_not_the_lifetime():
    busy = subprocess.Popen([sys.executable, "-c", "while True: pass"])
    try:
        time.sleep(0.5)
        assert _use(busy.pid, 0.5) > 0.05  # running: it uses CPU within the window
        os.kill(busy.pid, signal.SIGSTOP)
        time.sleep(0.05)
        # Its lifetime average is near 100 %; stopped, it uses nothing within the window.
        assert _use(busy.pid, 0.5) == 0.0
        report = bench_run.busiest(window_s=0.3, count=50)
        assert f"-c while True: pass` 0 %" in report or "while True" not in report
    finally:
        busy.kill()
        busy.wait()
