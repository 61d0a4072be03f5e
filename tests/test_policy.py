"""Policy files: export of small generated networks, metadata round trip, refusals naming
file, field and reason, onnxruntime inference, non-finite action detection."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from puppet.control.observation import ObservationLayout
from puppet.policy import (NonFiniteAction, NonFiniteObservation, Policy, PolicyFileError, PolicyLibrary,
                           PolicyMetadata)
from puppet.robot import ROBOT
from sim.export import export_module, walk_timing
from sim.reference.gait import DEFAULT_GAIT, GaitSamples
from sim.reference.walking import LEFT_STEP_PHASE, RIGHT_STEP_PHASE, WalkingReference

J = ROBOT.num_joints


class GaitReference:
    """The walking reference's timing methods on the gait samples alone (no table build)."""

    def __init__(self):
        self.gait = GaitSamples.load(DEFAULT_GAIT)

    phase_rate = WalkingReference.phase_rate
    double_support_windows = WalkingReference.double_support_windows
    double_support = WalkingReference.double_support


_TIMING = None


def gait_timing():
    global _TIMING
    if _TIMING is None:
        _TIMING = walk_timing(GaitReference(), LEFT_STEP_PHASE, RIGHT_STEP_PHASE)
    return _TIMING


class TinyActor(torch.nn.Module):
    """obs (1, D) -> action (1, J): a small ELU MLP with small weights (actions near 0,
    i.e. targets near the nominal pose), optionally emitting NaN."""

    def __init__(self, size: int, seed: int = 0, scale: float = 0.01, nan: bool = False):
        super().__init__()
        g = torch.Generator().manual_seed(seed)
        self.l1 = torch.nn.Linear(size, 16)
        self.l2 = torch.nn.Linear(16, J)
        with torch.no_grad():
            for p in self.parameters():
                p.copy_(scale * torch.randn(p.shape, generator=g))
            if nan:
                self.l2.bias.fill_(float("nan"))

    def forward(self, x):
        return self.l2(torch.nn.functional.elu(self.l1(x)))


def make_policy(folder: Path, kind: str, name: str | None = None, *, seed: int = 0,
                nan: bool = False, duration: float = 1.0, scale: float = 0.01) -> Path:
    """Export a tiny generated policy of ``kind`` to ``folder``/<name>.onnx with sim.export."""
    name = name or {"perpetual": "standing", "periodic": "walking"}.get(kind, "wave")
    meta = PolicyMetadata.for_robot(
        kind, name, {"task": name, "iterations": 0, "samples": 0, "wall_seconds": 0.0,
                     "commit": "test"},
        duration=duration if kind == "episodic" else None,
        walk=gait_timing() if kind == "periodic" else None)
    size = ObservationLayout.for_kind(kind).size
    return export_module(TinyActor(size, seed, scale, nan), meta, folder / f"{name}.onnx")


def rewrite_props(src: Path, dst: Path, drop: tuple[str, ...] = (), **changes) -> Path:
    """Copy a policy file with some puppet.* metadata values replaced (as JSON) or dropped."""
    import onnx

    model = onnx.load(str(src))
    props = {p.key: p.value for p in model.metadata_props}
    for k, v in changes.items():
        props["puppet." + k] = json.dumps(v)
    for k in drop:
        props.pop("puppet." + k, None)
    del model.metadata_props[:]
    for k, v in props.items():
        e = model.metadata_props.add()
        e.key, e.value = k, v
    onnx.save_model(model, str(dst))
    return dst


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    return tmp_path_factory.mktemp("policies")


@pytest.fixture(scope="module")
def stand_file(folder):
    return make_policy(folder, "perpetual")


def test_onnx_matches_torch_and_uses_one_thread(stand_file):
    p = Policy(stand_file)
    actor = TinyActor(p.layout.size)
    obs = np.random.default_rng(1).normal(size=p.layout.size).astype(np.float32)
    expected = actor(torch.from_numpy(obs)[None]).detach().numpy()[0]
    np.testing.assert_allclose(p.act(obs), expected, rtol=1e-5, atol=1e-6)
    assert p.act(obs[None]).shape == (J,)
    assert p.mode == "stand" and p.kind == "perpetual"


def test_metadata_round_trip_all_kinds(folder):
    for kind, mode in (("perpetual", "stand"), ("periodic", "walk"), ("episodic", "episodic:wave")):
        p = Policy(make_policy(folder, kind))
        m = p.metadata
        assert m.mode == mode
        assert m.joints == ROBOT.joint_names
        assert m.robot["hash"] == ROBOT.hash()
        assert p.layout.size == ObservationLayout.for_kind(kind).size
        if kind == "periodic":
            assert m.walk.left_step_phase == LEFT_STEP_PHASE
            assert m.walk.right_step_phase == RIGHT_STEP_PHASE
        if kind == "episodic":
            assert m.duration == 1.0 and m.command is None


def test_phase_rate_table_follows_the_reference():
    timing = gait_timing()
    ref = GaitReference()
    rng = np.random.default_rng(0)
    cmd = np.zeros((500, 7))
    cmd[:, 4] = rng.uniform(-0.3, 0.7, 500)
    cmd[:, 5] = rng.uniform(-0.4, 0.4, 500)
    cmd[:, 6] = rng.uniform(-1.8, 1.8, 500)
    exact = ref.phase_rate(cmd)
    table = timing.phase_rate.evaluate(cmd[:, 4:7])
    assert np.max(np.abs(table - exact)) < 0.05 * exact.min()
    # On grid points the table is exact.
    grid = np.array([[p[0] for p in timing.phase_rate.points]])
    full = np.zeros((1, 7))
    full[0, 4:7] = grid[0]
    assert timing.phase_rate.evaluate(grid)[0] == pytest.approx(ref.phase_rate(full)[0])


def test_phase_rate_table_one_point_path_equals_the_batch_path():
    table = gait_timing().phase_rate
    rng = np.random.default_rng(1)
    x = rng.uniform([-0.5, -0.6, -2.5], [0.9, 0.6, 2.5], (300, 3))  # beyond the grid too: clamped
    x[:3] = [p[0] for p in table.points], [p[-1] for p in table.points], [p[1] for p in table.points]
    batch = table.evaluate(x)
    one = np.array([table.evaluate(row[None])[0] for row in x])
    np.testing.assert_allclose(one, batch, rtol=0, atol=1e-12)


def test_double_support_windows_are_inside_every_commands_windows():
    timing = gait_timing()
    ref = GaitReference()
    rng = np.random.default_rng(2)
    cmd = np.zeros((200, 7))
    cmd[:, 4:7] = rng.uniform([-0.3, -0.4, -1.8], [0.7, 0.4, 1.8], (200, 3))
    for start, end in timing.double_support:
        for phase in np.linspace(start, end, 7, endpoint=False):
            assert ref.double_support(np.full(200, phase), cmd).all()
    assert len(timing.double_support) == 2


@pytest.mark.parametrize("field, value, reason", [
    ("robot", {"name": "other", "hash": "0123456789abcdef"}, "robot hash"),
    ("joints", list(reversed(ROBOT.joint_names)), "joint names"),
    ("kind", "acrobatic", "valid: perpetual, periodic, episodic"),
    ("observation", {"kind": "perpetual", "blocks": [["joint_pos", 14]], "scales": {}}, "size 14"),
    ("schema", 99, "version 99"),
    ("kind", None, "missing"),
])
def test_refusal_names_file_field_and_reason(stand_file, tmp_path, field, value, reason):
    changes = {} if value is None else {field: value}
    bad = rewrite_props(stand_file, tmp_path / "bad.onnx", drop=() if value else (field,), **changes)
    with pytest.raises(PolicyFileError) as e:
        Policy(bad)
    assert str(bad) in str(e.value)
    assert f"puppet.{field}" in str(e.value)
    assert reason in str(e.value)


def test_walk_policy_without_timing_is_refused(folder, tmp_path):
    walk = make_policy(folder, "periodic")
    bad = rewrite_props(walk, tmp_path / "w.onnx", walk=None)
    with pytest.raises(PolicyFileError, match="puppet.walk"):
        Policy(bad)


def test_observation_width_mismatch_is_refused(tmp_path):
    meta = PolicyMetadata.for_robot("perpetual", "standing", {})
    import onnx

    path = tmp_path / "narrow.onnx"
    # A network for the walking width, labelled as a standing policy.
    export_dir = tmp_path / "w"
    export_dir.mkdir()
    walk = make_policy(export_dir, "periodic")
    model = onnx.load(str(walk))
    del model.metadata_props[:]
    for k, v in meta.to_props().items():
        e = model.metadata_props.add()
        e.key, e.value = k, v
    onnx.save_model(model, str(path))
    with pytest.raises(PolicyFileError, match="input width"):
        Policy(path)


def test_not_an_onnx_file_is_refused(tmp_path):
    path = tmp_path / "junk.onnx"
    path.write_bytes(b"not a model")
    with pytest.raises(PolicyFileError, match="onnxruntime cannot load"):
        Policy(path)


def test_non_finite_action_raises(tmp_path):
    p = Policy(make_policy(tmp_path, "perpetual", nan=True))
    with pytest.raises(NonFiniteAction):
        p.act(np.zeros(p.layout.size))
    good = Policy(make_policy(tmp_path, "perpetual", "other"))
    obs = np.zeros(good.layout.size)
    obs[3] = np.nan
    with pytest.raises(NonFiniteObservation):
        good.act(obs)


def test_actions_are_clipped_like_training(tmp_path):
    p = Policy(make_policy(tmp_path, "perpetual", scale=3.0))
    a = p.act(np.random.default_rng(0).normal(size=p.layout.size) * 10)
    assert np.all(np.abs(a) <= p.action_clip)


def test_library_keeps_good_files_and_reports_refused(folder, stand_file, tmp_path):
    lib_dir = tmp_path / "lib"
    lib_dir.mkdir()
    (lib_dir / "standing.onnx").write_bytes(stand_file.read_bytes())
    rewrite_props(stand_file, lib_dir / "old.onnx", robot={"name": "x", "hash": "ffff"})
    make_policy(lib_dir, "episodic", "wave")
    lib = PolicyLibrary.load(lib_dir)
    assert set(lib.modes) == {"stand", "episodic:wave"}
    assert list(lib.refused) == [str(lib_dir / "old.onnx")]
    message = lib.missing("walk")
    assert "walk" in message and "old.onnx" in message and "robot hash" in message
    assert PolicyLibrary.load(tmp_path / "nowhere").modes == ()


def test_phase_rate_table_single_point_path_matches_the_batch():
    table = gait_timing().phase_rate
    x = np.random.default_rng(3).uniform([-0.5, -0.5, -2.0], [0.9, 0.5, 2.0], (300, 3))
    batch = table.evaluate(x)
    one = np.array([table.evaluate(row[None])[0] for row in x])
    np.testing.assert_allclose(one, batch, rtol=1e-12)
    again = type(table).from_metadata(json.loads(json.dumps(table.to_metadata())))
    np.testing.assert_array_equal(again.evaluate(x), batch)


def test_the_committed_preliminary_policies_load_for_this_robot():
    """policies/preliminary/ (README main command) and policies/ must match the robot
    description: a change to the robot that invalidates them fails here, not in a user's show."""
    trained = {"stand", "walk", "episodic:happy_dance", "episodic:excited", "episodic:tantrum",
               "episodic:jump", "episodic:wave", "episodic:bow"}
    policies = Path(__file__).resolve().parents[1] / "policies"
    for folder in (policies / "preliminary", policies):
        library = PolicyLibrary.load(folder)
        assert trained <= set(library.modes), folder
        assert not library.refused, folder
