# Jump: crouch, push off, a real flight phase (both feet off the ground, torso height in
# free fall between take-off and landing), absorb the landing, stand up.
# Take-off at 0.95 s with the legs nearly straight, landing at 1.13 s: 0.18 s of flight,
# about 0.88 m/s take-off speed and 4 cm of rise; the feet tuck 3 cm at the apex.
description: crouch, jump with a flight phase, absorb, stand
duration: 2.4
flight: [0.95, 1.13]
keys:
  - t: 0.7
    torso: {z: -0.06, pitch: 0.12}
    neck: {neck_pitch: 0.1}
  - t: 0.95
    torso: {z: 0.03, pitch: 0.0}
    neck: {neck_pitch: -0.25}
    left_foot: {z: 0.0}
    right_foot: {z: 0.0}
  - t: 1.04
    left_foot: {z: 0.03}
    right_foot: {z: 0.03}
  - t: 1.13
    torso: {z: 0.03, pitch: 0.0}
    left_foot: {z: 0.0}
    right_foot: {z: 0.0}
  - t: 1.35
    torso: {z: -0.05, pitch: 0.1}
    neck: {neck_pitch: 0.1}
  - t: 1.9
    torso: {z: 0.0, pitch: 0.0}
    neck: {neck_pitch: 0.0}
  - t: 2.4
    torso: {z: 0.0, pitch: 0.0}
    neck: {neck_pitch: 0.0}
    left_foot: {z: 0.0}
    right_foot: {z: 0.0}
reward_boosts:
  - {phi_start: 0.37, phi_end: 0.50, terms: [torso_height, torso_orientation], extra_weight: 2.0}
  - {phi_start: 0.39, phi_end: 0.48, terms: [contact], extra_weight: 3.0}
