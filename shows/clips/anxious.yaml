format: puppet-clip/1
name: anxious
description: Violet eyes, trembling retracted antennas, crouched torso, quick glances left and right.
duration: 2.4
tracks:
  eyes_rgb:
    interp: linear
    keys: [[0.0, [0.3, 0.8, 1.0]], [0.2, [0.6, 0.4, 1.0]], [2.1, [0.6, 0.4, 1.0]], [2.4, [0.3, 0.8, 1.0]]]
  antennas:
    interp: linear
    keys: [[0.0, 0.0], [0.3, -0.8], [0.4, -0.7], [0.5, -0.8], [0.6, -0.7], [0.7, -0.8], [0.8, -0.7],
           [2.0, -0.8], [2.4, 0.0]]
  neck_yaw:
    interp: cubic
    keys: [[0.0, 0.0], [0.5, 0.4], [0.8, 0.4], [1.2, -0.4], [1.6, -0.4], [2.4, 0.0]]
  torso_position:
    interp: cubic
    keys: [[0.0, [0, 0, 0.34]], [0.5, [0, 0, 0.31]], [2.0, [0, 0, 0.31]], [2.4, [0, 0, 0.34]]]
audio:
  - {t: 0.1, sound: anxious}
