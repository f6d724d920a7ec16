"""A picture of the swarm as an RGB array, pure CPU (matplotlib's Agg canvas: no browser, no display).

    img = render_rgb(scenario, flowers, swarm, task, width=640, height=480)   # uint8 (height, width, 3)

Top view of the field: hive pads, flowers (colour = species, paler = less pollinated, the same
colours as the meshcat scene), each vehicle as its wing span (a line across the body at its heading)
and a dot coloured by its hotter motor case (blue at ambient .. red at the burn-out limit); vehicles
that are out (crashed, burnt out) are drawn as grey crosses. Used by the environment's
render_mode="rgb_array".
"""
from __future__ import annotations

import numpy as np

from . import scene


def render_rgb(scenario, flowers, swarm, task=None, width: int = 640, height: int = 480) -> np.ndarray:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Circle

    for name, v in (("width", width), ("height", height)):
        if not (isinstance(v, (int, np.integer)) and 16 <= v <= 8192):
            raise ValueError(f"{name}: expected an integer number of pixels in [16, 8192], got {v!r}")
    X, Y = (float(x) for x in scenario.world.field_size_m)
    dpi = 100.0
    fig = Figure(figsize=(width / dpi, height / dpi), dpi=dpi)
    canvas = FigureCanvasAgg(fig)
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    fig.patch.set_facecolor((0.12, 0.12, 0.16))
    # keep the field's aspect ratio inside the image
    aspect = (width / height) / (X / Y)
    cx, cy, hx, hy = X / 2, Y / 2, X / 2 * max(1.0, aspect), Y / 2 * max(1.0, 1.0 / aspect)
    ax.set_xlim(cx - hx, cx + hx)
    ax.set_ylim(cy - hy, cy + hy)
    ax.set_axis_off()
    ax.add_patch(_field(X, Y))
    for h in scenario.hives:
        ax.add_patch(Circle(tuple(h.position_m), h.radius_m, color=scene.HIVE_RGB, zorder=1))
    if flowers.n:
        state = (scene.flower_state(task.flower_pollinated, task.flower_received) if task is not None
                 else np.zeros(flowers.n, int))
        rgb = scene.flower_rgb(flowers.species, state)
        size_pt = max(4.0, 2 * 0.1 * width / (2 * hx) * 72 / dpi)         # ~ the 0.1 m flower head
        ax.scatter(flowers.pos[:, 0], flowers.pos[:, 1], s=size_pt ** 2, c=rgb, edgecolors="k", linewidths=0.3, zorder=2)
    pos = np.asarray(swarm.pos, float)
    R = _rot(swarm.quat)
    span = scene.scenario_shape(scenario).span_m
    left = pos + span * R[:, :, 1]
    right = pos - span * R[:, :, 1]
    alive = np.ones(len(pos), bool)
    if task is not None:
        from ..pollination.task import ALIVE
        alive = np.isin(task.status, [int(s) for s in ALIVE])
    px_per_m = width / (2 * hx)
    lw = max(1.0, 0.02 * px_per_m * 72 / dpi)
    for j in np.flatnonzero(alive):
        ax.plot([left[j, 0], right[j, 0]], [left[j, 1], right[j, 1]], color=scene.WING_RGB, lw=lw, zorder=3,
                solid_capstyle="round")
    col = scene.temperature_rgb(np.max(np.asarray(swarm.T_case, float), axis=1))
    ms = max(3.0, 0.08 * px_per_m * 72 / dpi)
    ax.scatter(pos[alive, 0], pos[alive, 1], s=ms ** 2, c=col[alive], edgecolors="k", linewidths=0.4, zorder=4)
    if np.any(~alive):
        ax.scatter(pos[~alive, 0], pos[~alive, 1], s=ms ** 2, c="0.5", marker="x", zorder=4)
    canvas.draw()
    img = np.asarray(canvas.buffer_rgba())[:, :, :3].copy()
    return img


def _field(X: float, Y: float):
    from matplotlib.patches import Rectangle
    return Rectangle((0, 0), X, Y, facecolor=scene.FIELD_RGB, edgecolor=(1, 1, 1, 0.6), lw=1.0, zorder=0.5)


def _rot(q) -> np.ndarray:
    from ..swarm import rotation_matrices
    return rotation_matrices(np.asarray(q, float))
