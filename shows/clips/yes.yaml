format: puppet-clip/1
name: "yes"
description: Two nods with bright, widened eyes.
duration: 1.6
tracks:
  neck_pitch:
    interp: cubic
    keys: [[0.0, 0.0], [0.35, 0.28], [0.65, -0.04], [0.95, 0.24], [1.25, 0.0], [1.6, 0.0]]
  eye_radius:
    interp: linear
    keys: [[0.0, 1.0], [0.3, 1.0], [0.4, 0.85], [1.3, 0.85], [1.6, 1.0]]
  antennas:
    interp: cubic
    keys: [[0.0, 0.0], [0.35, 0.3], [0.95, 0.3], [1.6, 0.0]]
audio:
  - {t: 0.1, sound: "yes"}
