"""Headless Chromium for exported HTML files: a screenshot, and a probe of the viewer's scene.

    exe = find_chromium()                                  # None if there is no chromium on PATH
    screenshot(exe, "run.html", "run.png", 800, 600)      # software WebGL (SwiftShader), virtual time
    info = probe(exe, "run.html", 800, 600)                # {"vehicles": N, "vehicle_px": [[x, y], ...], ...}

Chromium runs with --headless --no-sandbox --enable-unsafe-swiftshader --use-angle=swiftshader and a
virtual time budget (8 s by default: the page's clock, and so the meshcat animation, advances 8 s
without waiting for real time). Every host name resolves to nothing (--host-resolver-rules), so a
page that needs the network fails visibly. `probe` runs a copy of the page with a script that, after
`at_ms` of virtual time, counts the children of /meshcat/fwmav/vehicles in the viewer's scene tree and
pauses the animation at a given time, projects every vehicle and flower head through the viewer's
camera into pixel coordinates and renders the canvas to a PNG: positions and picture belong to the
same frame.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

FLAGS = ["--headless", "--no-sandbox", "--enable-unsafe-swiftshader", "--use-angle=swiftshader",
         "--hide-scrollbars", "--mute-audio", "--no-first-run", "--disable-gpu-sandbox"]
OFFLINE = "--host-resolver-rules=MAP * ~NOTFOUND"      # no host name (nor IP literal) resolves

_PROBE = """
<script>
setTimeout(function () {
  var out = {};
  try {
    var vs = viewer.scene_tree.find(["meshcat", "fwmav", "vehicles"]);
    var fs = viewer.scene_tree.find(["meshcat", "fwmav", "flowers"]);
    out.vehicles = Object.keys(vs.children).length;
    out.flowers = Object.keys(fs.children).length;
    var c = viewer.renderer.domElement;
    out.canvas = [c.clientWidth, c.clientHeight];
    var T = MeshCat.THREE;
    var px = function (obj) {
      var v = new T.Vector3(); obj.getWorldPosition(v); v.project(viewer.camera);
      return [(v.x + 1) / 2 * c.clientWidth, (1 - v.y) / 2 * c.clientHeight, v.z];
    };
    out.animation_duration = viewer.animator.duration;
    var t = %(seek)s; if (t < 0) t = viewer.animator.duration;
    viewer.animator.pause(); viewer.animator.seek(t); out.animation_time = t;
    var cam = %(camera)s;
    if (cam) {   // field coordinates (z up) -> the camera's frame (y up, field centre at the origin)
      var f = function (p) { return [p[0] - cam.centre[0], p[2], -(p[1] - cam.centre[1])]; };
      var e = f(cam.eye), g = f(cam.target);
      viewer.camera.position.set(e[0], e[1], e[2]); viewer.controls.target.set(g[0], g[1], g[2]);
      viewer.controls.update(); viewer.camera.updateMatrixWorld(true);
    }
    viewer.scene.updateMatrixWorld(true);
    out.window = [window.innerWidth, window.innerHeight];
    out.vehicle_px = Object.keys(vs.children).sort().map(function (k) { return px(vs.children[k].object); });
    out.flower_px = Object.keys(fs.children).sort().map(function (k) {
      return px(fs.children[k].children["head"].children["<object>"].object); });
    out.wing_quaternions = Object.keys(vs.children).sort().map(function (k) {
      var ch = vs.children[k].children;
      return [k + "_wl", k + "_wr"].map(function (w) { var q = ch[w].object.quaternion; return [q.x, q.y, q.z, q.w]; });
    });
    if (window.fwmav_overlay_tick) {   // the overlay (viz.overlay) after the seek: its text and box
      window.fwmav_overlay_tick();
      var ov = document.getElementById("fwmav-overlay"), r = ov.getBoundingClientRect();
      out.overlay = {clock: document.getElementById("fwmav-clock").textContent,
                     legend: document.getElementById("fwmav-legend").innerText,
                     box: [r.left, r.top, r.width, r.height]};
    }
    out.png = viewer.capture_image();
  } catch (e) { out.error = String(e); }
  var pre = document.createElement("pre"); pre.id = "fwmav-probe";
  pre.textContent = JSON.stringify(out); document.body.appendChild(pre);
}, %(at_ms)d);
</script>
"""


def find_chromium() -> str | None:
    for name in ("chromium", "chromium-browser", "google-chrome", "chrome"):
        exe = shutil.which(name)
        if exe:
            return exe
    return None


def _run(exe: str, args: list[str], timeout_s: float, offline: bool = True) -> subprocess.CompletedProcess:
    with tempfile.TemporaryDirectory(prefix="fwmav-chromium-") as prof:
        cmd = [exe, *FLAGS, *([OFFLINE] if offline else []), f"--user-data-dir={prof}", *args]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout_s)


def screenshot(exe: str, html: str | Path, png: str | Path, width: int = 800, height: int = 600,
               budget_ms: int = 8000, timeout_s: float = 180.0) -> Path:
    """Screenshot of a file (offline: no name resolves) or of an http:// URL (e.g. a live view)."""
    png = Path(png).resolve()
    is_url = str(html).startswith(("http://", "https://"))
    png.parent.mkdir(parents=True, exist_ok=True)
    if png.exists():
        png.unlink()
    r = _run(exe, [f"--window-size={width},{height}", f"--virtual-time-budget={budget_ms}",
                   f"--screenshot={png}", str(html) if is_url else Path(html).resolve().as_uri()], timeout_s,
             offline=not is_url)
    if not png.exists():
        raise RuntimeError(f"chromium wrote no screenshot (exit {r.returncode}): {r.stderr[-2000:]}")
    return png


def probe(exe: str, html: str | Path, width: int = 800, height: int = 600, budget_ms: int = 8000,
          at_ms: int = 7000, seek_s: float = -1.0, camera: dict | None = None, timeout_s: float = 180.0) -> dict:
    """Scene facts of the page after at_ms of virtual time, with the animation paused at seek_s
    (negative: its end): vehicle/flower counts, their pixel positions (x, y from the top left, depth),
    each vehicle's wing rotations (left, right; x, y, z, w), the overlay's clock and legend text and
    its box (left, top, width, height in CSS pixels) under `overlay`,
    and `png`, the canvas rendered right then (a data: URL; `decode_png` turns it into an array).
    camera: {"eye": (x, y, z), "target": (x, y, z), "centre": (X/2, Y/2)} in field coordinates [m]
    to look from elsewhere than the default view."""
    src = Path(html).read_text(encoding="utf-8")
    i = src.rfind("</body>")
    fd, tmp = tempfile.mkstemp(suffix=".html", prefix="fwmav-probe-", dir=Path(html).resolve().parent)
    os.close(fd)
    try:
        Path(tmp).write_text(src[:i] + _PROBE % {"at_ms": at_ms, "seek": float(seek_s), "camera": json.dumps(camera)} + src[i:], encoding="utf-8")
        r = _run(exe, [f"--window-size={width},{height}", f"--virtual-time-budget={budget_ms}", "--dump-dom",
                       Path(tmp).as_uri()], timeout_s)
    finally:
        os.unlink(tmp)
    m = re.search(r'<pre id="fwmav-probe">(.*?)</pre>', r.stdout, re.S)
    if not m:
        raise RuntimeError(f"the probe did not run (chromium exit {r.returncode}): {r.stderr[-2000:]}")
    import html as _h
    return json.loads(_h.unescape(m.group(1)))


def decode_png(data_url: str):
    """(H, W, 3) uint8 array of a data:image/png;base64 URL."""
    import base64
    import io

    import numpy as np
    from PIL import Image
    raw = base64.b64decode(data_url.split(",", 1)[1])
    return np.asarray(Image.open(io.BytesIO(raw)).convert("RGB"))
