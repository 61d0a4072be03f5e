"""Where things are on the operator screen, and which button a click or touch lands on.

Kept apart from drawing so the on/off buttons can be tested without a window:
``Layout.hit(pos)`` maps a pixel position to a button name. Positions are
pixels from the window's top-left corner. The default size is the Steam
Deck's screen (1280 x 800).
"""

from __future__ import annotations

from dataclasses import dataclass

import pygame

from puppet.operator.outbox import ROBOT_OFF, ROBOT_ON

DEFAULT_SIZE = (1280, 800)
MIN_SIZE = (960, 600)
BUTTON_LABELS = {ROBOT_ON: "ROBOT ON", ROBOT_OFF: "ROBOT OFF"}


@dataclass(frozen=True)
class Layout:
    """Panel and button rectangles for a window of ``size`` (w, h) pixels."""

    size: tuple[int, int]
    top: pygame.Rect  # title, link indicator, buttons
    status: pygame.Rect  # battery, link, policy, faults, motor temperatures
    side_view: pygame.Rect
    top_view: pygame.Rect
    animation: pygame.Rect  # engine layers, clips, input source
    buttons: dict[str, pygame.Rect]

    @classmethod
    def for_size(cls, size: tuple[int, int] = DEFAULT_SIZE) -> "Layout":
        w, h = max(size[0], MIN_SIZE[0]), max(size[1], MIN_SIZE[1])
        bar = 78
        pad = 10
        status_w = int(w * 0.33)
        anim_w = int(w * 0.30)
        view_w = w - status_w - anim_w - 4 * pad
        body_h = h - bar - 2 * pad
        x_view = pad + status_w + pad
        side_h = int(body_h * 0.58)
        bw, bh = 170, bar - 2 * pad
        buttons = {
            ROBOT_ON: pygame.Rect(w - 2 * (bw + pad), pad, bw, bh),
            ROBOT_OFF: pygame.Rect(w - (bw + pad), pad, bw, bh),
        }
        return cls(
            size=(w, h),
            top=pygame.Rect(0, 0, w, bar),
            status=pygame.Rect(pad, bar + pad, status_w, body_h),
            side_view=pygame.Rect(x_view, bar + pad, view_w, side_h),
            top_view=pygame.Rect(x_view, bar + 2 * pad + side_h, view_w, body_h - side_h - pad),
            animation=pygame.Rect(x_view + view_w + pad, bar + pad, anim_w, body_h),
            buttons=buttons,
        )

    def hit(self, pos: tuple[float, float]) -> str | None:
        """The button under pixel ``pos``, or None."""
        for name, rect in self.buttons.items():
            if rect.collidepoint(int(pos[0]), int(pos[1])):
                return name
        return None

    def hit_normalised(self, x: float, y: float) -> str | None:
        """The button under a touch at (x, y) in 0..1 of the window (SDL finger events)."""
        return self.hit((x * self.size[0], y * self.size[1]))
