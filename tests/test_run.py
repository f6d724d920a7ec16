"""`fwmav-swarm run`: a short real run (2 vehicles, 4 flowers next to the hive, 40 s) that must
cross-pollinate and land beside the flowers to cool (the shipped scenario's cool_in_field), the summary and output files, the calibration cache, and the
usage errors (exit 2, clear message, nothing written)."""
import json
from pathlib import Path

import numpy as np
import pytest

from fwmav_swarm.cli import main
from fwmav_swarm.pollination.recording import load_recording
from fwmav_swarm.pollination.task import Status

FLOWERS = ("flowers.explicit=[{position_m: [7.0, 6.0], height_m: 0.3, species: clover}, "
           "{position_m: [7.0, 6.5], height_m: 0.3, species: clover}, "
           "{position_m: [5.0, 6.0], height_m: 0.5, species: phacelia}, "
           "{position_m: [5.0, 5.5], height_m: 0.5, species: phacelia}]")
# return_case_c lowered to 60 °C: the vehicle that flew heats ~2 K/s, so the vehicles land to cool after
# ~15 s of flight, and resume at 55 °C is not reached again within the run
SHORT = ["--duration", "40", "--threads", "1", "--no-progress", "--set", "swarm.n_vehicles=2",
         "--set", "flowers.patches=[]", "--set", FLOWERS, "--set", "task.end_when_done=false",
         "--set", "control.allocator.return_case_c=60", "--set", "control.allocator.resume_case_c=45"]

REQUIRED = {"scenario": str, "seed": int, "n_vehicles": int, "sim_seconds": float, "wall_seconds": float,
            "realtime_factor": float, "flowers_total": int, "flowers_pollinated": int, "visits": int,
            "collisions": int, "crashes": int, "burnt_out": int, "peak_case_temp_c": float, "energy_j": float}


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run") / "out"
    rc = main(["run", "pollination", "--out", str(out)] + SHORT)
    return rc, out


def test_short_run_pollinates_and_cools(short_run):
    rc, out = short_run
    assert rc == 0
    s = json.loads((out / "summary.json").read_text())
    for k, tp in REQUIRED.items():
        assert k in s, k
        assert isinstance(s[k], tp) and not isinstance(s[k], bool), (k, s[k])
    assert s["scenario"] == "pollination" and s["seed"] == 1 and s["n_vehicles"] == 2
    assert s["flowers_total"] == 4
    assert abs(s["sim_seconds"] - 40.0) < 0.05 and s["end_reason"] == "duration"
    assert s["realtime_factor"] == pytest.approx(s["sim_seconds"] / s["wall_seconds"])
    # cross-pollination: a flower pollinated by pollen carried from another flower of its species
    assert s["flowers_pollinated"] >= 1 and s["pollen_delivered"] >= 1.0
    assert s["visits"] >= 2
    assert s["crashes"] == 0 and s["burnt_out"] == 0
    assert 35.0 < s["peak_case_temp_c"] < 80.0
    assert s["energy_j"] > 0
    # thermal-aware: landed hot (motors off) beside the flowers
    assert s["allocator"]["hot_returns"] >= 1 and s["allocator"]["landings"] >= 1
    for f in ("recording.h5", "trajectories.png", "temperatures.png", "calibration.yaml"):
        assert (out / f).stat().st_size > 0, f
    assert not [p for p in out.iterdir() if p.name.startswith(".")], "temp files left behind"


def test_recording_shows_landing_and_cooling(short_run):
    _, out = short_run
    r = load_recording(out / "recording.h5")
    st = r.vehicles["status"]
    assert r.vehicles["pos"].shape[1:] == (2, 3)
    assert np.all(r.time[1:] > r.time[:-1])
    flew = (st == Status.AIRBORNE) & (r.vehicles["pos"][:, :, 2] > 0.3)
    on_hive = (st == Status.ON_HIVE) | (st == Status.ON_GROUND)   # landed: on the pad or in the field
    frames = np.arange(len(st))
    blocks = []
    for veh in range(st.shape[1]):
        air = np.flatnonzero(flew[:, veh])
        if air.size == 0:
            continue
        down = np.flatnonzero(on_hive[:, veh] & (frames > air[0]))
        if down.size:  # from the landing until it flies again (or the end)
            up = np.flatnonzero(flew[:, veh] & (frames > down[0]))
            blocks.append((veh, np.arange(down[0], up[0] if up.size else len(st))))
    assert blocks, "no vehicle landed after flying"
    veh, later = max(blocks, key=lambda b: len(b[1]))
    assert len(later) >= 10
    assert on_hive[later[-1], veh] and on_hive[later, veh].mean() > 0.8
    v = np.abs(r.vehicles["voltage"][later, veh]).max()
    assert v < 0.05, "motors must be off on the pad (drive zero; only the current loop's residual)"
    T = r.vehicles["T_case"][later, veh].max(1)
    assert T[-1] < T.max() - 0.3, "the case must cool on the pad (thermal model running)"
    assert r.flowers["frame_pollinated"][-1].sum() >= 1


def test_calibration_cache_reused(short_run, capsys):
    _, out = short_run
    before = (out / "calibration.yaml").read_text()
    rc = main(["run", "pollination", "--out", str(out)] + ["--duration", "1", "--threads", "1", "--no-progress", "--set", "swarm.n_vehicles=2",
               "--set", "flowers.patches=[]", "--set", FLOWERS])
    assert rc == 0
    assert "reusing" in capsys.readouterr().err
    assert (out / "calibration.yaml").read_text() == before


@pytest.mark.parametrize("args, words", [
    (["nosuch_scenario"], ["nosuch_scenario", "not found"]),
    (["pollination", "--seed", "-3"], ["pollination.yaml", "simulation.seed", "out of range"]),
    (["pollination", "--duration", "abc"], ["simulation.duration_s", "expected a number"]),
    (["pollination", "--set", "swarm.n_vehicels=3"], ["swarm.n_vehicels", "unknown key"]),
    (["pollination", "--set", "control.policy=my.mod:pol"], ["control.policy", "not supported"]),
    (["pollination", "--set", "control.allocator.resume_case_c=22"], ["control.allocator.resume_case_c", "ambient"]),
    (["pollination", "--set", "control.pid.z_q=1"], ["control.pid.z_q", "unknown name"]),
])
def test_bad_input_exit_2_nothing_written(tmp_path, capsys, args, words):
    out = tmp_path / "o"
    rc = main(["run"] + args + ["--out", str(out), "--no-progress"])
    assert rc == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ")
    for w in words:
        assert w in err, (w, err)
    assert not out.exists()


def test_bad_flag_syntax_exit_2(tmp_path, capsys):
    with pytest.raises(SystemExit) as e:
        main(["run", "pollination", "--out", str(tmp_path / "o"), "--set", "no_equals_sign"])
    assert e.value.code == 2
    assert "KEY=VALUE" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_out_is_a_file(tmp_path, capsys):
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["run", "pollination", "--out", str(f), "--no-progress"]) == 2
    assert "not a directory" in capsys.readouterr().err
    assert f.read_text() == "x"


def test_help_lists_run(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    h = capsys.readouterr().out
    for flag in ("--out", "--seed", "--duration", "--set"):
        assert flag in h
