# Excited: the head perks up, then the torso shakes rapidly (about 5 Hz roll and yaw),
# then settles. The paper boosts angular-velocity tracking during the shake.
description: perk up, rapid torso shake, settle
duration: 2.6
keys:
  - t: 0.4
    torso: {z: 0.01, roll: 0.0, yaw: 0.0}
    neck: {neck_pitch: -0.3, neck_forward: -0.05}
  - t: 0.6
    torso: {roll: 0.06, yaw: 0.06}
  - t: 0.7
    torso: {roll: -0.06, yaw: -0.06}
  - t: 0.8
    torso: {roll: 0.06, yaw: 0.06}
  - t: 0.9
    torso: {roll: -0.06, yaw: -0.06}
  - t: 1.0
    torso: {roll: 0.06, yaw: 0.06}
  - t: 1.1
    torso: {roll: -0.06, yaw: -0.06}
  - t: 1.2
    torso: {roll: 0.06, yaw: 0.06}
  - t: 1.3
    torso: {roll: -0.06, yaw: -0.06}
  - t: 1.4
    torso: {roll: 0.06, yaw: 0.06}
  - t: 1.5
    torso: {roll: -0.06, yaw: -0.06}
  - t: 1.6
    torso: {z: 0.01, roll: 0.0, yaw: 0.0}
    neck: {neck_pitch: -0.3, neck_forward: -0.05}
  - t: 2.2
    torso: {z: 0.0}
    neck: {neck_pitch: 0.0, neck_forward: 0.0}
  - t: 2.6
    torso: {z: 0.0, roll: 0.0, yaw: 0.0}
    neck: {neck_pitch: 0.0, neck_forward: 0.0}
reward_boosts:
  - {phi_start: 0.21, phi_end: 0.62, terms: [angvel_xy, angvel_z],
     extra_weight: 1.5}
