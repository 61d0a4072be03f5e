# Happy dance: bouncy side-to-side grooving with the head bopping against the body.
# Offsets from the nominal standing pose in the start path frame (m, rad); see
# sim/reference/episodic.py for the channels. Feet stay planted.
description: bouncy side-to-side groove, head bopping against the torso
duration: 3.2
keys:
  - t: 0.35
    torso: {z: -0.02, roll: 0.07, y: 0.008}
    neck: {neck_roll: -0.25, neck_pitch: -0.15, neck_yaw: 0.15}
  - t: 0.7
    torso: {z: 0.0, roll: 0.0, y: 0.0}
    neck: {neck_roll: 0.0, neck_pitch: -0.2, neck_yaw: 0.0}
  - t: 1.05
    torso: {z: -0.02, roll: -0.07, y: -0.008}
    neck: {neck_roll: 0.25, neck_pitch: -0.15, neck_yaw: -0.15}
  - t: 1.4
    torso: {z: 0.0, roll: 0.0, y: 0.0}
    neck: {neck_roll: 0.0, neck_pitch: -0.2, neck_yaw: 0.0}
  - t: 1.75
    torso: {z: -0.025, roll: 0.08, y: 0.01, yaw: 0.15}
    neck: {neck_roll: -0.3, neck_pitch: -0.1, neck_yaw: 0.25}
  - t: 2.1
    torso: {z: 0.0, roll: 0.0, y: 0.0, yaw: 0.0}
    neck: {neck_roll: 0.0, neck_pitch: -0.2, neck_yaw: 0.0}
  - t: 2.45
    torso: {z: -0.025, roll: -0.08, y: -0.01, yaw: -0.15}
    neck: {neck_roll: 0.3, neck_pitch: -0.1, neck_yaw: -0.25}
  - t: 2.8
    torso: {z: 0.0, roll: 0.0, y: 0.0, yaw: 0.0}
    neck: {neck_roll: 0.0, neck_pitch: -0.1, neck_yaw: 0.0}
  - t: 3.2
    torso: {z: 0.0, roll: 0.0, y: 0.0, yaw: 0.0}
    neck: {neck_roll: 0.0, neck_pitch: 0.0, neck_yaw: 0.0}
