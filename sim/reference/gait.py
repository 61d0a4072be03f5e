"""Artist-tunable gait samples (sim/gaits/*.yaml) and their combination for a walk command.

A gait file lists samples of the walk at a few forward speeds (step frequency,
double support, step height, stance width, torso height/lean/bob/sway/roll/
twist, head drop and bob). ``GaitSamples.params`` blends them for a batch of
velocity commands: the command's effort is an equivalent forward speed
sqrt(vx^2 + (a vy)^2 + (b yaw_rate)^2); forward and backward samples are
blended by the share of backward motion, and each parameter is interpolated piecewise linearly over
the samples' speeds (held constant beyond the first and last sample).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
import yaml

GAITS_DIR = Path(__file__).resolve().parents[1] / "gaits"
DEFAULT_GAIT = GAITS_DIR / "walk.yaml"


class GaitFileError(ValueError):
    """A gait file is malformed; the message names the file, the field and the reason."""


@dataclass
class GaitParams:
    """Gait parameters for N commands, each an (N,) array (units as in the gait file)."""

    step_frequency: np.ndarray  # Hz, gait cycles per second = phase rate
    double_support: np.ndarray  # cycle fraction of each double-support window
    step_height: np.ndarray  # m
    stance_width: np.ndarray  # m, between ankle centres (before lateral widening)
    torso_height: np.ndarray  # m
    torso_pitch: np.ndarray  # rad
    torso_bob: np.ndarray  # m
    torso_sway: np.ndarray  # gain
    torso_roll: np.ndarray  # rad
    torso_twist: np.ndarray  # rad
    head_drop: np.ndarray  # m
    head_bob: np.ndarray  # m
    head_bob_lag: np.ndarray  # cycle fraction


PARAM_NAMES = tuple(f.name for f in fields(GaitParams))
_LIMITS = {  # plausible bounds, to catch typos in the file early
    "step_frequency": (0.5, 4.0), "double_support": (0.0, 0.3), "step_height": (0.0, 0.1),
    "stance_width": (0.08, 0.3), "torso_height": (0.25, 0.38), "torso_pitch": (-0.3, 0.35),
    "torso_bob": (0.0, 0.03), "torso_sway": (0.0, 2.0), "torso_roll": (0.0, 0.2),
    "torso_twist": (0.0, 0.3), "head_drop": (0.0, 0.08), "head_bob": (0.0, 0.03),
    "head_bob_lag": (-0.5, 0.5),
}


@dataclass(frozen=True)
class Combination:
    lateral_equivalent: float  # equivalent forward m/s per m/s lateral
    turn_equivalent: float  # equivalent forward m/s per rad/s
    min_foot_separation: float  # m


class GaitSamples:
    """The gait samples of one file, sorted by speed."""

    def __init__(self, speeds: np.ndarray, table: np.ndarray, combination: Combination,
                 source: str, digest: str):
        self.speeds = speeds  # (S,) m/s
        self.table = table  # (S, P) parameters in PARAM_NAMES order
        self.combination = combination
        self.source = source
        self.digest = digest  # sha256 of the file's bytes

    @classmethod
    def load(cls, path: Path | str = DEFAULT_GAIT) -> "GaitSamples":
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: gait file not found")
        raw = path.read_bytes()
        doc = yaml.safe_load(raw)
        if not isinstance(doc, dict) or not isinstance(doc.get("samples"), list) \
                or len(doc["samples"]) < 1:
            raise GaitFileError(f"{path}: field 'samples': expected a non-empty list")
        rows, speeds = [], []
        for i, sample in enumerate(doc["samples"]):
            where = f"{path}: samples[{i}]"
            if not isinstance(sample, dict):
                raise GaitFileError(f"{where}: expected a mapping")
            unknown = set(sample) - set(PARAM_NAMES) - {"speed"}
            if unknown:
                raise GaitFileError(f"{where}: unknown field(s) {sorted(unknown)}; "
                                    f"valid: speed, {', '.join(PARAM_NAMES)}")
            row = []
            for name in ("speed", *PARAM_NAMES):
                if name not in sample:
                    raise GaitFileError(f"{where}: field {name!r} is missing")
                value = sample[name]
                if not isinstance(value, (int, float)) or not np.isfinite(value):
                    raise GaitFileError(f"{where}: field {name!r}: expected a number, "
                                        f"got {value!r}")
                lo, hi = _LIMITS.get(name, (-np.inf, np.inf))
                if not lo <= value <= hi:
                    raise GaitFileError(f"{where}: field {name!r}: {value} outside [{lo}, {hi}]")
                row.append(float(value))
            speeds.append(row[0])
            rows.append(row[1:])
        order = np.argsort(speeds)
        speeds = np.array(speeds)[order]
        if np.any(np.diff(speeds) <= 0):
            raise GaitFileError(f"{path}: field 'speed': samples need distinct speeds")
        comb = doc.get("combination", {})
        try:
            combination = Combination(**{k: float(v) for k, v in comb.items()})
        except TypeError as exc:
            raise GaitFileError(f"{path}: field 'combination': {exc}") from None
        return cls(speeds, np.array(rows)[order], combination, str(path),
                   hashlib.sha256(raw).hexdigest())

    def equivalent_speed(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Effort of velocity commands v (N, 3) (vx, vy, yaw_rate).

        Returns the equivalent speed magnitude (N,) m/s and the backward share (N,) in [0, 1]:
        the parameters blend the forward samples at +magnitude with the backward ones at
        -magnitude by that share, which is continuous through vx = 0.
        """
        c = self.combination
        vx, vy, w = v[:, 0], v[:, 1], v[:, 2]
        mag = np.sqrt(vx ** 2 + (c.lateral_equivalent * vy) ** 2 + (c.turn_equivalent * w) ** 2)
        backward = np.where(mag > 1e-9, np.maximum(-vx, 0.0) / np.maximum(mag, 1e-9), 0.0)
        return mag, backward

    def params(self, v: np.ndarray) -> GaitParams:
        """Blended gait parameters for velocity commands v (N, 3) = (vx, vy m/s, yaw_rate rad/s)."""
        v = np.atleast_2d(np.asarray(v, dtype=float))
        mag, backward = self.equivalent_speed(v)
        fwd = self._interp(mag)
        bwd = self._interp(-mag)
        blended = (1 - backward)[:, None] * fwd + backward[:, None] * bwd
        return GaitParams(*blended.T)

    def _interp(self, speed: np.ndarray) -> np.ndarray:
        """(N, P) parameters at the given signed speeds, piecewise linear in speed."""
        return np.stack([np.interp(speed, self.speeds, self.table[:, k])
                         for k in range(self.table.shape[1])], axis=-1)

    def stance_width(self, p: GaitParams, vy: np.ndarray) -> np.ndarray:
        """(N,) ankle spacing (m): widened so lateral walking keeps the feet apart.

        The feet come closest in the double support after the trailing foot lands, when
        they are |vy| * stance time closer than the stance width.
        """
        stance_time = (0.5 + p.double_support) / p.step_frequency
        return np.maximum(p.stance_width,
                          self.combination.min_foot_separation + np.abs(vy) * stance_time)
