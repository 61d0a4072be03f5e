format: puppet-clip/1
name: curious
description: Head stretched forward and tilted, antennas perked, green eyes widening.
duration: 2.6
tracks:
  neck_forward:
    interp: cubic
    keys: [[0.0, 0.0], [0.6, 0.3], [2.0, 0.3], [2.6, 0.0]]
  neck_pitch:
    interp: cubic
    keys: [[0.0, 0.0], [0.6, -0.35], [2.0, -0.35], [2.6, 0.0]]
  neck_roll:
    interp: cubic
    keys: [[0.0, 0.0], [0.8, 0.3], [1.8, 0.3], [2.6, 0.0]]
  antennas:
    interp: cubic
    keys: [[0.0, 0.0], [0.5, 0.6], [2.1, 0.6], [2.6, 0.0]]
  eyes_rgb:
    interp: linear
    keys: [[0.0, [0.3, 0.8, 1.0]], [0.3, [0.3, 1.0, 0.5]], [2.3, [0.3, 1.0, 0.5]], [2.6, [0.3, 0.8, 1.0]]]
audio:
  - {t: 0.3, sound: curious}
