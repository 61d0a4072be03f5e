# An approximation of the paper's second puppeteering scene: the robot is shy at first,
# then approaches a person, extends its head, is rewarded with a head scratch, and thanks them
# with a wave and a bow.
# Format: docs/shows.md.
format: puppet-show/1
name: shy_robot
description: The shy robot approaching for a head scratch (paper, puppeteering figure, bottom).
mapping: steamdeck
cues:
  - {at: 0.0, press: A, note: stand}
  - {wait: 1.0}

  # Shy: leaning back, looking away, small eyes, anxious.
  - {show: {left_eye_radius: 0.55, right_eye_radius: 0.55, left_antenna: -0.8, right_antenna: -0.8}, for: 7.0, note: "small eyes, antennas folded back"}
  - {at: 1.0, axis: left_stick_y, interp: cubic, keys: [[0.0, 0.0], [1.0, -0.7], [6.0, -0.7], [7.0, 0.0]], note: "leaning back"}
  - {at: 1.0, axis: right_stick_x, interp: cubic, keys: [[0.0, 0.0], [1.0, 0.8], [2.5, 0.8], [2.8, -0.3], [3.2, -0.3], [3.5, 0.8], [5.0, 0.8], [6.0, 0.0]], note: "looks away, a quick peek at the person, away again"}
  - {at: 1.5, press: L5, note: "anxious (L5)"}
  - {at: 5.0, long_press: R4, note: "no (R4 long)"}

  # It warms up: looks at the person and approaches.
  - {at: 8.5, press: L4, note: "happy (L4)"}
  - {at: 9.5, walk: {vx: 0.15}, for: 3.0, note: "approaches slowly"}
  - {wait: 1.5}

  # Extends its head for the scratch: torso forward, head up and forward, gaze up.
  - {axis: left_stick_y, interp: cubic, keys: [[0.0, 0.0], [1.0, 0.6], [7.0, 0.6], [8.0, 0.0]], note: "leans in"}
  - {at: 14.0, hold: dpad_up, for: 0.8, note: "head up (d-pad up)"}
  - {at: 14.0, axis: right_stick_y, interp: cubic, keys: [[0.0, 0.0], [1.0, 0.5], [6.0, 0.5], [7.0, 0.0]], note: "gaze up at the person"}

  # The head scratch: head rolls side to side, happy eyes and antennas.
  - {at: 15.5, show: {left_eye_r: 1.0, left_eye_g: 0.7, left_eye_b: 0.2, right_eye_r: 1.0, right_eye_g: 0.7, right_eye_b: 0.2, left_antenna: 0.6, right_antenna: 0.6}, for: 5.0, note: "warm eyes, antennas up"}
  - repeat: 3
    cues:
      - {hold: dpad_right, for: 0.6}
      - {hold: dpad_left, for: 0.6}
    note: head scratch (d-pad left/right)
  - {at: 16.0, audio: happy}
  - {at: 20.0, press: R4, note: "yes (R4)"}
  - {wait: 2.0}
  - {episodic: wave, note: "a thank-you wave"}
  - {wait: 0.5}
  - {episodic: bow, note: "and a bow"}
  - {wait: 0.5}
