"""The clip library: every clip file in a folder (shows/clips/ by default), by name."""

from __future__ import annotations

import logging
from pathlib import Path

from puppet.animation.clip import Clip, ClipError, load_clip

log = logging.getLogger(__name__)

CLIPS_DIR = Path(__file__).resolve().parents[2] / "shows" / "clips"


class ClipLibrary:
    """Clips by name. ``get`` raises KeyError listing the names that exist."""

    def __init__(self, clips: dict[str, Clip], folder: str = "") -> None:
        self._clips = dict(clips)
        self.folder = folder

    @classmethod
    def load(cls, folder: Path | str = CLIPS_DIR) -> "ClipLibrary":
        """Load every ``*.yaml`` in ``folder``; the first invalid file raises ClipError."""
        folder = Path(folder)
        if not folder.is_dir():
            raise ClipError(f"{folder}: <folder>: clip folder not found")
        clips = {}
        for path in sorted(folder.glob("*.yaml")):
            clip = load_clip(path)
            clips[clip.name] = clip
        log.debug("loaded %d clips from %s", len(clips), folder)
        return cls(clips, str(folder))

    def get(self, name: str) -> Clip:
        try:
            return self._clips[name]
        except KeyError:
            raise KeyError(f"no clip {name!r} in {self.folder or 'the library'}; "
                           f"available: {', '.join(sorted(self._clips))}") from None

    def __contains__(self, name: str) -> bool:
        return name in self._clips

    def names(self) -> tuple[str, ...]:
        return tuple(sorted(self._clips))

    def require(self, names, context: str) -> None:
        """Raise ClipError if any of ``names`` is missing (``context`` says who needs them)."""
        missing = sorted(set(names) - set(self._clips))
        if missing:
            raise ClipError(f"{self.folder or '<library>'}: {context} needs clips that are missing: "
                            f"{', '.join(missing)}; available: {', '.join(sorted(self._clips))}")
