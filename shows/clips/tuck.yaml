format: puppet-clip/1
name: tuck
description: Neck fully tucked in, eyes off, antennas retracted, torso lowered; held until released (B again or X).
duration: 0.8
sustain: true
tracks:
  neck_forward:
    interp: cubic
    keys: [[0.0, 0.0], [0.8, -0.6]]
  neck_pitch:
    interp: cubic
    keys: [[0.0, 0.0], [0.8, 0.6]]
  antennas:
    interp: linear
    keys: [[0.0, 0.0], [0.6, -1.5]]
  eye_radius:
    interp: linear
    keys: [[0.0, 1.0], [0.5, 0.0]]
  eyes_rgb:
    interp: step
    keys: [[0.0, [0.3, 0.8, 1.0]], [0.5, [0.0, 0.0, 0.0]]]
  torso_position:
    interp: cubic
    keys: [[0.0, [0, 0, 0.34]], [0.8, [0, 0, 0.27]]]
audio:
  - {t: 0.0, sound: beep_short}
