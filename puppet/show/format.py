"""Show files, format ``puppet-show/1`` (documented in docs/shows.md): the public entry point.

The format is implemented in three modules, re-exported here so that callers
can keep importing from ``puppet.show.format``:

* ``puppet.show.model``: the constants, the cue types, ``Step``, ``Scheduled``,
  ``Show`` and the errors (``ShowIssue``, ``ShowError``);
* ``puppet.show.parse``: reading and validating a file (``load_show``,
  ``parse_show``), reporting every problem at once;
* ``puppet.show.schedule``: unrolling ``repeat`` blocks into cues at absolute times.
"""

from __future__ import annotations

from puppet.show.model import (AXIS_INTERPOLATIONS, CUE_PARAMS, FORMAT, LONG_MARGIN_S, MAX_EVENTS,
                               SHOWS_DIR, TAIL_S, TAP_S, TICK_S, TIMING_KEYS, TOP_KEYS,
                               WALK_FIELDS, AudioCue, Axis, Button, ClipCue, Cue, EpisodicCue,
                               MotionStopCue, Release, Repeat, Scheduled, Show, ShowError,
                               ShowIssue, ShowOverride, StandCue, Step, Wait, WalkCue,
                               cue_duration)
from puppet.show.parse import (clip_durations, load_show, long_press_time, parse_show,
                               resolve_show_path, sound_names)
from puppet.show.schedule import schedule, unrolled_size

__all__ = [
    # puppet.show.model
    "FORMAT", "SHOWS_DIR", "TICK_S", "TAP_S", "LONG_MARGIN_S", "TAIL_S", "MAX_EVENTS",
    "AXIS_INTERPOLATIONS", "WALK_FIELDS", "TOP_KEYS", "TIMING_KEYS", "CUE_PARAMS",
    "Button", "Release", "Axis", "ClipCue", "EpisodicCue", "AudioCue", "WalkCue", "ShowOverride",
    "StandCue", "MotionStopCue", "Wait", "Repeat", "Cue", "cue_duration", "Step", "Scheduled",
    "Show", "ShowIssue", "ShowError",
    # puppet.show.parse
    "load_show", "parse_show", "resolve_show_path", "sound_names", "clip_durations",
    "long_press_time",
    # puppet.show.schedule
    "schedule", "unrolled_size",
]
