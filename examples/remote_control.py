"""Remote control of a running robot from a script, over Zenoh (docs/remote.md).

Start the robot side first (the twin stands in for the robot), then this script:

    python -m puppet.transport.pairing new ~/.config/puppet/puppet.secret   # once
    puppet onboard &                       # listens on tcp/127.0.0.1:7447
    python examples/remote_control.py      # --robot NAME --connect tcp/HOST:7447

It reads the robot's telemetry, sends high-level cues (stand, an audio clip, a
timed walk with a turn, an episodic motion) and mapped operator inputs (a
button press and a stick held over time), printing the active policy as it goes.
"""

from __future__ import annotations

import argparse
import time

from puppet.show.remote import Remote
from puppet.transport.keys import DEFAULT_ROBOT


def policy(remote: Remote) -> str:
    state = remote.state(timeout_s=1.0)
    return state.policy if state is not None else "(no telemetry)"


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--robot", default=DEFAULT_ROBOT)
    p.add_argument("--connect", default=None, help="onboard endpoint, e.g. tcp/192.168.1.20:7447")
    args = p.parse_args()

    with Remote(args.robot, args.connect) as remote:
        state = remote.state(timeout_s=5.0)
        if state is None:
            print("no telemetry: is 'puppet onboard' running, with the same pairing secret?")
            return 1
        print(f"connected: policy {state.policy}, battery {state.battery_v:.1f} V, "
              f"faults {list(state.faults) or 'none'}")

        remote.stand()
        remote.audio("chirp")
        print("stand ->", policy(remote))

        remote.walk(vx=0.25, yaw_rate=0.5, duration=3.0)  # a left curve, then stand again
        time.sleep(1.0)
        print("walk ->", policy(remote))
        time.sleep(2.5)
        print("after the walk ->", policy(remote))

        remote.episodic("wave")
        time.sleep(0.5)
        print("episodic ->", policy(remote))
        time.sleep(3.0)

        # Operator inputs go through the button map of whichever engine consumes them
        # (an operator app or another engine host with a RemoteSource).
        remote.press("R4")                          # short press: the "yes" clip
        remote.axis("right_stick_x", -0.8, hold_s=1.5)  # look left for 1.5 s

        remote.motion_stop()
        time.sleep(0.8)
        print("motion stop ->", policy(remote))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
