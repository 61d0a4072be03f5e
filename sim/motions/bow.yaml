# Bow: lean forward from the hips with the head down, hold, come back up. The torso moves
# back as it pitches so the centre of mass stays over the feet.
description: a polite bow
duration: 3.0
keys:
  - t: 0.9
    torso: {pitch: 0.3, z: -0.03, x: -0.03}
    neck: {neck_pitch: 0.35}
  - t: 1.7
    torso: {pitch: 0.3, z: -0.03, x: -0.03}
    neck: {neck_pitch: 0.35}
  - t: 2.5
    torso: {pitch: 0.0, z: 0.0, x: 0.0}
    neck: {neck_pitch: 0.0}
  - t: 3.0
    torso: {pitch: 0.0, z: 0.0, x: 0.0}
    neck: {neck_pitch: 0.0}
