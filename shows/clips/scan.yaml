format: puppet-clip/1
name: scan
description: A slow look around; the torso follows the head, lamp and narrowed eyes while scanning.
duration: 4.0
tracks:
  neck_yaw:
    interp: cubic
    keys: [[0.0, 0.0], [1.0, 0.8], [2.0, 0.8], [3.2, -0.8], [4.0, 0.0]]
  neck_pitch:
    interp: cubic
    keys: [[0.0, 0.0], [1.0, -0.1], [3.2, -0.1], [4.0, 0.0]]
  torso_orientation:
    interp: slerp
    keys: [[0.0, [0, 0, 0]], [1.0, [0, 0, 0.2]], [2.0, [0, 0, 0.2]], [3.2, [0, 0, -0.2]], [4.0, [0, 0, 0]]]
  eye_radius:
    interp: linear
    keys: [[0.0, 1.0], [0.4, 0.75], [3.6, 0.75], [4.0, 1.0]]
  lamp:
    interp: linear
    keys: [[0.0, 0.0], [0.5, 0.6], [3.5, 0.6], [4.0, 0.0]]
audio:
  - {t: 1.0, sound: scan}
  - {t: 3.2, sound: scan}
