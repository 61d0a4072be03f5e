"""Line numbers for YAML documents: where each value of a parsed file was written.

``load_with_lines(text)`` parses like ``yaml.safe_load`` and also returns a
``LineMap`` from field paths (``cues[3].walk.vx``) to 1-based line numbers,
taken from pyyaml's node marks. The show loader uses it for its own errors;
``puppet check`` uses it to place the errors of the clip and map validators,
which name fields but not lines.
"""

from __future__ import annotations

import re
from typing import Any

import yaml

_PART = re.compile(r"([^.\[\]]+)|\[(\d+)\]")


def split_field(field: str) -> tuple[str | int, ...]:
    """``"cues[3].walk.vx"`` -> ``("cues", 3, "walk", "vx")``."""
    out: list[str | int] = []
    for name, index in _PART.findall(field):
        out.append(int(index) if index else name)
    return tuple(out)


class LineMap:
    """Field path -> 1-based line of the value (for a mapping entry: the line of its key)."""

    def __init__(self) -> None:
        self._lines: dict[tuple[str | int, ...], int] = {}

    def add(self, path: tuple[str | int, ...], line: int) -> None:
        self._lines.setdefault(path, line)

    def line(self, field: str | tuple[str | int, ...]) -> int | None:
        """The line of ``field``, or of its nearest enclosing field that has one; None if none."""
        path = split_field(field) if isinstance(field, str) else tuple(field)
        while path:
            if path in self._lines:
                return self._lines[path]
            path = path[:-1]
        return self._lines.get((), None)


def _walk(node: yaml.Node, path: tuple[str | int, ...], lines: LineMap) -> None:
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            name = key.value if isinstance(key, yaml.ScalarNode) else str(key.value)
            lines.add(path + (name,), key.start_mark.line + 1)
            _walk(value, path + (name,), lines)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines.add(path + (i,), item.start_mark.line + 1)
            _walk(item, path + (i,), lines)


def load_with_lines(text: str) -> tuple[Any, LineMap]:
    """Parse one YAML document; raises ``yaml.YAMLError`` (with its own line) on bad syntax."""
    data = yaml.safe_load(text)
    lines = LineMap()
    node = yaml.compose(text, Loader=yaml.SafeLoader)
    if node is not None:
        lines.add((), node.start_mark.line + 1)
        _walk(node, (), lines)
    return data, lines


def yaml_error_line(error: yaml.YAMLError) -> int | None:
    """The 1-based line pyyaml reports for a syntax error, if any."""
    mark = getattr(error, "problem_mark", None) or getattr(error, "context_mark", None)
    return None if mark is None else mark.line + 1
