"""Nothing lost: checkpoints, recording segments and `fwmav-swarm run --resume DIR` (issue 16).

- the engine's whole state (Swarm.get_state / set_state) restores bit for bit;
- recording segments: what was segmented stays readable when the recorder never closes (a hard
  kill), and a recorder resumed from them writes the same arrays as one that never stopped;
- real subprocesses of `fwmav-swarm run quick` (4 vehicles, checkpoint every 2 s simulated):
  SIGKILL after a checkpoint leaves a readable recording up to the last checkpoint, SIGINT leaves
  an interrupted summary; --resume then completes either run, and its summary figures and every
  recording array equal those of the uninterrupted run with the same seed exactly (SIGTERM too);
- --resume says what is missing in a directory that is not a resumable run; a finished run has
  nothing to resume; a fresh run refuses a directory holding an unfinished one; a sweep's kept run
  directory with a checkpoint is continued by the sweep task.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from fwmav_swarm import Swarm, Vehicle
from fwmav_swarm import _engine
from fwmav_swarm.cli import main
from fwmav_swarm.pollination.checkpoint import CHECKPOINT_FILE, ResumeError, open_resume, read_checkpoint
from fwmav_swarm.pollination.recording import Recorder, list_segments, load_recording
from fwmav_swarm.pollination.scenario import ScenarioError, load_scenario
from fwmav_swarm.pollination.task import generate_flowers

DURATION, CHECKPOINT = 8.0, 2.0
ARGS = ["quick", "--duration", str(DURATION), "--set", "task.end_when_done=false",
        "--set", f"simulation.checkpoint_s={CHECKPOINT}", "--no-progress"]
# summary.json keys that measure wall-clock time or name the run, not the simulation
NOT_COMPARED = {"wall_seconds", "realtime_factor", "loop_wall_seconds", "loop_realtime_factor", "engine_seconds",
                "vehicle_substeps_per_s", "created_utc", "out_dir", "resumed_from_s"}


# ---------------------------------------------------------------------------------------------------- engine
def test_swarm_state_restores_bit_for_bit():
    v = Vehicle.load()
    a = Swarm(v, n=3, variation_seed=4)
    a.set_drive(vpp=[[9.0, 9.2], [8.8, 9.0], [9.1, 9.1]], vb=2.6, freq=23.0, current_loop=[True, False, True])
    a.set_wind([[0.3, 0.0, 0.0]] * 3)
    a.step(700)
    st = a.get_state()
    assert set(st["buffers"]) == set(_engine.ENGINE_BUFFERS)
    b = Swarm(v, n=3, variation_seed=5)              # other parameters: set_state brings a's back
    b.set_state(st)
    a.step(900)
    b.step(900)
    for k in _engine.ENGINE_BUFFERS:
        assert np.array_equal(getattr(a._e, k), getattr(b._e, k)), k
    assert a.time[0] > 0.3 and not np.array_equal(a.pos, st["buffers"]["pos"])    # it did move on
    bad = dict(st, buffers={k: v for k, v in st["buffers"].items() if k != "cl_integral"})
    with pytest.raises(ValueError, match="cl_integral"):
        b.set_state(bad)
    with pytest.raises(ValueError, match="state of 2 vehicle"):
        Swarm(v, n=2).set_state(st)


# ---------------------------------------------------------------------------------------------------- recording
def _frame(rng, n, F):
    return dict(pos=rng.normal(size=(n, 3)), T_case=rng.normal(size=(n, 2)), visits=rng.integers(0, 9, n),
                pollinated=rng.integers(0, 2, F), pollen_left=rng.normal(size=F))


def test_segments_survive_an_unclosed_recorder_and_resume_to_the_same_arrays(tmp_path):
    scn = load_scenario("quick")
    flowers = generate_flowers(scn)
    n, F = scn.swarm.n_vehicles, flowers.n
    rng = np.random.default_rng(3)
    frames = [_frame(rng, n, F) for _ in range(150)]
    wings = [(rng.normal(size=(n, 2)), rng.normal(size=(n, 2))) for _ in range(400)]

    def feed(rec, fr, wg, t0f, t0w):
        for i, f in enumerate(fr):
            rec.record_arrays(0.1 * (t0f + i), **f)
        for i, (th, ph) in enumerate(wg):
            rec.sample_wing_angles(0.01 * (t0w + i), th, ph)

    ref = Recorder(tmp_path / "ref" / "recording.h5", scn, flowers, wing_rate_hz=100.0)
    feed(ref, frames, wings, 0, 0)
    ref.close()
    path = tmp_path / "run" / "recording.h5"
    rec = Recorder(path, scn, flowers, wing_rate_hz=100.0, chunk_frames=16)
    feed(rec, frames[:70], wings[:180], 0, 0)
    rec.segment()
    feed(rec, frames[70:100], wings[180:260], 70, 180)
    rec.segment()
    state = rec.state()
    feed(rec, frames[100:120], wings[260:300], 100, 260)   # after the last segment: lost in a hard kill
    rec.f.flush()                                           # ... no close: the process dies here
    assert [p.name for p in list_segments(path)] == ["segment-000001.h5", "segment-000002.h5"]
    got = load_recording(path.parent)                       # the run directory works as well
    want = load_recording(tmp_path / "ref" / "recording.h5")
    assert got.attrs["incomplete"] and got.attrs["segments"] == 2 and len(got.time) == 100
    assert np.array_equal(got.time, want.time[:100]) and np.array_equal(got.wings["theta"], want.wings["theta"][:260])
    for k in want.vehicles:
        assert np.array_equal(got.vehicles[k], want.vehicles[k][:100]), k
    assert np.array_equal(got.flowers["frame_pollen_left"], want.flowers["frame_pollen_left"][:100])
    rec.f.close()
    # a resumed recorder starts from the segments and ends with the arrays of the one that never stopped
    res = Recorder(path, scn, flowers, wing_rate_hz=100.0, resume=state)
    feed(res, frames[100:], wings[260:], 100, 260)
    res.close()
    assert not list_segments(path) and not path.with_name("recording.h5.segments").exists()
    fin = load_recording(path)
    assert "incomplete" not in fin.attrs and len(fin.time) == 150
    for g in ("vehicles", "flowers", "wings"):
        for k, a in getattr(want, g).items():
            assert np.array_equal(getattr(fin, g)[k], a), (g, k)
    with pytest.raises(ValueError, match="frame"):          # the checkpoint needs more than is there
        Recorder(tmp_path / "none" / "recording.h5", scn, flowers, resume=dict(state, frames=5))


# ---------------------------------------------------------------------------------------------------- real runs
def _cli(*args, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "fwmav_swarm.cli", "run", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=dict(os.environ, PYTHONUNBUFFERED="1"), **kw)


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The uninterrupted run (it also calibrates once; the other runs reuse its calibration)."""
    out = tmp_path_factory.mktemp("ref") / "run"
    p = _cli(*ARGS, "--out", str(out))
    o, e = p.communicate(timeout=600)
    assert p.returncode == 0, o + e
    assert not (out / CHECKPOINT_FILE).exists() and not list_segments(out / "recording.h5")  # finished: cleaned up
    return out


def _start_with_calibration(ref: Path, out: Path) -> subprocess.Popen:
    out.mkdir(parents=True)
    shutil.copy(ref / "calibration.yaml", out / "calibration.yaml")   # reused: same vehicles and seed
    return _cli(*ARGS, "--out", str(out))


def _wait_for_checkpoint(p: subprocess.Popen, out: Path) -> None:
    t0 = time.time()
    while not (out / CHECKPOINT_FILE).exists():
        assert p.poll() is None, p.communicate()
        assert time.time() - t0 < 300, "no checkpoint written"
        time.sleep(0.05)


def _assert_same_run(ref: Path, out: Path) -> None:
    a, b = json.loads((ref / "summary.json").read_text()), json.loads((out / "summary.json").read_text())
    assert b["resumed_from_s"] > 0 and not b["interrupted"] and b["end_reason"] == "duration"
    assert {k: v for k, v in a.items() if k not in NOT_COMPARED} == {k: v for k, v in b.items() if k not in NOT_COMPARED}
    ra, rb = load_recording(ref / "recording.h5"), load_recording(out / "recording.h5")
    assert len(ra.time) == len(rb.time) and len(ra.wings["time"]) > 0
    for g in ("vehicles", "flowers", "wings"):
        for k, arr in getattr(ra, g).items():
            assert np.array_equal(arr, getattr(rb, g)[k]), (g, k)
    assert not (out / CHECKPOINT_FILE).exists() and not list_segments(out / "recording.h5")
    assert not list(out.glob(".recording.h5.tmp*"))


@pytest.mark.slow
def test_sigkill_keeps_the_recording_to_the_last_checkpoint_and_resume_completes_it(reference, tmp_path):
    out = tmp_path / "killed"
    p = _start_with_calibration(reference, out)
    _wait_for_checkpoint(p, out)
    # killed at once: 0.7 s later the faster engine had run 8 s of this scenario in CI (no kill)
    assert p.poll() is None, "the run ended before it could be killed"
    p.send_signal(signal.SIGKILL)
    p.communicate(timeout=60)
    assert p.returncode == -signal.SIGKILL
    assert not (out / "summary.json").exists() and not (out / "recording.h5").exists()
    ck = read_checkpoint(out / CHECKPOINT_FILE)
    rec = load_recording(out)                        # the segments: up to the last checkpoint or one past it
    ref = load_recording(reference / "recording.h5")
    n, m = ck["recorder"]["frames"], len(rec.time)
    # the segment is written before the checkpoint, so a kill between the two leaves one segment more
    # than the checkpoint counts (measured in CI: 70 frames against 47); --resume drops it
    assert rec.attrs["incomplete"] and 0 < n <= m < len(ref.time)
    assert ck["sim_seconds"] < rec.time[-1] + 1.0 / scn_rate(ref)
    for k, arr in ref.vehicles.items():
        assert np.array_equal(rec.vehicles[k], arr[:m]), k
    assert main(["export-html", str(out), "-o", str(tmp_path / "killed.html")]) == 0   # the playback reads it too
    assert (tmp_path / "killed.html").stat().st_size > 10000
    q = _cli("--resume", str(out), "--no-progress")
    o, e = q.communicate(timeout=600)
    assert q.returncode == 0, o + e
    assert "resuming" in e
    _assert_same_run(reference, out)


def scn_rate(rec) -> float:
    return float(rec.attrs["recording_rate_hz"])


@pytest.mark.slow
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_signal_then_resume_equals_the_uninterrupted_run(reference, tmp_path, sig):
    out = tmp_path / "interrupted"
    p = _start_with_calibration(reference, out)
    _wait_for_checkpoint(p, out)
    p.send_signal(sig)
    o, e = p.communicate(timeout=300)
    assert p.returncode == 128 + int(sig), o + e
    assert f"--resume {out}" in e
    s = json.loads((out / "summary.json").read_text())
    assert s["interrupted"] and 0 < s["sim_seconds"] < DURATION
    assert read_checkpoint(out / CHECKPOINT_FILE)["sim_seconds"] == pytest.approx(s["sim_seconds"], abs=1e-9)
    assert load_recording(out / "recording.h5").time[-1] == pytest.approx(s["sim_seconds"], abs=1e-9)
    q = _cli("--resume", str(out), "--no-progress")
    o, e = q.communicate(timeout=600)
    assert q.returncode == 0, o + e
    _assert_same_run(reference, out)


@pytest.mark.slow
def test_resume_says_what_is_missing_or_wrong(reference, tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ResumeError) as e:
        open_resume(empty)
    text = str(e.value)
    assert all(f in text for f in ("scenario.yaml", "calibration.yaml", "checkpoint.pkl"))
    with pytest.raises(ResumeError, match="finished"):
        open_resume(reference)
    with pytest.raises(ResumeError, match="no such directory"):
        open_resume(tmp_path / "nope")
    assert main(["run", "--resume", str(empty)]) == 2
    assert "checkpoint.pkl is missing" in capsys.readouterr().err
    assert main(["run", "quick", "--resume", str(empty)]) == 2
    assert "SCENARIO" in capsys.readouterr().err
    # an interrupted run whose scenario.yaml was edited afterwards
    out = tmp_path / "edited"
    p = _start_with_calibration(reference, out)
    _wait_for_checkpoint(p, out)
    p.send_signal(signal.SIGINT)
    p.communicate(timeout=300)
    assert open_resume(out).k_done > 0
    with pytest.raises(ScenarioError, match="unfinished run"):   # a fresh run does not overwrite it
        from fwmav_swarm.pollination.run import prepare
        prepare("quick", {"duration": 3}, out_dir=out)
    scn_file = out / "scenario.yaml"
    scn_file.write_text(scn_file.read_text().replace("seed: 1\n", "seed: 2\n", 1))
    with pytest.raises(ResumeError, match="scenario.yaml was changed"):
        open_resume(out)
    (out / CHECKPOINT_FILE).write_bytes(b"\x80\x05garbage")
    with pytest.raises(ResumeError, match="not a readable"):
        open_resume(out)


class _StopAt:
    """A 'live view' that sends this process SIGINT once the run reaches t_s: an interruption at an
    exact simulated time, in-process."""

    def __init__(self, t_s: float):
        self.t_s, self.sent = t_s, False

    def update(self, t, swarm, task):
        if t >= self.t_s and not self.sent:
            self.sent = True
            signal.raise_signal(signal.SIGINT)


@pytest.mark.slow
def test_sweep_task_continues_a_kept_run_from_its_checkpoint(reference, tmp_path):
    from fwmav_swarm.pollination.run import prepare, run
    from fwmav_swarm.sweep.task import run_scenario

    out = tmp_path / "sweep-run"
    out.mkdir()
    shutil.copy(reference / "calibration.yaml", out / "calibration.yaml")
    overrides = {"duration": DURATION, "task.end_when_done": False, "simulation.checkpoint_s": CHECKPOINT}
    job = prepare("quick", overrides, out_dir=out, progress=False)
    job.log = lambda m: None
    s1 = run(job, view=_StopAt(3.0))
    assert s1["interrupted"] and s1["sim_seconds"] == pytest.approx(3.0, abs=0.05)
    s2 = run_scenario(job.scenario, out)
    assert s2["resumed_from_s"] == pytest.approx(s1["sim_seconds"])
    _assert_same_run(reference, out)


# ---------------------------------------------------------------------------------------------------- validation
def test_checkpoint_interval_is_validated_and_rounded_to_control_periods():
    with pytest.raises(ScenarioError, match="simulation.checkpoint_s"):
        load_scenario("quick", {"simulation.checkpoint_s": 0})
    with pytest.raises(ScenarioError, match="simulation.checkpoint_s"):
        load_scenario("quick", {"simulation.checkpoint_s": "often"})
    scn = load_scenario("quick", {"simulation.checkpoint_s": 1.0})
    assert scn.checkpoint_every == round(1.0 / scn.control_dt) == 23
    assert load_scenario("quick", {"simulation.checkpoint_s": 1e-3}).checkpoint_every == 1
    assert load_scenario("quick").simulation.checkpoint_s == 30.0


class _Evil:
    def __reduce__(self):
        return (os.system, ("echo owned",))


def test_checkpoint_reader_builds_nothing_but_data(tmp_path):
    import pickle

    from fwmav_swarm.pollination import checkpoint as ckm
    p = tmp_path / "checkpoint.pkl"
    p.write_bytes(pickle.dumps({"format": ckm.FORMAT, "version": ckm.VERSION, "x": _Evil()}, protocol=5))
    with pytest.raises(ValueError, match="may not hold"):
        read_checkpoint(p)
    good = {"format": ckm.FORMAT, "version": ckm.VERSION, "fwmav_swarm_version": "0.0.0-other",
            "rng": np.random.default_rng(7), "a": np.arange(3.0)}
    p.write_bytes(pickle.dumps(good, protocol=5))
    with pytest.raises(ValueError, match="written by fwmav-swarm 0.0.0-other"):
        read_checkpoint(p)
    from fwmav_swarm import __version__
    p.write_bytes(pickle.dumps(dict(good, fwmav_swarm_version=__version__), protocol=5))
    with pytest.raises(ValueError, match="incomplete checkpoint"):   # numpy data and generators load; keys checked
        read_checkpoint(p)


@pytest.mark.slow
def test_averaged_fidelity_run_resumes_to_the_same_run(tmp_path):
    """simulation.fidelity: averaged (AveragedSwarm.get_state / set_state): SIGINT after a checkpoint,
    then --resume, equals the uninterrupted averaged run."""
    args = ["quick", "--duration", "40", "--set", "task.end_when_done=false", "--set", "simulation.checkpoint_s=2",
            "--set", "simulation.fidelity=averaged", "--no-progress"]
    ref = tmp_path / "ref"
    p = _cli(*args, "--out", str(ref))
    o, e = p.communicate(timeout=600)
    assert p.returncode == 0, o + e
    out = tmp_path / "interrupted"
    out.mkdir()
    shutil.copy(ref / "calibration.yaml", out / "calibration.yaml")
    p = _cli(*args, "--out", str(out))
    _wait_for_checkpoint(p, out)
    p.send_signal(signal.SIGINT)
    o, e = p.communicate(timeout=300)
    assert p.returncode == 130, o + e
    assert 0 < json.loads((out / "summary.json").read_text())["sim_seconds"] < 40
    q = _cli("--resume", str(out), "--no-progress")
    o, e = q.communicate(timeout=600)
    assert q.returncode == 0, o + e
    _assert_same_run(ref, out)
