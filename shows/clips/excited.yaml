format: puppet-clip/1
name: excited
description: Show functions for the excited episodic motion.
duration: 3.0
tracks:
  eyes_rgb:
    interp: linear
    keys: [[0.0, [0.3, 0.8, 1.0]], [0.15, [1.0, 0.6, 0.9]], [2.7, [1.0, 0.6, 0.9]], [3.0, [0.3, 0.8, 1.0]]]
  eye_radius:
    interp: cubic
    keys: [[0.0, 1.0], [0.4, 0.8], [0.8, 1.0], [1.2, 0.8], [1.6, 1.0], [3.0, 1.0]]
  antennas:
    interp: linear
    keys: [[0.0, 0.0], [0.2, 0.9], [0.35, 0.6], [0.5, 0.9], [0.65, 0.6], [0.8, 0.9], [2.6, 0.9], [3.0, 0.0]]
audio:
  - {t: 0.1, sound: happy}
