# Stomp: weight onto the left foot, the right foot rises high and slams down in place,
# the head nods with the impact, back to standing.
description: one emphatic right-foot stomp with a head nod
duration: 2.4
keys:
  - t: 0.6
    torso: {y: 0.045, roll: -0.06, z: -0.01}
    right_foot: {z: 0.0}
  - t: 1.0
    right_foot: {z: 0.06}
    neck: {neck_pitch: -0.15}
  - t: 1.12
    right_foot: {z: 0.0}
    neck: {neck_pitch: 0.0}
  - t: 1.25
    torso: {y: 0.045, roll: -0.06, z: -0.02}
    neck: {neck_pitch: 0.35}
  - t: 1.8
    torso: {y: 0.0, roll: 0.0, z: 0.0}
    neck: {neck_pitch: 0.0}
  - t: 2.4
    torso: {y: 0.0, roll: 0.0, z: 0.0}
    right_foot: {z: 0.0}
    neck: {neck_pitch: 0.0}
