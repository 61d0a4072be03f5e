"""Field checks for received messages: each failure raises ``Rejected`` with one reason.

A receiver drops a rejected message and counts it under ``Rejected.reason``
(one of ``DROP_REASONS``). Values outside a declared command range are not a
rejection: they are *flagged* (the field names are collected in a list) and
the message is delivered; the onboard side clamps, it is the authority.
"""

from __future__ import annotations

import math
from typing import Any, Iterable

from puppet.control.commands import Range

DROP_REASONS: tuple[str, ...] = (
    "not_json",        # payload is not UTF-8 JSON (binary, truncated, NaN literals included)
    "bad_envelope",    # outer object lacks "msg" (string) or "mac" (string)
    "unauthenticated", # MAC missing or wrong: sender not paired with this receiver
    "wrong_version",   # "version" is not the protocol version
    "unknown_type",    # "type" is not a protocol message type
    "wrong_key",       # type does not belong on the key it arrived on
    "wrong_robot",     # "robot" is not this receiver's robot
    "missing_field",   # a required field is absent
    "bad_field",       # a field has the wrong JSON type or an invalid value
    "non_finite",      # a number is NaN or infinite
    "stale_seq",       # seq not greater than the last accepted from that sender (dup/out of order)
    "handler_error",   # the message was valid but the handler raised (logged)
    "internal_error",  # decoding failed in an unexpected way (a bug; logged)
)


class Rejected(Exception):
    """A received message is invalid; ``reason`` is one of ``DROP_REASONS``."""

    def __init__(self, reason: str, detail: str = "") -> None:
        assert reason in DROP_REASONS, reason
        super().__init__(f"{reason}: {detail}" if detail else reason)
        self.reason = reason
        self.detail = detail


def _present(d: dict, name: str) -> Any:
    if name not in d:
        raise Rejected("missing_field", name)
    return d[name]


def number(d: dict, name: str, *, default: float | None = None, optional: bool = False) -> float:
    """A finite JSON number (not a bool). Absent -> ``default`` when ``optional``."""
    if optional and name not in d:
        return default  # type: ignore[return-value]
    return as_number(_present(d, name), name)


def as_number(x: Any, name: str) -> float:
    """``x`` as a finite float; ``name`` is used in the rejection detail."""
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise Rejected("bad_field", f"{name} must be a number, got {type(x).__name__}")
    try:
        if math.isfinite(x):
            return float(x)
    except OverflowError:  # an integer too large for a 64-bit float
        pass
    raise Rejected("non_finite", name)


def optional_number(d: dict, name: str) -> float | None:
    """A finite number, or None when absent or JSON null."""
    if d.get(name) is None:
        return None
    return number(d, name)


def integer(d: dict, name: str, *, minimum: int = 0) -> int:
    v = _present(d, name)
    if isinstance(v, bool) or not isinstance(v, int):
        raise Rejected("bad_field", f"{name} must be an integer, got {type(v).__name__}")
    if v < minimum:
        raise Rejected("bad_field", f"{name} must be >= {minimum}, got {v}")
    return v


def string(d: dict, name: str, *, choices: Iterable[str] | None = None,
           optional: bool = False) -> str | None:
    """A non-empty string (one of ``choices`` if given); None when optional and absent/null."""
    if optional and d.get(name) is None:
        return None
    v = _present(d, name)
    if not isinstance(v, str) or not v:
        raise Rejected("bad_field", f"{name} must be a non-empty string")
    if choices is not None and v not in choices:
        raise Rejected("bad_field", f"{name}={v!r} not one of {', '.join(choices)}")
    return v


def boolean(d: dict, name: str, *, default: bool = False) -> bool:
    """A JSON boolean; absent -> ``default``."""
    v = d.get(name, default)
    if not isinstance(v, bool):
        raise Rejected("bad_field", f"{name} must be true or false")
    return v


def obj(d: dict, name: str) -> dict:
    v = _present(d, name)
    if not isinstance(v, dict):
        raise Rejected("bad_field", f"{name} must be an object")
    return v


def number_list(d: dict, name: str, length: int) -> tuple[float, ...]:
    """A list of exactly ``length`` finite numbers."""
    return as_number_list(_present(d, name), name, length)


def as_number_list(v: Any, name: str, length: int) -> tuple[float, ...]:
    if not isinstance(v, list) or len(v) != length:
        raise Rejected("bad_field", f"{name} must be a list of {length} numbers")
    return tuple(as_number(x, f"{name}[{i}]") for i, x in enumerate(v))


def check_range(value: float, r: Range, name: str, flags: list[str]) -> float:
    """Append ``name`` to ``flags`` when ``value`` is outside ``r``; return the value unchanged."""
    if not r.lower <= value <= r.upper:
        flags.append(name)
    return value


def all_finite(value: Any, path: str = "") -> None:
    """Reject any non-finite number anywhere inside a JSON value."""
    if isinstance(value, float) and not math.isfinite(value):
        raise Rejected("non_finite", path or "value")
    if isinstance(value, int) and not isinstance(value, bool):
        try:
            float(value)
        except OverflowError:  # an integer too large for a 64-bit float
            raise Rejected("non_finite", path or "value") from None
    if isinstance(value, dict):
        for k, v in value.items():
            all_finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(value, list):
        for i, v in enumerate(value):
            all_finite(v, f"{path}[{i}]")
