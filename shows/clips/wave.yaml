format: puppet-clip/1
name: wave
description: Show functions for the wave episodic motion; the antennas wave along.
duration: 3.0
tracks:
  left_antenna:
    interp: cubic
    keys: [[0.0, 0.0], [0.4, 0.9], [0.8, 0.3], [1.2, 0.9], [1.6, 0.3], [2.0, 0.9], [3.0, 0.0]]
  eyes_rgb:
    interp: linear
    keys: [[0.0, [0.3, 0.8, 1.0]], [0.3, [0.5, 1.0, 0.8]], [2.7, [0.5, 1.0, 0.8]], [3.0, [0.3, 0.8, 1.0]]]
audio:
  - {t: 0.2, sound: chirp}
