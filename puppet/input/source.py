"""The input-source interface: everything that produces InputFrames.

Implementations: ``GamepadSource`` (pygame SDL GameController),
``KeyboardSource`` (pygame key events), ``ScriptedSource`` (a list of frames,
for tests and the show player). A remote (Zenoh) source implements the same
method elsewhere.
"""

from __future__ import annotations

import bisect
from abc import ABC, abstractmethod
from dataclasses import replace
from typing import Iterable

from puppet.input.frame import InputFrame


class InputSource(ABC):
    """Produces the current state of the operator's controls."""

    @abstractmethod
    def poll(self, now: float) -> InputFrame:
        """The controls as of ``now`` (seconds on the injected clock); the frame's ``t`` is ``now``.

        Never blocks; a source without a device returns a frame with ``connected=False``.
        """

    def close(self) -> None:  # noqa: B027 - optional hook
        """Release the device; the default does nothing."""


class ScriptedSource(InputSource):
    """Replays a list of frames: ``poll(now)`` returns the last frame with ``t <= now``
    (sample and hold), re-stamped with ``now``. Before the first frame it returns an empty frame."""

    def __init__(self, frames: Iterable[InputFrame], source: str = "scripted") -> None:
        self._frames = sorted(frames, key=lambda f: f.t)
        self._times = [f.t for f in self._frames]
        self._source = source

    def poll(self, now: float) -> InputFrame:
        i = bisect.bisect_right(self._times, now) - 1
        if i < 0:
            return InputFrame(t=now, source=self._source)
        return replace(self._frames[i], t=now)
