"""Regenerate the operator screenshot in the docs: the app on its own twin, a few inputs, a PNG.

    python -m puppet.operator.screenshot docs/img/operator.png

Runs headless (SDL's dummy video driver unless a display is set), starts
``puppet onboard`` with the twin as a child, presses ROBOT ON, triggers the
scan clip and the lamp from the keyboard map, lets it run for a few seconds
of real time and saves the window.
"""

from __future__ import annotations

import argparse
import logging
import os
from pathlib import Path

SECONDS = 6.0
KEY_AT = {1.0: "c", 2.5: "f", 4.5: "z"}  # seconds -> key (keyboard map: scan, lamp, happy)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="PNG to write")
    parser.add_argument("--port", type=int, default=17450, help="loopback port for the twin")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(levelname)s %(name)s: %(message)s")
    if not os.environ.get("DISPLAY"):
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    import pygame

    from puppet.operator.app import OperatorApp, OperatorConfig
    from puppet.operator.outbox import ROBOT_ON

    cfg = OperatorConfig(endpoint=f"tcp/127.0.0.1:{args.port}", with_twin=True,
                         screenshot=args.out)
    app = OperatorApp(cfg)
    pending = dict(KEY_AT)
    held: list[str] = []
    try:
        app.probe_onboard()
        start = app.clock.now()
        pygame.event.post(pygame.event.Event(
            pygame.MOUSEBUTTONDOWN, pos=app.layout.buttons[ROBOT_ON].center, button=1))
        while app.clock.now() - start < SECONDS:
            t = app.clock.now() - start
            for name in held:
                pygame.event.post(pygame.event.Event(pygame.KEYUP, key=pygame.key.key_code(name)))
            held = []
            for at in [a for a in pending if a <= t]:
                name = pending.pop(at)
                pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.key.key_code(name)))
                held.append(name)
            app.step()
            app.clock.sleep_until(app.clock.now() + 0.02)
    finally:
        app.close()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
