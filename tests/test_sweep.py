"""`fwmav-swarm sweep` on a local Ray instance with 2 workers (started once for this module): a small
sweep completes, failing and crashing runs are retried and the one that keeps failing is recorded,
an interrupted sweep resumes without redoing finished runs; plus the sweep file's validation and
expansion (no Ray needed). Runs are the 1-vehicle hover scenario for 1.5 s simulated."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from fwmav_swarm.cli import main
from fwmav_swarm.sweep import SweepFileError, load_sweep, run_key, run_sweep, summary_text
from helpers import sigint_default

BASE = {"scenario": "hover",
        "set": {"simulation.duration_s": 1.5, "output.record": False, "output.plots": False},
        "metrics": ["peak_case_temp_c", "energy_j"]}


def write_sweep(path: Path, **kw) -> Path:
    path.write_text(yaml.safe_dump({**BASE, **kw}, sort_keys=False))
    return path




# ---------------------------------------------------------------------------------------------------- spec
def test_expansion_grid_list_random_seeds(tmp_path):
    f = write_sweep(tmp_path / "s.yaml", grid={"swarm.heatsink": [False, True]},
                    list=[{"world.ambient_temperature_c": 20.0}, {"world.ambient_temperature_c": 30.0}],
                    random={"samples": 3, "seed": 7, "parameters": {
                        "control.allocator.cruise_speed_mps": {"uniform": [0.2, 0.3]},
                        "world.air_density_kg_m3": {"log_uniform": [1.0, 1.3]},
                        "task.pickup_units": {"integers": [1, 3]}}},
                    seeds={"start": 4, "count": 2})
    sw = load_sweep(f)
    pts = sw.points()
    assert len(pts) == 2 * 2 * 3 * 2
    assert sw.varied == ["swarm.heatsink", "world.ambient_temperature_c", "control.allocator.cruise_speed_mps",
                         "world.air_density_kg_m3", "task.pickup_units"]
    assert {p.seed for p in pts} == {4, 5} and len({p.run_id for p in pts}) == len(pts)
    for p in pts:  # each run's scenario carries its values
        s = p.scenario
        assert s.simulation.seed == p.seed and s.simulation.duration_s == 1.5 and s.simulation.threads == 1
        assert s.swarm.heatsink == p.parameters["swarm.heatsink"]
        assert s.world.ambient_temperature_c == p.parameters["world.ambient_temperature_c"]
        assert 0.2 <= s.control.allocator.cruise_speed_mps <= 0.3 and 1.0 <= s.world.air_density_kg_m3 <= 1.3
        assert s.task.pickup_units in (1, 2, 3)
    # the random draws are reproducible from random.seed, and differ between samples
    again = load_sweep(f).points()
    assert [p.run_id for p in again] == [p.run_id for p in pts]
    assert len({p.parameters["control.allocator.cruise_speed_mps"] for p in pts}) == 3
    assert run_key({"a": 1.0, "b": (1, 2)}, 3) == run_key({"b": [1, 2], "a": 1}, 3)


def test_sweep_file_errors_name_file_and_key(tmp_path):
    f = write_sweep(tmp_path / "bad.yaml", grid={"swarm.n_vehicles": [0, 1], "simulation.seed": [1]},
                    random={"samples": 0, "parameters": {"world.air_density_kg_m3": {"normal": [1, 2]}}},
                    metrics=["nope"], retries=-1, extra_key=1)
    with pytest.raises(SweepFileError) as e:
        load_sweep(f)
    keys = [k for k, _ in e.value.errors]
    for k in ("extra_key", "grid.simulation.seed", "random.samples", "random.parameters.world.air_density_kg_m3",
              "metrics", "retries"):
        assert k in keys, (k, keys)
    assert str(f) in str(e.value)
    # a value the scenario schema rejects is reported against the sweep key that set it
    f2 = write_sweep(tmp_path / "bad2.yaml", grid={"swarm.n_vehicles": [0, 1]}, list=[{"swarm.heatsinks": True}])
    with pytest.raises(SweepFileError) as e:
        load_sweep(f2)
    msgs = dict(e.value.errors)
    assert "out of range" in msgs["grid.swarm.n_vehicles"] and "unknown key" in msgs["list.swarm.heatsinks"]
    # the shipped sweep loads by name (12 runs: 3 sizes x heatsink or not x 2 seeds)
    shipped = load_sweep("heatsink_vs_swarm_size")
    assert len(shipped.points()) == 12 and shipped.varied == ["swarm.n_vehicles", "swarm.heatsink"]
    # CLI: exit 2, the message, nothing written
    out = tmp_path / "never"
    assert main(["sweep", str(f2), "--out", str(out)]) == 2
    assert not out.exists()


def test_missing_ray_says_how_to_install(tmp_path, monkeypatch, capsys):
    f = write_sweep(tmp_path / "s.yaml", grid={"swarm.heatsink": [False]})
    monkeypatch.setitem(sys.modules, "ray", None)      # import ray -> ImportError
    assert main(["sweep", str(f), "--out", str(tmp_path / "o")]) == 1
    err = capsys.readouterr().err
    assert "pip install" in err and "distributed" in err


# ---------------------------------------------------------------------------------------------------- on Ray
def test_small_sweep_completes(ray_local, tmp_path):
    f = write_sweep(tmp_path / "s.yaml", grid={"swarm.heatsink": [False, True]}, seeds=[0, 1])
    sw = load_sweep(f)
    res = run_sweep(sw, tmp_path / "out", progress=False)
    assert (res.ran, res.skipped, res.attempts, res.finished, res.failed) == (4, 0, 4, 4, 0)
    t = pq.read_table(res.table).to_pylist()
    assert len(t) == 4 and {r["status"] for r in t} == {"finished"}
    assert {(r["swarm.heatsink"], r["seed"]) for r in t} == {(False, 0), (False, 1), (True, 0), (True, 1)}
    for r in t:  # the summary.json of each run, as returned by its task
        assert r["n_vehicles"] == 1 and abs(r["sim_seconds"] - 1.5) < 0.05 and r["energy_j"] > 0
        assert r["attempts"] == 1 and r["error"] is None
    # physics through the sweep: the heatsinks' 1.94 g (sec. 3.6.5) are on the body, so the
    # vehicle with them hovers on more current and uses more energy in the same 1.5 s
    energy = {(r["swarm.heatsink"], r["seed"]): r["energy_j"] for r in t}
    for s in (0, 1):
        assert energy[(True, s)] > 1.3 * energy[(False, s)], energy
    assert res.plot is not None and res.plot.stat().st_size > 5000
    txt = summary_text(sw, res)
    assert "4 finished, 0 failed" in txt and "peak_case_temp_c" in txt


def test_failing_and_crashing_runs_are_retried_and_reported(ray_local, tmp_path):
    marks = tmp_path / "attempts"
    marks.mkdir()

    def flaky(scenario, run_dir, _marks=str(marks)):
        """heatsink + seed 0: always fails; no heatsink + seed 1: fails once; heatsink + seed 1:
        its worker process dies once; no heatsink + seed 0: fine."""
        import os as _os
        from pathlib import Path as _P

        from fwmav_swarm.sweep.task import run_scenario
        hs, seed = scenario.swarm.heatsink, scenario.simulation.seed
        m = _P(_marks) / f"{int(hs)}-{seed}"
        n = int(m.read_text()) if m.exists() else 0
        m.write_text(str(n + 1))
        if hs and seed == 0:
            raise RuntimeError("deliberate failure of this run")
        if not hs and seed == 1 and n == 0:
            raise RuntimeError("deliberate first-attempt failure")
        if hs and seed == 1 and n == 0:
            _os._exit(3)
        return run_scenario(scenario, run_dir)

    f = write_sweep(tmp_path / "s.yaml", grid={"swarm.heatsink": [False, True]}, seeds=[0, 1], retries=2)
    sw = load_sweep(f)
    res = run_sweep(sw, tmp_path / "out", progress=False, run_fn=flaky)
    by = {(r["parameters"]["swarm.heatsink"], r["seed"]): r for r in res.records}
    attempts = {p.name: int(p.read_text()) for p in marks.iterdir()}
    assert attempts == {"0-0": 1, "0-1": 2, "1-0": 3, "1-1": 2}      # really executed that often
    assert by[(True, 0)]["status"] == "failed" and by[(True, 0)]["attempts"] == 3
    assert "deliberate failure of this run" in by[(True, 0)]["error"] and len(by[(True, 0)]["errors"]) == 3
    assert by[(False, 1)]["status"] == "finished" and by[(False, 1)]["attempts"] == 2
    assert "first-attempt" in by[(False, 1)]["errors"][0]
    assert by[(True, 1)]["status"] == "finished" and by[(True, 1)]["attempts"] == 2   # survived its crash
    assert by[(False, 0)]["attempts"] == 1 and res.attempts == 8
    assert (res.finished, res.failed) == (3, 1)
    rows = {(r["swarm.heatsink"], r["seed"]): r for r in pq.read_table(res.table).to_pylist()}
    assert rows[(True, 0)]["status"] == "failed" and "deliberate failure" in rows[(True, 0)]["error"]
    assert rows[(True, 0)]["peak_case_temp_c"] is None and rows[(False, 0)]["peak_case_temp_c"] > 25.0
    assert "FAILED" in summary_text(sw, res)
    # a re-run tries the failed run again (it did not finish) and skips the three that did
    res2 = run_sweep(sw, tmp_path / "out", progress=False, run_fn=flaky)
    assert (res2.skipped, res2.ran, res2.attempts) == (3, 1, 3)
    assert int((marks / "1-0").read_text()) == 6


def test_interrupted_sweep_resumes_without_redoing(ray_local, tmp_path):
    # runs of 6 s simulated (about 1 s each in a worker), so that the SIGINT meets a run in flight. The
    # driver does not force-cancel it (Ray 2.61 aborted the driver with exit 1, "Tried to complete task
    # that was not pending", when that met a run whose reply was on its way): ray.shutdown() ends it
    f = write_sweep(tmp_path / "s.yaml", grid={"swarm.heatsink": [False]}, seeds=list(range(6)),
                    set={**BASE["set"], "simulation.duration_s": 6.0})
    out = tmp_path / "out"
    addr = ray_local.get_runtime_context().gcs_address
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    p = subprocess.Popen([sys.executable, "-m", "fwmav_swarm.cli", "sweep", str(f), "--out", str(out),
                          "--address", addr, "--max-parallel", "1", "--no-progress"],
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         preexec_fn=sigint_default)
    runs = out / "runs"
    t0 = time.time()
    while time.time() - t0 < 120 and p.poll() is None and len(list(runs.glob("*.json"))) < 2:
        time.sleep(0.2)
    assert p.poll() is None, p.communicate()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=60)
    assert p.returncode == 130, err
    assert "resume" in err
    before = {q.name: (q.read_text(), q.stat().st_mtime_ns) for q in runs.glob("*.json")}
    assert 2 <= len(before) < 6, before.keys()
    res = run_sweep(load_sweep(f), out, progress=False)
    assert res.skipped == len(before) and res.ran == 6 - len(before) and res.attempts == res.ran
    after = {q.name: (q.read_text(), q.stat().st_mtime_ns) for q in runs.glob("*.json")}
    assert len(after) == 6 and all(after[k] == v for k, v in before.items())   # finished runs untouched
    t = pq.read_table(res.table).to_pylist()
    assert sorted(r["seed"] for r in t) == list(range(6)) and {r["status"] for r in t} == {"finished"}
    # a sweep of another base scenario into the same DIR is refused instead of mixed in
    f2 = write_sweep(tmp_path / "s2.yaml", grid={"swarm.heatsink": [False]}, seeds=[0],
                     set={**BASE["set"], "simulation.duration_s": 2.0})
    with pytest.raises(SweepFileError, match="different base scenario"):
        run_sweep(load_sweep(f2), out, progress=False)
    assert np.isfinite([r["peak_case_temp_c"] for r in t]).all()


def test_unreachable_address_fails_fast(tmp_path):
    import socket
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()                                       # nothing listens there now
    f = write_sweep(tmp_path / "s.yaml", grid={"swarm.heatsink": [False]})
    t0 = time.time()   # a process of its own: this module's Ray instance is initialised in this one
    p = subprocess.run([sys.executable, "-m", "fwmav_swarm.cli", "sweep", str(f), "--out", str(tmp_path / "o"),
                        "--address", f"127.0.0.1:{port}"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and time.time() - t0 < 30 and "no Ray head node reachable" in p.stderr
    assert not (tmp_path / "o").exists()


def test_run_past_its_timeout_is_failed_and_the_sweep_goes_on(ray_local, tmp_path):
    """seed 1 hangs (sleeps for an hour): with timeout_s it is stopped (its worker process killed),
    recorded as failed with reason "timeout", and seed 0 still finishes."""
    pids = tmp_path / "pids"
    pids.mkdir()

    def hang_on_seed_1(scenario, run_dir, _pids=str(pids)):
        import os as _os
        import time as _time
        from pathlib import Path as _P

        from fwmav_swarm.sweep.task import run_scenario
        (_P(_pids) / str(scenario.simulation.seed)).write_text(str(_os.getpid()))
        if scenario.simulation.seed == 1:
            _time.sleep(3600)
        return run_scenario(scenario, run_dir)

    timeout = 40.0
    f = write_sweep(tmp_path / "s.yaml", grid={"swarm.heatsink": [False]}, seeds=[0, 1], retries=2, timeout_s=timeout)
    sw = load_sweep(f)
    assert sw.timeout_s == timeout
    t0 = time.monotonic()
    res = run_sweep(sw, tmp_path / "out", progress=False, run_fn=hang_on_seed_1, max_parallel=2)
    took = time.monotonic() - t0
    by = {r["seed"]: r for r in res.records}
    assert by[0]["status"] == "finished" and by[0]["reason"] is None and by[0]["summary"]["sim_seconds"] > 1.4
    assert by[1]["status"] == "failed" and by[1]["reason"] == "timeout" and by[1]["attempts"] == 1   # not retried
    assert "timeout" in by[1]["error"] and by[1]["wall_seconds"] >= timeout
    assert took < timeout + 60, took                    # stopped at its timeout, not after the hour
    saved = json.loads((tmp_path / "out" / "runs" / f"{by[1]['run_id']}.json").read_text())
    assert saved["reason"] == "timeout" and saved["status"] == "failed"
    pid = int((pids / "1").read_text())
    t1 = time.monotonic()
    while time.monotonic() - t1 < 30:                   # the hanging worker process is gone
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            break
        time.sleep(0.5)
    else:
        pytest.fail(f"the worker {pid} of the timed-out run is still alive")
    assert (res.finished, res.failed) == (1, 1) and "FAILED" in summary_text(sw, res)


def test_sweep_file_timeout_is_validated(tmp_path):
    for bad in (0, -5, "soon", True):
        f = write_sweep(tmp_path / "s.yaml", seeds=[0], timeout_s=bad)
        with pytest.raises(SweepFileError, match="timeout_s"):
            load_sweep(f)
    assert load_sweep(write_sweep(tmp_path / "s.yaml", seeds=[0])).timeout_s is None


def test_plot_ticks_at_the_swept_values(tmp_path):
    """sweep.png: a numeric x with few values gets its ticks at those values (2, 4, 8 vehicles: no
    tick at 2.5); many whole values get whole-number ticks only."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from fwmav_swarm.sweep.results import _numeric_ticks
    fig, ax = plt.subplots()
    ax.plot([2, 4, 8], [1, 2, 3])
    _numeric_ticks(ax, [2, 4, 8, 2, 4, 8])
    assert list(ax.get_xticks()) == [2.0, 4.0, 8.0]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["2", "4", "8"]
    ax.clear()
    ax.plot(range(0, 40, 3), range(0, 40, 3))
    _numeric_ticks(ax, list(range(0, 40, 3)))
    fig.canvas.draw()
    ticks = [t for t in ax.get_xticks() if 0 <= t <= 39]
    assert len(ticks) >= 3 and all(float(t).is_integer() for t in ticks)
    plt.close(fig)


def test_progress_weighs_runs_by_their_work(tmp_path):
    """The sweep's progress and ETA count work (vehicles x simulated seconds), so the 8-vehicle runs
    weigh 3x the 2-vehicle ones."""
    from fwmav_swarm.sweep.driver import run_work
    sw = load_sweep(write_sweep(tmp_path / "s.yaml", grid={"swarm.n_vehicles": [2, 6]}, seeds=[1]))
    w = {p.parameters["swarm.n_vehicles"]: run_work(p.scenario) for p in sw.points()}
    assert w == {2: 2 * 1.5, 6: 6 * 1.5}


def test_set_overrides_every_run_and_is_validated(tmp_path):
    """`sweep --set KEY=VALUE`: added to the file's set for every run (and to its fingerprint, so a
    resume into the same DIR tells the two apart); a key the grid varies, or a bad value, is an
    error naming the key."""
    f = write_sweep(tmp_path / "s.yaml", grid={"swarm.heatsink": [False, True]}, seeds=[1])
    base = load_sweep(f)
    sw = load_sweep(f, {"simulation.duration_s": 0.7})
    assert all(p.scenario.simulation.duration_s == 0.7 for p in sw.points()) and len(sw.points()) == 2
    assert sw.fingerprint != base.fingerprint
    with pytest.raises(SweepFileError, match="swarm.heatsink"):
        load_sweep(f, {"swarm.heatsink": True})
    with pytest.raises(SweepFileError, match="duration_s"):
        load_sweep(f, {"simulation.duration_s": -1})
    assert main(["sweep", str(f), "--set", "simulation.duration_s=-1"]) == 2


def test_a_string_override_such_as_the_vehicle_file_loads(tmp_path):
    """set / grid values that are strings (swarm.vehicle: a shipped name or a file) build their
    scenarios: the override's string marker is written out as a plain string in source_text."""
    veh = tmp_path / "light.yaml"
    veh.write_text("base: thesis_3g2\nname: light\n")
    f = write_sweep(tmp_path / "s.yaml", grid={"swarm.vehicle": ["baseline", str(veh)]}, seeds=[1])
    sw = load_sweep(f)
    names = sorted(p.scenario.load_vehicle().name for p in sw.points())
    assert names == ["baseline", "light"]
    assert all("swarm" in yaml.safe_load(p.scenario.source_text) for p in sw.points())
