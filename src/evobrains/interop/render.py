"""Frames of the worlds as RGB arrays (pure numpy, fast enough to record every step), and the
matplotlib window of ``render_mode="human"``."""

from __future__ import annotations

import os
import sys
from typing import Any

import numpy as np

__all__ = ["has_display", "foraging_frame", "transport_frame", "HumanWindow"]

_BG, _WALL, _ROBOT, _TRAIL = (245, 245, 240), (90, 90, 90), (30, 30, 30), (170, 170, 200)
_PALETTE = ((31, 119, 180), (214, 39, 40), (44, 160, 44), (148, 103, 189), (255, 127, 14))
_LANDMARK = ((220, 30, 30), (30, 60, 220), (30, 170, 60))  # food red, water blue, nest green


def has_display() -> bool:
    """Whether a window can open: Windows and macOS always; elsewhere DISPLAY or
    WAYLAND_DISPLAY must be set."""
    if sys.platform in ("win32", "darwin"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def foraging_frame(
    arena: float,
    landmarks: np.ndarray,
    reach: float,
    pose: np.ndarray,
    trail: np.ndarray,
    goal: int,
    size: int = 320,
) -> np.ndarray:
    """(size, size, 3) uint8: the arena seen from above (y up), landmarks ``(3, 2)`` as
    squares with their reach circle (the goal's drawn thicker), the robot ``pose`` (x, y,
    heading) as a disc with a heading line, and its ``trail`` (k, 2) of past positions."""
    img = np.empty((size, size, 3), np.uint8)
    img[:] = _BG
    scale = (size - 1) / arena
    yy, xx = np.mgrid[0:size, 0:size]
    wx, wy = xx / scale, (size - 1 - yy) / scale  # pixel centres in metres
    for px, py in np.asarray(trail).reshape(-1, 2)[::2]:
        c, r = int(round(px * scale)), int(round((size - 1) - py * scale))
        img[max(r - 1, 0) : r + 1, max(c - 1, 0) : c + 1] = _TRAIL
    for j, (lx, ly) in enumerate(landmarks):
        d = np.hypot(wx - lx, wy - ly)
        ring = np.abs(d - reach) < (2.0 if j == goal else 0.8) / scale
        img[ring] = _LANDMARK[j]
        half = max(0.05, 4 / scale)
        img[(np.abs(wx - lx) <= half) & (np.abs(wy - ly) <= half)] = _LANDMARK[j]
    x, y, th = (float(v) for v in pose)
    img[np.hypot(wx - x, wy - y) <= max(0.08, 3 / scale)] = _ROBOT
    for k in np.linspace(0.0, 0.25, 40):  # heading line, 0.25 m
        c = int(round((x + k * np.cos(th)) * scale))
        r = int(round((size - 1) - (y + k * np.sin(th)) * scale))
        if 0 <= r < size and 0 <= c < size:
            img[r, c] = _ROBOT
    img[[0, -1], :] = _WALL
    img[:, [0, -1]] = _WALL
    return img


def transport_frame(
    grid: tuple[int, int],
    pos: np.ndarray,
    table: np.ndarray,
    table_size: tuple[int, int],
    obstacles: np.ndarray,
    obstacle_size: int,
    goal: np.ndarray | None,
    cell: int = 12,
) -> np.ndarray:
    """(H*cell, W*cell, 3) uint8 of the transport grid (row 0 at the bottom): obstacles grey,
    the table brown, its goal (carry mode) outlined, robots as coloured squares."""
    W, H = grid
    small = np.empty((H, W, 3), np.uint8)
    small[:] = _BG
    for ox, oy in np.asarray(obstacles).reshape(-1, 2):
        small[oy : oy + obstacle_size, ox : ox + obstacle_size] = _WALL
    tw, th = table_size
    if goal is not None:
        gx, gy = int(goal[0]), int(goal[1])
        small[gy : gy + th, gx : gx + tw] = (235, 215, 170)
    tx, ty = int(table[0]), int(table[1])
    small[ty : ty + th, tx : tx + tw] = (150, 90, 40)
    palette = np.array(_PALETTE, dtype=np.uint8)
    for r, (x, y) in enumerate(np.asarray(pos).reshape(-1, 2)):
        small[y, x] = palette[r % len(palette)]
    img = np.repeat(np.repeat(small[::-1], cell, axis=0), cell, axis=1)
    img[::cell, :] = np.minimum(img[::cell, :], 225)  # faint grid lines
    img[:, ::cell] = np.minimum(img[:, ::cell], 225)
    return img


class HumanWindow:
    """A matplotlib window that shows frames (``render_mode="human"``)."""

    def __init__(self, title: str, fps: float) -> None:
        if not has_display():
            raise RuntimeError(
                "render_mode='human' needs a display (DISPLAY / WAYLAND_DISPLAY are unset); "
                "use render_mode='rgb_array' and save the frames (gymnasium.wrappers.RecordVideo)"
            )
        import matplotlib

        backend = str(matplotlib.get_backend()).lower()
        if backend in ("agg", "pdf", "ps", "svg", "cairo", "template") or "inline" in backend:
            raise RuntimeError(
                f"render_mode='human' needs an interactive matplotlib backend (got {backend!r}); "
                "set MPLBACKEND (e.g. TkAgg, QtAgg) or use render_mode='rgb_array'"
            )
        self.title, self.fps = title, fps
        self._fig: Any = None
        self._im: Any = None

    def show(self, frame: np.ndarray) -> None:
        import matplotlib.pyplot as plt

        if self._fig is None or not plt.fignum_exists(self._fig.number):
            self._fig, ax = plt.subplots(num=self.title)
            self._im = ax.imshow(frame)
            ax.set_axis_off()
            plt.show(block=False)
        else:
            self._im.set_data(frame)
        self._fig.canvas.draw_idle()
        plt.pause(1.0 / self.fps)

    def close(self) -> None:
        if self._fig is not None:
            import matplotlib.pyplot as plt

            plt.close(self._fig)
            self._fig = None
