# Keyboard fallback for a desktop without a gamepad (format: docs/mappings.md).
# Keys are 'key_' + the pygame key name, spaces as underscores.
format: puppet-mapping/1
name: keyboard
device: keyboard
description: WASD posture, IJKL gaze, arrows head height/roll, Q/E lateral, 1-8 episodic motions.
long_press_s: 0.5
bindings:
  - {input: key_space, when: press, action: motion_stop}
  - {input: key_h, when: press, action: homing}
  - {input: key_c, when: press, action: "clip:scan"}
  - {input: key_m, when: press, action: audio_level}
  - {input: key_return, when: press, action: stand}
  - {input: key_t, when: press, action: tuck}
  - {input: key_x, when: press, action: cancel}
  - {input: key_b, when: press, action: background_on}
  - {input: key_1, when: press, action: "episodic:happy_dance"}
  - {input: key_2, when: press, action: "episodic:excited"}
  - {input: key_3, when: press, action: "episodic:jump"}
  - {input: key_4, when: press, action: "episodic:tantrum"}
  - {input: key_5, when: press, action: "episodic:wave"}
  - {input: key_6, when: press, action: "episodic:spin"}
  - {input: key_7, when: press, action: "episodic:stomp"}
  - {input: key_8, when: press, action: "episodic:bow"}
  - {input: key_f, when: press, action: lamp_toggle}
  - {input: key_r, when: short, action: walk_toggle}
  - {input: key_r, when: hold, action: velocity_gain_full}
  - {input: key_z, when: short, action: "clip:happy"}
  - {input: key_z, when: long, action: "clip:angry"}
  - {input: key_n, when: short, action: "clip:anxious"}
  - {input: key_n, when: long, action: "clip:curious"}
  - {input: key_y, when: short, action: "clip:yes"}
  - {input: key_y, when: long, action: "clip:no"}
  - {input: key_u, when: press, action: "audio:expressive"}
axes:
  posture_pitch: {positive: key_w, negative: key_s}
  posture_yaw: {positive: key_a, negative: key_d}
  posture_roll: {positive: key_q, negative: key_e}
  gaze_pitch: {positive: key_i, negative: key_k}
  gaze_yaw: {positive: key_j, negative: key_l}
  head_height: {positive: key_up, negative: key_down}
  head_roll: {positive: key_right, negative: key_left}
