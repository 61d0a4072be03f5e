"""Dense sampling of a reference generator into a grid, and fast multilinear look-up.

The paper densely samples its reference generators and interpolates during
training so that reference look-up never slows training; this module is that
mechanism, shared by the walking and the episodic references. A table is a
regular grid over D axes (a periodic axis wraps, the others clamp) holding F
features per grid point. Tables can be cached as .npz under
sim/reference/cache/ (git-ignored), keyed by a hash of their inputs.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import numpy as np

log = logging.getLogger(__name__)

CACHE_DIR = Path(__file__).resolve().parent / "cache"


@dataclass(frozen=True)
class Axis:
    """One grid axis: ``n`` points from ``lo`` to ``hi`` (a periodic axis excludes ``hi``)."""

    name: str
    lo: float
    hi: float
    n: int
    periodic: bool = False

    def points(self) -> np.ndarray:
        if self.periodic:
            return self.lo + (self.hi - self.lo) * np.arange(self.n) / self.n
        return np.linspace(self.lo, self.hi, self.n)

    @property
    def step(self) -> float:
        return (self.hi - self.lo) / (self.n if self.periodic else max(self.n - 1, 1))


class GridTable:
    """F features on a regular D-dimensional grid, looked up by multilinear interpolation."""

    def __init__(self, axes: tuple[Axis, ...], values: np.ndarray):
        shape = tuple(a.n for a in axes)
        if values.shape[:-1] != shape:
            raise ValueError(f"table values {values.shape} do not match the axes {shape}")
        self.axes = axes
        self.values = values
        self._flat = values.reshape(-1, values.shape[-1])
        self._strides = np.array([int(np.prod(shape[i + 1:])) for i in range(len(shape))])

    @property
    def num_features(self) -> int:
        return self.values.shape[-1]

    def grid_points(self) -> np.ndarray:
        """(prod(n), D) coordinates of every grid point, in ``values`` order."""
        mesh = np.meshgrid(*(a.points() for a in self.axes), indexing="ij")
        return np.stack([m.reshape(-1) for m in mesh], axis=-1)

    def lookup(self, x: np.ndarray) -> np.ndarray:
        """(N, F) features at the points x (N, D); outside the grid a clamped axis holds its
        edge value and a periodic axis wraps."""
        x = np.asarray(x, dtype=float)
        n = x.shape[0]
        base = np.zeros(n, dtype=np.int64)
        index = [np.zeros((n, 2), dtype=np.int64) for _ in self.axes]
        weight = []
        for d, axis in enumerate(self.axes):
            u = (x[:, d] - axis.lo) / axis.step
            if axis.periodic:
                i0 = np.floor(u)
                frac = u - i0
                i0 = i0.astype(np.int64) % axis.n
                i1 = (i0 + 1) % axis.n
            else:
                u = np.clip(u, 0.0, axis.n - 1)
                i0 = np.minimum(np.floor(u).astype(np.int64), max(axis.n - 2, 0))
                frac = u - i0
                i1 = np.minimum(i0 + 1, axis.n - 1)
            index[d][:, 0], index[d][:, 1] = i0 * self._strides[d], i1 * self._strides[d]
            weight.append(frac)
        out = np.zeros((n, self.num_features))
        for corner in range(1 << len(self.axes)):
            flat = base.copy()
            w = np.ones(n)
            for d in range(len(self.axes)):
                bit = (corner >> d) & 1
                flat += index[d][:, bit]
                w *= weight[d] if bit else 1.0 - weight[d]
            out += w[:, None] * self._flat[flat]
        return out

    def save(self, path: Path, meta: dict[str, str]) -> None:
        path.parent.mkdir(parents=True, exist_ok=True)
        spec = np.array([(a.lo, a.hi, a.n, a.periodic) for a in self.axes], dtype=float)
        names = np.array([a.name for a in self.axes])
        tmp = path.with_suffix(".tmp.npz")
        np.savez(tmp, values=self.values.astype(np.float32), spec=spec, names=names,
                 meta_keys=np.array(list(meta)), meta_values=np.array(list(meta.values())))
        tmp.replace(path)

    @classmethod
    def load(cls, path: Path) -> tuple["GridTable", dict[str, str]]:
        with np.load(path) as f:
            axes = tuple(Axis(str(name), lo, hi, int(n), bool(p))
                         for name, (lo, hi, n, p) in zip(f["names"], f["spec"]))
            meta = dict(zip(map(str, f["meta_keys"]), map(str, f["meta_values"])))
            return cls(axes, f["values"].astype(np.float64)), meta


def build_table(axes: tuple[Axis, ...], generate: Callable[[np.ndarray], np.ndarray],
                chunk: int, label: str = "table") -> GridTable:
    """Sample ``generate`` (points (M, D) -> features (M, F)) over the grid, ``chunk`` points
    at a time, reporting progress through the log."""
    empty = GridTable(axes, np.zeros(tuple(a.n for a in axes) + (1,)))
    points = empty.grid_points()
    parts = []
    start = time.perf_counter()
    for i in range(0, len(points), chunk):
        parts.append(generate(points[i:i + chunk]))
        done = min(i + chunk, len(points))
        log.info("%s: %d / %d grid points (%.0f s)", label, done, len(points),
                 time.perf_counter() - start)
    values = np.concatenate(parts).reshape(tuple(a.n for a in axes) + (-1,))
    return GridTable(axes, values)


def cached_table(key: str, axes: tuple[Axis, ...], generate: Callable[[np.ndarray], np.ndarray],
                 chunk: int, label: str, cache_dir: Path = CACHE_DIR) -> GridTable:
    """The table for ``key`` from the cache, built (and saved) on first use."""
    path = cache_dir / f"{label}_{key}.npz"
    if path.is_file():
        try:
            table, meta = GridTable.load(path)
            if meta.get("key") == key and table.axes == axes:
                return table
            log.warning("%s: stale cache entry, rebuilding", path)
        except (OSError, ValueError, KeyError) as exc:  # a damaged cache file is rebuilt
            log.warning("%s: unreadable cache entry (%s), rebuilding", path, exc)
    log.warning("%s: building reference table (first use; cached afterwards)", path)
    table = build_table(axes, generate, chunk, label)
    table.save(path, {"key": key})
    return table
