"""Visualisation: wing geometry against the model's frames, the recorder's wing samples, playback
commands (one animation message), the self-contained HTML export, the live view's server life cycle
and batching, and the CPU snapshot. The headless-browser test is tests/test_viz_browser.py."""
import math
import os

import numpy as np
import pytest

from fwmav_swarm.pollination.recording import Recorder, load_recording
from fwmav_swarm.pollination.scenario import load_scenario
from fwmav_swarm.swarm import Swarm, rotation_matrices
from fwmav_swarm.pollination.task import TaskModel, generate_flowers
from fwmav_swarm.viz import scene
from fwmav_swarm.viz.playback import export_html, playback_commands
from fwmav_swarm.viz.static import VIEWER_JS

POS = [[1.0, 1.0, 0.8], [2.0, 1.2, 1.0], [1.4, 2.1, 0.6]]
FLOWERS = [{"position_m": [0.6, 2.4], "height_m": 0.5, "species": "clover"},
           {"position_m": [2.5, 2.4], "height_m": 0.4, "species": "vetch"},
           {"position_m": [2.4, 0.5], "height_m": 0.3, "species": "clover"}]


def small_scenario(**extra):
    ov = {"world.field_size_m": [3.0, 3.0], "swarm.n_vehicles": 3, "swarm.placement.mode": "explicit",
          "swarm.placement.positions_m": POS, "hives": [{"name": "pad", "position_m": [1.5, 1.5], "radius_m": 0.3}],
          "flowers.species": [{"name": "clover"}, {"name": "vetch"}], "flowers.explicit": FLOWERS,
          "flowers.patches": [], "simulation.duration_s": 1.0, "output.recording_rate_hz": 23.0}
    ov.update(extra)
    return load_scenario("hover", ov)


def record_bench(path, scn, periods=23, wing_rate_hz=None, mark_flowers=True):
    """Vehicles clamped on the bench at POS (mode bench: the body holds still, the wings flap as
    simulated at 23 Hz), recorded every control period with wing samples in between. Flower 0 gets
    pollinated and flower 1 receives pollen half-way (set by hand: no vehicle visits here)."""
    flowers = generate_flowers(scn)
    sw = Swarm(scn.load_vehicle(), n=3, mode="bench", dt=scn.dt, threads=1)
    sw.reset(positions=POS)
    sw.set_drive(vpp=2.0, vb=2.5, freq=23.0)
    task = TaskModel.from_scenario(scn, flowers)
    sub = scn.substeps
    with Recorder(path, scn, flowers, wing_rate_hz=wing_rate_hz) as rec:
        rec.record(0.0, sw, task)
        rec.sample_wings(0.0, sw)
        k = 0
        for p in range(periods):
            end = (p + 1) * sub
            while k < end:
                k_next = end if math.isinf(rec.next_wing_s) else min(end, max(k + 1, math.ceil(rec.next_wing_s / scn.dt - 1e-9)))
                sw.step(k_next - k)
                k = k_next
                if k * scn.dt >= rec.next_wing_s - 1e-12:
                    rec.sample_wings(k * scn.dt, sw)
            if mark_flowers and p == periods // 2:
                task.flower_pollinated[0] = True
                task.flower_received[0] = 1.0
                task.flower_received[1] = 0.5
            rec.record(end * scn.dt, sw, task)
    return flowers


@pytest.fixture(scope="module")
def bench_recording(tmp_path_factory):
    scn = small_scenario()
    path = tmp_path_factory.mktemp("viz") / "recording.h5"
    record_bench(path, scn)
    return scn, path


# ---------------------------------------------------------------------------------------------------- geometry
@pytest.mark.parametrize("theta,phi", [(0.0, 0.0), (0.7, 0.0), (-0.9, 0.6), (0.4, -1.1)])
def test_wing_rotation_matches_the_model_frames(theta, phi):
    """docs/model.md: span s = (sin th, +-cos th, 0), chord c = -cos ph z - sin ph t, t = a x s, a = -+z."""
    ql, qr = scene.wing_quats_xyzw(np.array([theta, theta]), np.array([phi, phi]))
    for q, sgn in ((ql, 1.0), (qr, -1.0)):
        R = rotation_matrices(np.array([[q[3], q[0], q[1], q[2]]]))[0]
        s = np.array([math.sin(theta), sgn * math.cos(theta), 0.0])
        a = np.array([0.0, 0.0, -sgn])
        t = np.cross(a, s)
        c = -math.cos(phi) * np.array([0, 0, 1.0]) - math.sin(phi) * t
        assert np.allclose(R @ [0, sgn, 0], s, atol=1e-12)          # span axis of the drawn wing
        assert np.allclose(R @ [0, 0, -1], c, atol=1e-12)           # chord: leading -> trailing edge
    assert np.allclose(scene.body_quat_xyzw([[1.0, 0.1, 0.2, 0.3]]), [[0.1, 0.2, 0.3, 1.0]])


def test_colours():
    rgb = scene.flower_rgb([0, 0, 0, 1], [0, 1, 2, 2])
    assert np.allclose(rgb[2], scene.SPECIES_RGB[0]) and np.allclose(rgb[3], scene.SPECIES_RGB[1])
    assert rgb[0].min() > rgb[1].min() > rgb[2].min()              # paler the less pollinated
    assert np.array_equal(scene.flower_state([1, 0, 0], [1.0, 0.5, 0.0]), [2, 1, 0])
    T = scene.temperature_rgb([25.0, 52.5, 80.0, 120.0])
    assert T[0, 2] > 0.9 and T[0, 0] < 0.2 and T[2, 0] > 0.9 and T[2, 2] < 0.1 and np.allclose(T[2], T[3])


# ---------------------------------------------------------------------------------------------------- recorder
def test_recorder_keeps_wing_samples_well_above_the_beat(bench_recording):
    scn, path = bench_recording
    r = load_recording(path)
    assert math.isclose(r.wing_rate_hz, 10 / scn.control_dt)       # 230 Hz at 23 Hz control
    n = len(r.wings["time"])
    assert n == pytest.approx(1.0 * r.wing_rate_hz, abs=2)       # one simulated second
    assert r.wings["theta"].shape == r.wings["phi"].shape == (n, 3, 2)
    assert np.all(np.diff(r.wings["time"]) > 0) and np.max(np.diff(r.wings["time"])) <= 1.0 / r.wing_rate_hz + scn.dt
    assert r.units["wings/theta"] == "rad"
    # the samples resolve the 23 Hz beat: the flap angle changes sign ~ twice per beat
    th = r.wings["theta"][len(r.wings["time"]) // 2:, 0, 0]
    crossings = np.count_nonzero(np.diff(np.sign(th - th.mean())) != 0)
    assert 0.8 * 23 <= crossings <= 1.2 * 23                       # half a second: 11.5 beats, 2 crossings each
    assert r.attrs["n_wing_samples"] == n


def test_recorder_without_wing_samples(tmp_path):
    scn = small_scenario()
    record_bench(tmp_path / "r.h5", scn, periods=3, wing_rate_hz=0)
    r = load_recording(tmp_path / "r.h5")
    assert r.wings == {} and r.wing_rate_hz == 0.0 and "theta" in r.vehicles
    with pytest.raises(ValueError, match="wing_rate_hz"):
        Recorder(tmp_path / "x.h5", scn, generate_flowers(scn), wing_rate_hz=-1.0)
    assert not (tmp_path / "x.h5").exists()


# ---------------------------------------------------------------------------------------------------- playback
def test_playback_is_one_animation_message_with_every_vehicle(bench_recording):
    scn, path = bench_recording
    r = load_recording(path)
    cmds, info = playback_commands(r, speed=0.1)
    anims = [c for c in cmds if c["type"] == "set_animation"]
    assert len(anims) == 1 and cmds[-1] is anims[0]
    (clip,) = anims[0]["animations"]
    names = [t["name"] for t in clip["clip"]["tracks"]]
    for j in range(3):
        v = scene.vehicle_name(j)
        assert {f"{v}.position", f"{v}.quaternion", f"{v}_wl.quaternion", f"{v}_wr.quaternion"} <= set(names)
    # flowers 0 and 1 change state once, flower 2 never
    assert "f0000_head.material.color" in names and "f0001_head.material.color" in names
    assert "f0002_head.material.color" not in names
    tr = {t["name"]: t for t in clip["clip"]["tracks"]}
    times = np.frombuffer(tr["v0001.position"]["times"].data, np.float32)
    vals = np.frombuffer(tr["v0001.position"]["values"].data, np.float32).reshape(-1, 3)
    assert times[-1] == pytest.approx((r.time[-1] - r.time[0]) / 0.1, rel=1e-6)     # slowed 10x
    assert np.allclose(vals, r.vehicles["pos"][:, 1], atol=1e-6)
    wt = np.frombuffer(tr["v0000_wl.quaternion"]["times"].data, np.float32)
    assert len(wt) == len(r.wings["time"])
    col = np.frombuffer(tr["f0000_head.material.color"]["values"].data, np.float32).reshape(-1, 3)
    assert np.allclose(col[0], scene.flower_rgb(0, 0)) and np.allclose(col[-1], scene.flower_rgb(0, 2))
    assert tr["f0000_head.material.color"]["interpolation"] == 2300
    assert info.wing_samples == len(wt) and "10.0 per 23 Hz wing beat" in info.wings
    # one node per vehicle below /meshcat/fwmav/vehicles
    nodes = {c["path"].split("/")[4] for c in cmds if c["path"].startswith(scene.ROOT + "/vehicles/")}
    assert nodes == {"v0000", "v0001", "v0002"}


def test_playback_window_decimation_and_errors(bench_recording):
    scn, path = bench_recording
    r = load_recording(path)
    cmds, info = playback_commands(r, t_from=0.2, t_to=0.6, temperature_colours=True, trails=True)
    assert info.t_from == 0.2 and info.t_to == 0.6 and info.pose_frames == np.count_nonzero((r.time >= 0.2) & (r.time <= 0.6))
    names = [t["name"] for t in cmds[-1]["animations"][0]["clip"]["tracks"]]
    assert "v0002_body.material.color" in names and any(c["path"].endswith("/trails") for c in cmds)
    # a small budget: poses decimated, wings dropped (they would alias) with the reason given
    cmds, info = playback_commands(r, max_floats=1000)
    assert info.pose_stride > 1 and info.floats <= 1000 and info.wing_samples == 0 and "not animated" in info.wings
    for kw, msg in (({"t_from": 0.8, "t_to": 0.3}, "--from < --to"), ({"t_to": 5.0}, "covers"),
                    ({"speed": 0.0}, "--speed"), ({"t_from": 0.30, "t_to": 0.31}, "widen")):
        with pytest.raises(ValueError, match=msg):
            playback_commands(r, **kw)


def test_export_html_is_self_contained(bench_recording, tmp_path):
    scn, path = bench_recording
    out, info = export_html(path, tmp_path / "run.html")
    text = out.read_text()
    js = VIEWER_JS.read_text()
    assert len(js) > 500_000 and js[:2000] in text and js[-2000:] in text     # three.js + meshcat bundle inlined
    low = text.lower()
    assert "<script src" not in low and "<link" not in low and "<iframe" not in low and "@import" not in low
    assert "new MeshCat.Viewer" in text and "handle_command_bytearray" in text
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]       # no temp file left
    from fwmav_swarm.cli import main
    assert main(["export-html", str(path), "-o", str(tmp_path / "b.html"), "--from", "0.5", "--to", "0.2"]) == 2
    assert not (tmp_path / "b.html").exists()
    assert main(["export-html", str(tmp_path / "missing.h5"), "-o", str(tmp_path / "c.html")]) == 2


# ---------------------------------------------------------------------------------------------------- live view
def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:                                    # a zombie is gone for our purpose
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"
    except OSError:
        return False


def test_live_view_one_message_per_frame_and_no_process_left():
    from fwmav_swarm.viz import LiveView

    scn = small_scenario(**{"swarm.n_vehicles": 40, "swarm.placement.mode": "grid", "swarm.placement.positions_m": []})
    flowers = generate_flowers(scn)
    sw = Swarm(scn.load_vehicle(), n=40, mode="bench", dt=scn.dt, threads=1)
    task = TaskModel.from_scenario(scn, flowers)
    view = LiveView(scn, flowers, 40, max_fps=1e6)
    pid = view._server.proc.pid
    try:
        assert view.url.startswith("http://127.0.0.1:") and _alive(pid)
        m0 = view.stats["messages"]
        for k in range(5):
            sw.step(10)
            view.update(k * 0.01, sw, task)
            view.flush()
        # one per frame for 40 vehicles, + one per vehicle whose state colour differs from the scene's
        # initial (airborne) colour, on the first frame only
        n_col = int(np.count_nonzero(np.asarray(task.status) != 0))
        assert view.stats["messages"] - m0 == 5 + n_col
        task.flower_pollinated[1] = True
        view.update(0.06, sw, task)
        view.flush()
        assert view.stats["messages"] - m0 == 7 + n_col              # + one re-coloured flower
        task.status[3] = 3                                           # crashed: re-coloured once
        view.update(0.07, sw, task)
        view.flush()
        assert view.stats["messages"] - m0 == 9 + n_col
        # the simulation's thread only copies the state: frames arriving faster than the server
        # acknowledges replace each other instead of waiting
        for k in range(50):
            view.update(0.1 + k * 0.01, sw, task)
        view.flush()
        s = view.stats
        assert s["frames"] == 57 and s["sent_frames"] + s["dropped_frames"] == 57 and s["sent_frames"] >= 8
        html = view.static_html()                                    # meshcat's own export, via the server
        assert "v0039_wl.quaternion" not in html and "MeshCat.Viewer" in html
        # throttling: a slow max_fps skips frames cheaply
        view.min_interval_s = 10.0
        view.update(0.7, sw, task)
        assert view.stats["frames"] == 57 and view.stats["updates"] == 58
    finally:
        view.close()
        view.close()
    assert not _alive(pid)


def test_live_view_unbatched_sends_per_object():
    from fwmav_swarm.viz import LiveView

    scn = small_scenario()
    flowers = generate_flowers(scn)
    sw = Swarm(scn.load_vehicle(), n=3, mode="bench", dt=scn.dt, threads=1)
    with LiveView(scn, flowers, 3, max_fps=1e6, batched=False) as view:
        m0 = view.stats["messages"]
        view.update(0.0, sw, None)
        view.flush()
        assert view.stats["messages"] - m0 == 10                     # body + 2 wings per vehicle, the clock
    assert view._server.proc.poll() is not None


# ---------------------------------------------------------------------------------------------------- snapshot
def test_render_rgb_draws_vehicles_and_flowers_where_they_are(bench_recording):
    from fwmav_swarm.viz import render_rgb

    scn, _ = bench_recording
    flowers = generate_flowers(scn)
    sw = Swarm(scn.load_vehicle(), n=3, mode="bench", dt=scn.dt, threads=1)
    sw.reset(positions=POS)
    task = TaskModel.from_scenario(scn, flowers)
    task.flower_pollinated[0] = True
    img = render_rgb(scn, flowers, sw, task, width=300, height=300)
    assert img.shape == (300, 300, 3) and img.dtype == np.uint8
    px = lambda x, y: img[int(round((1 - y / 3.0) * 299)), int(round(x / 3.0 * 299))].astype(float) / 255  # noqa: E731
    cold = scene.temperature_rgb(sw.T_case.max(axis=1))[0]
    for x, y, _ in POS:
        assert np.abs(px(x, y) - cold).max() < 0.08                    # vehicle dot (blue: cold motors)
    assert np.abs(px(0.6, 2.4) - scene.flower_rgb(0, 2)).max() < 0.08  # pollinated clover: full magenta
    assert np.abs(px(2.4, 0.5) - scene.flower_rgb(0, 0)).max() < 0.08  # unvisited clover: pale
    assert np.abs(px(0.3, 0.3) - np.array(scene.FIELD_RGB)).max() < 0.03
    with pytest.raises(ValueError, match="width"):
        render_rgb(scn, flowers, sw, task, width=3)


def test_view_serves_the_animation_after_the_objects_and_stops(bench_recording):
    """`fwmav-swarm view`: the server replays the scene to a browser that connects later; the
    animation must come after every object it animates (meshcat's own export shows the order)."""
    import base64
    import re

    import umsgpack

    from fwmav_swarm.viz.playback import view_recording

    _, path = bench_recording
    srv = view_recording(path, block=False, say=lambda m: None, speed=0.5)
    pid = srv.proc.pid
    try:
        html = srv.static_html()
        tail = html.split("new MeshCat.Viewer")[-1]
        cmds = [umsgpack.unpackb(base64.b64decode(b)) for b in re.findall(r"base64,([A-Za-z0-9+/=]+)", tail)]
        kinds = [c["type"] for c in cmds]
        assert kinds.count("set_animation") == 1
        k = kinds.index("set_animation")
        assert not [c for c in cmds[k + 1:] if c["path"].startswith(scene.ROOT)]
        assert sum(1 for c in cmds if c["type"] == "set_object" and c["path"].endswith("/body")) == 3
    finally:
        srv.close()
    assert not _alive(pid)


def test_run_view_options_need_view(tmp_path, capsys):
    from fwmav_swarm.cli import main
    assert main(["run", "hover", "--out", str(tmp_path / "o"), "--trails"]) == 2
    assert "--trails: only with --view" in capsys.readouterr().err
    assert main(["run", "hover", "--out", str(tmp_path / "o"), "--view", "--view-fps", "0"]) == 2
    assert "max_fps" in capsys.readouterr().err and not (tmp_path / "o").exists()


def test_a_killed_process_leaves_no_meshcat_server(tmp_path):
    """SIGKILL of the process that started the server (no atexit, no close) also ends the server."""
    import subprocess
    import sys
    import time

    code = ("from fwmav_swarm.viz.server import MeshcatServer; import time; s = MeshcatServer(); "
            "print(s.proc.pid, flush=True); time.sleep(60)")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        pid = int(p.stdout.readline())
        assert _alive(pid)
    finally:
        p.kill()
        p.wait()
    t0 = time.monotonic()
    while _alive(pid) and time.monotonic() - t0 < 10:
        time.sleep(0.1)
    assert not _alive(pid)


def test_live_view_failure_stops_the_view_not_the_run(capsys):
    from fwmav_swarm.viz import LiveView

    scn = small_scenario()
    flowers = generate_flowers(scn)
    sw = Swarm(scn.load_vehicle(), n=3, mode="bench", dt=scn.dt, threads=1)
    view = LiveView(scn, flowers, 3, max_fps=1e6)
    view._server.proc.kill()                  # the server dies under the view
    view._server.proc.wait()
    view._server.send = lambda *a, **k: (_ for _ in ()).throw(RuntimeError("server gone"))
    view.update(0.0, sw, None)
    view.flush()
    view.update(0.1, sw, None)                # reports once, closes the view, does not raise
    view.update(0.2, sw, None)
    assert view._closed and "live view stopped" in capsys.readouterr().err


def test_keep_view_reason():
    from fwmav_swarm.cli import keep_view_reason
    assert keep_view_reason(False, stdin_tty=True, env={}) is None                 # kept until Ctrl-C
    assert keep_view_reason(True, stdin_tty=True, env={}) == "--close-view"
    assert keep_view_reason(False, stdin_tty=True, env={"CI": "true"}) == "CI is set"
    assert keep_view_reason(False, stdin_tty=False, env={}) == "standard input is not a terminal"


def _run_with_view(tmp_path, stdin, env, extra=()):
    import subprocess
    import sys
    cmd = [sys.executable, "-m", "fwmav_swarm.cli", "run", "hover", "--duration", "0.3", "--set", "swarm.n_vehicles=1",
           "--out", str(tmp_path / "o"), "--no-progress", "--view", *extra]
    from helpers import sigint_default
    return subprocess.Popen(cmd, stdin=stdin, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, env=env, text=True,
                            preexec_fn=sigint_default)


def test_live_view_stays_open_after_the_run_until_ctrl_c(tmp_path):
    """On a terminal the live view outlives the run: its page still answers, with the overlay, until
    SIGINT; the run's summary names the playback command. Without a terminal it closes with the run."""
    import os
    import pty
    import re
    import signal
    import subprocess
    import time
    import urllib.request

    env = {k: v for k, v in os.environ.items() if k != "CI"}
    master, slave = pty.openpty()
    p = _run_with_view(tmp_path, slave, env)
    os.close(slave)
    lines, url = [], None
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 240:
            line = p.stdout.readline()
            if not line:
                break
            lines.append(line)
            if "still serving" in line:
                url = re.search(r"(http://\S+)", line).group(1)
                break
        assert url, "".join(lines)
        assert any("play it back: fwmav-swarm view " + str(tmp_path / "o" / "recording.h5") in x for x in lines)
        time.sleep(1.0)
        assert p.poll() is None                                     # still running after the run ended
        page = urllib.request.urlopen(url, timeout=10).read().decode()
        assert "fwmav-overlay" in page and "main.min.js" in page
        p.send_signal(signal.SIGINT)
        assert p.wait(timeout=30) == 0
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
        os.close(master)
    with pytest.raises(OSError):
        urllib.request.urlopen(url, timeout=5)                      # the server went with it
    q = _run_with_view(tmp_path, subprocess.DEVNULL, env)
    out, _ = q.communicate(timeout=240)
    assert q.returncode == 0 and "live view: closed with the run (standard input is not a terminal)" in out
