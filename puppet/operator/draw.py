"""Draws the operator screen with pygame: a StatusModel, the twin outlines, the buttons.

Only drawing lives here; what to show is decided in puppet/operator/status.py
and where in puppet/operator/layout.py. ``ScreenRenderer.draw`` paints one
frame onto any pygame Surface (the window, or an off-screen surface for
screenshots).
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np
import pygame

from puppet.operator.layout import BUTTON_LABELS, Layout
from puppet.operator.outbox import ROBOT_OFF, ROBOT_ON
from puppet.operator.status import TEMP_HOT_C, StatusModel
from puppet.operator.twin_view import BODY, EYE, LAMP, Shape, hull, project

BG = (24, 26, 31)
PANEL = (36, 39, 46)
TEXT = (225, 228, 235)
DIM = (140, 146, 158)
OK = (80, 200, 120)
WARN = (240, 190, 60)
BAD = (235, 80, 70)
ACCENT = (90, 160, 240)
LEVEL_COLORS = {"ok": OK, "warn": WARN, "hot": BAD}
LINK_COLORS = {"good": OK, "poor": WARN, "lost": BAD, "waiting": DIM}
BUTTON_COLORS = {ROBOT_ON: (40, 140, 80), ROBOT_OFF: (170, 50, 45)}
SIDE_COLORS = {1: (120, 126, 140), 0: (200, 204, 214), -1: (165, 170, 182)}
BODY_COLOR = (215, 200, 170)


def _fmt(x: float | None, spec: str, unit: str = "", none: str = "-") -> str:
    return none if x is None else f"{x:{spec}}{unit}"


class ScreenRenderer:
    """Paints frames; keeps fonts and a cache of rendered text."""

    def __init__(self) -> None:
        if not pygame.font.get_init():
            pygame.font.init()
        self._fonts = {s: pygame.font.Font(None, s) for s in (18, 22, 26, 34, 44)}
        self._text_cache: dict[tuple, pygame.Surface] = {}
        self.trail: deque[tuple[float, float]] = deque(maxlen=250)  # path frame x, y (m)

    # -- primitives ----------------------------------------------------------------------
    def text(self, surf: pygame.Surface, s: str, pos: tuple[int, int], size: int = 22,
             color=TEXT, anchor: str = "topleft") -> pygame.Rect:
        key = (s, size, color)
        img = self._text_cache.get(key)
        if img is None:
            if len(self._text_cache) > 2000:
                self._text_cache.clear()
            img = self._text_cache[key] = self._fonts[size].render(s, True, color)
        rect = img.get_rect(**{anchor: pos})
        surf.blit(img, rect)
        return rect

    def bar(self, surf: pygame.Surface, rect: pygame.Rect, frac: float, color) -> None:
        pygame.draw.rect(surf, (60, 64, 74), rect, border_radius=3)
        frac = 0.0 if not math.isfinite(frac) else min(max(frac, 0.0), 1.0)
        if frac > 0:
            pygame.draw.rect(surf, color, (rect.x, rect.y, max(2, int(rect.w * frac)), rect.h),
                             border_radius=3)

    def panel(self, surf: pygame.Surface, rect: pygame.Rect, title: str) -> int:
        pygame.draw.rect(surf, PANEL, rect, border_radius=8)
        self.text(surf, title, (rect.x + 12, rect.y + 10), 22, DIM)
        return rect.y + 34

    # -- the frame -----------------------------------------------------------------------
    def draw(self, surf: pygame.Surface, layout: Layout, model: StatusModel,
             shapes: list[Shape] | None, path_frame=(0.0, 0.0, 0.0), robot: str = "",
             pressed: str | None = None) -> None:
        """One full frame. ``shapes``: twin outlines (None: no telemetry yet)."""
        surf.fill(BG)
        self._top(surf, layout, model, robot, pressed)
        self._status(surf, layout.status, model)
        self._animation(surf, layout.animation, model)
        if shapes is not None:
            self.trail.append((float(path_frame[0]), float(path_frame[1])))
        self._side_view(surf, layout.side_view, shapes, path_frame, "fall" in model.faults)
        self._top_view(surf, layout.top_view, shapes, path_frame)

    def _top(self, surf, layout: Layout, model: StatusModel, robot: str, pressed) -> None:
        pygame.draw.rect(surf, PANEL, layout.top)
        self.text(surf, "puppet operator", (16, 12), 34)
        self.text(surf, f"robot {robot}" if robot else "", (18, 48), 22, DIM)
        link = model.link
        color = LINK_COLORS[link.state]
        x = 300
        pygame.draw.circle(surf, color, (x, 39), 14)
        label = {"good": "LINK GOOD", "poor": "LINK POOR", "lost": "LINK LOST",
                 "waiting": "NO TELEMETRY"}[link.state]
        self.text(surf, label, (x + 24, 20), 34, color)
        since = "" if link.since_last_s is None else f"last {link.since_last_s:.2f} s ago"
        self.text(surf, f"{link.telemetry_hz:.0f} Hz  {since}", (x + 26, 50), 22, DIM)
        self.text(surf, f"robot {model.policy}", (640, 14), 26)
        self.text(surf, f"requested {model.requested_mode}", (640, 44), 22, DIM)
        for name, rect in layout.buttons.items():
            col = BUTTON_COLORS[name]
            if name == pressed:
                col = tuple(min(255, c + 60) for c in col)
            pygame.draw.rect(surf, col, rect, border_radius=10)
            self.text(surf, BUTTON_LABELS[name], rect.center, 26, TEXT, "center")

    def _status(self, surf, rect: pygame.Rect, m: StatusModel) -> None:
        y = self.panel(surf, rect, "STATUS")
        x = rect.x + 14
        w = rect.w - 28
        link = m.link
        self.text(surf, "Battery", (x, y), 22, DIM)
        self.text(surf, _fmt(m.battery_v, ".1f", " V"), (x, y + 18), 44)
        self.text(surf, "Policy", (x + w // 2, y), 22, DIM)
        phase = "" if m.phase is None else f"  {m.phase:.2f}"
        self.text(surf, f"{m.policy}{phase}", (x + w // 2, y + 22), 34)
        y += 62
        self.text(surf, "Connection", (x, y), 22, DIM)
        y += 20
        self.bar(surf, pygame.Rect(x, y + 4, 120, 12), link.stability, LINK_COLORS[link.state])
        self.text(surf, f"{100 * link.stability:.0f} %  telemetry {link.telemetry_hz:.0f} Hz",
                  (x + 130, y), 22)
        y += 22
        lat = _fmt(link.latency_ms, ".1f", " ms")
        self.text(surf, f"latency {lat}   dropped {link.dropped}", (x, y), 22)
        y += 22
        onboard = _fmt(link.onboard_hz, ".0f", " msg/s")
        present = "present" if m.onboard_present else "absent"
        self.text(surf, f"onboard gets {onboard} from us, dropped {link.onboard_dropped}; "
                        f"{present}", (x, y), 22, DIM)
        y += 28
        self.text(surf, "Faults", (x, y), 22, DIM)
        faults = ", ".join(m.faults) if m.faults else "none"
        self.text(surf, faults, (x + 70, y), 22, BAD if m.faults else OK)
        y += 30
        hottest = m.hottest
        title = "Motor temperatures"
        if hottest is not None:
            title += f"  (max {hottest.celsius:.0f} C, {hottest.joint})"
        self.text(surf, title, (x, y), 22, DIM)
        y += 22
        row_h = max(16, min(22, (rect.bottom - y - 8) // max(1, len(m.motor_temps) or 1)))
        if not m.motor_temps:
            self.text(surf, "no telemetry", (x, y), 22, DIM)
        for mt in m.motor_temps:
            self.text(surf, mt.joint, (x, y), 18 if row_h < 20 else 22)
            bar = pygame.Rect(x + 150, y + 3, w - 220, row_h - 8)
            self.bar(surf, bar, (mt.celsius - 20.0) / (TEMP_HOT_C + 10.0 - 20.0),
                     LEVEL_COLORS[mt.level])
            self.text(surf, f"{mt.celsius:.1f} C", (x + w, y), 22, LEVEL_COLORS[mt.level],
                      "topright")
            y += row_h

    def _animation(self, surf, rect: pygame.Rect, m: StatusModel) -> None:
        y = self.panel(surf, rect, "ANIMATION")
        x = rect.x + 14
        w = rect.w - 28

        def row(label: str, value: str, frac: float | None = None, color=ACCENT) -> None:
            nonlocal y
            self.text(surf, label, (x, y), 22, DIM)
            if frac is not None:
                self.bar(surf, pygame.Rect(x + 150, y + 4, w - 220, 12), frac, color)
            self.text(surf, value, (x + w, y), 22, TEXT, "topright")
            y += 24

        row("engine sees mode", m.mode)
        row("joystick layer", {"perp": "J_perp (stand)", "peri": "J_peri (walk)",
                               "off": "off"}.get(m.joystick, m.joystick))
        gain = m.walking_gain
        row("walking gain", _fmt(None if gain is None else 100 * gain, ".0f", " %"), gain)
        row("speed modulation", _fmt(m.speed_modulation, ".2f"), m.speed_modulation)
        row("background a", f"{m.background[0]:.2f}", m.background[0])
        row("background b", f"{m.background[1]:.2f}", m.background[1])
        row("lamp", f"{100 * m.lamp:.0f} %", m.lamp, WARN)
        row("audio level", m.audio_level or "-")
        row("episodic", m.episodic or "-")
        y += 6
        self.text(surf, "Playing clips (alpha body, beta show)", (x, y), 22, DIM)
        y += 24
        if not m.clips:
            self.text(surf, "none", (x, y), 22, DIM)
            y += 24
        for c in m.clips[:8]:
            color = DIM if c.released else TEXT
            self.text(surf, f"{c.name}  {c.time:.1f} s", (x, y), 22, color)
            bw = (w - 150) // 2 - 6
            self.bar(surf, pygame.Rect(x + 150, y + 2, bw, 8), c.alpha, ACCENT)
            self.bar(surf, pygame.Rect(x + 150 + bw + 8, y + 2, bw, 8), c.beta, WARN)
            self.text(surf, f"a {c.alpha:.2f}", (x + 150, y + 10), 18, DIM)
            self.text(surf, f"b {c.beta:.2f}", (x + 158 + bw, y + 10), 18, DIM)
            y += 30
        y = max(y + 6, rect.bottom - 30 - 20 * min(4, len(m.notes)))
        self.text(surf, f"input: {m.input_source or '-'}", (x, y), 22, ACCENT)
        y += 24
        for note in m.notes[-4:]:
            self.text(surf, note[:60], (x, y), 18, DIM)
            y += 20

    # -- the twin --------------------------------------------------------------------------
    def _shape(self, surf, s: Shape, pts2: np.ndarray, to_px, scale: float) -> None:
        color = SIDE_COLORS[s.side]
        if s.role == BODY:
            color = BODY_COLOR if s.side == 0 else tuple(int(0.8 * c) for c in BODY_COLOR)
        if s.color is not None:
            color = tuple(int(255 * c) for c in s.color)
        px = [to_px(p) for p in pts2]
        if s.kind == "poly":
            poly = [to_px(p) for p in hull(pts2)]
            if len(poly) >= 3:
                pygame.draw.polygon(surf, color, poly)
                pygame.draw.polygon(surf, (40, 40, 46), poly, 1)
        elif s.kind == "line":
            width = max(2, int(2 * s.radius * scale))
            pygame.draw.line(surf, color, px[0], px[1], width)
            for p in px:
                pygame.draw.circle(surf, color, p, width // 2)
        else:
            r = max(2, int(s.radius * scale))
            pygame.draw.circle(surf, color, px[0], r)
            if s.role in (EYE, LAMP):
                pygame.draw.circle(surf, (30, 30, 34), px[0], r, 1)

    def _side_view(self, surf, rect: pygame.Rect, shapes, path_frame, fallen: bool) -> None:
        top = self.panel(surf, rect, "TWIN  side")
        area = pygame.Rect(rect.x + 8, top, rect.w - 16, rect.bottom - top - 8)
        scale = area.h / 0.9  # px per metre: 0.9 m of height fills the view
        ground = area.bottom - 20
        cx = area.centerx

        def to_px(p):
            return int(cx + p[0] * scale), int(ground - p[1] * scale)

        pygame.draw.line(surf, (90, 96, 108), (area.x, ground), (area.right, ground), 2)
        for k in range(-3, 4):
            gx = cx + int(k * 0.1 * scale)
            pygame.draw.line(surf, (70, 74, 84), (gx, ground), (gx, ground + 6), 1)
        if shapes is None:
            self.text(surf, "waiting for telemetry", area.center, 26, DIM, "center")
            return
        order = sorted(shapes, key=lambda s: -s.side)  # far (left) side first, seen from the right
        for s in order:
            self._shape(surf, s, project(s.points, "side", path_frame), to_px, scale)
        self.text(surf, "forward ->", (area.right - 8, area.bottom - 4), 18, DIM, "bottomright")
        if fallen:  # telemetry has no torso tilt: the figure stands level, so say it in words
            self.text(surf, "FALLEN", (area.x + 8, area.y + 4), 34, BAD)

    def _top_view(self, surf, rect: pygame.Rect, shapes, path_frame) -> None:
        top = self.panel(surf, rect, "TWIN  top (world, 0.5 m grid)")
        area = pygame.Rect(rect.x + 8, top, rect.w - 16, rect.bottom - top - 8)
        scale = min(area.w, area.h) / 2.0  # 2 m across
        x0, y0 = float(path_frame[0]), float(path_frame[1])

        def to_px(p):
            return int(area.centerx + (p[0] - x0) * scale), int(area.centery - (p[1] - y0) * scale)

        clip = surf.get_clip()
        surf.set_clip(area)
        step = 0.5
        half_w, half_h = area.w / (2 * scale), area.h / (2 * scale)
        for gx in np.arange(math.floor((x0 - half_w) / step) * step, x0 + half_w + step, step):
            px = to_px((gx, y0))[0]
            pygame.draw.line(surf, (52, 56, 64), (px, area.y), (px, area.bottom), 1)
        for gy in np.arange(math.floor((y0 - half_h) / step) * step, y0 + half_h + step, step):
            py = to_px((x0, gy))[1]
            pygame.draw.line(surf, (52, 56, 64), (area.x, py), (area.right, py), 1)
        if len(self.trail) >= 2:
            pygame.draw.lines(surf, (80, 110, 160), False, [to_px(p) for p in self.trail], 2)
        if shapes is None:
            surf.set_clip(clip)
            return
        for s in sorted(shapes, key=lambda s: float(np.mean(s.points[:, 2]))):
            self._shape(surf, s, project(s.points, "top"), to_px, scale)
        yaw = float(path_frame[2])
        tip = to_px((x0 + 0.3 * math.cos(yaw), y0 + 0.3 * math.sin(yaw)))
        pygame.draw.line(surf, ACCENT, to_px((x0, y0)), tip, 2)
        surf.set_clip(clip)
