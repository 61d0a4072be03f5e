"""``puppet play --live``: a show in real time against a running onboard process over Zenoh.

The operator half is the same as headless playback (``ShowOperator``: show
timeline, cue driver, engine, outbox); only the clock (``RealClock``) and the
link differ. Each tick's messages go out through a transport ``Link`` in the
operator role, with a heartbeat at 10 Hz, and the engine sees the mode the
onboard's telemetry last reported. The report is built from the received
telemetry, plus transport latencies: operator -> onboard as the onboard
measured it (``state.link``), onboard -> operator as measured here.
"""

from __future__ import annotations

import json
import logging
import time
from pathlib import Path
from typing import Callable

import numpy as np

from puppet.clock import RealClock
from puppet.realtime import freeze_startup_heap
from puppet.show.model import Show
from puppet.show.player import DT, PROGRESS_EVERY_S, IgnoredActions, ShowOperator, telemetry_record
from puppet.show.report import ReportBuilder
from puppet.transport import (Inbox, KeySpace, Link, SessionConfig, StateMsg, load_secret,
                              open_session)
from puppet.transport.session import ONBOARD_ENDPOINT
from puppet.transport.keys import DEFAULT_ROBOT

log = logging.getLogger(__name__)

HEARTBEAT_EVERY = 5  # ticks (10 Hz)


def _stats(values: list[float]) -> dict | None:
    if not values:
        return None
    a = np.asarray(values)
    return {"n": int(a.size), "mean": round(float(a.mean()), 3),
            "p99": round(float(np.percentile(a, 99)), 3), "max": round(float(a.max()), 3)}


def play_live(show: Show, *, robot: str = DEFAULT_ROBOT, endpoint: str | None = None,
              secret: bytes | None = None, telemetry: Path | None = None, wait_s: float = 10.0,
              progress: Callable[[str], None] | None = None) -> dict:
    """Play ``show`` against the onboard process of ``robot`` at ``endpoint``; returns the report.

    Raises RuntimeError when no telemetry arrives within ``wait_s`` seconds.
    """
    say = progress or (lambda line: None)
    config = SessionConfig.operator(endpoint or ONBOARD_ENDPOINT)
    session = open_session(config if endpoint else config.with_env())
    inbox = Inbox(maxlen=256)
    link = Link(session, KeySpace(robot), "operator",
                secret if secret is not None else load_secret(robot), inbox)
    log_file = open(telemetry, "w") if telemetry is not None else None
    try:
        end = time.monotonic() + wait_s
        while inbox.latest("state") is None:
            if time.monotonic() > end:
                raise RuntimeError(f"no telemetry from robot {robot!r} at "
                                   f"{endpoint or ONBOARD_ENDPOINT} within {wait_s} s: is "
                                   "'puppet onboard' running there with the same secret?")
            link.heartbeat()
            time.sleep(0.05)
        say(f"connected to {robot}")
        operator = ShowOperator(show)
        builder, ignored = ReportBuilder(), IgnoredActions()
        to_onboard_mean: list[float] = []
        to_onboard_max: list[float] = []
        ticks = int(round(show.duration / DT)) + 1
        freeze_startup_heap()
        clock = RealClock()
        overruns, next_progress = 0, PROGRESS_EVERY_S
        for k in range(ticks):
            t = k * DT
            if clock.now() > t + DT:
                overruns += 1
            clock.sleep_until(t)
            state: StateMsg | None = inbox.latest("state")  # type: ignore[assignment]
            op = operator.step(t, state.policy if state is not None else None)
            for e in op.notes:
                if e.note:
                    say(f"{e.t:7.2f} s  {e.note}")
            for msg in op.messages():
                link.put(msg)
            if k % HEARTBEAT_EVERY == 0:
                link.heartbeat()
            ignored.add(t, op.driver.output.diagnostics.ignored)
            builder.observe(t, state, op.driver.output.requests)
            if state is not None:
                lk = state.link
                if lk.get("latency_ms_mean") is not None:
                    to_onboard_mean.append(float(lk["latency_ms_mean"]))
                if lk.get("latency_ms_max") is not None:
                    to_onboard_max.append(float(lk["latency_ms_max"]))
            if log_file is not None:
                log_file.write(json.dumps(telemetry_record(op, state)) + "\n")
            if t >= next_progress:
                next_progress += PROGRESS_EVERY_S
                say(f"{t:7.2f} s / {show.duration:.1f} s  policy "
                    f"{state.policy if state else '-'}")
        wall = clock.now()
        received = link.stats.snapshot(time.time()).to_dict()
        last: StateMsg | None = inbox.latest("state")  # type: ignore[assignment]
    finally:
        if log_file is not None:
            log_file.close()
        link.close(session=True)
    sim = ticks * DT
    return {
        "show": show.name, "file": show.path, "mapping": show.mapping.name, "live": True,
        "robot": robot, "endpoint": endpoint or ONBOARD_ENDPOINT,
        "duration_s": round(sim, 3), "wall_s": round(wall, 3),
        "speed_sim_per_wall": round(sim / max(wall, 1e-9), 3), "ticks": ticks,
        "tick_overruns": overruns,
        **builder.result(),
        "ignored_actions": ignored.result(),
        "transport_latency_ms": {
            "operator_to_onboard_window_mean": _stats(to_onboard_mean),
            "operator_to_onboard_window_max": _stats(to_onboard_max),
            "onboard_to_operator_last_window": {k: received[k] for k in
                                                ("latency_ms_mean", "latency_ms_max", "rate_hz")},
        },
        "onboard_link": last.link if last is not None else None,
        "outputs": {"telemetry": str(telemetry) if telemetry else None},
    }
