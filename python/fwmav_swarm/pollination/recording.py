"""Recording of a run (HDF5), summary.json and plots.

    with Recorder(out / "recording.h5", scn, task.flowers) as rec:   # temp file, renamed on success
        ... rec.record(t, swarm, task) every scn.record_every control periods ...
    r = load_recording(out / "recording.h5")          # arrays, units, the embedded Scenario
    write_summary(out / "summary.json", make_summary(scn, task, sim_seconds, wall_seconds))
    plot_trajectories(r, out / "trajectories.png"); plot_temperatures(r, out / "temperatures.png")

File layout (docs/scenarios.md, "Recording"): root attributes (format, version, scenario name, seed,
rates, the scenario as YAML twice: `scenario_yaml` with every default filled in, `scenario_source`
as written); `/vehicles/<name>` frames (T, N, ...), `/flowers/<name>` static (F, ...) and frames
(T, F), `/hives/<name>`; every dataset has `unit` and `description` attributes. Frames are buffered
(64 at a time) and appended to chunked, resizable datasets in `<name>.tmp-<pid>` beside the target, which is renamed onto
the target only when the recorder closes without error: a failed run leaves no half-written file
(and an older file of the same name untouched).

Segments (what survives a hard kill): `segment()` (the runner calls it at every checkpoint,
`simulation.checkpoint_s`) writes the frames and wing samples recorded since the previous segment as
one more complete, self-describing file `<name>.segments/segment-NNNNNN.h5` (the same layout and
attributes, plus `segment_index`, `first_frame`, `first_wing_sample`), written to a temp file, synced
and renamed into place. A SIGKILL or power loss can only lose the open temp file, so the segments
always hold the recording up to the last checkpoint; `load_recording(<name>)` reads them (joined,
`attrs["incomplete"]` True) when the closed file is missing. `close()` removes the segments once the
complete file is in place. `Recorder(..., resume=...)` (`fwmav-swarm run --resume`) starts its temp
file with the first `frames` frames and `wing_samples` wing samples of the segments (or, without
segments, of the closed file of an interrupted run) and goes on from there.

Wing samples for slowed playback (`fwmav_swarm.viz`): the frames above come at most once per control
period (one wing beat at 23 Hz), which aliases the wing motion. With `record_wings`, the recorder also
keeps `/wings/time`, `/wings/theta` and `/wings/phi` at `wing_rate_hz` (default WING_SAMPLES_PER_BEAT
samples per control period); the caller feeds them with `sample_wings(t, swarm)` whenever
`t >= rec.next_wing_s` (the runner splits its engine calls at those times).
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import __version__
from .scenario import Scenario, scenario_from_dict
from ..files import fsync_path as _fsync, save_figure_atomic, write_json_atomic

FORMAT = "fwmav-swarm recording"
VERSION = 1
SEGMENT_GLOB = "segment-*.h5"


def segments_dir(path: str | Path) -> Path:
    """The folder of a recording's segments: <path>.segments beside it."""
    path = Path(path)
    return path.with_name(path.name + ".segments")


def list_segments(path: str | Path) -> list[Path]:
    """The segment files of the recording `path`, in order (empty without segments)."""
    d = segments_dir(path)
    return sorted(d.glob(SEGMENT_GLOB)) if d.is_dir() else []

# name: (unit, description, per-vehicle trailing shape key, dtype)
VEHICLE_FIELDS: dict[str, tuple[str, str, tuple, str]] = {
    "pos": ("m", "world position of the CoM (x, y, z up)", (3,), "f8"),
    "quat": ("-", "attitude quaternion w, x, y, z, body -> world", (4,), "f8"),
    "vel": ("m/s", "world-frame velocity of the CoM", (3,), "f8"),
    "omega": ("rad/s", "angular velocity, body frame", (3,), "f8"),
    "theta": ("rad", "flap angle left, right (positive = forward)", (2,), "f4"),
    "phi": ("rad", "pitch angle left, right (positive = trailing edge back)", (2,), "f4"),
    "theta_dot": ("rad/s", "flap rate left, right", (2,), "f4"),
    "phi_dot": ("rad/s", "pitch rate left, right", (2,), "f4"),
    "T_case": ("degC", "motor case temperature left, right", (2,), "f4"),
    "T_winding": ("degC", "motor winding temperature left, right", (2,), "f4"),
    "current": ("A", "motor current left, right", (2,), "f4"),
    "voltage": ("V", "motor terminal voltage left, right", (2,), "f4"),
    "events": ("bits", "engine event bits (fwmav_swarm.EVENT_BITS, attribute event_bits)", (), "u4"),
    "status": ("enum", "task status (fwmav_swarm.task.Status, attribute status_names)", (), "i1"),
    "pollen_load": ("pollen units", "pollen carried per species (attribute species)", ("S",), "f4"),
    "visits": ("count", "completed flower visits so far", (), "i4"),
    "energy": ("J", "electrical energy drawn so far (both motors)", (), "f8"),
}
WING_FIELDS = ("theta", "phi", "theta_dot", "phi_dot")
WING_SAMPLES_PER_BEAT = 10           # default wing samples per control period (230 Hz at 23 Hz control)
WING_SAMPLE_FIELDS: dict[str, tuple[str, str]] = {
    "theta": ("rad", "flap angle left, right, at the wing sample rate (attribute rate_hz)"),
    "phi": ("rad", "pitch angle left, right, at the wing sample rate (attribute rate_hz)"),
}
FLOWER_FRAME_FIELDS: dict[str, tuple[str, str, str]] = {
    "pollinated": ("bool", "flower pollinated", "u1"),
    "pollen_received": ("pollen units", "foreign same-species pollen received", "f4"),
    "pollen_left": ("pollen units", "pollen the flower can still give", "f4"),
    "visits": ("count", "completed visits so far", "i4"),
}
FLOWER_STATIC: dict[str, tuple[str, str]] = {
    "pos": ("m", "x, y and height above the ground"),
    "species": ("index", "species index (attribute species)"),
    "radius": ("m", "visit radius"),
    "dwell": ("s", "dwell time of a visit"),
    "capacity": ("pollen units", "pollen the flower can give in total"),
    "needed": ("pollen units", "pollen that pollinates it"),
}


def _utc_now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


class Recorder:
    """Writes frames of every vehicle and flower to HDF5, atomically (see module docstring)."""

    def __init__(self, path: str | Path, scenario: Scenario, flowers, n_vehicles: int | None = None,
                 record_wings: bool | None = None, compression: str | None = None, chunk_frames: int = 64,
                 wing_rate_hz: float | None = None, resume: dict | None = None):
        """wing_rate_hz [Hz]: rate of the /wings samples (only with record_wings); None = WING_SAMPLES_PER_BEAT
        per control period; 0 = no wing samples. resume: {"frames", "wing_samples", "next_wing_s"} (the
        recorder's `state()` at a checkpoint): start from that many frames and wing samples of the
        existing segments (or closed file); raises ValueError naming the file when they hold fewer."""
        import h5py

        self.path = Path(path)
        self.scenario = scenario
        self.n = int(n_vehicles if n_vehicles is not None else scenario.swarm.n_vehicles)
        self.F = int(flowers.n)
        self.S = max(1, len(flowers.species_names))
        self.wings = scenario.output.record_wings if record_wings is None else bool(record_wings)
        comp = scenario.output.compression if compression is None else compression
        self._comp = None if comp == "none" else comp
        self.frames = 0
        self._written = 0
        self._buf: list[dict] = []
        self._chunk = max(1, int(chunk_frames))
        self._closed = False
        if wing_rate_hz is None:
            wing_rate_hz = WING_SAMPLES_PER_BEAT / scenario.control_dt
        if not (isinstance(wing_rate_hz, (int, float)) and math.isfinite(wing_rate_hz) and wing_rate_hz >= 0):
            raise ValueError(f"wing_rate_hz: expected a rate >= 0 Hz (0 = no wing samples), got {wing_rate_hz!r}")
        self.wing_rate_hz = float(wing_rate_hz) if self.wings else 0.0
        self.next_wing_s = 0.0 if self.wing_rate_hz > 0 else math.inf   # [s] simulated time of the next wing sample
        self.wing_samples = 0
        self._wbuf: list[tuple[float, np.ndarray, np.ndarray]] = []
        self._wwritten = 0
        self._flowers = flowers
        self.seg_dir = segments_dir(self.path)
        self.n_segments = 0           # segment files written (their last index)
        self._seg_frames = 0          # frames / wing samples already in segments
        self._seg_wings = 0
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.tmp = self.path.with_name(f".{self.path.name}.tmp-{os.getpid()}")
        self.f = h5py.File(self.tmp, "w")
        try:
            self._init_file(self.f, flowers, chunk_frames)
            if resume is not None:
                self._resume(resume)
            else:                   # segments of an older, unfinished recording of this name
                for old in list_segments(self.path):
                    old.unlink()
        except BaseException:
            self.abort()
            raise

    def state(self) -> dict:
        """What `resume` needs to go on from here (call after segment())."""
        return {"frames": self.frames, "wing_samples": self.wing_samples, "next_wing_s": self.next_wing_s}

    def _init_file(self, f, flowers, chunk_frames: int) -> None:
        from ..swarm import EVENT_BITS
        from .task import Status

        scn = self.scenario
        a = f.attrs
        a["format"], a["version"], a["fwmav_swarm_version"] = FORMAT, VERSION, __version__
        a["created_utc"] = _utc_now()
        a["scenario_name"] = scn.name
        a["seed"] = int(scn.simulation.seed)
        a["n_vehicles"], a["n_flowers"] = self.n, self.F
        a["dt_s"], a["control_dt_s"] = scn.dt, scn.control_dt
        a["recording_period_s"] = scn.record_every * scn.control_dt
        a["recording_rate_hz"] = 1.0 / (scn.record_every * scn.control_dt)
        a["field_size_m"] = np.asarray(scn.world.field_size_m, float)
        a["scenario_yaml"] = scn.to_yaml()
        a["scenario_source"] = scn.source_text
        a["scenario_path"] = scn.source_path
        a["units_note"] = "SI units; temperatures in degC; every dataset has a 'unit' attribute"
        v = f.create_group("vehicles")
        v.attrs["event_bits"] = json.dumps(EVENT_BITS)
        v.attrs["status_names"] = json.dumps({s.name: int(s) for s in Status})
        v.attrs["species"] = json.dumps(list(flowers.species_names))
        kw = dict(compression=self._comp) if self._comp else {}
        ch = max(1, int(chunk_frames))
        t = v.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(ch,), **kw)
        t.attrs["unit"], t.attrs["description"] = "s", "simulated time of the frame"
        for name, (unit, desc, shp, dt) in self._vehicle_fields().items():
            tail = tuple(self.S if s == "S" else s for s in shp)
            d = v.create_dataset(name, shape=(0, self.n) + tail, maxshape=(None, self.n) + tail, dtype=dt,
                                 chunks=(ch, self.n) + tail, **kw)
            d.attrs["unit"], d.attrs["description"] = unit, desc
        fl = f.create_group("flowers")
        fl.attrs["species"] = json.dumps(list(flowers.species_names))
        for name, (unit, desc) in FLOWER_STATIC.items():
            d = fl.create_dataset(name, data=np.asarray(getattr(flowers, name)))
            d.attrs["unit"], d.attrs["description"] = unit, desc
        for name, (unit, desc, dt) in FLOWER_FRAME_FIELDS.items():
            d = fl.create_dataset(f"frame_{name}", shape=(0, self.F), maxshape=(None, self.F or None), dtype=dt,
                                  chunks=(ch, max(1, self.F)), **kw)
            d.attrs["unit"], d.attrs["description"] = unit, desc + " (per frame)"
        h = f.create_group("hives")
        d = h.create_dataset("pos", data=np.asarray([list(x.position_m) + [0.0] for x in scn.hives], float))
        d.attrs["unit"], d.attrs["description"] = "m", "pad centre (on the ground)"
        d = h.create_dataset("radius", data=np.asarray([x.radius_m for x in scn.hives], float))
        d.attrs["unit"], d.attrs["description"] = "m", "pad radius"
        h.attrs["names"] = json.dumps([x.name for x in scn.hives])
        if self.wing_rate_hz > 0:
            w = f.create_group("wings")
            w.attrs["rate_hz"] = self.wing_rate_hz
            wch = max(1, 4 * ch)
            d = w.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(wch,), **kw)
            d.attrs["unit"], d.attrs["description"] = "s", "simulated time of the wing sample"
            for name, (unit, desc) in WING_SAMPLE_FIELDS.items():
                d = w.create_dataset(name, shape=(0, self.n, 2), maxshape=(None, self.n, 2), dtype="f4",
                                     chunks=(wch, self.n, 2), shuffle=bool(kw), **kw)
                d.attrs["unit"], d.attrs["description"] = unit, desc

    def _vehicle_fields(self) -> dict:
        return {k: v for k, v in VEHICLE_FIELDS.items() if self.wings or k not in WING_FIELDS}

    # ------------------------------------------------------------------ frames
    def record(self, t: float, swarm, task=None) -> None:
        """One frame from a Swarm (and the TaskModel, if given)."""
        vals: dict[str, Any] = {
            "pos": swarm.pos, "quat": swarm.quat, "vel": swarm.vel_world, "omega": swarm.omega,
            "T_case": swarm.T_case, "T_winding": swarm.T_winding, "current": swarm.current,
            "voltage": swarm.voltage, "events": swarm.events,
        }
        if self.wings:
            vals.update(theta=swarm.theta, phi=swarm.phi, theta_dot=swarm.theta_dot, phi_dot=swarm.phi_dot)
        if task is not None:
            vals.update(status=task.status, pollen_load=task.load, visits=task.visits, energy=task.energy_j,
                        pollinated=task.flower_pollinated, pollen_received=task.flower_received,
                        pollen_left=task.flower_pollen, flower_visits=task.flower_visits)
        self.record_arrays(t, **vals)

    def record_arrays(self, t: float, **arrays) -> None:
        """One frame from plain arrays named as in VEHICLE_FIELDS (vehicles) and FLOWER_FRAME_FIELDS
        (flowers; `flower_visits` for the flowers' visit counts). Missing ones are written as zeros."""
        if self._closed:
            raise RuntimeError("recorder is closed")
        try:
            frame = {"vehicles/time": np.float64(t)}
            for name, (_u, _d, shp, dt) in self._vehicle_fields().items():
                shape = (self.n,) + tuple(self.S if x == "S" else x for x in shp)
                src = arrays.get(name)
                frame[f"vehicles/{name}"] = (np.zeros(shape, dt) if src is None
                                             else np.array(src, dtype=dt).reshape(shape))
            for name, (_u, _d, dt) in FLOWER_FRAME_FIELDS.items():
                src = arrays.get("flower_visits" if name == "visits" else name)
                frame[f"flowers/frame_{name}"] = (np.zeros(self.F, dt) if src is None
                                                  else np.array(src, dtype=dt).reshape(self.F))
            self._buf.append(frame)
            self.frames += 1
            if len(self._buf) >= self._chunk:
                self._flush()
        except BaseException:
            self.abort()
            raise

    def sample_wings(self, t: float, swarm) -> None:
        """One wing sample (flap and pitch angles of every vehicle) at simulated time t [s]; sets
        next_wing_s to the following sample time. Ignored when the recorder keeps no wing samples."""
        self.sample_wing_angles(t, swarm.theta, swarm.phi)

    def next_wing_time(self, t: float) -> float:
        """The wing sample time that follows a sample taken at t [s] (inf without wing samples)."""
        if self.wing_rate_hz <= 0:
            return np.inf
        period = 1.0 / self.wing_rate_hz
        return (math.floor(t / period + 1e-6) + 1) * period

    def sample_wing_angles(self, t: float, theta, phi) -> None:
        """As sample_wings, from (N, 2) flap and pitch angle arrays [rad] (e.g. a Swarm.step_sampled
        snapshot)."""
        if self.wing_rate_hz <= 0:
            return
        if self._closed:
            raise RuntimeError("recorder is closed")
        try:
            self._wbuf.append((float(t), np.array(theta, np.float32).reshape(self.n, 2),
                               np.array(phi, np.float32).reshape(self.n, 2)))
            self.wing_samples += 1
            self.next_wing_s = self.next_wing_time(t)
            if len(self._wbuf) >= 4 * self._chunk:
                self._flush_wings()
        except BaseException:
            self.abort()
            raise

    def _flush_wings(self) -> None:
        if not self._wbuf:
            return
        m = len(self._wbuf)
        cols = {"wings/time": np.array([b[0] for b in self._wbuf]), "wings/theta": np.stack([b[1] for b in self._wbuf]),
                "wings/phi": np.stack([b[2] for b in self._wbuf])}
        _append(self.f, cols, self._wwritten)
        self._wwritten += m
        self._wbuf = []

    def _flush(self) -> None:
        """Appends the buffered frames to the datasets (one resize and write per dataset)."""
        if not self._buf:
            return
        m = len(self._buf)
        _append(self.f, {key: np.stack([fr[key] for fr in self._buf]) for key in self._buf[0]}, self._written)
        self._written += m
        self._buf = []

    # ------------------------------------------------------------------ segments (hard-kill safety)
    def segment(self) -> Path | None:
        """Writes the frames and wing samples since the previous segment as the next segment file
        (temp file, fsync, rename; see the module docstring). None when there is nothing new."""
        if self._closed:
            raise RuntimeError("recorder is closed")
        import h5py

        try:
            self._flush()
            self._flush_wings()
            if self._written == self._seg_frames and self._wwritten == self._seg_wings:
                return None
            cols = _time_columns(self.f, (self._seg_frames, self._written), (self._seg_wings, self._wwritten))
            self.seg_dir.mkdir(parents=True, exist_ok=True)
            idx = self.n_segments + 1
            dst = self.seg_dir / f"segment-{idx:06d}.h5"
            tmp = self.seg_dir / f".{dst.name}.tmp-{os.getpid()}"
            try:
                with h5py.File(tmp, "w") as g:
                    self._init_file(g, self._flowers, self._chunk)
                    _append(g, cols, 0)
                    g.attrs["segment_index"] = idx
                    g.attrs["first_frame"], g.attrs["first_wing_sample"] = self._seg_frames, self._seg_wings
                    g.attrs["n_frames"] = self._written - self._seg_frames
                    g.attrs["n_wing_samples"] = self._wwritten - self._seg_wings
                    g.attrs["closed_utc"] = _utc_now()
                _fsync(tmp)
                os.replace(tmp, dst)
                _fsync(self.seg_dir)
            finally:
                if tmp.exists():
                    tmp.unlink()
            self.n_segments = idx
            self._seg_frames, self._seg_wings = self._written, self._wwritten
            return dst
        except BaseException:
            self.abort()
            raise

    def _resume(self, state: dict) -> None:
        """Fills the fresh temp file with the recording up to a checkpoint (see __init__)."""
        import h5py

        n_fr, n_w = int(state["frames"]), int(state["wing_samples"])
        segs = list_segments(self.path)
        sources = segs if segs else ([self.path] if self.path.is_file() else [])
        if not sources and (n_fr or n_w):
            raise ValueError(f"{self.path}: neither the recording nor its segments ({self.seg_dir}) exist; "
                             f"the checkpoint needs its first {n_fr} frame(s)")
        got_f = got_w = 0
        for i, src in enumerate(sources):
            if got_f >= n_fr and got_w >= n_w:        # written after the checkpoint (then killed): dropped
                src.unlink()
                continue
            try:
                with h5py.File(src, "r") as g:
                    if g.attrs.get("format") != FORMAT:
                        raise ValueError(f"{src}: not a {FORMAT} file")
                    f0 = int(g.attrs.get("first_frame", 0))
                    w0 = int(g.attrs.get("first_wing_sample", 0))
                    if (f0, w0) != (got_f, got_w):
                        raise ValueError(f"{src}: starts at frame {f0} and wing sample {w0}, expected {got_f} "
                                         f"and {got_w} (a segment is missing)")
                    len_f, len_w = int(g["vehicles/time"].shape[0]), int(g["wings/time"].shape[0]) if "wings" in g else 0
                    nf, nw = min(len_f, n_fr - got_f), min(len_w, n_w - got_w)
                    if segs and (nf, nw) != (len_f, len_w):   # segments end at checkpoints
                        raise ValueError(f"{src}: runs past the checkpoint (frames {f0}-{f0 + len_f}, the "
                                         f"checkpoint has {n_fr}); not a segment of this run's checkpoints")
                    if self.wing_rate_hz <= 0 and nw:
                        raise ValueError(f"{src}: holds wing samples, this recorder keeps none")
                    cols = _time_columns(g, (0, nf), (0, nw) if "wings" in g else None)
            except OSError as e:
                raise ValueError(f"{src}: unreadable ({e})") from None
            _append(self.f, cols, None)
            got_f, got_w = got_f + nf, got_w + nw
            if segs:
                self.n_segments = i + 1
        if (got_f, got_w) != (n_fr, n_w):
            raise ValueError(f"{sources[0] if sources else self.path}: holds {got_f} frame(s) and {got_w} wing "
                             f"sample(s), the checkpoint needs {n_fr} and {n_w}")
        self.frames = self._written = self._seg_frames = n_fr
        self.wing_samples = self._wwritten = self._seg_wings = n_w
        self.next_wing_s = float(state["next_wing_s"])
        if segs:
            for extra in list_segments(self.path)[self.n_segments:]:
                extra.unlink()
        else:       # the closed file of an interrupted run: first into a segment, then the file goes
            self._seg_frames = self._seg_wings = 0
            self.segment()
        if self.path.exists():
            self.path.unlink()

    # ------------------------------------------------------------------ finishing
    def close(self) -> Path:
        """Finishes the file and renames it onto the target path."""
        if self._closed:
            return self.path
        try:
            self._flush()
            self._flush_wings()
        except BaseException:
            self.abort()
            raise
        self.f.attrs["n_frames"] = self.frames
        self.f.attrs["n_wing_samples"] = self.wing_samples
        self.f.attrs["closed_utc"] = _utc_now()
        self.f.close()
        self._closed = True
        os.replace(self.tmp, self.path)
        if self.seg_dir.is_dir():     # the complete file holds everything the segments held
            for p in self.seg_dir.iterdir():
                p.unlink()
            self.seg_dir.rmdir()
        return self.path

    def abort(self) -> None:
        """Drops the temp file; the target path and the segments written so far are not touched."""
        if self._closed:
            return
        self._closed = True
        try:
            self.f.close()
        except Exception:  # noqa: BLE001
            pass
        try:
            os.unlink(self.tmp)
        except FileNotFoundError:
            pass

    def __enter__(self) -> "Recorder":
        return self

    def __exit__(self, exc_type, exc, tb) -> bool:
        if exc_type is None:
            self.close()
        else:
            self.abort()
        return False


def _time_columns(f, frames: tuple[int, int], wings: tuple[int, int] | None) -> dict[str, np.ndarray]:
    """The per-frame datasets of an open recording file (vehicles/*, flowers/frame_*), rows
    frames[0]:frames[1], and the wings/* ones, rows wings[0]:wings[1] (if given and present)."""
    a, b = frames
    out = {f"vehicles/{k}": d[a:b] for k, d in f["vehicles"].items()}
    out.update({f"flowers/{k}": d[a:b] for k, d in f["flowers"].items() if k.startswith("frame_")})
    if wings is not None and "wings" in f:
        a, b = wings
        out.update({f"wings/{k}": d[a:b] for k, d in f["wings"].items()})
    return out


def _append(f, cols: dict[str, np.ndarray], at: int | None) -> None:
    """Writes rows into the resizable datasets `cols` names, starting at row `at` (None: at each
    dataset's end), growing them as needed."""
    for key, arr in cols.items():
        d = f[key]
        k0 = d.shape[0] if at is None else at
        m = len(arr)
        if m == 0:
            continue
        d.resize((k0 + m,) + d.shape[1:])
        d[k0:k0 + m] = arr


@dataclass
class Recording:
    """A recording loaded back: arrays, their units and descriptions, attributes, the Scenario."""
    path: str
    attrs: dict
    time: np.ndarray
    vehicles: dict[str, np.ndarray]
    flowers: dict[str, np.ndarray]
    hives: dict[str, np.ndarray]
    units: dict[str, str] = field(default_factory=dict)         # "vehicles/pos" -> "m"
    descriptions: dict[str, str] = field(default_factory=dict)
    species: list[str] = field(default_factory=list)
    event_bits: dict[str, int] = field(default_factory=dict)
    status_names: dict[str, int] = field(default_factory=dict)
    wings: dict[str, np.ndarray] = field(default_factory=dict)   # /wings samples: time, theta, phi (may be empty)
    wing_rate_hz: float = 0.0

    @property
    def scenario(self) -> Scenario:
        import yaml
        return scenario_from_dict(yaml.safe_load(self.attrs["scenario_yaml"]), source_path=f"{self.path}:scenario_yaml",
                                  source_text=str(self.attrs.get("scenario_source", "")))


def load_recording(path: str | Path) -> Recording:
    """Reads a recording: a recording.h5 file, or a run directory holding one. When the file is
    missing but its segments exist (a run killed hard, or one still running: see the module
    docstring), the segments are joined in order: `attrs["incomplete"]` is then True and
    `attrs["segments"]` says how many were read."""
    path = Path(path)
    if path.is_dir():
        path = path / "recording.h5"
    if path.exists() or not list_segments(path):
        return _load_file(path)
    return _load_segments(path, list_segments(path))


def _load_segments(path: Path, segs: list[Path]) -> Recording:
    parts = [_load_file(p) for p in segs]
    first = parts[0]
    n_f = n_w = 0
    for p, r in zip(segs, parts):
        f0, w0 = int(r.attrs.get("first_frame", -1)), int(r.attrs.get("first_wing_sample", -1))
        if (f0, w0) != (n_f, n_w):
            raise ValueError(f"{p}: starts at frame {f0} and wing sample {w0}, the segments before it end at "
                             f"{n_f} and {n_w} (a segment is missing)")
        n_f += len(r.time)
        n_w += len(r.wings.get("time", ()))
    cat = lambda rs, get: np.concatenate([get(r) for r in rs])  # noqa: E731
    attrs = dict(first.attrs, incomplete=True, segments=len(parts), n_frames=n_f, n_wing_samples=n_w,
                 closed_utc=parts[-1].attrs.get("closed_utc"))
    for k in ("segment_index", "first_frame", "first_wing_sample"):
        attrs.pop(k, None)
    return Recording(
        path=str(path), attrs=attrs, time=cat(parts, lambda r: r.time),
        vehicles={k: cat(parts, lambda r: r.vehicles[k]) for k in first.vehicles},
        flowers={k: (cat(parts, lambda r: r.flowers[k]) if k.startswith("frame_") else v) for k, v in first.flowers.items()},
        hives=first.hives, units=first.units, descriptions=first.descriptions, species=first.species,
        event_bits=first.event_bits, status_names=first.status_names,
        wings={k: cat(parts, lambda r: r.wings[k]) for k in first.wings}, wing_rate_hz=first.wing_rate_hz)


def _load_file(path: Path) -> Recording:
    import h5py

    with h5py.File(path, "r") as f:
        if f.attrs.get("format") != FORMAT:
            raise ValueError(f"{path}: not a {FORMAT} file (format attribute {f.attrs.get('format')!r})")
        attrs = {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}
        units, desc = {}, {}
        out = {}
        for g in ("vehicles", "flowers", "hives"):
            out[g] = {}
            for key, d in f[g].items():  # flowers: static arrays, and frame_<name> (T, F) per frame
                out[g][key] = d[()]
                units[f"{g}/{key}"] = str(d.attrs.get("unit", ""))
                desc[f"{g}/{key}"] = str(d.attrs.get("description", ""))
        v = f["vehicles"]
        rec = Recording(path=str(path), attrs=attrs, time=out["vehicles"].pop("time"), vehicles=out["vehicles"],
                        flowers=out["flowers"], hives=out["hives"], units=units, descriptions=desc,
                        species=json.loads(v.attrs["species"]), event_bits=json.loads(v.attrs["event_bits"]),
                        status_names=json.loads(v.attrs["status_names"]))
        rec.hives["names"] = np.asarray(json.loads(f["hives"].attrs["names"]))
        if "wings" in f:
            for key, d in f["wings"].items():
                rec.wings[key] = d[()]
                units[f"wings/{key}"] = str(d.attrs.get("unit", ""))
                desc[f"wings/{key}"] = str(d.attrs.get("description", ""))
            rec.wing_rate_hz = float(f["wings"].attrs.get("rate_hz", 0.0))
    return rec


# ---------------------------------------------------------------------------------------------------- summary
SUMMARY_KEYS: dict[str, str] = {
    "scenario": "scenario name",
    "seed": "simulation.seed",
    "n_vehicles": "number of vehicles",
    "sim_seconds": "simulated time [s]",
    "wall_seconds": "wall-clock time of the run [s]",
    "realtime_factor": "sim_seconds / wall_seconds",
    "flowers_total": "number of flowers",
    "flowers_pollinated": "flowers pollinated",
    "flowers_pollinated_fraction": "flowers_pollinated / flowers_total",
    "flowers_pollinated_per_min": "flowers pollinated per simulated minute",
    "visits": "completed flower visits, all vehicles",
    "collisions": "new vehicle-vehicle contacts",
    "crashes": "vehicles ended by a ground impact, a collision (if it ends vehicles) or divergence",
    "diverged": "of the crashes: engine divergence",
    "burnt_out": "vehicles ended by a motor over its thermal limit",
    "vehicles_alive": "vehicles still in the game at the end",
    "peak_case_temp_c": "highest motor case temperature of any vehicle [°C]",
    "energy_j": "electrical energy drawn by all motors [J]",
    "pollen_delivered": "foreign same-species pollen delivered [pollen units]",
    "pollen_picked_up": "pollen picked up from flowers [pollen units]",
    "pollen_carried": "pollen still carried at the end [pollen units]",
    "reward_total": "sum of all rewards",
    "fwmav_swarm_version": "package version",
    "created_utc": "when the summary was written",
}


def make_summary(scenario: Scenario, task, sim_seconds: float, wall_seconds: float, extra: dict | None = None) -> dict:
    """summary.json contents from the scenario and the TaskModel at the end of a run (SUMMARY_KEYS)."""
    c = task.counts()
    sim, wall = float(sim_seconds), float(wall_seconds)
    F = c["flowers_total"]
    out = {
        "scenario": scenario.name,
        "seed": int(scenario.simulation.seed),
        "n_vehicles": int(task.n_vehicles),
        "sim_seconds": sim,
        "wall_seconds": wall,
        "realtime_factor": sim / wall if wall > 0 else float("inf"),
        "flowers_total": F,
        "flowers_pollinated": c["flowers_pollinated"],
        "flowers_pollinated_fraction": c["flowers_pollinated"] / F if F else 0.0,
        "flowers_pollinated_per_min": c["flowers_pollinated"] / (sim / 60.0) if sim > 0 else 0.0,
        "visits": c["visits"],
        "collisions": c["collisions"],
        "crashes": c["crashes"],
        "diverged": c["diverged"],
        "burnt_out": c["burnt_out"],
        "vehicles_alive": c["vehicles_alive"],
        "peak_case_temp_c": c["peak_case_temp_c"],
        "energy_j": c["energy_j"],
        "pollen_delivered": c["pollen_delivered"],
        "pollen_picked_up": c["pollen_picked_up"],
        "pollen_carried": c["pollen_carried"],
        "reward_total": c["reward_total"],
        "fwmav_swarm_version": __version__,
        "created_utc": _utc_now(),
    }
    if extra:
        out.update(extra)
    return out


def _json_safe(x):
    if isinstance(x, dict):
        return {k: _json_safe(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_json_safe(v) for v in x]
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, (np.floating, float)):
        x = float(x)
        return x if math.isfinite(x) else None
    if isinstance(x, np.ndarray):
        return _json_safe(x.tolist())
    return x


def write_summary(path: str | Path, summary: dict) -> Path:
    """Writes summary.json atomically (temp file + rename); non-finite numbers become null."""
    return write_json_atomic(path, _json_safe(summary))


def read_summary(path: str | Path) -> dict:
    with open(path) as f:
        return json.load(f)


# summary.json "end_reason" -> words
END_REASONS = {"all_flowers_pollinated": "every flower pollinated (task.end_when_done)",
               "duration": "the scenario's duration", "no_vehicle_left": "no vehicle left",
               "interrupted": "interrupted"}


def format_summary(s: dict) -> str:
    """The readable end-of-run summary."""
    lines = [
        f"scenario {s['scenario']} (seed {s['seed']}), {s['n_vehicles']} vehicles, "
        f"{s['sim_seconds']:.1f} s simulated in {s['wall_seconds']:.1f} s (real-time factor {s['realtime_factor']:.3g})"
        + (f"; ended: {END_REASONS.get(s['end_reason'], s['end_reason'])}" if s.get("end_reason") else ""),
        f"flowers pollinated   {s['flowers_pollinated']} / {s['flowers_total']} "
        f"({100 * s.get('flowers_pollinated_fraction', 0):.0f} %, {s.get('flowers_pollinated_per_min', 0):.2f} per min)",
        f"visits               {s['visits']}",
        f"collisions           {s['collisions']}",
        f"crashes              {s['crashes']}",
        f"thermal cut-offs     {s['burnt_out']}",
        f"peak case temp       {s['peak_case_temp_c']:.1f} °C",
        f"energy used          {s['energy_j']:.1f} J",
    ]
    return "\n".join(lines)


# ---------------------------------------------------------------------------------------------------- plots
def _plt():
    import matplotlib
    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path: Path) -> Path:
    return save_figure_atomic(fig, path, dpi=110)


def plot_trajectories(rec: Recording, path: str | Path, max_vehicles: int = 400) -> Path:
    """Top view of the field: flowers by species (filled when pollinated at the end, pale when not),
    hive pads, every vehicle's path (start o, end x), in the colours of the 3D view (fwmav_swarm.colours)."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 7))
    try:
        X, Y = (rec.attrs.get("field_size_m") if "field_size_m" in rec.attrs else (None, None))
        fl = rec.flowers
        from .. import colours as C     # the colours of the 3D view (one table for every plot and view)
        pol = fl["frame_pollinated"][-1].astype(bool) if len(fl.get("frame_pollinated", [])) else np.zeros(len(fl["pos"]), bool)
        for si, name in enumerate(rec.species):
            m = fl["species"] == si
            if not np.any(m):
                continue
            ax.scatter(fl["pos"][m & ~pol, 0], fl["pos"][m & ~pol, 1], s=14, facecolors=[C.flower_rgb(si, 0)],
                       edgecolors=[C.species_rgb(si)], label=f"{name} ({int(np.sum(m & pol))}/{int(np.sum(m))} pollinated)")
            ax.scatter(fl["pos"][m & pol, 0], fl["pos"][m & pol, 1], s=14, color=[C.species_rgb(si)])
        for (hx, hy, _), r in zip(rec.hives["pos"], rec.hives["radius"]):
            ax.add_patch(plt.Circle((hx, hy), r, color=C.HIVE_RGB, alpha=0.35))
        pos = rec.vehicles["pos"]
        for i in range(min(pos.shape[1], max_vehicles)):
            ax.plot(pos[:, i, 0], pos[:, i, 1], lw=0.6, alpha=0.6, color=C.VEHICLE_RGB)
        if len(pos):
            ax.plot(pos[0, :, 0], pos[0, :, 1], "o", ms=2, color="k")
            ax.plot(pos[-1, :, 0], pos[-1, :, 1], "x", ms=3, color="k")
        if X is not None:
            ax.set_xlim(0, X)
            ax.set_ylim(0, Y)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_title(f"{rec.attrs.get('scenario_name', '')}: trajectories (o start, x end)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(loc="upper right", fontsize=7)
        return _save(fig, path)
    finally:
        plt.close(fig)


def plot_temperatures(rec: Recording, path: str | Path, limit_c: float | None = None) -> Path:
    """Motor case temperatures over time: every motor thin, the hottest per frame thick."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(8, 4))
    try:
        t = rec.time
        Tc = rec.vehicles["T_case"]
        if len(t):
            flat = Tc.reshape(len(t), -1)
            if flat.shape[1] <= 200:
                ax.plot(t, flat, lw=0.5, alpha=0.5)
            ax.plot(t, flat.max(axis=1), lw=2, color="k", label="hottest case")
            ax.plot(t, flat.mean(axis=1), lw=1.5, color="tab:blue", label="mean case")
        if limit_c is None:
            try:
                limit_c = rec.scenario.task.burnout_case_c or 80.0
            except Exception:  # noqa: BLE001
                limit_c = 80.0
        ax.axhline(limit_c, color="r", ls="--", label=f"limit {limit_c:g} °C")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("motor case temperature [°C]")
        ax.set_title(f"{rec.attrs.get('scenario_name', '')}: motor temperatures")
        ax.legend(fontsize=7)
        fig.tight_layout()
        return _save(fig, path)
    finally:
        plt.close(fig)
