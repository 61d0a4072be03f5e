format: puppet-clip/1
name: "no"
description: Head shake, antennas flattening.
duration: 1.8
tracks:
  neck_yaw:
    interp: cubic
    keys: [[0.0, 0.0], [0.3, 0.35], [0.65, -0.35], [1.0, 0.3], [1.35, -0.2], [1.8, 0.0]]
  antennas:
    interp: linear
    keys: [[0.0, 0.0], [0.3, -0.4], [1.4, -0.4], [1.8, 0.0]]
audio:
  - {t: 0.1, sound: "no"}
