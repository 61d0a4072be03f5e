# Tantrum: hunched and grumpy, stomps left then right (weight shifted onto the other
# foot first), then shakes the head "no" and straightens up.
description: hunch, stomp left, stomp right, shake the head, straighten
duration: 3.6
keys:
  - t: 0.4
    torso: {pitch: 0.15, z: -0.02}
    neck: {neck_pitch: 0.15}
  - t: 0.7
    torso: {y: -0.045, roll: 0.06}
    left_foot: {z: 0.0}
  - t: 0.9
    left_foot: {z: 0.04}
  - t: 1.02
    left_foot: {z: 0.0}
  - t: 1.15
    torso: {y: -0.045, roll: 0.06}
  - t: 1.45
    torso: {y: 0.045, roll: -0.06}
    right_foot: {z: 0.0}
  - t: 1.65
    right_foot: {z: 0.04}
  - t: 1.77
    right_foot: {z: 0.0}
  - t: 1.9
    torso: {y: 0.045, roll: -0.06}
  - t: 2.1
    torso: {y: 0.0, roll: 0.0}
    neck: {neck_yaw: 0.45}
  - t: 2.3
    neck: {neck_yaw: -0.45}
  - t: 2.5
    neck: {neck_yaw: 0.45}
  - t: 2.7
    neck: {neck_yaw: -0.45}
  - t: 2.9
    torso: {pitch: 0.15, z: -0.02}
    neck: {neck_yaw: 0.0, neck_pitch: 0.15}
  - t: 3.6
    torso: {pitch: 0.0, z: 0.0, y: 0.0, roll: 0.0}
    neck: {neck_yaw: 0.0, neck_pitch: 0.0}
    left_foot: {z: 0.0}
    right_foot: {z: 0.0}
