"""Recording (HDF5 round trip with units, atomic writes), summary.json and plots, fed from the task
model and a Swarm driven open loop."""
import json
import os

import h5py
import numpy as np
import pytest

from fwmav_swarm.pollination.recording import (FLOWER_FRAME_FIELDS, SUMMARY_KEYS, VEHICLE_FIELDS, Recorder, format_summary,
                                   load_recording, make_summary, plot_temperatures, plot_trajectories, read_summary,
                                   write_summary)
from fwmav_swarm.pollination.scenario import load_scenario
from fwmav_swarm.pollination.task import TaskModel, build_swarm, generate_flowers

REQUIRED = ("scenario", "seed", "n_vehicles", "sim_seconds", "wall_seconds", "realtime_factor", "flowers_total",
            "flowers_pollinated", "visits", "collisions", "crashes", "burnt_out", "peak_case_temp_c", "energy_j")


@pytest.fixture(scope="module")
def small():
    # 3 vehicles of the default scenario, 100 Hz control with 25 substeps (dt = 0.4 ms), every frame
    scn = load_scenario("pollination", {"swarm.n_vehicles": 3, "simulation.control_rate_hz": 100,
                                        "simulation.substeps": 25, "output.recording_rate_hz": 100,
                                        "simulation.duration_s": 0.2})
    flowers = generate_flowers(scn)
    return scn, flowers


def fly(scn, flowers, rec=None, steps=None):
    sw = build_swarm(scn, threads=1)
    sw.set_drive(vpp=[[1.9, 1.9], [2.0, 2.0], [1.8, 1.8]], vb=2.5, freq=23.0)   # open loop
    tm = TaskModel.from_scenario(scn, flowers)
    frames = []
    for k in range(steps or scn.n_control_steps):
        sw.reset_accumulators()
        sw.step(scn.substeps)
        tm.step(sw.pos, sw.vel_world, sw.T_case, sw.events, scn.control_dt, sw.means()["p_elec"])
        if rec is not None and k % scn.record_every == 0:
            rec.record(float(sw.time[0]), sw, tm)
            frames.append({"t": float(sw.time[0]), "pos": sw.pos.copy(), "T_case": sw.T_case.copy(),
                           "theta": sw.theta.copy(), "events": sw.events.copy(), "energy": tm.energy_j.copy(),
                           "left": tm.flower_pollen.copy()})
    return sw, tm, frames


def test_round_trip_with_units_and_scenario(small, tmp_path):
    scn, flowers = small
    path = tmp_path / "run" / "recording.h5"
    with Recorder(path, scn, flowers) as rec:
        sw, tm, frames = fly(scn, flowers, rec)
    assert path.is_file() and not [p for p in path.parent.iterdir() if p.name.startswith(".")]
    r = load_recording(path)
    assert len(r.time) == len(frames) == scn.n_control_steps == 20
    assert np.allclose(r.time, [f["t"] for f in frames])
    assert np.allclose(r.vehicles["pos"], [f["pos"] for f in frames])
    assert np.allclose(r.vehicles["T_case"], [f["T_case"] for f in frames], atol=1e-4)      # float32
    assert np.allclose(r.vehicles["theta"], [f["theta"] for f in frames], atol=1e-6)
    assert np.array_equal(r.vehicles["events"], [f["events"] for f in frames])
    assert np.allclose(r.vehicles["energy"], [f["energy"] for f in frames])
    assert np.allclose(r.flowers["frame_pollen_left"], [f["left"] for f in frames])
    assert np.allclose(r.flowers["pos"], flowers.pos) and r.species == list(flowers.species_names)
    assert r.vehicles["pos"][-1, :, 2].max() > 0.16                 # it did fly (open loop)
    # units and descriptions on every dataset
    for name, (unit, *_rest) in VEHICLE_FIELDS.items():
        assert r.units[f"vehicles/{name}"] == unit and r.descriptions[f"vehicles/{name}"]
    assert r.units["vehicles/time"] == "s" and r.units["vehicles/T_case"] == "degC"
    assert r.units["flowers/pos"] == "m" and r.units["hives/radius"] == "m"
    for name, (unit, *_rest) in FLOWER_FRAME_FIELDS.items():
        assert r.units[f"flowers/frame_{name}"] == unit
    with h5py.File(path) as f:
        def check(name, obj):
            if isinstance(obj, h5py.Dataset):
                assert "unit" in obj.attrs and "description" in obj.attrs, name
        f.visititems(check)
    # the scenario is embedded and loads back identically
    assert r.scenario.to_dict() == scn.to_dict()
    assert r.attrs["scenario_source"] == scn.source_text
    assert np.isclose(r.attrs["recording_rate_hz"], 1.0 / scn.control_dt)
    assert r.event_bits["crashed"] == 32 and r.status_names["ON_HIVE"] == 1


def test_atomic_write_on_failure(small, tmp_path):
    scn, flowers = small
    path = tmp_path / "recording.h5"
    with pytest.raises(RuntimeError, match="boom"):
        with Recorder(path, scn, flowers) as rec:
            fly(scn, flowers, rec, steps=3)
            raise RuntimeError("boom")
    assert list(tmp_path.iterdir()) == []                           # nothing half-written, no temp file
    # an earlier recording of the same name survives a failed run untouched
    with Recorder(path, scn, flowers) as rec:
        fly(scn, flowers, rec, steps=2)
    before = path.read_bytes()
    rec = Recorder(path, scn, flowers)
    with pytest.raises(ValueError):
        rec.record_arrays(0.0, pos=np.zeros((5, 3)))                # wrong shape: aborts the recorder
    assert path.read_bytes() == before and sorted(p.name for p in tmp_path.iterdir()) == ["recording.h5"]
    with pytest.raises(RuntimeError, match="closed"):
        rec.record_arrays(0.0)


def test_summary_json_and_plots(small, tmp_path):
    scn, flowers = small
    with Recorder(tmp_path / "recording.h5", scn, flowers) as rec:
        sw, tm, _ = fly(scn, flowers, rec)
    s = make_summary(scn, tm, sim_seconds=float(sw.time[0]), wall_seconds=0.5, extra={"policy": "open-loop"})
    for k in REQUIRED:
        assert k in s and k in SUMMARY_KEYS
    assert s["n_vehicles"] == 3 and s["flowers_total"] == flowers.n and s["seed"] == scn.simulation.seed
    assert np.isclose(s["realtime_factor"], s["sim_seconds"] / 0.5) and s["energy_j"] > 0
    assert s["peak_case_temp_c"] >= 25.0 and s["policy"] == "open-loop"
    p = write_summary(tmp_path / "summary.json", s)
    back = read_summary(p)
    assert back["scenario"] == "pollination" and set(REQUIRED) <= set(back)
    assert json.loads(p.read_text())["visits"] == 0
    assert "flowers pollinated" in format_summary(back)
    r = load_recording(tmp_path / "recording.h5")
    for fn, name in ((plot_trajectories, "trajectories.png"), (plot_temperatures, "temperatures.png")):
        out = fn(r, tmp_path / name)
        assert out.is_file() and out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and out.stat().st_size > 5000
    assert not [x for x in os.listdir(tmp_path) if x.startswith(".")]


def test_reader_rejects_other_files(tmp_path):
    p = tmp_path / "other.h5"
    with h5py.File(p, "w") as f:
        f.attrs["format"] = "something else"
    with pytest.raises(ValueError, match="not a fwmav-swarm recording"):
        load_recording(p)


def test_a_field_without_flowers_records(tmp_path):
    from fwmav_swarm.pollination.scenario import scenario_from_dict
    scn = scenario_from_dict({"swarm": {"n_vehicles": 2}, "simulation": {"duration_s": 1.0}})
    flowers = generate_flowers(scn)
    tm = TaskModel.from_scenario(scn, flowers)
    sw = build_swarm(scn, threads=1)
    with Recorder(tmp_path / "r.h5", scn, flowers) as rec:
        rec.record(0.0, sw, tm)
        rec.record(0.1, sw, tm)
    r = load_recording(tmp_path / "r.h5")
    assert flowers.n == 0 and r.flowers["frame_pollinated"].shape == (2, 0) and r.vehicles["pos"].shape == (2, 2, 3)
    assert plot_trajectories(r, tmp_path / "t.png").is_file()
