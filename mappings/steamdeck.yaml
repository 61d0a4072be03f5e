# Steam Deck button map: the paper's puppeteering button-mapping table, row by row.
# Format: docs/mappings.md. SDL names the back buttons paddle1..4 (R4, L4, R5, L5).
format: puppet-mapping/1
name: steamdeck
device: gamepad
description: The paper's Steam Deck layout (Puppeteering Interface appendix).
long_press_s: 0.5
labels:
  menu: start
  view: back
  A: a
  B: b
  X: x
  Y: y
  L1: leftshoulder
  R1: rightshoulder
  L2: lefttrigger
  R2: righttrigger
  L3: leftstick
  R3: rightstick
  R4: paddle1
  L4: paddle2
  R5: paddle3
  L5: paddle4
  dpad_up: dpup
  dpad_down: dpdown
  dpad_left: dpleft
  dpad_right: dpright
  left_stick_x: leftx
  left_stick_y: lefty
  right_stick_x: rightx
  right_stick_y: righty
bindings:
  # Menu: motion stop. View: homing (the onboard side allows it only at startup or in motion stop).
  - {input: menu, when: press, action: motion_stop}
  - {input: view, when: press, action: homing}
  # L3: scan animation. R3: audio level toggle.
  - {input: L3, when: press, action: "clip:scan"}
  - {input: R3, when: press, action: audio_level}
  # A stand, B tuck, X cancel all animations, Y background layer on.
  - {input: A, when: press, action: stand}
  - {input: B, when: press, action: tuck}
  - {input: X, when: press, action: cancel}
  - {input: Y, when: press, action: background_on}
  # Trackpads: one episodic motion per quadrant (left pad: the paper's four).
  - {input: pad0_upper_left, when: press, action: "episodic:happy_dance"}
  - {input: pad0_upper_right, when: press, action: "episodic:excited"}
  - {input: pad0_lower_left, when: press, action: "episodic:jump"}
  - {input: pad0_lower_right, when: press, action: "episodic:tantrum"}
  - {input: pad1_upper_left, when: press, action: "episodic:wave"}
  - {input: pad1_upper_right, when: press, action: "episodic:spin"}
  - {input: pad1_lower_left, when: press, action: "episodic:stomp"}
  - {input: pad1_lower_right, when: press, action: "episodic:bow"}
  # L1: head lamp on/off.
  - {input: L1, when: press, action: lamp_toggle}
  # R1: single press starts/stops walking; held, the velocity gain is 100 % (50 % otherwise).
  - {input: R1, when: short, action: walk_toggle}
  - {input: R1, when: hold, action: velocity_gain_full}
  # Back buttons: short / long press.
  - {input: L4, when: short, action: "clip:happy"}
  - {input: L4, when: long, action: "clip:angry"}
  - {input: L5, when: short, action: "clip:anxious"}
  - {input: L5, when: long, action: "clip:curious"}
  - {input: R4, when: short, action: "clip:yes"}
  - {input: R4, when: long, action: "clip:no"}
  - {input: R5, when: press, action: "audio:expressive"}
axes:
  # Left stick: walking forward velocity and turning rate; standing torso pitch-forward /
  # height-down and torso yaw with the head held still.
  posture_pitch: {input: left_stick_y}
  posture_yaw: {input: left_stick_x, scale: -1}
  # L2 / R2: lateral velocity while walking, torso roll while standing.
  posture_roll: {positive: L2, negative: R2}
  # Right stick: head pitch and yaw (standing: plus torso past the neck's range).
  gaze_pitch: {input: right_stick_y}
  gaze_yaw: {input: right_stick_x, scale: -1}
  # D-pad: head up/down and head roll.
  head_height: {positive: dpad_up, negative: dpad_down}
  head_roll: {positive: dpad_right, negative: dpad_left}
