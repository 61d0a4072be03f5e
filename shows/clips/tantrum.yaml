format: puppet-clip/1
name: tantrum
description: Show functions for the tantrum episodic motion.
duration: 4.0
tracks:
  eyes_rgb:
    interp: step
    keys: [[0.0, [0.3, 0.8, 1.0]], [0.1, [1.0, 0.1, 0.05]], [0.6, [1.0, 0.4, 0.0]], [1.1, [1.0, 0.1, 0.05]],
           [1.6, [1.0, 0.4, 0.0]], [2.1, [1.0, 0.1, 0.05]], [3.8, [0.3, 0.8, 1.0]]]
  eye_radius:
    interp: linear
    keys: [[0.0, 1.0], [0.2, 0.5], [3.6, 0.5], [4.0, 1.0]]
  antennas:
    interp: linear
    keys: [[0.0, 0.0], [0.2, -1.2], [0.4, -0.6], [0.6, -1.2], [0.8, -0.6], [1.0, -1.2], [3.6, -1.2], [4.0, 0.0]]
audio:
  - {t: 0.1, sound: angry}
