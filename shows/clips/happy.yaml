format: puppet-clip/1
name: happy
description: Warm yellow eyes, antennas up and bouncing, head sway, a small bounce of the torso.
duration: 2.0
tracks:
  eyes_rgb:
    interp: linear
    keys: [[0.0, [0.3, 0.8, 1.0]], [0.2, [1.0, 0.8, 0.2]], [1.7, [1.0, 0.8, 0.2]], [2.0, [0.3, 0.8, 1.0]]]
  antennas:
    interp: cubic
    keys: [[0.0, 0.0], [0.3, 0.8], [0.6, 0.5], [0.9, 0.8], [1.2, 0.5], [1.5, 0.8], [2.0, 0.0]]
  neck_roll:
    interp: cubic
    keys: [[0.0, 0.0], [0.5, 0.2], [1.0, -0.2], [1.5, 0.15], [2.0, 0.0]]
  torso_position:
    interp: cubic
    keys: [[0.0, [0, 0, 0.34]], [0.5, [0, 0, 0.325]], [1.0, [0, 0, 0.345]], [1.5, [0, 0, 0.325]],
           [2.0, [0, 0, 0.34]]]
audio:
  - {t: 0.15, sound: happy}
