"""The discrepancy workflow on synthetic data (its identification, parameter and gap-closure guarantees).

For every library effect, hidden at its typical magnitude in the experiment the library lists first
for it, with 2 % noise: diagnose names that effect and no other, the held-out residual of the most
affected channel falls by at least 50 % (the model error against the noise-free record; against the
noisy data too where the effect is at least twice the noise), and the fitted parameter is within
20 % of the truth.
With no hidden effect it names nothing. One process shares the candidate simulations of each
experiment (diagnose/simulate.py cache), so the file runs in a few minutes.
"""
import json
from functools import lru_cache

import pytest

from fwmav_swarm import effects as fx
from fwmav_swarm.diagnose import synth
from fwmav_swarm.cli import main
from fwmav_swarm.diagnose.trial import run_trial

# Below this ratio of the hidden effect's RMS change to the noise RMS, even a perfect model cannot cut
# the residual against the noisy data by half (the noise stays): 1 - 1/sqrt(1 + 2^2) = 0.55.
DATA_FALL_SNR = 2.0

trial = lru_cache(maxsize=None)(run_trial)   # the report test reads a result the effect test made


@pytest.mark.parametrize("effect", [e.name for e in fx.EFFECTS])
def test_names_hidden_effect(effect):
    tr = trial(effect, noise=0.02, seed=3)
    assert tr.named == [effect], tr.result.verdict
    assert tr.param_error <= 0.2, (tr.value_fit, tr.value_true)
    assert tr.result.named[0]["evidence"]["closes_gap"], tr.result.verdict
    # held-out model error against the noise-free record (the workflow never sees it)
    assert tr.error_fall >= 0.5, (tr.affected, tr.error_before, tr.error_after)
    # and against the noisy data itself, wherever the effect stands clear of the noise
    if tr.signal_to_noise >= DATA_FALL_SNR:
        assert tr.heldout_fall >= 0.5, (tr.affected, tr.heldout_before, tr.heldout_after)
    else:
        assert tr.heldout_fall > 0, (tr.affected, tr.heldout_before, tr.heldout_after)


@pytest.mark.parametrize("effect,values", [
    # drag factor away from its typical 1.0. Since the drag factor scales only the drag part (issue 13),
    # 2.0 doubles the drag; the screen (first parameter only) then names spring stand-ins instead
    # (docs/diagnose.md, "Second parameters"); 1.5 is what this test can require
    ("twist_lift_factor", (1.353, 1.5)),
    ("wake_capture", (0.2, 0.25)),              # a slow-decaying wake (typical decay 0.1 period)
    ("stroke_plane_compliance", (60.0, 0.5)),   # a well-damped mount (typical 0.2)
])
def test_second_parameter_away_from_typical(effect, values):
    """Both parameters recovered within 20 % when the second is far from its typical value (the
    screening grid varies only the first: the joint grid and the direct pattern search must find it)."""
    tr = run_trial(effect, noise=0.02, seed=3, value=values)
    assert tr.named == [effect], tr.result.verdict
    errs = tr.param_errors()
    assert set(errs) == {q.name for q in fx.get(effect).params}
    assert max(errs.values()) <= 0.2, (tr.params_fit, tr.params_true)
    assert tr.error_fall >= 0.5 and tr.heldout_fall >= 0.5


@pytest.mark.parametrize("kind", ["bench", "proof_mass", "thermal", "hover"])
def test_no_hidden_effect_names_nothing(kind):
    tr = run_trial(None, noise=0.02, seed=4, kind=kind)
    assert tr.named == [], tr.result.verdict
    assert tr.result.verdict.startswith("no effect in the library explains the gap")


def test_cli_synth_diagnose_json_and_report(tmp_path, capsys):
    out = tmp_path / "dip"
    assert main(["synth", "--experiment", "bench", "--hidden", "stroke_plane_compliance=80", "--noise", "0.01",
                 "--seed", "2", "-o", str(out)]) == 0
    truth = json.loads((out / "truth.json").read_text())
    assert truth["hidden"][0]["params"]["natural_frequency"] == 80.0 and truth["vehicle"] == "baseline"
    capsys.readouterr()
    assert main(["diagnose", str(out), "--json", "--report", str(out / "report")]) == 0
    res = json.loads(capsys.readouterr().out)
    assert set(res) == {"named", "gap_before", "gap_after", "heldout_before", "heldout_after", "sensor",
                        "missing_channels"}
    assert res["missing_channels"] == [] and res["sensor"]["delay_s"]["value"] < 1e-3
    assert [n["effect"] for n in res["named"]] == ["stroke_plane_compliance"]
    n = res["named"][0]
    assert set(n) == {"effect", "params", "ci", "evidence", "fold_params"} and len(n["fold_params"]) == 5
    lo, hi = n["ci"]["natural_frequency"]
    assert lo <= n["params"]["natural_frequency"] <= hi
    assert abs(n["params"]["natural_frequency"] - 80.0) < 0.2 * 80.0
    assert res["gap_after"]["force_z"] < 0.5 * res["gap_before"]["force_z"]
    assert (out / "report" / "index.html").exists() and (out / "report" / "overlay.png").exists()
    # the repaired vehicle file loads and has the effect on at the fitted value
    from fwmav_swarm import Vehicle
    v = Vehicle.load(out / "report" / "repaired_vehicle.yaml")
    assert v.effect_on("stroke_plane_compliance")
    assert v.effects["stroke_plane_compliance"]["params"][0] == pytest.approx(n["params"]["natural_frequency"])


def test_cli_parquet_data(tmp_path, capsys):
    out = tmp_path / "wear"
    assert main(["synth", "--experiment", "bench", "--hidden", "gearbox_wear", "--noise", "0.02", "--seed", "5",
                 "--format", "parquet", "-o", str(out)]) == 0
    assert (out / "data.parquet").exists() and not (out / "data.csv").exists()
    capsys.readouterr()
    assert main(["diagnose", str(out / "data.parquet"), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert [n["effect"] for n in res["named"]] == ["gearbox_wear"]


def test_synth_rejects_bad_arguments(tmp_path, capsys):
    assert main(["synth", "--experiment", "bench", "--hidden", "no_such_effect", "-o", str(tmp_path)]) == 2
    assert "unknown effect 'no_such_effect'" in capsys.readouterr().err
    assert main(["synth", "--experiment", "bench", "--hidden", "gearbox_wear=7", "-o", str(tmp_path)]) == 2
    assert "wear must lie in [0, 0.5]" in capsys.readouterr().err
    assert main(["synth", "--experiment", "bench", "--noise", "-1", "-o", str(tmp_path)]) == 2
    assert not (tmp_path / "data.csv").exists()
    with pytest.raises(ValueError, match="already on"):
        synth.synthesize("bench", {"winding_temp_coeff": None}, 0.0, 0, vehicle="thesis_3g2")


def test_diagnose_bad_data_exit_2(tmp_path, capsys):
    (tmp_path / "data.csv").write_text("time [s],drive_vpp_left [V],drive_freq_left [Hz],force_z [N]\n0,2,23,0\n0.002,2,23,x\n")
    (tmp_path / "data.yaml").write_text("experiment: {kind: bench}\nvehicle: baseline\n")
    assert main(["diagnose", str(tmp_path)]) == 2
    assert "data row 2, column 'force_z'" in capsys.readouterr().err


def test_two_hidden_effects_named_in_turn():
    """A worn gearbox and a rebounding stopper together: the first round names the larger gap, the
    second finds the other once it is re-simulated with the first on, and the first is refitted."""
    from fwmav_swarm.diagnose import workflow
    data, truth = synth.synthesize("bench", {"gearbox_wear": None, "stopper_rebound": 0.7}, 0.02, 5)
    res = workflow.run(data, seed=5)
    got = {n["effect"]: n["params"] for n in res.named}
    assert set(got) == {"gearbox_wear", "stopper_rebound"}, res.verdict
    assert got["gearbox_wear"]["wear"] == pytest.approx(0.12, rel=0.2)
    assert got["stopper_rebound"]["restitution"] == pytest.approx(0.7, rel=0.2)
    for c in ("force_z", "phi_left"):
        assert res.heldout_after[c] < 0.5 * res.heldout_before[c]


def test_thermal_report_shows_window_means(tmp_path):
    from fwmav_swarm.diagnose import report
    tr = trial("bushing_friction_heat", noise=0.02, seed=3)
    idx = report.write_report(tr.result, tmp_path / "rep", "thermal data")
    assert (tmp_path / "rep" / "residual_time.png").stat().st_size > 10_000
    assert "Mean residual over the thermal run in 40 windows" in idx.read_text()
    assert "bushing_friction_heat" in idx.read_text()


def test_effect_outside_the_library_is_not_passed_off_as_a_fit(tmp_path):
    """A 15 % stiffer torsional spring is no library effect, and its stiffness is sourced to the thesis
    (not an `estimate:` candidate). A lighter rotor (actuator.rotor_inertia, an estimate: both raise
    the resonance) stands in for it, but the repaired model leaves a gap far beyond the noise in the
    load cell, and says so. (Before the estimate parameters were candidates, gearbox wear stood in,
    leaving force_z and theta_left beyond 3 x the noise; the rotor leaves theta_left at 2.0 x.)"""
    veh = tmp_path / "stiff.yaml"
    veh.write_text("base: baseline\nname: stiffer_spring\nactuator:\n"
                   "  spring_stiffness: {value: 20.7, unit: N*mm/rad, source: test}\n")
    data, _ = synth.synthesize("bench", {}, 0.02, 1, vehicle=str(veh))
    from fwmav_swarm.diagnose import workflow
    res = workflow.run(data, vehicle="baseline", seed=1)
    assert res.named and not any(n["evidence"]["closes_gap"] for n in res.named), res.verdict
    assert "does not close the gap" in res.verdict and "the library may lack the effect" in res.verdict
    over = res.named[0]["evidence"]["residual_over_noise"]
    assert over.get("force_z", 0) > 3 and over.get("torque_y", 0) > 3, over
