"""Access to the SDL2 library that pygame bundles, and pygame setup for background input.

``init_pygame_input()`` initialises only the parts of pygame the input path
needs (display for the event queue, the GameController subsystem) and sets
the SDL hint that keeps gamepad events arriving while the window is not
focused. ``bundled_sdl()`` opens pygame's own libSDL2 through ctypes (found in
``/proc/self/maps`` after ``import pygame``), so calls made there act on the
same SDL instance as pygame.
"""

from __future__ import annotations

import ctypes
import logging
import os
from functools import lru_cache

log = logging.getLogger(__name__)


def init_pygame_input() -> None:
    """Initialise pygame's display (event queue) and controller subsystems, idempotently.

    Uses the dummy video driver when no display is available (headless tests, CI).
    """
    os.environ.setdefault("SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS", "1")
    if not os.environ.get("DISPLAY") and not os.environ.get("WAYLAND_DISPLAY"):
        os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    import pygame
    from pygame._sdl2 import controller

    if not pygame.display.get_init():
        pygame.display.init()
    if not controller.get_init():
        controller.init()


@lru_cache(maxsize=1)
def bundled_sdl() -> ctypes.CDLL:
    """The libSDL2 that pygame loaded, as a ctypes library. Raises OSError if not found."""
    import pygame  # noqa: F401 - loads libSDL2 into the process

    with open("/proc/self/maps") as maps:
        paths = {line.split()[-1] for line in maps if "/libSDL2-2" in line or "/libSDL2.so" in line}
    if not paths:
        raise OSError("pygame's libSDL2 is not mapped into this process (/proc/self/maps)")
    path = sorted(paths)[0]
    log.debug("using bundled SDL2 at %s", path)
    return ctypes.CDLL(path)
