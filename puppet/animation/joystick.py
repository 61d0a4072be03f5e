"""The joystick layer: J_perp (standing) and J_peri (walking) of the paper.

Both take the blended configuration and the operator's axis intents (-1..1,
see puppet/input/mapping.py) and work in task space:

* posture control (left stick, L2/R2 while standing) offsets the torso
  (pitch forward, height down, yaw, roll) while the head pose -- height and
  orientation in path coordinates -- is kept, so the neck counter-rotates and
  the gaze stays fixed;
* gaze control (right stick) offsets the head orientation. While standing, the
  part of the gaze offset beyond the neck's knee goes to the torso, so the gaze
  offset is the sum of the torso and the local head offset (the paper's
  yaw-mapping figure; the same for pitch);
* the D-pad offsets head height and head roll.

The neck joints then follow from the head target by ``HeadChain.inverse``.
While walking the torso belongs to the periodic policy (nominal torso here),
the posture axes become forward, lateral and turning velocity scaled by the
velocity gain, and near top speed the antennas duck back and the eyes narrow.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from puppet.animation import quat as Q
from puppet.animation.clip import NECK, POS, QUAT, SHOW_CHANNELS
from puppet.animation.head import Configuration, HeadChain, HeadPose
from puppet.control.commands import StandCommand, WalkCommand
from puppet.robot import ROBOT

_S, _W = StandCommand.RANGES, WalkCommand.RANGES
_NECK = {ROBOT.joints[i].name: ROBOT.joints[i] for i in ROBOT.indices("neck")}


@dataclass(frozen=True)
class JoystickConfig:
    """Full-deflection offsets and the neck knees; defaults from the command ranges and ROBOT.

    Angles in rad, heights in m, velocities in m/s and rad/s.
    """

    torso_pitch: float = _S["torso_pitch"].upper  # left stick up: pitch forward
    torso_drop: float = _S["torso_height"].default - _S["torso_height"].lower  # left stick down
    torso_yaw: float = _S["torso_yaw"].upper
    torso_roll: float = _S["torso_roll"].upper
    gaze_yaw: float = _W["head_yaw"].upper
    gaze_up: float = -_W["head_pitch"].lower  # pitch magnitudes (positive pitch looks down)
    gaze_down: float = _W["head_pitch"].upper
    # Knees: local head offsets at which the torso starts to follow. The neck's range less the
    # room posture control needs to counter-rotate.
    yaw_knee: float = _NECK["neck_yaw"].upper - _S["torso_yaw"].upper
    pitch_knee_down: float = _NECK["neck_pitch"].upper - _S["torso_pitch"].upper
    pitch_knee_up: float = -_NECK["neck_pitch"].lower + _S["torso_pitch"].lower
    head_up: float = _S["head_height"].upper
    head_down: float = -_S["head_height"].lower
    head_roll: float = _S["head_roll"].upper
    # Walking at 100 % gain.
    vx_forward: float = _W["vx"].upper
    vx_backward: float = -_W["vx"].lower
    vy: float = _W["vy"].upper
    yaw_rate: float = _W["yaw_rate"].upper
    gain_low: float = 0.5
    gain_high: float = 1.0
    # Speed modulation of the show functions: starts at this fraction of top speed.
    modulation_start: float = 0.6
    antenna_duck: float = -1.2  # rad, antennas at top speed
    eye_radius_top_speed: float = 0.5  # eye radius factor at top speed


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


class Velocity(NamedTuple):
    """Path-frame velocity command: vx, vy (m/s), yaw rate (rad/s)."""

    vx: float = 0.0
    vy: float = 0.0
    yaw_rate: float = 0.0


class JoystickLayer:
    """J_perp and J_peri; pure functions of (state, intents), no memory."""

    def __init__(self, chain: HeadChain, config: JoystickConfig = JoystickConfig()) -> None:
        self.chain = chain
        self.cfg = config
        self._antennas = (SHOW_CHANNELS.index("left_antenna"), SHOW_CHANNELS.index("right_antenna"))
        self._radii = (SHOW_CHANNELS.index("left_eye_radius"), SHOW_CHANNELS.index("right_eye_radius"))

    @staticmethod
    def configuration(state: list[float]) -> Configuration:
        return Configuration((state[POS], state[POS + 1], state[POS + 2]),
                             Q.normalize((state[QUAT], state[QUAT + 1], state[QUAT + 2], state[QUAT + 3])),
                             tuple(state[NECK:NECK + 4]))

    def _gaze(self, axes: dict[str, float]) -> tuple[float, float]:
        """Total gaze (pitch, yaw) offsets in rad; gaze_pitch + is up (negative pitch)."""
        cfg = self.cfg
        up = axes["gaze_pitch"]
        pitch = -up * (cfg.gaze_up if up > 0 else cfg.gaze_down)
        return pitch, axes["gaze_yaw"] * cfg.gaze_yaw

    def _head_target(self, head: HeadPose, axes: dict[str, float], pitch: float,
                     yaw: float) -> HeadPose:
        cfg = self.cfg
        hh = axes["head_height"]
        roll, p, y = Q.to_zyx(head.quat)
        return HeadPose(head.height + hh * (cfg.head_up if hh > 0 else cfg.head_down),
                        Q.from_zyx(roll + axes["head_roll"] * cfg.head_roll, p + pitch, y + yaw))

    def perp(self, blended: Configuration, axes: dict[str, float]) -> Configuration:
        """J_perp: the standing configuration from the blended one and the intents."""
        cfg = self.cfg
        head = self.chain.forward(blended.torso_pos, blended.torso_quat, blended.neck)
        roll, pitch, yaw = Q.to_zyx(blended.torso_quat)
        px, py, pz = blended.torso_pos
        pp = axes["posture_pitch"]
        if pp >= 0.0:
            pitch += pp * cfg.torso_pitch
        else:
            pz += pp * cfg.torso_drop
        yaw += axes["posture_yaw"] * cfg.torso_yaw
        roll -= axes["posture_roll"] * cfg.torso_roll  # + = lean left = negative roll
        g_pitch, g_yaw = self._gaze(axes)
        yaw += g_yaw - _clip(g_yaw, -cfg.yaw_knee, cfg.yaw_knee)
        pitch += g_pitch - _clip(g_pitch, -cfg.pitch_knee_up, cfg.pitch_knee_down)
        torso_quat = Q.from_zyx(roll, pitch, yaw)
        target = self._head_target(head, axes, g_pitch, g_yaw)
        # A head raised (D-pad up) past the neck's reach lifts the torso, within its height range.
        hh = axes["head_height"]
        lift = (hh if hh > 0.0 else 0.0) * cfg.head_up  # max(0, hh): conditionals beat builtins
        short = target.height - self.chain.reach((px, py, pz), torso_quat)
        short = short if short < lift else lift  # min(lift, short)
        if short > 0.0:
            pz = max(pz, min(pz + short, _S["torso_height"].upper))
        torso_pos = (px, py, pz)
        return Configuration(torso_pos, torso_quat, self.chain.inverse(torso_pos, torso_quat, target))

    def peri(self, blended: Configuration, axes: dict[str, float]) -> tuple[Configuration, HeadPose]:
        """J_peri: the configuration about the nominal torso (the walk cycle's) and the head
        target. The walk cycle owns the torso, so the head commands come from the target,
        an offset on the cycle's own head motion, rather than from this configuration."""
        torso_pos, torso_quat = self.chain.nominal_torso_pos, Q.IDENTITY
        head = self.chain.forward(torso_pos, torso_quat, blended.neck)
        g_pitch, g_yaw = self._gaze(axes)
        target = self._head_target(head, axes, g_pitch, g_yaw)
        neck = self.chain.inverse(torso_pos, torso_quat, target)
        return Configuration(torso_pos, torso_quat, neck), target

    def velocity(self, axes: dict[str, float], gain: float) -> Velocity:
        """J_peri's path velocity from the posture axes at velocity ``gain`` (0.5 or 1)."""
        cfg = self.cfg
        pp = axes["posture_pitch"]
        return Velocity(pp * (cfg.vx_forward if pp > 0 else cfg.vx_backward) * gain,
                        axes["posture_roll"] * cfg.vy * gain,
                        axes["posture_yaw"] * cfg.yaw_rate * gain)

    def speed_modulation(self, v: Velocity) -> float:
        """0 below ``modulation_start`` of top speed, rising to 1 at top speed."""
        cfg = self.cfg
        sx, sy = abs(v.vx) / cfg.vx_forward, abs(v.vy) / cfg.vy
        s = sy if sy > sx else sx  # max(sx, sy)
        return _clip((s - cfg.modulation_start) / (1.0 - cfg.modulation_start), 0.0, 1.0)

    def modulate(self, show: list[float], m: float) -> None:
        """Duck the antennas and narrow the eyes by modulation ``m`` (0..1), in place."""
        if m <= 0.0:
            return
        cfg = self.cfg
        for i in self._antennas:
            show[i] += m * (cfg.antenna_duck - show[i])
        f = 1.0 - m * (1.0 - cfg.eye_radius_top_speed)
        for i in self._radii:
            show[i] *= f
