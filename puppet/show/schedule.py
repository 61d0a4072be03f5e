"""Scheduling a show: unrolling its ``repeat`` blocks into cues at absolute times.

``schedule`` turns the steps as written (``at``/``after`` timings, nested
repeats) into ``Scheduled`` events; ``_check_holds`` checks the result's
hold/release pairs. Used by ``puppet.show.parse`` when it validates a show.
"""

from __future__ import annotations

from puppet.show.model import Button, Release, Repeat, Scheduled, Step, cue_duration


def unrolled_size(steps: tuple[Step, ...]) -> int:
    """How many cues ``steps`` schedule once every repeat is unrolled."""
    return sum(s.cue.count * unrolled_size(s.cue.steps) if isinstance(s.cue, Repeat) else 1
               for s in steps)


def schedule(steps: tuple[Step, ...], start: float = 0.0) -> tuple[list[Scheduled], float]:
    """Unroll ``steps`` beginning at ``start`` (s); returns the events and the block's end."""
    events: list[Scheduled] = []
    prev_end = end = start
    for s in steps:
        t = start + s.at if s.at is not None else prev_end + s.after
        if isinstance(s.cue, Repeat):
            block_end = t
            for _ in range(s.cue.count):
                inner, block_end = schedule(s.cue.steps, block_end)
                events += inner
            prev_end = block_end
        else:
            prev_end = t + cue_duration(s.cue)
            events.append(Scheduled(t, prev_end, s.cue, s.field, s.line, s.note))
        end = max(end, prev_end)
    return events, end


def _check_holds(events: list[Scheduled], fail) -> None:
    """Every ``release`` must end an open ``hold`` of the same input."""
    open_holds: dict[str, Scheduled] = {}
    for e in events:
        if isinstance(e.cue, Button) and e.cue.duration is None:
            if e.cue.input in open_holds:
                fail(e, f"{e.cue.label!r} is already held (since {open_holds[e.cue.input].field})")
            open_holds[e.cue.input] = e
        elif isinstance(e.cue, Release):
            if open_holds.pop(e.cue.input, None) is None:
                fail(e, f"release of {e.cue.label!r} at {e.t:.3f} s, which no open hold holds")

