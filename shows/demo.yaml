# The demo show: standing posture and gaze, triggered clips, walking with turns,
# two episodic motions and motion stop. Format: docs/shows.md.
format: puppet-show/1
name: demo
description: A 45 s tour of the puppeteering interface on the Steam Deck map.
mapping: steamdeck
cues:
  - {at: 0.0, press: A, note: "stand (A)"}
  - {wait: 1.0}

  # Standing: body posture on the left stick (the head keeps its gaze) ...
  - axis: left_stick_y
    interp: cubic
    keys: [[0.0, 0.0], [1.0, 0.8], [2.0, 0.8], [3.0, -0.6], [4.0, -0.6], [5.0, 0.0]]
    note: posture pitch (left stick up/down)
  - axis: left_stick_x
    at: 6.0
    interp: cubic
    keys: [[0.0, 0.0], [1.0, 0.9], [2.0, -0.9], [3.0, 0.0]]
    note: posture yaw (left stick left/right)
  # ... and the gaze on the right stick, with the torso following past the neck's reach.
  - axis: right_stick_x
    interp: cubic
    keys: [[0.0, 0.0], [1.0, 0.8], [2.0, 0.8], [3.0, -1.0], [4.0, -1.0], [5.0, 0.0]]
    note: gaze yaw (right stick)
  - axis: right_stick_y
    at: 12.0
    interp: cubic
    keys: [[0.0, 0.0], [0.8, -0.7], [1.6, 0.5], [2.4, 0.0]]
    note: gaze pitch (right stick)

  # Triggered clips: back buttons (short and long press), L3, and a clip cue.
  - {press: R4, note: "yes (R4 short)"}
  - {wait: 2.0}
  - {long_press: R4, note: "no (R4 long)"}
  - {wait: 2.0}
  - {press: L1, note: "head lamp on (L1)"}
  - {clip: curious, note: "clip cue"}
  - {wait: 2.5}
  - {press: L1, note: "head lamp off (L1)"}

  # Walking with turns: R1 starts walking, the left stick steers, R1 stops.
  - {press: R1, note: "start walking (R1)"}
  - axis: left_stick_y
    after: 0.5
    interp: linear
    keys: [[0.0, 0.0], [1.0, 0.7], [5.0, 0.7], [6.0, 0.0]]
    note: forward
  - axis: left_stick_x
    at: 28.0
    interp: linear
    keys: [[0.0, 0.0], [0.5, -0.8], [2.0, -0.8], [2.5, 0.0]]
    note: turn right while walking
  - {at: 30.5, press: R1, note: "stop walking (R1)"}
  - {wait: 1.5}
  # A walk cue: velocity and turn rate for a duration, then back to standing.
  - {walk: {vx: 0.25, yaw_rate: 0.6}, for: 3.0, note: "walk cue: curve to the left"}
  - {wait: 1.5}

  # Two episodic motions: a trackpad quadrant, then an episodic cue.
  - {press: pad0_lower_left, note: "jump (left trackpad, lower left)"}
  - {wait: 3.0}
  - {episodic: happy_dance, note: "happy dance (episodic cue)"}
  - {wait: 0.5}
  - {audio: happy}
  - {wait: 1.0}

  # Motion stop (menu button).
  - {press: menu, note: "motion stop (menu)"}
  - {wait: 2.0}
