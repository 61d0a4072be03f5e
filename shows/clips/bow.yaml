format: puppet-clip/1
name: bow
description: Show functions for the bow episodic motion; eyes close during the bow, antennas fold forward.
duration: 3.0
tracks:
  eye_radius:
    interp: cubic
    keys: [[0.0, 1.0], [0.8, 0.1], [2.0, 0.1], [2.8, 1.0], [3.0, 1.0]]
  antennas:
    interp: cubic
    keys: [[0.0, 0.0], [0.8, 0.9], [2.0, 0.9], [3.0, 0.0]]
audio:
  - {t: 2.4, sound: chirp}
