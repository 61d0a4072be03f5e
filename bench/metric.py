"""One measured number of a benchmark, as ``bench/run.py`` collects it from ``measure()``.

Each bench/bench_*.py script may define ``measure(quick: bool = False) -> list[Metric]``;
``bench/run.py`` calls it in a child process with a time limit and writes every metric
to docs/benchmarks.md. ``quick`` asks for a smaller workload (a smoke run).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass


@dataclass(frozen=True)
class Metric:
    """``value`` in ``unit``; ``baseline`` (same unit, measured in the same run) is what the
    value is compared with, named by ``baseline_name``. ``target`` is the project's aim,
    ``better`` says which way is good ("lower" or "higher")."""

    name: str
    value: float
    unit: str
    baseline: float | None = None
    baseline_name: str = ""
    target: float | None = None
    better: str = "lower"
    note: str = ""

    def __post_init__(self) -> None:
        if self.better not in ("lower", "higher"):
            raise ValueError(f"Metric {self.name!r}: better must be 'lower' or 'higher', "
                             f"got {self.better!r}")

    @property
    def ratio(self) -> float | None:
        """value / baseline, when there is a non-zero baseline."""
        return None if not self.baseline else self.value / self.baseline

    @property
    def reached(self) -> bool | None:
        """Whether the target is met (None when there is no target)."""
        if self.target is None:
            return None
        return self.value <= self.target if self.better == "lower" else self.value >= self.target

    def to_dict(self) -> dict:
        return asdict(self)
