"""A virtual SDL game controller attached to pygame's own SDL2 (for tests, demos, the show player).

SDL's virtual joystick driver (``SDL_JoystickAttachVirtualEx``) makes a device
that SDL and pygame treat exactly like a plugged-in controller: it raises
``CONTROLLERDEVICEADDED``, has an automatic GameController mapping in which
joystick button i is SDL controller button i (so the back paddles are buttons
16-19), and its state is set with ``SDL_JoystickSetVirtualButton`` /
``SDL_JoystickSetVirtualAxis``. SDL2's virtual driver has no touchpads, so
``touch`` posts the ``CONTROLLERTOUCHPAD*`` events that a real trackpad sends.

Usage::

    pad = VirtualGamepad()          # attaches; a GamepadSource sees it on its next poll
    pad.press("a"); pad.set_axis("leftx", 0.5)
    pad.touch(0, 0.2, 0.3)          # left trackpad, upper-left quadrant
    pad.detach()
"""

from __future__ import annotations

import ctypes

from puppet.input.gamepad import SDL_AXIS_ORDER, SDL_BUTTON_ORDER
from puppet.input.sdl import bundled_sdl, init_pygame_input

_SDL_JOYSTICK_TYPE_GAMECONTROLLER = 1
_SDL_VIRTUAL_JOYSTICK_DESC_VERSION = 1
STEAM_DECK_IDS = (0x28DE, 0x1205)  # Valve vendor id, Steam Deck product id


class _VirtualJoystickDesc(ctypes.Structure):
    """SDL_VirtualJoystickDesc (SDL 2.0.24 - 2.30, desc version 1)."""

    _fields_ = [
        ("version", ctypes.c_uint16), ("type", ctypes.c_uint16),
        ("naxes", ctypes.c_uint16), ("nbuttons", ctypes.c_uint16), ("nhats", ctypes.c_uint16),
        ("vendor_id", ctypes.c_uint16), ("product_id", ctypes.c_uint16),
        ("padding", ctypes.c_uint16),
        ("button_mask", ctypes.c_uint32), ("axis_mask", ctypes.c_uint32),
        ("name", ctypes.c_char_p), ("userdata", ctypes.c_void_p),
        ("Update", ctypes.c_void_p), ("SetPlayerIndex", ctypes.c_void_p),
        ("Rumble", ctypes.c_void_p), ("RumbleTriggers", ctypes.c_void_p),
        ("SetLED", ctypes.c_void_p), ("SendEffect", ctypes.c_void_p),
    ]


def _bind(sdl: ctypes.CDLL) -> None:
    sdl.SDL_JoystickAttachVirtualEx.argtypes = [ctypes.POINTER(_VirtualJoystickDesc)]
    sdl.SDL_JoystickAttachVirtualEx.restype = ctypes.c_int
    sdl.SDL_JoystickDetachVirtual.argtypes = [ctypes.c_int]
    sdl.SDL_JoystickDetachVirtual.restype = ctypes.c_int
    sdl.SDL_JoystickOpen.argtypes = [ctypes.c_int]
    sdl.SDL_JoystickOpen.restype = ctypes.c_void_p
    sdl.SDL_JoystickClose.argtypes = [ctypes.c_void_p]
    sdl.SDL_JoystickInstanceID.argtypes = [ctypes.c_void_p]
    sdl.SDL_JoystickInstanceID.restype = ctypes.c_int
    sdl.SDL_JoystickSetVirtualButton.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_uint8]
    sdl.SDL_JoystickSetVirtualButton.restype = ctypes.c_int
    sdl.SDL_JoystickSetVirtualAxis.argtypes = [ctypes.c_void_p, ctypes.c_int, ctypes.c_int16]
    sdl.SDL_JoystickSetVirtualAxis.restype = ctypes.c_int
    sdl.SDL_GetError.restype = ctypes.c_char_p
    sdl.SDL_NumJoysticks.restype = ctypes.c_int
    sdl.SDL_JoystickGetDeviceInstanceID.argtypes = [ctypes.c_int]
    sdl.SDL_JoystickGetDeviceInstanceID.restype = ctypes.c_int


class VirtualGamepad:
    """A virtual controller with all 21 SDL controller buttons (paddles included) and 6 axes.

    Axis values use the InputFrame convention (sticks -1..1 with y up, triggers 0..1)
    and are converted to SDL's raw convention here. State changes reach pygame on the
    next event pump (``GamepadSource.poll`` pumps).
    """

    def __init__(self, name: str = "puppet virtual gamepad",
                 ids: tuple[int, int] = STEAM_DECK_IDS) -> None:
        init_pygame_input()
        self._sdl = bundled_sdl()
        _bind(self._sdl)
        self._desc = _VirtualJoystickDesc(
            version=_SDL_VIRTUAL_JOYSTICK_DESC_VERSION, type=_SDL_JOYSTICK_TYPE_GAMECONTROLLER,
            naxes=len(SDL_AXIS_ORDER), nbuttons=len(SDL_BUTTON_ORDER), nhats=0,
            vendor_id=ids[0], product_id=ids[1], name=name.encode())
        self.device_index = self._sdl.SDL_JoystickAttachVirtualEx(ctypes.byref(self._desc))
        if self.device_index < 0:
            raise OSError(f"SDL_JoystickAttachVirtualEx failed: {self._sdl.SDL_GetError().decode()}")
        self._joy = self._sdl.SDL_JoystickOpen(self.device_index)
        if not self._joy:
            raise OSError(f"SDL_JoystickOpen failed: {self._sdl.SDL_GetError().decode()}")
        self.instance_id = self._sdl.SDL_JoystickInstanceID(self._joy)
        for trigger in ("lefttrigger", "righttrigger"):
            self.set_axis(trigger, 0.0)

    def _check(self, rc: int, what: str) -> None:
        if rc != 0:
            raise OSError(f"{what} failed: {self._sdl.SDL_GetError().decode()}")

    def set_button(self, name: str, down: bool) -> None:
        """Press or release SDL controller button ``name`` (``a``, ``paddle1``, ...)."""
        try:
            index = SDL_BUTTON_ORDER.index(name)
        except ValueError:
            raise KeyError(f"unknown button {name!r}; valid: {', '.join(SDL_BUTTON_ORDER)}") from None
        self._check(self._sdl.SDL_JoystickSetVirtualButton(self._joy, index, int(down)),
                    f"SDL_JoystickSetVirtualButton({name})")

    def press(self, name: str) -> None:
        self.set_button(name, True)

    def release(self, name: str) -> None:
        self.set_button(name, False)

    def set_axis(self, name: str, value: float) -> None:
        """Set axis ``name`` (InputFrame convention: sticks -1..1 y up, triggers 0..1)."""
        try:
            index = SDL_AXIS_ORDER.index(name)
        except ValueError:
            raise KeyError(f"unknown axis {name!r}; valid: {', '.join(SDL_AXIS_ORDER)}") from None
        value = max(-1.0, min(1.0, float(value)))
        if name.endswith("trigger"):
            raw = int(round(-32768 + max(0.0, value) * 65535))
        else:
            raw = int(round((-value if name in ("lefty", "righty") else value) * 32767))
        self._check(self._sdl.SDL_JoystickSetVirtualAxis(self._joy, index, raw),
                    f"SDL_JoystickSetVirtualAxis({name})")

    def _post_touch(self, kind: int, pad: int, finger: int, x: float, y: float,
                    pressure: float) -> None:
        import pygame

        pygame.event.post(pygame.event.Event(
            kind, instance_id=self.instance_id, touch_id=pad, finger_id=finger,
            x=float(x), y=float(y), pressure=float(pressure)))

    def touch(self, pad: int, x: float, y: float, finger: int = 0, pressure: float = 1.0) -> None:
        """Put a finger down on trackpad ``pad`` at (x, y) in 0..1 from the top-left."""
        import pygame

        self._post_touch(pygame.CONTROLLERTOUCHPADDOWN, pad, finger, x, y, pressure)

    def lift(self, pad: int, finger: int = 0) -> None:
        """Lift a finger from trackpad ``pad``."""
        import pygame

        self._post_touch(pygame.CONTROLLERTOUCHPADUP, pad, finger, 0.0, 0.0, 0.0)

    def detach(self) -> None:
        """Unplug the device (raises ``CONTROLLERDEVICEREMOVED``)."""
        if self._joy:
            self._sdl.SDL_JoystickClose(self._joy)
            self._joy = None
            # Device indices shift as devices come and go; find ours by instance id.
            for index in range(self._sdl.SDL_NumJoysticks()):
                if self._sdl.SDL_JoystickGetDeviceInstanceID(index) == self.instance_id:
                    self._sdl.SDL_JoystickDetachVirtual(index)
                    break

    def __enter__(self) -> "VirtualGamepad":
        return self

    def __exit__(self, *exc) -> None:
        self.detach()
