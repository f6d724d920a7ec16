"""The page overlay of every view (live, playback, exported HTML): a legend and a simulated-time readout.

    legend = legend_data(scenario, flowers, mode="playback", speed=0.05)   # plain dict (JSON/msgpack)
    scene.static_commands(scenario, flowers, n, legend=legend)            # stored on the clock node
    page_html(title)                                                      # the meshcat page with the overlay

The overlay is HTML drawn over meshcat's canvas by OVERLAY_JS. It reads everything from the scene, so
one script serves the exported file and the pages of the meshcat server (live view, `view`):

- the legend from the property `fwmav_legend` of the clock node /meshcat/fwmav/fwmav_clock (sent once
  with the static scene: species colours, flower states, vehicle states or the temperature scale);
- the simulated time from that node's position.x, which the animation moves (playback: one linear
  track from the window's start to its end; live: each frame's track from the previous to the current
  time). So the readout is the simulated time of what is drawn, also when paused or scrubbed.

Colours come from fwmav_swarm.colours (the table every plot uses).
"""
from __future__ import annotations

import html as _html

from .. import colours as C
from .scene import CLOCK_NODE, MARKER_PX


def legend_data(scenario, flowers=None, *, mode: str = "playback", speed: float | None = None,
                temperature_range_c: tuple[float, float] | None = None, title: str | None = None) -> dict:
    """What the legend shows: the scenario's species (name, colour), the flower states of the first
    species, the vehicle colours (states, or the case-temperature scale when temperature_range_c),
    the marker size and the view's mode ("live" or "playback", with its speed factor)."""
    if mode not in ("live", "playback"):
        raise ValueError(f"mode: expected 'live' or 'playback', got {mode!r}")
    names = list(getattr(flowers, "species_names", ()) or [s.name for s in scenario.flowers.species])
    d = {"title": title or str(scenario.name), "mode": mode,
         "species": [[str(n), C.css(C.species_rgb(k))] for k, n in enumerate(names)],
         "flower_states": [["unvisited", C.css(C.flower_rgb(0, 0))], ["pollen received", C.css(C.flower_rgb(0, 1))],
                           ["pollinated", C.css(C.flower_rgb(0, 2))]],
         "marker_px": float(MARKER_PX)}
    if temperature_range_c is not None:
        lo, hi = (float(x) for x in temperature_range_c)
        d["temperature"] = {"lo_c": lo, "hi_c": hi,
                            "stops": [C.css(C.temperature_rgb(lo + f * (hi - lo), lo, hi)) for f in (0, 1 / 3, 2 / 3, 1)]}
    else:
        d["vehicle_states"] = [[label, C.css(rgb)] for label, _, rgb in C.VEHICLE_STATES]
    if speed is not None:
        d["speed"] = float(speed)
    return d


OVERLAY_CSS = """
#fwmav-overlay { position: absolute; left: 8px; top: 8px; z-index: 10; pointer-events: none;
  font: 13px/1.35 sans-serif; color: #f4f4f4; background: rgba(20, 22, 28, 0.78); padding: 8px 10px;
  border-radius: 6px; }
#fwmav-overlay div { white-space: nowrap; }
#fwmav-clock { font: bold 18px/1.2 monospace; margin-bottom: 4px; }
#fwmav-overlay .sw { display: inline-block; width: 11px; height: 11px; margin-right: 5px; vertical-align: -1px;
  border: 1px solid rgba(0, 0, 0, 0.6); }
#fwmav-overlay .rd { border-radius: 50%; }
#fwmav-overlay .h { margin-top: 5px; font-weight: bold; }
#fwmav-overlay .bar { display: inline-block; width: 120px; height: 10px; vertical-align: -1px; margin: 0 4px; }
"""

OVERLAY_JS = """
(function () {
  var box = document.createElement("div"); box.id = "fwmav-overlay";
  box.innerHTML = '<div id="fwmav-clock">t = 0.00 s</div><div id="fwmav-legend"></div>';
  document.body.appendChild(box);
  var clock = document.getElementById("fwmav-clock"), legend = document.getElementById("fwmav-legend");
  var shown = null;
  function esc(s) { var d = document.createElement("div"); d.textContent = String(s); return d.innerHTML; }
  function sw(c, round) { return '<span class="sw' + (round ? ' rd' : '') + '" style="background:' + c + '"></span>'; }
  function draw(L) {
    var h = '<div>' + esc(L.title) + (L.mode === "live" ? " (live)" : "") + '</div>';
    if (L.speed !== undefined) h += '<div>playback at ' + esc(L.speed) + ' x real time</div>';
    h += '<div class="h">flowers: species</div>';
    L.species.forEach(function (s) { h += '<div>' + sw(s[1], true) + esc(s[0]) + '</div>'; });
    h += '<div class="h">flowers: state (paler = less)</div><div>';
    L.flower_states.forEach(function (s) { h += sw(s[1], true) + esc(s[0]) + ' '; });
    h += '</div><div class="h">vehicles (square marker ' + esc(L.marker_px) + ' px at the CoM)</div>';
    if (L.temperature) {
      var T = L.temperature;
      h += '<div>hotter motor case: ' + esc(T.lo_c) + ' &deg;C<span class="bar" style="background:linear-gradient(to right,'
           + T.stops.join(",") + ')"></span>' + esc(T.hi_c) + ' &deg;C</div>';
    } else {
      L.vehicle_states.forEach(function (s) { h += '<div>' + sw(s[1], false) + esc(s[0]) + '</div>'; });
    }
    if (L.ended) h += '<div class="h">' + esc(L.ended) + '</div>';
    legend.innerHTML = h;
  }
  function tick() {
    try {
      var n = viewer.scene_tree.find(["meshcat", "fwmav", "%(clock)s"]).object;
      var L = n.fwmav_legend;
      if (L !== undefined) {
        var key = JSON.stringify(L);
        if (key !== shown) { draw(L); shown = key; }
      }
      clock.textContent = "t = " + n.position.x.toFixed(2) + " s simulated";
    } catch (e) { clock.textContent = "t = ?"; }
  }
  window.fwmav_overlay_tick = tick;
  function frame() { tick(); requestAnimationFrame(frame); }   // every rendered frame, as the viewer's loop
  requestAnimationFrame(frame);
  setInterval(tick, 250);                                      // and when no frame is drawn (hidden tab)
  tick();
})();
""".replace("%(clock)s", CLOCK_NODE)


_PAGE = """<!DOCTYPE html>
<html>
<head><meta charset="utf-8"><title>{title}</title>
<style>body {{ margin: 0; }} #meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}{css}</style>
</head>
<body>
<div id="meshcat-pane"></div>
<script type="text/javascript" src="../static/main.min.js"></script>
<script>
var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
try {{ viewer.connect(); }} catch (e) {{ console.info("Not connected to the meshcat websocket server: ", e); }}
</script>
<script>{js}</script>
</body>
</html>
"""


def page_html(title: str = "fwmav-swarm") -> str:
    """The meshcat server's page with the overlay (served at /fwmav/ by viz.meshcat_page)."""
    return _PAGE.format(title=_html.escape(title), css=OVERLAY_CSS, js=OVERLAY_JS)


def ended_command(text: str, legend: dict) -> dict:
    """A legend update (e.g. "run ended at 120.0 s: all flowers pollinated") for a live view kept open."""
    from .scene import ROOT, set_property
    return set_property(f"{ROOT}/{CLOCK_NODE}", "fwmav_legend", dict(legend, ended=str(text)))


__all__ = ["legend_data", "page_html", "ended_command", "OVERLAY_JS", "OVERLAY_CSS"]
