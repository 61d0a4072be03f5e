# Gait samples of the character's walk: the artist's knobs for the procedural gait.
#
# sim/reference/gait.py reads this file; sim/reference/walking.py turns it into
# whole-body reference trajectories (CoM plan + IK). Each sample describes the walk
# at one forward speed. For a command (vx, vy, yaw_rate) the samples are blended at
# an "equivalent speed" (see `combination`), so lateral walking and turning borrow
# the cadence of a forward walk of similar effort.
#
# One gait cycle is a left step then a right step: phase 0 lifts the left foot,
# phase 0.5 the right foot. Units: metres, seconds, radians, hertz.
# Editing this file invalidates the cached reference table (keyed by its hash).

samples:
  - speed: -0.3            # m/s, forward speed of this sample (negative: backwards)
    step_frequency: 1.7    # Hz, gait cycles per second = the phase rate
    double_support: 0.10   # fraction of the cycle spent in each double-support window
    step_height: 0.035     # m, swing-foot apex above the ground
    stance_width: 0.16     # m, between the ankle centres
    torso_height: 0.325    # m, mean torso centre height
    torso_pitch: -0.03     # rad, mean lean (positive forward)
    torso_bob: 0.004       # m, torso height amplitude (twice per cycle, high at mid-swing)
    torso_sway: 1.0        # gain on the LIPM lateral CoM sway
    torso_roll: 0.03       # rad, roll towards the stance foot at full sway
    torso_twist: 0.02      # rad, torso yaw against the swing leg
    head_drop: 0.005       # m, head held this much below its standing height
    head_bob: 0.004        # m, head height amplitude (twice per cycle)
    head_bob_lag: 0.05     # cycle fraction the head bob trails the torso bob

  - speed: 0.0             # stepping in place
    step_frequency: 1.6
    double_support: 0.12
    step_height: 0.03
    stance_width: 0.16
    torso_height: 0.33
    torso_pitch: 0.0
    torso_bob: 0.003
    torso_sway: 1.0
    torso_roll: 0.03
    torso_twist: 0.0
    head_drop: 0.005
    head_bob: 0.003
    head_bob_lag: 0.05

  - speed: 0.35
    step_frequency: 1.9
    double_support: 0.10
    step_height: 0.04
    stance_width: 0.16
    torso_height: 0.325
    torso_pitch: 0.05
    torso_bob: 0.005
    torso_sway: 0.9
    torso_roll: 0.04
    torso_twist: 0.04
    head_drop: 0.008
    head_bob: 0.006
    head_bob_lag: 0.06

  - speed: 0.7             # top speed: quick, low and leaning
    step_frequency: 2.3
    double_support: 0.08
    step_height: 0.045
    stance_width: 0.17
    torso_height: 0.315
    torso_pitch: 0.10
    torso_bob: 0.006
    torso_sway: 0.8
    torso_roll: 0.04
    torso_twist: 0.06
    head_drop: 0.012
    head_bob: 0.008
    head_bob_lag: 0.08

combination:
  lateral_equivalent: 1.0    # equivalent forward speed per m/s of lateral speed
  turn_equivalent: 0.2       # equivalent forward speed per rad/s of turning
  min_foot_separation: 0.11  # m, closest ankle distance; the stance widens in lateral walking
