"""Gamepad input through pygame's SDL GameController API, with hot-plug and deadzones.

The source opens the first game controller SDL reports, follows hot-plug
(``CONTROLLERDEVICEADDED`` / ``CONTROLLERDEVICEREMOVED``) and tracks trackpad
fingers from ``CONTROLLERTOUCHPAD*`` events. Buttons and axes are read from the
controller state on every poll. Events keep arriving while the window is not
focused (``SDL_JOYSTICK_ALLOW_BACKGROUND_EVENTS``, set by ``init_pygame_input``).

``poll`` takes only controller and joystick events from pygame's queue; other
events (window, keyboard) stay for their own consumers.
"""

from __future__ import annotations

import logging
import math

from puppet.input.frame import AXES, BUTTONS, PADDLES, InputFrame, Touch
from puppet.input.sdl import init_pygame_input
from puppet.input.source import InputSource

log = logging.getLogger(__name__)

# SDL_GameControllerButton order (SDL 2.0.14+): index -> name.
SDL_BUTTON_ORDER: tuple[str, ...] = (
    "a", "b", "x", "y", "back", "guide", "start", "leftstick", "rightstick",
    "leftshoulder", "rightshoulder", "dpup", "dpdown", "dpleft", "dpright", "misc1",
    "paddle1", "paddle2", "paddle3", "paddle4", "touchpad",
)
# SDL_GameControllerAxis order: index -> name.
SDL_AXIS_ORDER: tuple[str, ...] = AXES
_AXIS_FULL = 32767.0

assert set(SDL_BUTTON_ORDER) == set(BUTTONS) | set(PADDLES)


def radial_deadzone(x: float, y: float, deadzone: float) -> tuple[float, float]:
    """Stick deadzone: zero inside radius ``deadzone``, rescaled so the edge still reaches 1."""
    m = math.hypot(x, y)
    if m <= deadzone:
        return 0.0, 0.0
    scale = min(1.0, (m - deadzone) / (1.0 - deadzone)) / m
    return x * scale, y * scale


def trigger_deadzone(v: float, deadzone: float) -> float:
    """Trigger deadzone: 0 below ``deadzone``, rescaled to reach 1 at full travel."""
    return 0.0 if v <= deadzone else min(1.0, (v - deadzone) / (1.0 - deadzone))


class GamepadSource(InputSource):
    """The first connected SDL game controller as an InputFrame source.

    ``stick_deadzone`` is a radius on the -1..1 stick square, ``trigger_deadzone``
    a fraction of trigger travel.
    """

    def __init__(self, stick_deadzone: float = 0.08, trigger_deadzone: float = 0.05) -> None:
        if not 0.0 <= stick_deadzone < 1.0 or not 0.0 <= trigger_deadzone < 1.0:
            raise ValueError("deadzones must be in [0, 1)")
        init_pygame_input()
        import pygame
        from pygame._sdl2 import controller

        self._pg = pygame
        self._ctl = controller
        self.stick_deadzone = stick_deadzone
        self.trigger_deadzone = trigger_deadzone
        self._pad = None
        self._instance_id: int | None = None
        self._fingers: dict[tuple[int, int], Touch] = {}
        # Device and touchpad events are handled; button/axis events (controller and raw
        # joystick) are drained only, since the state is read from the controller directly.
        self._event_types = [
            pygame.CONTROLLERDEVICEADDED, pygame.CONTROLLERDEVICEREMOVED,
            pygame.CONTROLLERTOUCHPADDOWN, pygame.CONTROLLERTOUCHPADMOTION,
            pygame.CONTROLLERTOUCHPADUP, pygame.CONTROLLERAXISMOTION,
            pygame.CONTROLLERBUTTONDOWN, pygame.CONTROLLERBUTTONUP, pygame.JOYAXISMOTION,
            pygame.JOYBUTTONDOWN, pygame.JOYBUTTONUP, pygame.JOYHATMOTION, pygame.JOYBALLMOTION,
            pygame.JOYDEVICEADDED, pygame.JOYDEVICEREMOVED,
        ]
        self._touch_types = {pygame.CONTROLLERTOUCHPADDOWN, pygame.CONTROLLERTOUCHPADMOTION,
                             pygame.CONTROLLERTOUCHPADUP}
        self._open_first()

    @property
    def connected(self) -> bool:
        return self._pad is not None

    @property
    def name(self) -> str:
        return self._pad.name if self._pad is not None else ""

    def _open_first(self) -> None:
        for index in range(self._ctl.get_count()):
            if self._ctl.is_controller(index):
                self._open(index)
                return

    def _open(self, index: int) -> None:
        pad = self._ctl.Controller(index)
        self._pad = pad
        self._instance_id = pad.as_joystick().get_instance_id()
        self._fingers.clear()
        log.info("gamepad connected: %s (instance %d)", pad.name, self._instance_id)

    def _handle(self, event) -> None:
        pg = self._pg
        if event.type == pg.CONTROLLERDEVICEADDED:
            if self._pad is None and self._ctl.is_controller(event.device_index):
                self._open(event.device_index)
        elif event.type == pg.CONTROLLERDEVICEREMOVED:
            if event.instance_id == self._instance_id:
                log.warning("gamepad disconnected (instance %d)", event.instance_id)
                self._pad = None
                self._instance_id = None
                self._fingers.clear()
                self._open_first()
        elif event.type in self._touch_types and event.instance_id == self._instance_id:
            key = (int(event.touch_id), int(event.finger_id))
            if event.type == pg.CONTROLLERTOUCHPADUP:
                self._fingers.pop(key, None)
            else:
                self._fingers[key] = Touch(key[0], key[1], float(event.x), float(event.y),
                                           float(getattr(event, "pressure", 1.0)))

    def poll(self, now: float) -> InputFrame:
        for event in self._pg.event.get(self._event_types):
            self._handle(event)
        pad = self._pad
        if pad is None:
            return InputFrame(t=now, connected=False, source="gamepad")
        raw = [max(-1.0, min(1.0, pad.get_axis(i) / _AXIS_FULL)) for i in range(len(SDL_AXIS_ORDER))]
        lx, ly = radial_deadzone(raw[0], -raw[1], self.stick_deadzone)
        rx, ry = radial_deadzone(raw[2], -raw[3], self.stick_deadzone)
        axes = {
            "leftx": lx, "lefty": ly, "rightx": rx, "righty": ry,
            "lefttrigger": trigger_deadzone(max(0.0, raw[4]), self.trigger_deadzone),
            "righttrigger": trigger_deadzone(max(0.0, raw[5]), self.trigger_deadzone),
        }
        held = [name for i, name in enumerate(SDL_BUTTON_ORDER) if pad.get_button(i)]
        return InputFrame(
            t=now,
            axes=axes,
            buttons=frozenset(b for b in held if not b.startswith("paddle")),
            paddles=frozenset(b for b in held if b.startswith("paddle")),
            touches=tuple(self._fingers[k] for k in sorted(self._fingers)),
            source="gamepad",
        )

    def close(self) -> None:
        self._pad = None
        self._instance_id = None
