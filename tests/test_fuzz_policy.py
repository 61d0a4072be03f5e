"""Fuzzing policy metadata (puppet/policy/metadata.py) and policy files with hypothesis.

Properties:

* the metadata of a valid policy of each kind, with one ``puppet.*`` field removed, replaced
  by any JSON (NaN, infinities and huge integers included) or by text that is not JSON, or
  edited inside, is either accepted and matches the robot, or refused with a
  ``PolicyFileError`` carrying the file, the field and a reason; nothing else escapes;
* a real ONNX file (exported with sim.export) with fuzzed metadata or corrupted bytes is
  either a policy that acts finitely or refused the same way, through onnxruntime;
* a library never raises: each refused file is listed with its reason and leaves no
  policy behind for its mode, while the good files of the folder load.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from test_fuzz_common import FUZZ, FUZZ_FEW, HUGE_INT, json_values, mutations
from test_policy import gait_timing, make_policy

from puppet.policy import Policy, PolicyFileError, PolicyLibrary, PolicyMetadata
from puppet.policy.metadata import FIELDS, PREFIX

KINDS = ("perpetual", "periodic", "episodic")


def valid_props(kind: str) -> dict[str, str]:
    meta = PolicyMetadata.for_robot(
        kind, {"perpetual": "standing", "periodic": "walking"}.get(kind, "wave"), {},
        duration=1.0 if kind == "episodic" else None,
        walk=gait_timing() if kind == "periodic" else None)
    return meta.to_props()


PROPS = {kind: valid_props(kind) for kind in KINDS}


@st.composite
def fuzzed_props(draw, kind: str | None = None) -> dict[str, str]:
    """Valid metadata of one kind with one or two fields removed, replaced or edited."""
    props = dict(PROPS[kind or draw(st.sampled_from(KINDS))])
    for _ in range(draw(st.integers(1, 2))):
        key = PREFIX + draw(st.sampled_from(FIELDS))
        how = draw(st.sampled_from(("drop", "json", "text", "edit", "edit")))
        if how == "drop":
            props.pop(key, None)
        elif how == "json":
            props[key] = json.dumps(draw(json_values))
        elif how == "text":
            props[key] = draw(st.text(max_size=20))
        elif key in props and _is_json(props[key]):
            props[key] = json.dumps(draw(mutations(json.loads(props[key]), values=json_values)))
    return props


def check_refusal(e: PolicyFileError, path: str) -> None:
    assert e.path == path
    assert e.field.startswith(PREFIX) or e.field in ("file", "graph"), e.field
    assert e.reason and str(e).startswith(path)


def parse_or_refuse(props: dict[str, str], path: str = "fuzz.onnx") -> PolicyMetadata | None:
    try:
        meta = PolicyMetadata.from_props(props, path)
        meta.check_robot(path)
    except PolicyFileError as e:
        check_refusal(e, path)
        return None
    lo, hi, default = meta.command_bounds()
    assert np.all(lo <= default) and np.all(default <= hi)
    assert meta.layout.size > 0
    return meta


def test_valid_metadata_of_every_kind_is_accepted():
    for kind in KINDS:
        assert parse_or_refuse(PROPS[kind]) is not None, kind


@FUZZ
@given(fuzzed_props())
def test_fuzzed_metadata_is_accepted_or_refused_by_field(props):
    parse_or_refuse(props)


@pytest.mark.parametrize("field, value", [
    ("schema", HUGE_INT), ("duration", HUGE_INT), ("duration", float("nan")),
    ("action", {"scale": [HUGE_INT] * 14, "nominal": [0.0] * 14, "clip": 1.0}),
    ("action", {"scale": ["x"] * 14, "nominal": [0.0] * 14, "clip": 1.0}),
    ("action", {"scale": [[1.0]] * 14, "nominal": [0.0] * 14, "clip": 1.0}),
    ("observation", {"blocks": 5}), ("observation", {"blocks": [[1, 2, 3]]}),
    ("observation", {"blocks": [["x", HUGE_INT]]}),
    ("command", {"names": None}),
    ("walk", {"phase_rate": None, "double_support": [[0, 1]]}),
    ("walk", {"phase_rate": {}, "double_support": [[HUGE_INT, 1]]}),
])
@pytest.mark.parametrize("kind", KINDS)
def test_awkward_metadata_values_are_refused_by_field(kind, field, value):
    props = {**PROPS[kind], PREFIX + field: json.dumps(value)}
    parse_or_refuse(props)


@pytest.fixture(scope="module")
def files(tmp_path_factory) -> dict[str, Path]:
    folder = tmp_path_factory.mktemp("fuzz_policies")
    return {kind: make_policy(folder, kind) for kind in KINDS}


def load_or_refuse(path: Path) -> Policy | None:
    try:
        policy = Policy(path)
    except PolicyFileError as e:
        check_refusal(e, str(path))
        return None
    action = policy.act(np.zeros(policy.layout.size, dtype=np.float32))
    assert action.shape == (policy.num_joints,) and np.all(np.isfinite(action))
    return policy


@FUZZ_FEW
@given(st.data())
def test_a_policy_file_with_fuzzed_metadata_loads_or_is_refused(files, data):
    kind = data.draw(st.sampled_from(KINDS))
    props = data.draw(fuzzed_props(kind))
    load_or_refuse(with_props(files[kind], files[kind].with_name(f"fuzzed_{kind}.onnx"), props))


@FUZZ_FEW
@given(st.data())
def test_a_corrupted_policy_file_is_refused_or_still_a_policy(files, data):
    kind = data.draw(st.sampled_from(KINDS))
    raw = bytearray(files[kind].read_bytes())
    how = data.draw(st.sampled_from(("truncate", "flip", "garbage")))
    if how == "truncate":
        raw = raw[:data.draw(st.integers(0, len(raw) - 1))]
    elif how == "flip":
        for _ in range(data.draw(st.integers(1, 16))):
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] ^= data.draw(st.integers(1, 255))
    else:
        raw = bytearray(data.draw(st.binary(max_size=256)))
    dst = files[kind].with_name(f"corrupt_{kind}.onnx")
    dst.write_bytes(bytes(raw))
    load_or_refuse(dst)


def test_a_missing_file_and_a_folder_are_refused(tmp_path):
    assert load_or_refuse(tmp_path / "absent.onnx") is None
    (tmp_path / "dir.onnx").mkdir()
    assert load_or_refuse(tmp_path / "dir.onnx") is None


@FUZZ_FEW
@given(st.data())
def test_a_library_keeps_good_files_and_lists_refusals(tmp_path_factory, files, data):
    folder = tmp_path_factory.mktemp("library")
    (folder / "standing.onnx").write_bytes(files["perpetual"].read_bytes())
    walk = with_props(files["periodic"], folder / "walking.onnx",
                      data.draw(fuzzed_props("periodic")))
    library = PolicyLibrary.load(folder)
    assert "stand" in library
    if "walk" in library:
        assert str(walk) not in library.refused
    else:
        assert str(walk) in library.refused and library.refused[str(walk)]
        assert "walk" in library.missing("walk")


def with_props(src: Path, dst: Path, props: dict[str, str]) -> Path:
    """Copy the policy file ``src`` to ``dst`` with exactly ``props`` as its puppet metadata."""
    import onnx

    model = onnx.load(str(src))
    others = {p.key: p.value for p in model.metadata_props if not p.key.startswith(PREFIX)}
    del model.metadata_props[:]
    for k, v in (others | props).items():
        e = model.metadata_props.add()
        e.key, e.value = k, v
    onnx.save_model(model, str(dst))
    return dst


def _is_json(text: str) -> bool:
    try:
        json.loads(text)
    except ValueError:
        return False
    return True
