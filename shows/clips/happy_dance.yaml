format: puppet-clip/1
name: happy_dance
description: Show functions for the happy-dance episodic motion (the policy moves the body).
duration: 4.0
tracks:
  eyes_rgb:
    interp: linear
    keys: [[0.0, [0.3, 0.8, 1.0]], [0.2, [1.0, 0.85, 0.2]], [3.7, [1.0, 0.85, 0.2]], [4.0, [0.3, 0.8, 1.0]]]
  left_antenna:
    interp: cubic
    keys: [[0.0, 0.0], [0.5, 0.9], [1.0, 0.2], [1.5, 0.9], [2.0, 0.2], [2.5, 0.9], [3.0, 0.2], [4.0, 0.0]]
  right_antenna:
    interp: cubic
    keys: [[0.0, 0.0], [0.5, 0.2], [1.0, 0.9], [1.5, 0.2], [2.0, 0.9], [2.5, 0.2], [3.0, 0.9], [4.0, 0.0]]
  lamp:
    interp: step
    keys: [[0.0, 0.0], [1.0, 0.5], [1.25, 0.0], [2.0, 0.5], [2.25, 0.0], [3.0, 0.5], [3.25, 0.0]]
audio:
  - {t: 0.0, sound: happy}
