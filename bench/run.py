"""Run every benchmark and write docs/benchmarks.md.

    python bench/run.py [--quick] [--only engine,transport] [--limit 300] [--out docs/benchmarks.md]

Each ``bench/bench_*.py`` runs in its own child process with a time limit. A script
that defines ``measure(quick=False) -> list[Metric]`` (bench/metric.py) is imported in
the child and its metrics go into the report's table: value, the baseline measured in
the same run where there is one, the ratio, the project's target and whether it is
reached. A script without ``measure()`` is run as it is and its output is quoted. The
report also records the machine (CPU model, cores, Python, date) and the load on it
before and after, since the 2-core machine is shared (a training run may be on it).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import importlib.util
import inspect
import json
import logging
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

BENCH = Path(__file__).resolve().parent
ROOT = BENCH.parent
MARK = "BENCH-METRICS "  # the child's result line

log = logging.getLogger(__name__)

# What the issue asks the report to cover, and which metric names answer it (a prefix match).
REQUIRED: tuple[tuple[str, str], ...] = (
    ("animation-engine tick", "engine tick"),
    ("ONNX inference per policy", "onnx inference"),
    ("onboard tick without physics", "onboard tick without physics"),
    ("twin real-time factor with policies", "twin real-time factor with"),
    ("`puppet play` speed on the demo show", "play speed"),
    ("command latency operator -> onboard p50 / p99", "command latency"),
    ("50 Hz loop lateness p50 / p99 / max", "50 Hz loop lateness"),
    ("training environment steps per second vs a plain loop", "training env"),
)


@dataclass
class ScriptResult:
    """What one bench script gave: metrics (dicts of Metric fields) or its raw output."""

    script: str
    status: str  # "ok", "timeout", "error"
    wall_s: float
    metrics: list[dict] = field(default_factory=list)
    output: str = ""  # stdout tail for scripts without measure(), or the error


# -- child side --------------------------------------------------------------------------------
def _import(path: Path):
    for p in (str(BENCH), str(ROOT)):
        if p not in sys.path:
            sys.path.insert(0, p)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)  # type: ignore[union-attr]
    return module


def child(path: Path, quick: bool) -> int:
    """Import ``path``, call its ``measure`` and print the metrics as one JSON line."""
    module = _import(path)
    measure = module.measure
    kwargs = {"quick": quick} if "quick" in inspect.signature(measure).parameters else {}
    metrics = [m.to_dict() if hasattr(m, "to_dict") else dict(m) for m in measure(**kwargs)]
    print(MARK + json.dumps(metrics), flush=True)
    return 0


def has_measure(path: Path) -> bool:
    """Whether the script defines a top-level ``measure`` (checked without importing it)."""
    return any(line.startswith("def measure(") for line in path.read_text().splitlines())


# -- parent side -------------------------------------------------------------------------------
def run_script(path: Path, quick: bool, limit_s: float) -> ScriptResult:
    measured = has_measure(path)
    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(path)]
    if quick:
        cmd.append("--quick")
    if not measured:
        cmd = [sys.executable, str(path)]
    env = {**os.environ,
           "PYTHONPATH": os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")])}
    start = time.monotonic()
    try:
        proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, timeout=limit_s,
                              env=env)
    except subprocess.TimeoutExpired as e:
        tail = (e.stdout or b"").decode(errors="replace") if isinstance(e.stdout, bytes) \
            else (e.stdout or "")
        return ScriptResult(path.name, "timeout", time.monotonic() - start,
                            output=f"stopped after {limit_s:.0f} s\n{tail[-2000:]}")
    wall = time.monotonic() - start
    if proc.returncode != 0:
        return ScriptResult(path.name, "error", wall,
                            output=(proc.stdout[-1000:] + proc.stderr[-2000:]).strip())
    if not measured:
        return ScriptResult(path.name, "ok", wall, output=proc.stdout.strip()[-3000:])
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(MARK)]
    if not lines:
        return ScriptResult(path.name, "error", wall, output="measure() printed no metrics\n"
                            + proc.stdout[-1000:] + proc.stderr[-1000:])
    return ScriptResult(path.name, "ok", wall, metrics=json.loads(lines[-1][len(MARK):]))


# -- machine and load --------------------------------------------------------------------------
def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def cpu_seconds() -> dict[int, float]:
    """{pid: CPU seconds used so far (user + system)} of every process /proc shows."""
    tick = os.sysconf("SC_CLK_TCK")
    out = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()  # after "pid (comm)"
            out[int(stat.parent.name)] = (int(fields[11]) + int(fields[12])) / tick
        except (OSError, IndexError, ValueError):
            continue  # the process ended while being read
    return out


def busiest(window_s: float = 1.0, count: int = 3) -> str:
    """The processes using the most CPU over the next ``window_s`` seconds (not over their
    lifetime, as ps's pcpu is: a paused training run must not look busy)."""
    before = cpu_seconds()
    time.sleep(window_s)
    after = cpu_seconds()
    use = sorted(((after[p] - before[p]) / window_s * 100, p) for p in after if p in before)[::-1]
    parts = []
    for percent, pid in use[:count]:
        try:
            args = " ".join(Path(f"/proc/{pid}/cmdline").read_bytes().decode(errors="replace")
                            .split("\0"))
            args = " ".join(args.split())  # one line: -c scripts hold newlines
        except OSError:
            continue
        parts.append(f"`{(args or str(pid))[:70]}` {percent:.0f} %")
    return "; ".join(parts) or "unknown"


def speed_probe(repeats: int = 5) -> float:
    """ms for a fixed pure-Python workload, best of ``repeats``: how fast this machine runs
    Python right now. Shared hosts drift (this project has seen 2x between runs an hour
    apart with nothing else running), so two reports compare only as far as their probes do."""
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        sum(i * i for i in range(200_000))
        best = min(best, time.perf_counter() - start)
    return best * 1e3


def load_now() -> str:
    """Load averages (1, 5, 15 min), the speed probe and the busiest processes over one second."""
    try:
        avg = " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        avg = "unknown"
    return (f"load average {avg}; speed probe {speed_probe():.1f} ms; "
            f"busiest processes over 1 s: {busiest()}")


# -- report ------------------------------------------------------------------------------------
def _fmt(x: float | None) -> str:
    if x is None:
        return ""
    a = abs(x)
    return f"{x:.3g}" if a < 10 else f"{x:.1f}" if a < 1000 else f"{x:,.0f}"


def metric_row(m: dict, script: str) -> str:
    from metric import Metric  # bench/ is on sys.path when run.py runs

    metric = Metric(**m)
    target = "" if metric.target is None else \
        f"{'<=' if metric.better == 'lower' else '>='} {_fmt(metric.target)} {metric.unit}"
    reached = {None: "", True: "yes", False: "**no**"}[metric.reached]
    baseline = "" if metric.baseline is None else \
        f"{_fmt(metric.baseline)} ({metric.baseline_name})"
    ratio = "" if metric.ratio is None else f"{metric.ratio:.2f}"
    return (f"| {metric.name} | {_fmt(metric.value)} {metric.unit} | {baseline} | {ratio} | "
            f"{target} | {reached} | {metric.note} | {script} |")


def report(results: list[ScriptResult], machine: dict[str, str], quick: bool) -> str:
    rows = [metric_row(m, r.script) for r in results for m in r.metrics]
    names = [m["name"].lower() for r in results for m in r.metrics]
    missing = [what for what, prefix in REQUIRED
               if not any(n.startswith(prefix.lower()) for n in names)]
    out = [
        "# Benchmarks",
        "",
        f"Written by `python bench/run.py{' --quick' if quick else ''}` on {machine['date']}. "
        "Each bench/bench_*.py ran in its own process; numbers are from that one run, on a "
        "shared machine, so read them with the load and the speed probe (a fixed pure-Python "
        "loop, lower is faster) below. Targets are the project's aims (issue 8), not tests.",
        "",
        "## Machine",
        "",
        f"* CPU: {machine['cpu']}, {machine['cores']} cores",
        f"* Python {machine['python']}, {machine['platform']}",
        f"* before: {machine['load_before']}",
        f"* after: {machine['load_after']}",
        "",
        "## Results",
        "",
        "| metric | value | baseline (same run) | ratio | target | reached | note | script |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
        *rows,
        "",
    ]
    if missing:
        out += ["Not measured in this run (no script reports it yet, or its script failed):", ""]
        out += [f"* {what}" for what in missing] + [""]
    out += ["## Scripts", "", "| script | status | wall s |", "| --- | --- | --- |"]
    out += [f"| {r.script} | {r.status} | {r.wall_s:.1f} |" for r in results] + [""]
    for r in results:
        if r.output:
            out += [f"### {r.script} ({r.status})", "", "```", r.output, "```", ""]
    return "\n".join(out).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--quick", action="store_true", help="smaller workloads (a smoke run)")
    p.add_argument("--only", default="", help="comma-separated script names, e.g. engine,twin")
    p.add_argument("--limit", type=float, default=300.0, help="seconds per script")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "benchmarks.md")
    p.add_argument("--child", type=Path, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        return child(args.child, args.quick)
    logging.basicConfig(level=logging.INFO, format="%(message)s")
    scripts = sorted(BENCH.glob("bench_*.py"))
    if args.only:
        wanted = {f"bench_{n.strip().removeprefix('bench_').removesuffix('.py')}.py"
                  for n in args.only.split(",") if n.strip()}
        unknown = wanted - {s.name for s in scripts}
        if unknown:
            p.error(f"unknown scripts {sorted(unknown)}; valid: "
                    f"{', '.join(s.stem.removeprefix('bench_') for s in scripts)}")
        scripts = [s for s in scripts if s.name in wanted]
    machine = {"date": _dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z"),
               "cpu": cpu_model(), "cores": str(os.cpu_count()),
               "python": platform.python_version(), "platform": platform.platform(),
               "load_before": load_now()}
    results = []
    for path in scripts:
        log.info("running %s ...", path.name)
        r = run_script(path, args.quick, args.limit)
        log.info("  %s in %.1f s, %d metrics", r.status, r.wall_s, len(r.metrics))
        results.append(r)
    machine["load_after"] = load_now()
    sys.path.insert(0, str(BENCH))
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(report(results, machine, args.quick))
    log.info("wrote %s", args.out)
    return 0 if all(r.status == "ok" for r in results) else 1


if __name__ == "__main__":
    raise SystemExit(main())
