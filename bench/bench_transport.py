"""Command latency operator -> onboard over loopback, between two processes.

Starts the echo onboard endpoint (``python -m puppet.transport.echo``) in a
second process, sends ``--count`` signed policy commands at ``--rate`` Hz
from this process through the real publisher, and reports the one-way
latency the onboard side measured (arrival minus the sender's timestamp;
both processes share the machine's clock), plus the operator-side cost of
one ``put`` (stamp, encode, sign, publish).

It also times ``encode`` alone, right after a 5 ms sleep (as each paced command is)
and back to back. On the shared host the first Python call after an idle spell is
several times slower than the same call repeated (its caches have gone to other
work); that cold cost, paid by the sender and again by the receiver, is most of the
latency here, not the wire.

The baseline is the floor under that: the same sessions and endpoint, the same
payload size and pace, but raw bytes from a Zenoh publisher to a subscriber
callback in a second process (no message, codec, signature or checks). What the
project's code adds is the difference.

    python bench/bench_transport.py --count 2000 --rate 200
    python bench/bench_transport.py --raw    # the floor alone
"""

from __future__ import annotations

import argparse
import json
import os
import struct
import subprocess
import sys
import threading
import time

import numpy as np

from puppet.control.commands import StandCommand, WalkCommand
from puppet.transport import Inbox, KeySpace, Link, PolicyMsg, SessionConfig, open_session
from puppet.transport.codec import encode
from puppet.transport.echo import latency_ms

COMMAND = PolicyMsg(mode="walk", stand=StandCommand(), walk=WalkCommand(vx=0.3, yaw_rate=0.2))
SECRET = "bench-transport-secret-0000"


def paced(count: int, rate: float):
    """Yield ``count`` times at ``rate`` Hz on a fixed schedule (a late send does not shift
    the ones after it), as a 200 Hz operator sends."""
    period, next_t = 1.0 / rate, time.monotonic()
    for i in range(count):
        yield i
        next_t += period
        time.sleep(max(0.0, next_t - time.monotonic()))


def run(args: argparse.Namespace) -> tuple[dict, np.ndarray]:
    """Send ``args.count`` commands at ``args.rate`` Hz to an echo process on ``args.port``;
    return the echo's summary and the operator-side put() costs (s)."""
    endpoint = f"tcp/127.0.0.1:{args.port}"
    env = {**os.environ, "PUPPET_SECRET": SECRET}
    echo = subprocess.Popen([sys.executable, "-m", "puppet.transport.echo", "--robot", "bench",
                             "--listen", endpoint, "--duration", "600"],
                            stdout=subprocess.PIPE, text=True, env=env)
    assert json.loads(echo.stdout.readline())["ready"]
    link = Link(open_session(SessionConfig.operator(endpoint)), KeySpace("bench"), "operator",
                SECRET.encode(), Inbox())
    deadline = time.monotonic() + 10
    while not link.presence.is_present("onboard"):
        if time.monotonic() > deadline:
            raise SystemExit("the echo endpoint did not come up")
        time.sleep(0.01)
    time.sleep(0.2)

    put_cost = []
    for _ in paced(args.count, args.rate):
        t0 = time.perf_counter()
        link.put(COMMAND)
        put_cost.append(time.perf_counter() - t0)
    time.sleep(0.5)
    echo.terminate()
    out, _ = echo.communicate(timeout=10)
    summary = json.loads(out.strip().splitlines()[-1])
    link.close(session=True)
    return summary, np.array(put_cost)


RAW_KEY = "bench/raw"
_STAMP = struct.Struct("<d")


def raw_echo(endpoint: str, count: int) -> None:
    """Child side of the floor: print ready, collect ``count`` stamped payloads (or 30 s),
    print one JSON line of one-way latency percentiles (ms)."""
    latencies, done = [], threading.Event()

    def on_sample(sample) -> None:
        arrival = time.time()
        latencies.append(arrival - _STAMP.unpack_from(sample.payload.to_bytes())[0])
        if len(latencies) >= count:
            done.set()

    session = open_session(SessionConfig.onboard(endpoint))
    sub = session.declare_subscriber(RAW_KEY, on_sample)
    print(json.dumps({"ready": True}), flush=True)
    done.wait(30.0)
    sub.undeclare()
    session.close()
    print(json.dumps(latency_ms(latencies)), flush=True)


def run_raw(args: argparse.Namespace) -> dict:
    """The floor: raw stamped bytes, as large as a signed command, at ``args.rate`` Hz to a
    subscriber in a second process on ``args.port``; returns its latency percentiles (ms)."""
    endpoint = f"tcp/127.0.0.1:{args.port}"
    echo = subprocess.Popen([sys.executable, __file__, "--raw-echo", "--port", str(args.port),
                             "--count", str(args.count)], stdout=subprocess.PIPE, text=True)
    assert json.loads(echo.stdout.readline())["ready"]
    session = open_session(SessionConfig.operator(endpoint))
    pub = session.declare_publisher(RAW_KEY)
    pad = bytes(len(encode(COMMAND, SECRET.encode())) - _STAMP.size)
    # Until the subscriber's interest has reached this session, puts go nowhere: give it time.
    time.sleep(1.0)
    for _ in paced(args.count, args.rate):
        pub.put(_STAMP.pack(time.time()) + pad)
    out, _ = echo.communicate(timeout=40)
    pub.undeclare()
    session.close()
    return json.loads(out.strip().splitlines()[-1])


def encode_cost_us(idle_s: float, count: int = 200) -> float:
    """Median us per ``encode`` of a policy command, each after ``idle_s`` of sleep (0: back to back)."""
    secret, cost = SECRET.encode(), []
    for _ in range(count):
        if idle_s:
            time.sleep(idle_s)
        t0 = time.perf_counter()
        encode(COMMAND, secret)
        cost.append(time.perf_counter() - t0)
    return float(np.median(cost)) * 1e6


def measure(quick: bool = False) -> list:
    """Command latency p50 / p99 / max and put() cost (for bench/run.py); target p99 < 1 ms."""
    from metric import Metric

    args = argparse.Namespace(count=500 if quick else 2000, rate=200.0, port=17998)
    summary, cost = run(args)
    raw = run_raw(args)
    lat = summary.get("latency_ms", {})
    note = f"{lat.get('n', 0)} of {args.count} received at {args.rate:.0f} Hz, two processes"
    raw_name = "raw Zenoh bytes, same sessions and pace"
    note += f"; baseline: {raw['n']} of {args.count} raw payloads received"
    return [Metric("command latency p50 operator -> onboard", lat["p50"], "ms", raw.get("p50"), raw_name,
                   note=note),
            Metric("command latency p99 operator -> onboard", lat["p99"], "ms", raw.get("p99"), raw_name,
                   target=1.0),
            Metric("command latency max operator -> onboard", lat["max"], "ms", raw.get("max"), raw_name),
            Metric("operator put() cost p50", float(np.percentile(cost, 50)) * 1e6, "us"),
            Metric("command encode cost p50 after a 5 ms idle", encode_cost_us(0.005), "us",
                   baseline=encode_cost_us(0.0), baseline_name="back to back",
                   note="the cold cost of an idle spell, paid on both sides")]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--count", type=int, default=2000)
    p.add_argument("--rate", type=float, default=200.0, help="commands per second")
    p.add_argument("--port", type=int, default=17999)
    p.add_argument("--raw", action="store_true", help="measure only the raw-Zenoh floor")
    p.add_argument("--raw-echo", action="store_true", help=argparse.SUPPRESS)  # the floor's child
    args = p.parse_args()
    if args.raw_echo:
        return raw_echo(f"tcp/127.0.0.1:{args.port}", args.count)
    raw = run_raw(args)
    nan = float("nan")
    print(f"raw Zenoh floor: p50 {raw.get('p50', nan):.3f} ms, p99 {raw.get('p99', nan):.3f} ms, "
          f"max {raw.get('max', nan):.3f} ms ({raw['n']} of {args.count} received)")
    if args.raw:
        return
    summary, put_cost = run(args)

    lat = summary.get("latency_ms", {})
    cost = np.array(put_cost) * 1e6
    print(f"commands sent {args.count} at {args.rate:.0f} Hz, received {lat.get('n', 0)}, "
          f"drops {summary['drops']}")
    print(f"one-way latency operator -> onboard: p50 {lat.get('p50', float('nan')):.3f} ms, "
          f"p99 {lat.get('p99', float('nan')):.3f} ms, max {lat.get('max', float('nan')):.3f} ms")
    print(f"operator put() cost: p50 {np.percentile(cost, 50):.1f} us, "
          f"p99 {np.percentile(cost, 99):.1f} us")
    cold, warm = encode_cost_us(0.005), encode_cost_us(0.0)
    print(f"encode cost p50: {cold:.1f} us after a 5 ms idle, {warm:.1f} us back to back "
          f"({cold / warm:.1f}x)")


if __name__ == "__main__":
    main()
