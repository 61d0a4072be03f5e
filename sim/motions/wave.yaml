# Wave: no arms, so the character waves hello with its head, rocking it side to side
# with a little torso sway, then a small nod.
description: a head-rocking hello with a nod at the end
duration: 3.0
keys:
  - t: 0.4
    torso: {yaw: 0.1, roll: 0.03}
    neck: {neck_yaw: 0.2, neck_pitch: -0.15, neck_roll: 0.0}
  - t: 0.75
    neck: {neck_roll: 0.35}
    torso: {roll: -0.03}
  - t: 1.1
    neck: {neck_roll: -0.35}
    torso: {roll: 0.03}
  - t: 1.45
    neck: {neck_roll: 0.35}
    torso: {roll: -0.03}
  - t: 1.8
    neck: {neck_roll: -0.35}
    torso: {roll: 0.03}
  - t: 2.1
    neck: {neck_roll: 0.0, neck_pitch: 0.25}
    torso: {roll: 0.0}
  - t: 2.4
    neck: {neck_pitch: -0.1}
  - t: 3.0
    torso: {yaw: 0.0, roll: 0.0}
    neck: {neck_yaw: 0.0, neck_pitch: 0.0, neck_roll: 0.0}
