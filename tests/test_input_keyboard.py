"""Keyboard fallback: real pygame key events through KeyboardSource and the keyboard map."""

import pygame
import pytest

from puppet.animation.engine import AnimationEngine
from puppet.animation.library import ClipLibrary
from puppet.input.keyboard import KeyboardSource, key_button
from puppet.input.mapping import load_mapping


def _key(kind, name):
    pygame.event.post(pygame.event.Event(kind, key=pygame.key.key_code(name), mod=0, unicode="",
                                         scancode=0))


def test_key_names():
    assert key_button("left shift") == "key_left_shift"
    assert key_button("W") == "key_w"


def test_keyboard_drives_the_engine():
    src = KeyboardSource()
    engine = AnimationEngine(load_mapping("keyboard"), ClipLibrary.load())
    t = 0.0
    _key(pygame.KEYDOWN, "w")
    _key(pygame.KEYDOWN, "return")
    frame = src.poll(t)
    assert frame.buttons == {"key_w", "key_return"}
    out = engine.tick(frame, t, "stand")
    assert out.requests == ("stand",) and out.stand.torso_pitch > 0.3
    _key(pygame.KEYUP, "w")
    _key(pygame.KEYUP, "return")
    _key(pygame.KEYDOWN, "3")
    t += 0.02
    out = engine.tick(src.poll(t), t, "stand")
    assert out.requests == ("episodic:jump",)
    _key(pygame.KEYUP, "3")
    assert src.poll(t + 0.02).buttons == frozenset()


def test_keyboard_long_press():
    src = KeyboardSource()
    engine = AnimationEngine(load_mapping("keyboard"), ClipLibrary.load())
    _key(pygame.KEYDOWN, "y")
    started = []
    for k in range(40):
        t = k * 0.02
        out = engine.tick(src.poll(t), t, "stand")
        started += [c.name for c in out.diagnostics.clips if c.time == pytest.approx(0.0)]
    _key(pygame.KEYUP, "y")
    assert started == ["no"]  # R4 long press: "no", and no "yes"
