"""How many vehicles play back smoothly: frame cost of the exported meshcat animation in headless Chromium.

    python benchmarks/viz_playback.py [--n 20,100,300,1000] [--seconds 10] [--frames 60]

For each swarm size: a synthetic recording (vehicles circling over a 20 x 20 m field at 10 Hz,
wing samples at 230 Hz; the recording content does not matter for the cost), exported with
`export_html`; then Chromium (software WebGL, SwiftShader: the CPU renders, no GPU) loads it and an
inline script times `--frames` frames of what the viewer does per displayed frame: the animation
mixer update (all keyframe tracks) and a render, forced to finish by reading a pixel back.
Prints file size, export time, and ms per frame (mixer / render) = the frame rate the viewer can
reach on this machine without a GPU.
"""
from __future__ import annotations

import argparse
import json
import math
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from fwmav_swarm.pollination.recording import Recorder
from fwmav_swarm.pollination.scenario import load_scenario
from fwmav_swarm.pollination.task import generate_flowers
from fwmav_swarm.viz import browser
from fwmav_swarm.viz.playback import export_html

BENCH_JS = """
<script>
(function () {
  var a = viewer.animator, T = a.duration, K = %(frames)d, gl = viewer.renderer.getContext();
  var px = new Uint8Array(4), tm = 0, tr = 0;
  a.pause();
  viewer.render(); gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);      // warm-up
  for (var k = 0; k < K; k++) {
    var t0 = performance.now();
    a.seek(T * (k + 0.5) / K);
    var t1 = performance.now();
    viewer.renderer.render(viewer.scene, viewer.camera);
    gl.readPixels(0, 0, 1, 1, gl.RGBA, gl.UNSIGNED_BYTE, px);
    var t2 = performance.now();
    tm += t1 - t0; tr += t2 - t1;
  }
  var pre = document.createElement("pre"); pre.id = "bench";
  pre.textContent = JSON.stringify({mixer_ms: tm / K, render_ms: tr / K, calls: viewer.renderer.info.render.calls, tracks: a.actions.length ?
      a.actions[0]._clip.tracks.length : 0, vehicles: Object.keys(viewer.scene_tree.find(["meshcat", "fwmav", "vehicles"]).children).length});
  document.body.appendChild(pre);
})();
</script>
"""


class _Wings:
    def __init__(self, n):
        self.theta = np.zeros((n, 2))
        self.phi = np.zeros((n, 2))


def synthetic_recording(path: Path, n: int, seconds: float) -> None:
    scn = load_scenario("pollination", {"swarm.n_vehicles": n, "output.recording_rate_hz": 10.0,
                                        "swarm.placement.mode": "random"})
    flowers = generate_flowers(scn)
    X, Y = scn.world.field_size_m
    rng = np.random.default_rng(1)
    c = rng.uniform(2, min(X, Y) - 2, (n, 2))
    r, w0 = rng.uniform(0.5, 1.5, n), rng.uniform(0.2, 0.6, n)
    wing = _Wings(n)
    with Recorder(path, scn, flowers, n_vehicles=n) as rec:
        for k in range(int(seconds * 10) + 1):
            t = k / 10
            a = w0 * t
            pos = np.stack([c[:, 0] + r * np.cos(a), c[:, 1] + r * np.sin(a), 1.0 + 0.2 * np.sin(a)], 1)
            yaw = a + np.pi / 2
            quat = np.stack([np.cos(yaw / 2), 0 * yaw, 0 * yaw, np.sin(yaw / 2)], 1)
            rec.record_arrays(t, pos=pos, quat=quat, T_case=np.full((n, 2), 25.0 + 4 * t))
            while rec.next_wing_s <= t + 0.1 - 1e-9 and k < int(seconds * 10):
                tw = rec.next_wing_s
                wing.theta[:] = 0.9 * math.sin(2 * math.pi * 23 * tw)
                wing.phi[:] = 0.6 * math.cos(2 * math.pi * 23 * tw)
                rec.sample_wings(tw, wing)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", default="20,100,300,1000", help="swarm sizes, comma separated")
    p.add_argument("--seconds", type=float, default=10.0, help="recorded seconds")
    p.add_argument("--frames", type=int, default=60, help="frames timed per size")
    p.add_argument("--window", default="1280,720", help="browser window size W,H [px]")
    a = p.parse_args(argv)
    exe = browser.find_chromium()
    if exe is None:
        print("no chromium on PATH", file=sys.stderr)
        return 2
    print(f"{'N':>6} {'html MB':>8} {'export s':>8} {'wings':>40} {'mixer ms':>9} {'render ms':>9} {'fps':>6}")
    with tempfile.TemporaryDirectory() as d:
        d = Path(d)
        for n in (int(x) for x in a.n.split(",")):
            synthetic_recording(d / f"r{n}.h5", n, a.seconds)
            t0 = time.perf_counter()
            html, info = export_html(d / f"r{n}.h5", d / f"r{n}.html")
            t_exp = time.perf_counter() - t0
            src = html.read_text()
            i = src.rfind("</body>")
            (d / "b.html").write_text(src[:i] + BENCH_JS % {"frames": a.frames} + src[i:])
            with tempfile.TemporaryDirectory() as prof:
                r = subprocess.run([exe, *browser.FLAGS, f"--user-data-dir={prof}", f"--window-size={a.window}",
                                    "--dump-dom", (d / "b.html").as_uri()], capture_output=True, text=True, timeout=1800)
            m = re.search(r'<pre id="bench">(.*?)</pre>', r.stdout, re.S)
            if not m:
                print(f"{n:>6} benchmark did not run: {r.stderr[-500:]}")
                continue
            b = json.loads(m.group(1))
            ms = b["mixer_ms"] + b["render_ms"]
            print(f"{n:>6} {html.stat().st_size / 1e6:8.1f} {t_exp:8.1f} {info.wings[:40]:>40} {b['mixer_ms']:9.2f} "
                  f"{b['render_ms']:9.2f} {1000 / ms:6.1f}   (vehicles in tree {b['vehicles']}, tracks {b['tracks']}, draw calls {b['calls']})",
                  flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
