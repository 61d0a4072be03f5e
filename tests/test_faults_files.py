"""Fault: a show or clip file changed while it plays. Defined outcome: ignored. Show and clips
are read and validated once, when playback starts; the validated version plays to the end,
whatever happens to the files meanwhile (rewritten, broken, deleted), so nothing is ever half
applied; the next playback reads the new version and validates it first. The operator side of
`puppet play` (ShowOperator: timeline, cue driver, engine, outbox) is run tick by tick."""

from __future__ import annotations

import logging
import shutil
from pathlib import Path

import pytest

from puppet.animation.clip import ClipError
from puppet.animation.library import CLIPS_DIR, ClipLibrary
from puppet.show.format import ShowError, load_show
from puppet.show.player import DT, ShowOperator

DEMO = Path(__file__).resolve().parents[1] / "shows" / "demo.yaml"


def commands(show_path: Path, clips: Path, meddle=None) -> list:
    """Every message of every tick of the show, as dicts; ``meddle(t)`` runs before each tick."""
    show = load_show(show_path)
    operator = ShowOperator(show, ClipLibrary.load(clips))
    out = []
    for k in range(int(round(show.duration / DT)) + 1):
        t = k * DT
        if meddle is not None:
            meddle(t)
        policy = "stand" if t > 0.1 else None
        out.append([m.to_dict() for m in operator.step(t, policy).messages()])
    return out


@pytest.fixture
def files(tmp_path):
    show = tmp_path / "demo.yaml"
    shutil.copy(DEMO, show)
    clips = tmp_path / "clips"
    shutil.copytree(CLIPS_DIR, clips)
    return show, clips


def test_files_changed_while_playing_are_ignored(files):
    show, clips = files
    baseline = commands(show, clips)
    done = set()

    def meddle(t: float) -> None:
        if t >= 3.0 and "show" not in done:  # the show rewritten mid-way, then broken
            show.write_text(show.read_text().replace("press: R4", "press: L4"))
            done.add("show")
        if t >= 4.0 and "broken" not in done:
            show.write_text("format: puppet-show/1\ncues: [{at: oops")
            done.add("broken")
        if t >= 5.0 and "clips" not in done:  # clips the show plays later: changed, broken, gone
            (clips / "yes.yaml").write_text((clips / "no.yaml").read_text().replace(
                "name: no", "name: yes"))
            (clips / "curious.yaml").write_text("{{{ not yaml")
            (clips / "happy.yaml").unlink()
            done.add("clips")

    meddled = commands(show, clips, meddle)
    assert done == {"show", "broken", "clips"}
    assert meddled == baseline


def test_the_next_playback_validates_the_changed_files(files):
    show, clips = files
    show.write_text("format: puppet-show/1\ncues: [{at: oops")
    with pytest.raises(ShowError) as e:
        load_show(show)
    assert str(show) in str(e.value)
    (clips / "curious.yaml").write_text("{{{ not yaml")
    with pytest.raises(ClipError, match="curious.yaml"):
        ClipLibrary.load(clips)


SHORT = """format: puppet-show/1
name: short
mapping: steamdeck
cues:
  - {at: 0.0, press: A}
  - {at: 1.0, press: R4}
  - {at: 2.0, press: A}
"""


def test_a_changed_show_file_is_reported(tmp_path, caplog):
    from puppet.policy import PolicyLibrary
    from puppet.show.player import play

    show = tmp_path / "short.yaml"
    show.write_text(SHORT)

    def on_tick(op, state):
        if abs(op.t - 0.5) < 1e-9:
            show.write_text(SHORT.replace("press: R4", "press: L4"))

    with caplog.at_level(logging.WARNING, logger="puppet.show.player"):
        loaded = load_show(show)
        report = play(loaded, policies=PolicyLibrary(), on_tick=on_tick)
    assert "changed" in caplog.text and str(show) in caplog.text
    warnings = [r for r in caplog.records
                if r.name == "puppet.show.player" and "changed" in r.getMessage()]
    assert len(warnings) == 1  # once, although the file differs at every later look
    assert 0.5 < report["show_file_changed_s"] <= 1.0  # seen at the next look (every 1 s)
    # The validated show played to its end (the rewrite is not read).
    assert report["ticks"] == int(round(loaded.duration / DT)) + 1
