format: puppet-clip/1
name: stomp
description: Show functions for the stomp episodic motion; eyes flash on each stomp.
duration: 3.0
tracks:
  eye_radius:
    interp: linear
    keys: [[0.0, 1.0], [0.7, 1.0], [0.75, 0.5], [0.9, 1.0], [1.7, 1.0], [1.75, 0.5], [1.9, 1.0], [3.0, 1.0]]
  antennas:
    interp: linear
    keys: [[0.0, 0.0], [0.7, 0.2], [0.75, -0.5], [0.9, 0.2], [1.7, 0.2], [1.75, -0.5], [1.9, 0.2], [3.0, 0.0]]
audio:
  - {t: 0.75, sound: angry}
  - {t: 1.75, sound: angry}
