"""Frames of the foot for :class:`footenv.envs.foot_stance.FootStanceEnv`.

Drawing only: the env hands over world-frame positions read from the model
(segment capsules, pylon axis, markers, GRF, COP) and gets back an
``(height, width, 3)`` uint8 image drawn with matplotlib's Agg canvas, so no
display is needed. ``"human"`` mode shows the same frames in a pyplot window
when a display exists.
"""

from __future__ import annotations

import os
import sys

import numpy as np

from ..analysis.plots import GRF_ARROW_M_PER_BW   # one arrow scale for the GIF and these frames

LAMINA_COLOURS = ("#1f4e79", "#2e8b57", "#8b4513", "#6a3d9a")
VIEW_X_M = (-0.30, 0.35)      # world window; the foot stays within it during a stance
VIEW_Y0_M = -0.04             # bottom of the window; its top follows from the frame's aspect


def display_available() -> bool:
    """Whether a window can be opened (an X11 or Wayland display, or not Linux)."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


class FootRenderer:
    """Draws scenes (see :meth:`draw`) into RGB arrays; optionally shows them."""

    def __init__(self, width: int, height: int, human: bool = False, fps: int = 100):
        from matplotlib.backends.backend_agg import FigureCanvasAgg
        from matplotlib.figure import Figure

        self.width, self.height, self.fps = int(width), int(height), int(fps)
        dpi = 100
        self._figure = Figure(figsize=(self.width / dpi, self.height / dpi), dpi=dpi)
        self._canvas = FigureCanvasAgg(self._figure)
        self._axes = self._figure.add_axes((0, 0, 1, 1))
        self._human = bool(human) and display_available()
        self._window = None

    def draw(self, scene: dict) -> np.ndarray:
        """Frame of one scene: ``segments`` [(a, b, thickness_m, lamina)], ``pylon`` [(x, y)]*2,
        ``ground_y``, ``cop_x`` (None without contact), ``grf`` (x, y) [N],
        ``body_weight_N``, ``markers`` {name: (x, y)}, ``time_s``, ``phase``."""
        ax = self._axes
        ax.cla()
        metres_per_pixel = (VIEW_X_M[1] - VIEW_X_M[0]) / self.width   # equal scale in x and y
        ax.set_xlim(*VIEW_X_M)
        ax.set_ylim(VIEW_Y0_M, VIEW_Y0_M + self.height * metres_per_pixel)
        ax.set_axis_off()
        metres_per_point = metres_per_pixel * 100 / 72   # 100 dpi
        ground = scene["ground_y"]
        ax.fill_between(VIEW_X_M, VIEW_Y0_M, ground, color="#cccccc", zorder=0)
        ax.plot(VIEW_X_M, (ground, ground), color="#555555", lw=1.0, zorder=1)
        laminas = []
        for a, b, thickness, lamina in scene["segments"]:
            if lamina not in laminas:
                laminas.append(lamina)
            colour = LAMINA_COLOURS[laminas.index(lamina) % len(LAMINA_COLOURS)]
            ax.plot((a[0], b[0]), (a[1], b[1]), color=colour, solid_capstyle="round", zorder=3,
                    lw=max(1.0, thickness / metres_per_point))
        (x0, y0), (x1, y1) = scene["pylon"]
        ax.plot((x0, x1), (y0, y1), color="#777777", lw=6, solid_capstyle="butt", zorder=2,
                label="pylon")
        attachment = scene.get("pylon_attachment") or []
        if len(attachment) == 2:          # the adapter joining the pylon to the keel, one rigid body
            (ax0, ay0), (ax1, ay1) = attachment
            ax.plot((ax0, ax1), (ay0, ay1), color="#555555", lw=5, solid_capstyle="round", zorder=2)
            ax.plot(ax0, ay0, "s", color="#555555", ms=7, zorder=2)
            ax.plot(ax1, ay1, "o", color="#555555", ms=6, zorder=4)
        for x, y in scene["markers"].values():
            ax.plot(x, y, "o", color="#d62728", ms=3, zorder=4)
        cop = scene["cop_x"]
        if cop is not None:
            fx, fy = scene["grf"]
            k = GRF_ARROW_M_PER_BW / scene["body_weight_N"]
            ax.annotate("", xy=(cop + k * fx, ground + k * fy), xytext=(cop, ground), zorder=5,
                        arrowprops=dict(arrowstyle="-|>", color="#ff7f0e", lw=2))
            ax.plot(cop, ground, "v", color="#d62728", ms=8, zorder=6, label="COP")
            ax.plot([], [], color="#ff7f0e", lw=2, label=f"GRF ({GRF_ARROW_M_PER_BW:g} m = 1 BW)")
        ax.legend(loc="upper right", fontsize=7, frameon=False)
        ax.text(0.02, 0.97, f"t = {scene['time_s']:.2f} s   stance {100 * scene['phase']:.0f} %",
                transform=ax.transAxes, va="top", fontsize=9, family="monospace")
        if scene.get("synthetic"):
            ax.text(0.98, 0.03, "SYNTHETIC DATA", transform=ax.transAxes, ha="right", va="bottom",
                    fontsize=8, color="#b00020", fontweight="bold")
        self._canvas.draw()
        rgba = np.asarray(self._canvas.buffer_rgba())
        return np.ascontiguousarray(rgba[: self.height, : self.width, :3], dtype=np.uint8)

    def show(self, frame: np.ndarray) -> None:
        """Show a frame in a window; does nothing where no display exists."""
        if not self._human:
            return
        import matplotlib.pyplot as plt

        if self._window is None:
            plt.ion()
            fig, ax = plt.subplots(figsize=(self.width / 100, self.height / 100))
            ax.set_axis_off()
            self._window = (fig, ax.imshow(frame))
        else:
            self._window[1].set_data(frame)
        self._window[0].canvas.draw_idle()
        plt.pause(1.0 / self.fps)

    def close(self) -> None:
        """Close the window, if one was opened."""
        if self._window is not None:
            import matplotlib.pyplot as plt

            plt.close(self._window[0])
            self._window = None
