"""``puppet check``: broken shows, clips and maps each report file, line, field and reason."""

import shutil
import textwrap

import pytest

from puppet.cli import main
from puppet.show.check import check_file, default_files

BROKEN_SHOW = """\
format: puppet-show/1
mapping: steamdeck
cues:
  - {press: Z}
  - {walk: {vx: 5.0}, for: 1}
  - {clip: nosuchclip}
"""
BROKEN_CLIP = """\
format: puppet-clip/1
name: wobble
duration: 1.0
tracks:
  left_antenna:
    interp: linear
    keys: [[0.0, 0.0], [0.5, 9.0]]
"""
BROKEN_MAP = """\
format: puppet-mapping/1
name: broken
device: gamepad
bindings:
  - {input: a, when: press, action: stand}
  - {input: b, when: sometimes, action: tuck}
"""
UNKNOWN = "just: a file\n"
SYNTAX = "format: puppet-show/1\ncues: [\n"


@pytest.fixture
def broken(tmp_path):
    files = {"show.yaml": BROKEN_SHOW, "wobble.yaml": BROKEN_CLIP, "broken.yaml": BROKEN_MAP,
             "unknown.yaml": UNKNOWN, "syntax.yaml": SYNTAX}
    out = {}
    for name, text in files.items():
        (tmp_path / name).write_text(text)
        out[name] = tmp_path / name
    return out


def test_the_trees_own_files_are_valid():
    files = default_files()
    assert len(files) >= 20
    for path in files:
        kind, issues = check_file(path)
        assert kind is not None and issues == [], (path, [str(i) for i in issues])


def test_each_broken_file_reports_its_problems(broken):
    kind, issues = check_file(broken["show.yaml"])
    assert kind == "show"
    assert [(i.line, i.field) for i in issues] == [
        (4, "cues[0].press"), (5, "cues[1].walk.vx"), (6, "cues[2].clip")]
    kind, (issue,) = check_file(broken["wobble.yaml"])
    assert kind == "clip" and issue.line == 7 and issue.field == "tracks.left_antenna.keys[1]"
    assert "outside" in issue.reason
    kind, (issue,) = check_file(broken["broken.yaml"])
    assert kind == "mapping" and issue.line == 6 and issue.field == "bindings[1].when"
    assert "sometimes" in issue.reason
    kind, (issue,) = check_file(broken["unknown.yaml"])
    assert kind is None and "kind of file" in issue.reason
    kind, (issue,) = check_file(broken["syntax.yaml"])
    assert issue.field == "<yaml>" and issue.line is not None


def test_cli_prints_every_problem_and_fails(broken, capsys):
    assert main(["check", *map(str, broken.values())]) == 1
    out = capsys.readouterr().out
    show = broken["show.yaml"]
    assert f"{show}:4: cues[0].press: unknown input 'Z'" in out
    assert f"{show}:5: cues[1].walk.vx: 5.0 outside" in out
    assert f"{broken['wobble.yaml']}:7: tracks.left_antenna.keys[1]:" in out
    assert f"{broken['broken.yaml']}:6: bindings[1].when:" in out
    assert "checked 5 files: 7 problems" in out


def test_cli_passes_on_valid_files(tmp_path, capsys):
    from puppet.show.format import SHOWS_DIR

    shutil.copy(SHOWS_DIR / "demo.yaml", tmp_path / "demo.yaml")
    assert main(["check", str(tmp_path / "demo.yaml")]) == 0
    assert "ok (show)" in capsys.readouterr().out


def test_a_show_with_a_broken_map_names_the_map(tmp_path, broken):
    show = tmp_path / "uses_broken_map.yaml"
    show.write_text(textwrap.dedent(f"""\
        format: puppet-show/1
        mapping: {broken['broken.yaml']}
        cues:
          - {{wait: 1}}
        """))
    _, (issue,) = check_file(show)
    assert issue.field == "mapping" and issue.line == 2 and "bindings[1].when" in issue.reason
