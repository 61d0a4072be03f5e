"""Shared pieces of the fuzz suite (tests/test_fuzz_*.py): settings, value strategies, and
the structured mutations applied to valid documents. No tests live here.

Every fuzz test runs a modest number of examples (``FUZZ``) without a deadline, so the
whole suite stays well under a minute on the shared 2-core machine.
"""

from __future__ import annotations

import copy
from typing import Any

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

FUZZ = settings(max_examples=150, deadline=None,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])
FUZZ_FEW = settings(FUZZ, max_examples=60)  # examples that cost a file write or a Zenoh round trip

HUGE_INT = 10 ** 400  # an integer no 64-bit float can hold
DEEP = 100_000  # nesting depth past every recursion limit

# Text that survives UTF-8 (no lone surrogates); ``names`` are never empty.
text = st.text(st.characters(blacklist_categories=("Cs",)), max_size=12)
names = st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=12)

scalars = (st.none() | st.booleans() | st.integers() | st.integers(-2 ** 70, 2 ** 70)
           | st.floats(allow_nan=False, allow_infinity=False) | st.floats() | text)
finite_scalars = (st.none() | st.booleans() | st.integers(-2 ** 53, 2 ** 53)
                  | st.floats(allow_nan=False, allow_infinity=False) | text)


def nested(leaves: st.SearchStrategy, keys: st.SearchStrategy = text) -> st.SearchStrategy:
    """Lists and string-keyed mappings of ``leaves``, a few levels deep."""
    return st.recursive(leaves, lambda c: st.lists(c, max_size=4)
                        | st.dictionaries(keys, c, max_size=4), max_leaves=12)


json_values = nested(scalars)  # includes NaN, infinities and huge integers
finite_json = nested(finite_scalars)
# What YAML can carry (safe_load): also integer keys and finite or non-finite floats.
yaml_values = nested(scalars, names | st.integers(-5, 5))


def paths(doc: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (tuple of keys and indices) into a nested dict/list document, root included."""
    out = [prefix]
    if isinstance(doc, dict):
        for k, v in doc.items():
            out += paths(v, prefix + (k,))
    elif isinstance(doc, list):
        for i, v in enumerate(doc):
            out += paths(v, prefix + (i,))
    return out


def mutate(doc: Any, path: tuple, action: str, value: Any) -> Any:
    """A copy of ``doc`` with the node at ``path`` replaced by ``value`` (``replace``), removed
    (``delete``), or, for a mapping or list, given an extra entry ``value`` (``add``)."""
    holder = [copy.deepcopy(doc)]  # the root gets a parent, so every path has one
    path = (0, *path)
    parent = holder
    for p in path[:-1]:
        parent = parent[p]
    last = path[-1]
    node = parent[last]
    if action == "replace" or (action == "add" and not isinstance(node, (dict, list))):
        parent[last] = value
    elif action == "delete":
        if parent is holder:
            return doc
        del parent[last]
    elif isinstance(node, dict):
        node[f"fuzz_{len(node)}"] = value
    else:
        node.append(value)
    return holder[0]


@st.composite
def mutations(draw: st.DrawFn, doc: Any, values: st.SearchStrategy = yaml_values,
              max_edits: int = 3) -> Any:
    """``doc`` after one to ``max_edits`` random structural edits (replace, delete, add)."""
    for _ in range(draw(st.integers(1, max_edits))):
        where = draw(st.sampled_from(paths(doc)))
        action = draw(st.sampled_from(("replace", "replace", "delete", "add")))
        doc = mutate(doc, where, action, draw(values))
    return doc


def deep_list(depth: int = DEEP) -> str:
    """JSON / YAML flow text of ``depth`` nested lists."""
    return "[" * depth + "]" * depth


# -- file documents ----------------------------------------------------------------------------
@st.composite
def text_edits(draw: st.DrawFn, text: str, max_edits: int = 4) -> str:
    """``text`` with a few characters deleted, inserted or replaced at random places."""
    chars = st.sampled_from(list(":-[]{},#&*!|>'\"%@` \n\t0123456789.e+") + ["\x00", "\ufeff"]) \
        | st.characters(blacklist_categories=("Cs",))
    for _ in range(draw(st.integers(1, max_edits))):
        i = draw(st.integers(0, len(text)))
        j = min(len(text), i + draw(st.integers(0, 8)))
        text = text[:i] + draw(st.text(chars, max_size=6)) + text[j:]
    return text


def dump(doc: Any) -> str:
    """YAML text for a document (integer keys and non-finite floats included)."""
    import yaml

    return yaml.safe_dump(doc, sort_keys=False, allow_unicode=True)


def assert_names_file_field_reason(error: Exception, path: Any) -> None:
    """A loader's error reads ``<file>: <field>: <reason>`` (a line number may follow the file)."""
    message = str(error)
    assert message.startswith(str(path)), message
    rest = message[len(str(path)):]
    if rest.startswith(":") and rest[1:].split(":", 1)[0].isdigit():  # file:line:
        rest = ":" + rest[1:].split(":", 1)[1]
    field, _, reason = rest.removeprefix(": ").partition(": ")
    assert field.strip() and reason.strip(), message


# Files no loader may choke on: binary, nesting past the recursion limit, huge numbers.
HOSTILE_TEXTS = (
    b"\xff\xfe\x00garbage",  # not UTF-8
    "a: " + "{b: " * 1200 + "}" * 1200,  # nesting past the recursion limit
    "&a [*a, *a]",
    "!!python/object:os.system ls",
    f"duration: {HUGE_INT}",
    "duration: .nan\n",
    "- - - - -",
    "",
    "\ufeff",
)


def write(folder, name: str, text: str | bytes):
    """Write ``text`` (str as UTF-8, or raw bytes) to ``folder/name.yaml``; the path."""
    path = folder / f"{name}.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode("utf-8"))
    return path
