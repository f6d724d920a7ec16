"""Visualisation: meshcat live view, playback of recordings, self-contained HTML, RGB snapshots.

    from fwmav_swarm.viz import LiveView, render_rgb
    view = LiveView(scenario, flowers, n_vehicles)      # meshcat server on localhost; print(view.url)
    view.update(t, swarm, task); view.close()
    img = render_rgb(scenario, flowers, swarm, task)    # (480, 640, 3) uint8, matplotlib Agg

    from fwmav_swarm.viz.playback import export_html, view_recording
    export_html("runs/p1/recording.h5", "run.html")     # offline HTML with the meshcat animation

See docs/viz.md.
"""
from .live import LiveView
from .snapshot import render_rgb

__all__ = ["LiveView", "render_rgb"]
