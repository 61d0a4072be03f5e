# Xbox-style controller: no back paddles or trackpads, so those actions are chords with the
# guide button held (format: docs/mappings.md).
format: puppet-mapping/1
name: xbox
device: gamepad
description: Xbox layout; guide + button stands in for the Steam Deck's back buttons and trackpads.
long_press_s: 0.5
labels:
  menu: start
  view: back
  LB: leftshoulder
  RB: rightshoulder
  LT: lefttrigger
  RT: righttrigger
  LS: leftstick
  RS: rightstick
modifiers: [guide]
bindings:
  - {input: menu, when: press, action: motion_stop}
  - {input: view, when: press, action: homing}
  - {input: LS, when: press, action: "clip:scan"}
  - {input: RS, when: press, action: audio_level}
  - {input: a, when: press, action: stand}
  - {input: b, when: press, action: tuck}
  - {input: x, when: press, action: cancel}
  - {input: y, when: press, action: background_on}
  - {input: LB, when: press, action: lamp_toggle}
  - {input: RB, when: short, action: walk_toggle}
  - {input: RB, when: hold, action: velocity_gain_full}
  # Left trackpad quadrants -> guide + A/B/X/Y; right trackpad -> guide + D-pad.
  - {input: a, with: guide, when: press, action: "episodic:happy_dance"}
  - {input: b, with: guide, when: press, action: "episodic:excited"}
  - {input: x, with: guide, when: press, action: "episodic:jump"}
  - {input: y, with: guide, when: press, action: "episodic:tantrum"}
  - {input: dpup, with: guide, when: press, action: "episodic:wave"}
  - {input: dpright, with: guide, when: press, action: "episodic:spin"}
  - {input: dpdown, with: guide, when: press, action: "episodic:stomp"}
  - {input: dpleft, with: guide, when: press, action: "episodic:bow"}
  # Back buttons: L4 -> guide + LB, L5 -> guide + LS, R4 -> guide + RB, R5 -> guide + RS.
  - {input: LB, with: guide, when: short, action: "clip:happy"}
  - {input: LB, with: guide, when: long, action: "clip:angry"}
  - {input: LS, with: guide, when: short, action: "clip:anxious"}
  - {input: LS, with: guide, when: long, action: "clip:curious"}
  - {input: RB, with: guide, when: short, action: "clip:yes"}
  - {input: RB, with: guide, when: long, action: "clip:no"}
  - {input: RS, with: guide, when: press, action: "audio:expressive"}
axes:
  posture_pitch: {input: lefty}
  posture_yaw: {input: leftx, scale: -1}
  posture_roll: {positive: LT, negative: RT}
  gaze_pitch: {input: righty}
  gaze_yaw: {input: rightx, scale: -1}
  head_height: {positive: dpup, negative: dpdown}
  head_roll: {positive: dpright, negative: dpleft}
