# Spin: a half turn on the spot in four steps (left, right, left, right), shifting the
# weight over the standing foot before each step. Ends facing backwards: the end path
# frame is the start frame turned by pi. Foot yaws turn the nominal stance about the
# start frame's origin, so the feet move on an arc.
description: half turn on the spot in four steps
duration: 4.3
keys:
  - t: 0.5
    torso: {yaw: 0.0, y: -0.04, roll: 0.05}
    left_foot: {z: 0.0, yaw: 0.0}
    right_foot: {z: 0.0, yaw: 0.0}
  - t: 0.75
    left_foot: {z: 0.03, yaw: 0.5236}
  - t: 1.0
    torso: {yaw: 0.5236, y: -0.04, roll: 0.05}
    left_foot: {z: 0.0, yaw: 1.0472}
  - t: 1.3
    torso: {yaw: 0.5236, y: 0.04, roll: -0.05}
    right_foot: {z: 0.0, yaw: 0.0}
  - t: 1.55
    right_foot: {z: 0.03, yaw: 1.0472}
  - t: 1.8
    torso: {yaw: 1.5708, y: 0.04, roll: -0.05}
    right_foot: {z: 0.0, yaw: 2.0944}
  - t: 2.1
    torso: {yaw: 1.5708, y: -0.04, roll: 0.05}
    left_foot: {z: 0.0, yaw: 1.0472}
  - t: 2.35
    left_foot: {z: 0.03, yaw: 2.0944}
  - t: 2.6
    torso: {yaw: 2.618, y: -0.04, roll: 0.05}
    left_foot: {z: 0.0, yaw: 3.14159265}
  - t: 2.9
    torso: {yaw: 2.618, y: 0.04, roll: -0.05}
    right_foot: {z: 0.0, yaw: 2.0944}
  - t: 3.15
    right_foot: {z: 0.03, yaw: 2.618}
  - t: 3.4
    torso: {yaw: 3.14159265, y: 0.04, roll: -0.05}
    right_foot: {z: 0.0, yaw: 3.14159265}
  - t: 3.8
    torso: {y: 0.0, roll: 0.0}
  - t: 4.3
    torso: {yaw: 3.14159265, y: 0.0, roll: 0.0}
    left_foot: {z: 0.0, yaw: 3.14159265}
    right_foot: {z: 0.0, yaw: 3.14159265}
