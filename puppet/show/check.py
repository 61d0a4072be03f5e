"""``puppet check FILE...``: validate show files, animation clips and button maps.

The kind of each file comes from its ``format`` entry (``puppet-show/1``,
``puppet-clip/1``, ``puppet-mapping/1``), or from its folder when that entry
is missing or wrong (``mappings/``, ``shows/clips/``, ``shows/``). Shows are
checked by ``puppet.show.parse`` (every problem in the file); clips and maps
by the engine's own validators (``puppet.animation.clip.load_clip``,
``puppet.input.mapping.load_mapping``), which stop at a file's first problem.
Each problem prints as ``FILE:LINE: FIELD: REASON``; the line comes from the
YAML node marks. Without files, every show, clip and map in the tree is checked.
Exit status: 0 when everything is valid, 1 otherwise.
"""

from __future__ import annotations

import argparse
import logging
import os
from pathlib import Path

import yaml

from puppet.show.model import SHOWS_DIR, ShowError, ShowIssue
from puppet.show.parse import load_show
from puppet.show.yamlpos import LineMap, load_with_lines, yaml_error_line

log = logging.getLogger(__name__)

KINDS = ("show", "clip", "mapping")
_FORMAT_PREFIX = {"puppet-show/": "show", "puppet-clip/": "clip", "puppet-mapping/": "mapping"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("files", nargs="*", type=Path,
                   help="show, clip or button-map YAML files (default: all in the tree)")
    p.add_argument("--kind", choices=KINDS, help="treat every file as this kind")
    p.add_argument("-q", "--quiet", action="store_true", help="print problems only")


def default_files() -> list[Path]:
    """Every show, clip and button map in the tree."""
    from puppet.animation.library import CLIPS_DIR
    from puppet.input.mapping import MAPPINGS_DIR

    return [*sorted(SHOWS_DIR.glob("*.yaml")), *sorted(CLIPS_DIR.glob("*.yaml")),
            *sorted(MAPPINGS_DIR.glob("*.yaml"))]


def guess_kind(path: Path, data: object) -> str | None:
    """``show``, ``clip`` or ``mapping`` from the ``format`` entry, else from the folder."""
    fmt = data.get("format") if isinstance(data, dict) else None
    if isinstance(fmt, str):
        for prefix, kind in _FORMAT_PREFIX.items():
            if fmt.startswith(prefix):
                return kind
    parts = path.resolve().parts
    if "mappings" in parts:
        return "mapping"
    if len(parts) >= 2 and parts[-2] == "clips":
        return "clip"
    if "shows" in parts:
        return "show"
    return None


def _split_error(path: Path, message: str) -> tuple[str, str]:
    """``"<path>: <field>: <reason>"`` (the clip and map validators' form) -> (field, reason)."""
    prefix = f"{path}: "
    rest = message[len(prefix):] if message.startswith(prefix) else message
    field, sep, reason = rest.partition(": ")
    return (field, reason) if sep else ("<file>", rest)


def _validator_issue(path: Path, lines: LineMap, message: str) -> ShowIssue:
    field, reason = _split_error(path, message)
    line = None if field.startswith("<") else lines.line(field)
    return ShowIssue(str(path), line, field, reason)


def check_file(path: Path, kind: str | None = None) -> tuple[str | None, list[ShowIssue]]:
    """Validate one file; returns its kind (None if unknown) and every problem found."""
    try:
        text = path.read_text()
    except OSError as e:
        return kind, [ShowIssue(str(path), None, "<file>", e.strerror or str(e))]
    try:
        data, lines = load_with_lines(text)
    except yaml.YAMLError as e:
        return kind, [ShowIssue(str(path), yaml_error_line(e), "<yaml>", " ".join(str(e).split()))]
    kind = kind or guess_kind(path, data)
    if kind == "show":
        try:
            load_show(path)
        except ShowError as e:
            return kind, list(e.issues)
        return kind, []
    if kind == "clip":
        from puppet.animation.clip import ClipError, load_clip

        try:
            load_clip(path)
        except ClipError as e:
            return kind, [_validator_issue(path, lines, str(e))]
        return kind, []
    if kind == "mapping":
        from puppet.input.mapping import MappingError, load_mapping

        try:
            load_mapping(path)
        except MappingError as e:
            return kind, [_validator_issue(path, lines, str(e))]
        return kind, []
    return None, [ShowIssue(str(path), lines.line("format"), "format",
                            "cannot tell the kind of file: expected format puppet-show/1, "
                            "puppet-clip/1 or puppet-mapping/1 (or use --kind)")]


def run(args: argparse.Namespace) -> int:
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")  # key names are checked with pygame
    paths = list(args.files) or default_files()
    total = 0
    for path in paths:
        kind, issues = check_file(path, args.kind)
        for issue in issues:
            print(issue)
        total += len(issues)
        if not issues and not args.quiet:
            print(f"{path}: ok ({kind})")
    if not args.quiet:
        bad = "no problems" if total == 0 else f"{total} problem{'s' if total != 1 else ''}"
        print(f"checked {len(paths)} file{'s' if len(paths) != 1 else ''}: {bad}")
    return 0 if total == 0 else 1
