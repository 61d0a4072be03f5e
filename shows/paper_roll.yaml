# An approximation of the paper's first puppeteering scene: the robot discovers a paper
# roll and kicks it under the bench. Curiosity through the head lamp, triggered head
# animations and gaze; a run-up, a kick (the stomp motion stands in for it), then
# celebration with two episodic motions. Format: docs/shows.md.
format: puppet-show/1
name: paper_roll
description: Discovering and kicking a paper roll (paper, puppeteering figure, top).
mapping: steamdeck
cues:
  - {at: 0.0, press: A, note: stand}
  - {wait: 1.0}

  # Something catches its eye: the scan animation, then the gaze drifts to the right.
  - {press: L3, note: "scan (L3)"}
  - {wait: 3.0}
  - axis: right_stick_x
    interp: cubic
    keys: [[0.0, 0.0], [0.8, 0.7], [2.5, 0.7]]
    note: gaze to the right, towards the roll
  - axis: right_stick_y
    at: 5.0
    interp: cubic
    keys: [[0.0, 0.0], [1.0, -0.6], [4.0, -0.6]]
    note: and down at it
  - {at: 5.5, press: L1, note: "head lamp on: a closer look (L1)"}
  - {at: 6.0, hold: dpad_down, for: 1.2, note: "head lowered (d-pad down)"}
  - {at: 7.5, long_press: L5, note: "curious (L5 long)"}
  - {wait: 2.0}
  - {press: L1, note: "lamp off"}
  - {axis: right_stick_x, keys: [[0.0, 0.7], [0.6, 0.0]], interp: linear}
  - {at: 10.6, axis: right_stick_y, keys: [[0.0, -0.6], [0.6, -0.2], [3.0, -0.2], [3.5, 0.0]], interp: linear}

  # The approach: a few careful steps, turning towards the roll.
  - {after: 0.2, walk: {vx: 0.15, yaw_rate: -0.4}, for: 2.5, note: "careful steps towards it"}
  - {wait: 1.5}
  - {press: R4, note: "yes (R4): it decides"}
  - {wait: 2.0}

  # Run-up and kick.
  - {walk: {vx: 0.6}, for: 2.0, note: "run-up at full speed (antennas duck back)"}
  - {wait: 1.0}
  - {episodic: stomp, note: "the kick"}
  - {wait: 0.6}

  # Celebration.
  - {audio: happy}
  - {press: pad0_upper_right, note: "excited (left trackpad, upper right)"}
  - {wait: 3.6}
  - {episodic: happy_dance, note: "happy dance"}
  - {wait: 1.0}
