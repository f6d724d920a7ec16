"""Playback of a recording in meshcat (`fwmav-swarm view`) and as a self-contained HTML file
(`fwmav-swarm export-html`).

    cmds, info = playback_commands(load_recording("runs/p1/recording.h5"), speed=0.1, t_from=10, t_to=12)
    export_html("runs/p1/recording.h5", "run.html", speed=1.0)
    srv = view_recording("runs/p1/recording.h5", block=False); print(srv.web_url); srv.close()

The whole run becomes one meshcat animation (play/pause, reset, a time slider and a speed factor in
the viewer's "Animations" panel): vehicle poses at the recording rate, wing flap and pitch at the wing
sample rate (`/wings`, 230 Hz by default: ~10 samples per 23 Hz wing beat, so `--speed 0.05` shows
the beats), flower colours as discrete steps when a flower receives pollen or is pollinated, and
optionally each vehicle's case-temperature colour and trails. Large runs are decimated to stay
within `max_floats` keyframe values (about 4 bytes each in the file): poses first lose every other
frame, wing samples are dropped when fewer than 4 per beat would remain (the wings then stay still and
`info["wings"]` says why).
"""
from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import scene
from .static import SceneBuffer, write_html

DEFAULT_MAX_FLOATS = 6_000_000          # keyframe values per file/view (~24 MB of Float32 before base64)
MIN_WING_SAMPLES_PER_BEAT = 4.0


@dataclass
class PlaybackInfo:
    t_from: float
    t_to: float
    speed: float
    n_vehicles: int
    n_flowers: int
    pose_frames: int
    pose_stride: int
    wing_samples: int = 0
    wing_stride: int = 0
    wings: str = ""
    floats: int = 0
    notes: list[str] = field(default_factory=list)

    def describe(self) -> str:
        s = (f"{self.n_vehicles} vehicle(s), {self.n_flowers} flower(s), t = {self.t_from:.2f} .. {self.t_to:.2f} s "
             f"at speed {self.speed:g} ({(self.t_to - self.t_from) / self.speed:.1f} s of playback); "
             f"{self.pose_frames} pose frames ({_stride_words(self.pose_stride)}), wings: {self.wings}")
        return s + "".join(f"\n  note: {n}" for n in self.notes)


def _stride_words(k: int) -> str:
    return "every recorded frame" if k == 1 else f"one recorded frame in {k}"


def _flowers_of(rec):
    from ..pollination.task import FlowerField
    fl = rec.flowers
    return FlowerField(pos=np.asarray(fl["pos"], float).reshape(-1, 3), species=np.asarray(fl["species"], int),
                       radius=np.asarray(fl["radius"], float), dwell=np.asarray(fl["dwell"], float),
                       capacity=np.asarray(fl["capacity"], float), needed=np.asarray(fl["needed"], float),
                       species_names=tuple(rec.species))


def _window(times: np.ndarray, t_from, t_to, label: str) -> tuple[float, float]:
    if len(times) == 0:
        raise ValueError(f"{label}: the recording holds no frames")
    lo, hi = float(times[0]), float(times[-1])
    a = lo if t_from is None else float(t_from)
    b = hi if t_to is None else float(t_to)
    for name, v in (("--from", a), ("--to", b)):
        if not math.isfinite(v):
            raise ValueError(f"{name}: expected a finite time [s], got {v!r}")
    if not (lo - 1e-9 <= a <= hi + 1e-9) or not (lo - 1e-9 <= b <= hi + 1e-9):
        raise ValueError(f"--from/--to: the recording {label} covers t = {lo:g} .. {hi:g} s; got {a:g} .. {b:g} s")
    if b <= a:
        raise ValueError(f"--from/--to: expected --from < --to, got {a:g} .. {b:g} s")
    return a, b


def playback_commands(rec, *, speed: float = 1.0, t_from: float | None = None, t_to: float | None = None,
                      trails: bool = False, temperature_colours: bool = False,
                      max_floats: int = DEFAULT_MAX_FLOATS) -> tuple[list[dict], PlaybackInfo]:
    """Every meshcat command of a playback: the static scene, then one set_animation."""
    if not (isinstance(speed, (int, float)) and math.isfinite(speed) and 1e-4 <= speed <= 1e4):
        raise ValueError(f"--speed: expected a playback speed factor in [1e-4, 1e4] (1 = real time, 0.05 = 20x "
                         f"slowed), got {speed!r}")
    if not (isinstance(max_floats, (int, np.integer)) and max_floats >= 1000):
        raise ValueError(f"max_floats: expected an integer >= 1000, got {max_floats!r}")
    scn = rec.scenario
    flowers = _flowers_of(rec)
    a, b = _window(rec.time, t_from, t_to, rec.path)
    sel = np.flatnonzero((rec.time >= a - 1e-9) & (rec.time <= b + 1e-9))
    if len(sel) < 2:
        raise ValueError(f"--from/--to: the window {a:g} .. {b:g} s holds {len(sel)} recorded frame(s) "
                         f"(recording period {float(rec.attrs.get('recording_period_s', 0)):g} s); widen it")
    V = rec.vehicles
    N = V["pos"].shape[1]
    per_pose = 9 + (4 if temperature_colours else 0)      # values + times of position, quaternion (and colour)
    # poses get at most half the budget; wings the rest
    pose_stride = max(1, math.ceil(len(sel) * N * per_pose / (max_floats / 2)))
    sel_p = sel[::pose_stride]
    if sel_p[-1] != sel[-1]:
        sel_p = np.append(sel_p, sel[-1])
    tt = (rec.time[sel_p] - a) / speed
    info = PlaybackInfo(a, b, float(speed), N, flowers.n, len(sel_p), pose_stride)
    if pose_stride > 1:
        info.notes.append(f"poses decimated to one recorded frame in {pose_stride} to stay within {max_floats:.3g} values; "
                          "use --from/--to for a shorter window at full rate")
    rgb = None
    temp_range = None
    if temperature_colours:
        limit = _limit_c(rec)
        amb = float(scn.world.ambient_temperature_c)
        temp_range = (amb, limit)
        rgb = scene.temperature_rgb(np.max(V["T_case"][sel_p], axis=2), amb, limit)
        info.notes.append(f"vehicle colour = hotter motor case, blue {amb:g} °C .. red {limit:g} °C")
    wt = theta = phi = None
    budget = max_floats - len(sel_p) * N * per_pose
    W = rec.wings
    beat_hz = float(scn.simulation.control_rate_hz)
    if W and len(W.get("time", [])):
        wsel = np.flatnonzero((W["time"] >= a - 1e-9) & (W["time"] <= b + 1e-9))
        rate = float(rec.wing_rate_hz)
        stride = max(1, math.ceil(len(wsel) * N * 10 / max(budget, 1)))   # 2 quaternion tracks: 4 values + time
        if len(wsel) >= 2 and rate / stride / beat_hz >= MIN_WING_SAMPLES_PER_BEAT:
            wsel = wsel[::stride]
            wt, theta, phi = (W["time"][wsel] - a) / speed, W["theta"][wsel], W["phi"][wsel]
            info.wing_samples, info.wing_stride = len(wsel), stride
            info.wings = (f"{len(wsel)} samples at {rate / stride:.0f} Hz ({rate / stride / beat_hz:.1f} per "
                          f"{beat_hz:g} Hz wing beat)")
        else:
            info.wings = (f"not animated: {len(wsel)} wing samples at {rate:.0f} Hz would leave "
                          f"{rate / stride / beat_hz:.1f} per wing beat within the budget; use a shorter --from/--to")
    elif "theta" in V:
        rate = 1.0 / float(rec.attrs.get("recording_period_s", 1.0))
        wt, theta, phi = tt, V["theta"][sel_p], V["phi"][sel_p]
        info.wing_samples, info.wing_stride = len(sel_p), pose_stride
        info.wings = f"at the recording rate only ({rate / pose_stride:.3g} Hz; no /wings samples: the beat is aliased)"
    else:
        info.wings = "not recorded (output.record_wings: false)"
    tracks = scene.vehicle_tracks(tt, V["pos"][sel_p], V["quat"][sel_p], wt, theta, phi, body_rgb=rgb)
    if rgb is None and "status" in V:       # vehicle states as discrete colours (colours.VEHICLE_STATES)
        tracks += scene.vehicle_state_tracks((rec.time[sel] - a) / speed, V["status"][sel])
    tracks.append(scene.clock_track([0.0, (b - a) / speed], [a, b]))    # the overlay's simulated time
    fl = rec.flowers
    if flowers.n and "frame_pollinated" in fl and len(fl["frame_pollinated"]):
        states = scene.flower_state(fl["frame_pollinated"][sel], fl["frame_pollen_received"][sel])
        tracks += scene.flower_tracks((rec.time[sel] - a) / speed, flowers.species, states)
    info.floats = int(sum(_n_values(tr) for tr in tracks))
    from .overlay import legend_data
    legend = legend_data(scn, flowers, mode="playback", speed=float(speed), temperature_range_c=temp_range)
    cmds = scene.static_commands(scn, flowers, N, legend=legend, t0_s=a)
    if trails:
        P = V["pos"][sel]
        cmds.append(scene.set_object(f"{scene.ROOT}/trails", scene.trail_object([P[:, j] for j in range(N)])))
    cmds.append(scene.animation_command(tracks))
    return cmds, info


def _n_values(tr: dict) -> int:
    return (len(tr["times"].data) + len(tr["values"].data)) // 4


def _limit_c(rec) -> float:
    try:
        t = rec.scenario.task.burnout_case_c
        return float(t) if t is not None else 80.0
    except Exception:  # noqa: BLE001
        return 80.0


def _load(recording):
    from ..pollination.recording import Recording, load_recording
    if isinstance(recording, Recording):
        return recording
    from ..pollination.recording import list_segments
    p = Path(recording)
    target = p / "recording.h5" if p.is_dir() else p
    if not target.is_file() and not list_segments(target):   # segments: a run killed hard (or still running)
        raise FileNotFoundError("no such file (expected a recording.h5 written by `fwmav-swarm run`, its "
                                "recording.h5.segments/ or the run directory)")
    try:
        return load_recording(recording)
    except OSError as e:
        raise ValueError(f"not an HDF5 recording written by `fwmav-swarm run` ({e})") from e


def export_html(recording, out: str | Path, **kw) -> tuple[Path, PlaybackInfo]:
    """Writes the playback as one self-contained HTML file (atomically); returns (path, info)."""
    rec = _load(recording)
    cmds, info = playback_commands(rec, **kw)
    buf = SceneBuffer()
    buf.extend(cmds)
    title = f"fwmav-swarm: {rec.attrs.get('scenario_name', '')} ({Path(rec.path).name})"
    return write_html(out, buf.html(title)), info


def view_recording(recording, *, zmq_url: str | None = None, open_browser: bool = False, block: bool = True,
                   say=print, **kw):
    """Sends the playback to a meshcat server (started on localhost unless zmq_url) and, with block,
    serves it until Ctrl-C. Returns the MeshcatServer (closed when block returns)."""
    import webbrowser

    from .server import MeshcatServer

    rec = _load(recording)
    if rec.attrs.get("incomplete"):
        say(f"{recording}: an unfinished run: playing its {rec.attrs.get('segments')} recording segment(s), "
            f"{float(rec.time[-1]) if len(rec.time) else 0.0:.1f} s (up to its last checkpoint)")
    cmds, info = playback_commands(rec, **kw)
    srv = MeshcatServer(zmq_url=zmq_url)
    try:
        t0 = time.perf_counter()
        for c in cmds:
            srv.send(c)
        say(f"playback: {info.describe()}")
        say(f"sent to meshcat in {time.perf_counter() - t0:.1f} s; open {srv.web_url}  (Animations panel: play, "
            "pause, time slider, timeScale)")
        if open_browser:
            webbrowser.open(srv.web_url, new=2)
        if block:
            import signal
            say("serving; press Ctrl-C to stop the meshcat server")

            def _term(signum, frame):
                raise KeyboardInterrupt
            main = threading.current_thread() is threading.main_thread()
            old = signal.signal(signal.SIGTERM, _term) if main else None
            try:
                while srv.running or zmq_url is not None:
                    time.sleep(0.5)
            except KeyboardInterrupt:
                pass
            finally:
                if main:
                    signal.signal(signal.SIGTERM, old)
            srv.close()
    except BaseException:
        srv.close()
        raise
    return srv
