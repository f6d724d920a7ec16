"""Checkpoints of `fwmav-swarm run` and `fwmav-swarm run --resume DIR` (docs/cli.md, "run").

Every `simulation.checkpoint_s` of simulated time (whole control periods), and when SIGINT or SIGTERM
ends the run early, the run directory gets

    DIR/checkpoint.pkl     the state after the last control period done: the engine (every
                           per-vehicle buffer, the drive, the parameters: Swarm.get_state), the
                           controllers (PID integrators, filters, phases), the sensors (latest frames,
                           gyro bias, noise RNG), the task model (flowers, per-vehicle status,
                           counters), the allocator, the wind field, the stepper's clocks and the
                           recorder's counters
    DIR/recording.h5.segments/segment-NNNNNN.h5   the recording up to then (recording.Recorder.segment)

both written to a temp file, synced and renamed, the segment first: a hard kill at any moment leaves
a checkpoint whose frames are all in the segments. `DIR/scenario.yaml` (the scenario as run, every
default filled in, written once at the start) and `DIR/calibration.yaml` complete a resumable run
directory. `open_resume(DIR)` checks all of it and says what is missing (`run.prepare_resume(DIR)` makes the
Job); the run then continues
from the checkpoint, and because every state and random stream is restored bit for bit, its
summary figures and recording samples equal those of the uninterrupted run with the same seed.
A run that ends normally removes its checkpoint (nothing left to resume).

The checkpoint is a Python pickle, read back with an unpickler that only builds numpy arrays, numpy
random generators, the package's own classes and a few containers; a checkpoint from another
fwmav-swarm version is refused (resume with the version that wrote it).
"""
from __future__ import annotations

import datetime as _dt
import hashlib
import io
import json
import pickle
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from ..files import write_atomic

FORMAT = "fwmav-swarm checkpoint"
VERSION = 1
CHECKPOINT_FILE = "checkpoint.pkl"
SCENARIO_FILE = "scenario.yaml"
CALIBRATION_FILE = "calibration.yaml"
SUMMARY_FILE = "summary.json"
RECORDING_FILE = "recording.h5"


class ResumeError(Exception):
    """DIR is not a resumable run directory; .problems lists what is missing or wrong."""

    def __init__(self, run_dir: str | Path, problems: list[str]):
        self.run_dir, self.problems = str(run_dir), list(problems)
        super().__init__(f"--resume {run_dir}: not a resumable run directory:\n  " + "\n  ".join(self.problems))


# ---------------------------------------------------------------------------------------------------- scenario
def scenario_text(scn) -> str:
    """The scenario as run, as YAML: every default filled in, the vehicle as its resolved file path (so
    that it loads back the same from the run directory)."""
    import yaml

    d = scn.to_dict()
    if scn.vehicle_path:
        d["swarm"]["vehicle"] = scn.vehicle_path
    head = (f"# The scenario of this run as it was run (every default filled in), written by fwmav-swarm "
            f"{__version__}.\n# `fwmav-swarm run --resume DIR` continues the run with it; do not edit.\n")
    return head + yaml.safe_dump(d, sort_keys=False)


def save_scenario(scn, out_dir: Path) -> str:
    text = scenario_text(scn)
    write_atomic(Path(out_dir) / SCENARIO_FILE, text)
    return text


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


# ---------------------------------------------------------------------------------------------------- pickling
class _NoEngine(pickle.Pickler):
    """Refuses to pickle the engine: its state goes in through Swarm.get_state (plain arrays)."""

    def persistent_id(self, obj):
        from ..swarm import Swarm
        if isinstance(obj, Swarm) or type(obj).__module__.startswith("fwmav_swarm._engine"):
            raise pickle.PicklingError(f"checkpoint: a {type(obj).__name__} is reachable from the saved objects")
        return None


_ALLOWED = {
    ("collections", "deque"), ("collections", "OrderedDict"),
    ("builtins", "set"), ("builtins", "frozenset"), ("builtins", "complex"), ("builtins", "slice"),
    ("builtins", "range"), ("builtins", "bytearray"),
    ("numpy", "dtype"), ("numpy", "ndarray"),
    ("numpy._core.numeric", "_frombuffer"), ("numpy.core.numeric", "_frombuffer"),
    ("numpy._core.multiarray", "_reconstruct"), ("numpy.core.multiarray", "_reconstruct"),
    ("numpy._core.multiarray", "scalar"), ("numpy.core.multiarray", "scalar"),
    ("scipy.spatial._ckdtree", "cKDTree"),
}
_NUMPY_RANDOM_CTORS = {"__bit_generator_ctor", "__generator_ctor", "__randomstate_ctor", "__pyx_unpickle_SeedSequence"}


class _SafeUnpickler(pickle.Unpickler):
    """Builds only numpy arrays and random generators, fwmav_swarm classes and a few containers."""

    def find_class(self, module, name):
        if (module, name) in _ALLOWED:
            return super().find_class(module, name)
        if module.startswith("numpy.random.") or module.startswith("fwmav_swarm."):
            obj = super().find_class(module, name)
            if isinstance(obj, type) or (module.startswith("numpy.random.") and name in _NUMPY_RANDOM_CTORS):
                return obj
        raise pickle.UnpicklingError(f"a checkpoint may not hold {module}.{name}")


# ---------------------------------------------------------------------------------------------------- writing
def write_checkpoint(out_dir: Path, *, k_done: int, stepper, alloc, recorder_state: dict | None,
                     scenario_yaml: str, vehicle_hash: str, wall_seconds: float) -> Path:
    """Writes DIR/checkpoint.pkl atomically (temp file, fsync, rename): the state after k_done control
    periods. Call recorder.segment() first, so that the segments hold every frame it counts."""
    st = stepper
    payload = {
        "format": FORMAT, "version": VERSION, "fwmav_swarm_version": __version__,
        "created_utc": _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "scenario_sha256": _sha(scenario_yaml), "vehicle_hash": vehicle_hash,
        "k_done": int(k_done), "sim_seconds": int(k_done) * st.control_dt,
        "wall_seconds": float(wall_seconds),
        "engine": st.swarm.get_state(),
        "stepper": {"k_sub": st.k_sub, "k": st.k, "next_frame": st.next_frame, "engine_s": st.engine_s,
                    "engine_calls": st.engine_calls},
        "recorder": recorder_state,
        "objects": {"ctl": st.ctl, "sensors": st.sensors, "task": st.task, "wind": st.wind, "flowers": st.flowers,
                    "alloc": alloc},
    }
    buf = io.BytesIO()
    _NoEngine(buf, protocol=5).dump(payload)
    return write_atomic(Path(out_dir) / CHECKPOINT_FILE, buf.getvalue(), durable=True)


def read_checkpoint(path: Path) -> dict:
    """Reads and checks a checkpoint file; raises ValueError saying what is wrong with it."""
    try:
        data = Path(path).read_bytes()
    except OSError as e:
        raise ValueError(f"{path}: cannot read ({e.strerror or e})") from None
    try:
        ck = _SafeUnpickler(io.BytesIO(data)).load()
    except Exception as e:  # noqa: BLE001  (truncated or foreign data: any unpickling error)
        raise ValueError(f"{path}: not a readable {FORMAT} ({type(e).__name__}: {e})") from None
    if not isinstance(ck, dict) or ck.get("format") != FORMAT:
        raise ValueError(f"{path}: not a {FORMAT} file")
    if ck.get("version") != VERSION:
        raise ValueError(f"{path}: checkpoint format version {ck.get('version')!r}, this fwmav-swarm reads {VERSION}")
    if ck.get("fwmav_swarm_version") != __version__:
        raise ValueError(f"{path}: written by fwmav-swarm {ck.get('fwmav_swarm_version')}, this is {__version__}; "
                         f"resume with the version that wrote it")
    need = ("k_done", "engine", "stepper", "objects", "recorder", "scenario_sha256", "vehicle_hash")
    missing = [k for k in need if k not in ck]
    if missing:
        raise ValueError(f"{path}: incomplete checkpoint (no {', '.join(missing)})")
    return ck


def restore(stepper, ck: dict):
    """Puts a checkpoint's state into a freshly built PeriodStepper (same scenario, vehicle and
    calibration); returns the allocator it holds."""
    st, o = stepper, ck["objects"]
    st.swarm.set_state(ck["engine"])
    st.ctl, st.sensors, st.task, st.wind, st.flowers = o["ctl"], o["sensors"], o["task"], o["wind"], o["flowers"]
    s = ck["stepper"]
    st.k_sub, st.k, st.next_frame = int(s["k_sub"]), int(s["k"]), float(s["next_frame"])
    st.engine_s, st.engine_calls = float(s["engine_s"]), int(s["engine_calls"])
    return o["alloc"]


# ---------------------------------------------------------------------------------------------------- resume
@dataclass
class Resume:
    """What `run` needs to continue a run: the checkpoint, the scenario (and its saved text) and the
    calibration of the run directory (pollination.run.prepare_resume makes the Job)."""
    checkpoint: dict
    scenario_yaml: str
    scenario: object = None
    calibration: object = None

    @property
    def k_done(self) -> int:
        return int(self.checkpoint["k_done"])


def finished_reason(run_dir: Path) -> str | None:
    """end_reason of a run that ended normally (summary.json, not interrupted), else None."""
    try:
        s = json.loads((Path(run_dir) / SUMMARY_FILE).read_text())
    except (OSError, ValueError):
        return None
    if isinstance(s, dict) and not s.get("interrupted") and s.get("end_reason"):
        return str(s["end_reason"])
    return None


def open_resume(run_dir: str | Path) -> Resume:
    """Checks that run_dir is a resumable run directory and returns what continues it. Raises
    ResumeError listing every problem found."""
    from ..control.calibration import Calibration
    from .recording import list_segments
    from .scenario import ScenarioError, load_scenario
    from .stepper import vehicle_hash

    d = Path(run_dir)
    if not d.is_dir():
        raise ResumeError(d, ["no such directory" if not d.exists() else "not a directory"])
    done = finished_reason(d)
    if done is not None and not (d / CHECKPOINT_FILE).exists():
        raise ResumeError(d, [f"the run there has finished ({SUMMARY_FILE}: end_reason {done!r}); nothing to resume"])
    missing = [f"{name} is missing ({what})" for name, what in (
        (SCENARIO_FILE, "the scenario as run, written when the run starts"),
        (CALIBRATION_FILE, "the vehicles' calibration"),
        (CHECKPOINT_FILE, "written every simulation.checkpoint_s of simulated time and when a run is interrupted; "
                          "a run stopped before its first checkpoint cannot be resumed"),
    ) if not (d / name).is_file()]
    if missing:
        raise ResumeError(d, missing)
    problems = []
    text = (d / SCENARIO_FILE).read_text()
    try:
        scn = load_scenario(d / SCENARIO_FILE)
    except ScenarioError as e:
        raise ResumeError(d, [f"{SCENARIO_FILE}: {e}"]) from None
    try:
        ck = read_checkpoint(d / CHECKPOINT_FILE)
    except ValueError as e:
        raise ResumeError(d, [str(e)]) from None
    if ck["scenario_sha256"] != _sha(text):
        problems.append(f"{SCENARIO_FILE} was changed after the checkpoint was written (it must stay as the run wrote it)")
    try:
        vh = vehicle_hash(scn.load_vehicle())
        if vh != ck["vehicle_hash"]:
            problems.append(f"the vehicle file {scn.vehicle_path or scn.swarm.vehicle} changed since the run started")
    except Exception as e:  # noqa: BLE001
        problems.append(f"the vehicle {scn.swarm.vehicle}: {e}")
    try:
        calib = Calibration.load(d / CALIBRATION_FILE)
        if calib.n != scn.swarm.n_vehicles:
            problems.append(f"{CALIBRATION_FILE} holds {calib.n} vehicle(s), the scenario {scn.swarm.n_vehicles}")
    except Exception as e:  # noqa: BLE001  (any unreadable calibration)
        calib = None
        problems.append(f"{CALIBRATION_FILE}: unreadable ({type(e).__name__}: {e})")
    if ck["k_done"] >= scn.n_control_steps:
        problems.append(f"the checkpoint is at the scenario's end ({ck['sim_seconds']:g} s); nothing to resume")
    rec = ck["recorder"]
    if scn.output.record and rec is not None and rec["frames"] > 0:
        if not list_segments(d / RECORDING_FILE) and not (d / RECORDING_FILE).is_file():
            problems.append(f"the recording up to the checkpoint is missing: neither {RECORDING_FILE} nor "
                            f"{RECORDING_FILE}.segments/ is there")
    if problems:
        raise ResumeError(d, problems)
    return Resume(ck, text, scn, calib)
