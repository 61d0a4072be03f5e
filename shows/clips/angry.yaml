format: puppet-clip/1
name: angry
description: Red narrowed eyes, antennas pinned back, head lowered in a glare, torso leaning in.
duration: 2.2
tracks:
  eyes_rgb:
    interp: linear
    keys: [[0.0, [0.3, 0.8, 1.0]], [0.15, [1.0, 0.1, 0.05]], [1.9, [1.0, 0.1, 0.05]], [2.2, [0.3, 0.8, 1.0]]]
  eye_radius:
    interp: linear
    keys: [[0.0, 1.0], [0.2, 0.55], [1.9, 0.55], [2.2, 1.0]]
  antennas:
    interp: linear
    keys: [[0.0, 0.0], [0.25, -1.0], [1.9, -1.0], [2.2, 0.0]]
  neck_pitch:
    interp: cubic
    keys: [[0.0, 0.0], [0.4, 0.2], [1.8, 0.2], [2.2, 0.0]]
  torso_orientation:
    interp: slerp
    keys: [[0.0, [0, 0, 0]], [0.4, [0, 0.1, 0]], [1.8, [0, 0.1, 0]], [2.2, [0, 0, 0]]]
audio:
  - {t: 0.2, sound: angry}
