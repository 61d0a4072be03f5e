"""One policy file at runtime: onnxruntime on one thread, metadata checked, obs -> action.

The file must carry the metadata of ``puppet.policy.metadata``; a file that
does not match the robot is refused with a ``PolicyFileError`` naming the
file, the field and the reason. ``Policy.act`` returns the action (J,) and
raises ``NonFiniteAction`` instead of ever returning NaN or infinity.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from puppet.policy.metadata import PolicyFileError, PolicyMetadata
from puppet.robot import ROBOT, RobotDescription

log = logging.getLogger(__name__)


class NonFiniteAction(RuntimeError):
    """The network produced NaN or infinite actions; they must not reach the actuators."""


class NonFiniteObservation(ValueError):
    """The state estimate fed to the policy is not finite: skip this tick, keep the policy."""


def _session(path: Path):
    import onnxruntime as ort

    opts = ort.SessionOptions()
    opts.intra_op_num_threads = 1
    opts.inter_op_num_threads = 1
    opts.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    opts.log_severity_level = 3
    return ort.InferenceSession(str(path), sess_options=opts, providers=["CPUExecutionProvider"])


class Policy:
    """A loaded, validated policy. ``act(obs (D,) float) -> action (J,) float64``."""

    def __init__(self, path: Path | str, robot: RobotDescription = ROBOT):
        self.path = Path(path)
        src = str(self.path)
        if not self.path.is_file():
            raise PolicyFileError(src, "file", "no such file")
        try:
            self.session = _session(self.path)
        except Exception as e:  # onnxruntime raises its own exception types for bad files
            raise PolicyFileError(src, "file", f"onnxruntime cannot load it ({e})") from None
        try:
            props = dict(self.session.get_modelmeta().custom_metadata_map)
        except UnicodeDecodeError as e:  # a damaged file: metadata bytes that are not text
            raise PolicyFileError(src, "file", f"metadata is not UTF-8 text ({e.reason})") from None
        self.metadata = PolicyMetadata.from_props(props, src)
        self.metadata.check_robot(src, robot)
        self.layout = self.metadata.layout
        inputs, outputs = self.session.get_inputs(), self.session.get_outputs()
        if len(inputs) != 1 or len(outputs) < 1:
            raise PolicyFileError(src, "graph", f"needs one input and an output, has "
                                  f"{len(inputs)} inputs and {len(outputs)} outputs")
        self._input = inputs[0].name
        self._output = outputs[0].name
        width = inputs[0].shape[-1] if inputs[0].shape else None
        if isinstance(width, int) and width != self.layout.size:
            raise PolicyFileError(src, "graph", f"input width {width}, the observation layout "
                                  f"has {self.layout.size}")
        out_width = outputs[0].shape[-1] if outputs[0].shape else None
        if isinstance(out_width, int) and out_width != robot.num_joints:
            raise PolicyFileError(src, "graph", f"output width {out_width}, the robot has "
                                  f"{robot.num_joints} joints")
        self.num_joints = robot.num_joints
        self.action_clip = float(self.metadata.action["clip"])
        # One run up front: a graph that loads but cannot run is refused at load time.
        try:
            self._bind()
            probe = self._run(np.zeros(self.layout.size, dtype=np.float32))
        except Exception as e:
            raise PolicyFileError(src, "graph", f"cannot run on a zero observation ({e})") from None
        if probe.shape != (robot.num_joints,):
            raise PolicyFileError(src, "graph", f"action shape {probe.shape}, expected "
                                  f"({robot.num_joints},)")

    @property
    def kind(self) -> str:
        return self.metadata.kind

    @property
    def mode(self) -> str:
        return self.metadata.mode

    def _bind(self) -> None:
        """Bind the observation buffer to the session once: a tick's run then skips
        onnxruntime's per-call input conversion (about a third of run()'s cost at 50 Hz)."""
        import onnxruntime as ort

        self._obs = np.zeros((1, self.layout.size), dtype=np.float32)
        self._binding = self.session.io_binding()
        self._binding.bind_ortvalue_input(self._input, ort.OrtValue.ortvalue_from_numpy(self._obs))
        self._binding.bind_output(self._output)

    def _run(self, obs: np.ndarray) -> np.ndarray:
        self._obs[0] = obs.reshape(-1)  # into the bound buffer, as float32
        self.session.run_with_iobinding(self._binding)
        return self._binding.copy_outputs_to_cpu()[0].astype(np.float64).reshape(-1)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The action (J,) for observation ``obs`` (D,) or (1, D), clipped like in training.

        Raises NonFiniteObservation for a non-finite observation and NonFiniteAction when the
        network output is not finite.
        """
        obs = np.asarray(obs)
        if obs.size != self.layout.size:
            raise ValueError(f"{self.path}: observation has {obs.size} values, "
                             f"the layout {self.layout.size}")
        if not np.isfinite(obs).all():
            raise NonFiniteObservation(f"{self.path}: non-finite observation")
        a = self._run(obs)
        if not np.isfinite(a).all():
            raise NonFiniteAction(f"{self.path}: non-finite action {a}")
        return np.minimum(np.maximum(a, -self.action_clip), self.action_clip)
