format: puppet-clip/1
name: background
description: Idle life. Intermittent blinks (one single, one double), slow antenna sway, a faint head bob.
duration: 6.0
loop: true
tracks:
  eye_radius:
    interp: linear
    keys: [[0.0, 1.0], [1.20, 1.0], [1.27, 0.05], [1.36, 1.0], [4.30, 1.0], [4.37, 0.05],
           [4.45, 1.0], [4.58, 1.0], [4.65, 0.05], [4.73, 1.0]]
  left_antenna:
    interp: cubic
    keys: [[0.0, 0.0], [1.5, 0.15], [3.0, -0.05], [4.5, 0.12]]
  right_antenna:
    interp: cubic
    keys: [[0.0, 0.05], [1.5, -0.08], [3.0, 0.14], [4.5, -0.02]]
  neck_pitch:
    interp: cubic
    keys: [[0.0, 0.0], [3.0, 0.03]]
