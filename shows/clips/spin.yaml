format: puppet-clip/1
name: spin
description: Show functions for the spin episodic motion; antennas swept back by the turn.
duration: 4.0
tracks:
  antennas:
    interp: cubic
    keys: [[0.0, 0.0], [0.8, -0.9], [3.2, -0.9], [4.0, 0.0]]
  eye_radius:
    interp: linear
    keys: [[0.0, 1.0], [0.8, 0.7], [3.2, 0.7], [4.0, 1.0]]
  lamp:
    interp: linear
    keys: [[0.0, 0.0], [1.0, 0.8], [3.0, 0.8], [4.0, 0.0]]
audio:
  - {t: 0.3, sound: chirp}
