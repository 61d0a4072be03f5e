"""Keyboard input: a fallback for a desktop without a gamepad.

Keys are tracked from ``KEYDOWN`` / ``KEYUP`` events (so the source works with
synthesised events too) and reported as buttons named ``key_<pygame key
name>`` with spaces replaced by underscores (``key_w``, ``key_left_shift``).
The keyboard map (mappings/keyboard.yaml) turns key pairs into axes. Keyboard
events need the window to have focus (unlike gamepad events).
"""

from __future__ import annotations

from puppet.input.frame import KEY_PREFIX, InputFrame
from puppet.input.sdl import init_pygame_input
from puppet.input.source import InputSource


def key_button(key_name: str) -> str:
    """The InputFrame button name of a pygame key name: ``"left shift"`` -> ``"key_left_shift"``."""
    return KEY_PREFIX + key_name.lower().replace(" ", "_")


class KeyboardSource(InputSource):
    """The keys held down, as InputFrame buttons; no axes (the map builds them)."""

    def __init__(self) -> None:
        init_pygame_input()
        import pygame

        self._pg = pygame
        self._held: set[str] = set()

    def poll(self, now: float) -> InputFrame:
        pg = self._pg
        for event in pg.event.get([pg.KEYDOWN, pg.KEYUP]):
            name = key_button(pg.key.name(event.key))
            if event.type == pg.KEYDOWN:
                self._held.add(name)
            else:
                self._held.discard(name)
        return InputFrame(t=now, buttons=frozenset(self._held), source="keyboard")
