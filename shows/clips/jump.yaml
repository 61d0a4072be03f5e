format: puppet-clip/1
name: jump
description: Show functions for the jump episodic motion; antennas fold back on the take-off.
duration: 2.5
tracks:
  antennas:
    interp: cubic
    keys: [[0.0, 0.0], [0.6, 0.3], [0.9, -1.2], [1.4, 0.8], [2.0, 0.2], [2.5, 0.0]]
  eye_radius:
    interp: linear
    keys: [[0.0, 1.0], [0.6, 0.6], [0.9, 1.0], [2.5, 1.0]]
  lamp:
    interp: linear
    keys: [[0.0, 0.0], [0.85, 0.0], [0.9, 1.0], [1.3, 0.0]]
audio:
  - {t: 0.55, sound: alert}
  - {t: 1.35, sound: beep_short}
