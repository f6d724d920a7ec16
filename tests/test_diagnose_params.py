"""`estimate:` vehicle parameters as candidates of the time-series diagnosis (issue 13).

Bench data (2 % noise, fixed seed) from the baseline vehicle with one `estimate:` parameter changed by
15-25 %: diagnose names exactly that key path, `params` in the vehicle file's unit. Tolerance 5 % of
the true value: a third of the smallest change hidden here (15 %), so a pass means the value was
recovered, not only the direction; the fits seen while writing this test were within 0.6 %. The 95 %
bootstrap interval must also exclude the file's value (the change is resolved, not only fitted).
The wing's two masses (plate and leading-edge spar) are told apart by the bench record once the
leaders are compared at their refined resolution (docs/diagnose.md, "Vehicle parameters").
All trials share one process's candidate simulations (diagnose/simulate.py cache): the first costs
about 30 s idle (minutes on a loaded machine: marked slow), each further one seconds.
"""
import json
from functools import lru_cache

import pytest
import yaml

from fwmav_swarm import Vehicle
from fwmav_swarm.cli import main
from fwmav_swarm.diagnose import synth
from fwmav_swarm.diagnose.trial import run_trial

TOLERANCE = 0.05
FILE_VALUE = {"flexure.stiffness": 2.5e-4, "actuator.motor_constant": 9.44e-4, "wing.hub_inertia": 6.0e-8}

trial = lru_cache(maxsize=None)(run_trial)


@pytest.mark.slow
@pytest.mark.parametrize("path,value", [
    ("flexure.stiffness", 3.0e-4),          # +20 % [N*m/rad]
    ("actuator.motor_constant", 8.024e-4),  # -15 % [N*m/A]
    ("wing.hub_inertia", 7.5e-8),           # +25 % [kg*m^2]
])
def test_names_hidden_parameter(path, value):
    v = Vehicle.load("baseline")
    sec, key = path.split(".")
    assert v.sources[sec][key].startswith("estimate:") and v.p[sec][key] == pytest.approx(FILE_VALUE[path])
    tr = trial(path, noise=0.02, seed=3, kind="bench", value=value)
    assert tr.named == [path], tr.result.verdict
    n = tr.result.named[0]
    assert set(n["params"]) == {key} and n["unit"] == synth.file_unit(v, path)
    fit = n["params"][key]
    assert abs(fit - value) <= TOLERANCE * value, (fit, value)
    lo, hi = n["ci"][key]
    assert lo <= fit <= hi and not (lo <= FILE_VALUE[path] <= hi), (lo, hi)
    # gap closure: the record pins the motor constant to better than the finest local grid's spacing
    # (0.9 %), and the interpolated fit's 0.5 % bias leaves torque_x 1.2 x the noise level (the true
    # value gives 0.96 x; docs/diagnose.md): the check may flag a channel, but only just
    over = n["evidence"].get("residual_over_noise", {})
    assert n["evidence"]["closes_gap"] or max(over.values()) < 1.5, tr.result.verdict
    assert tr.error_fall >= 0.5, (tr.affected, tr.error_before, tr.error_after)


@pytest.mark.slow
def test_wing_masses_told_apart_at_refined_resolution():
    """plate_mass +29 %: both wing masses add inertia about the stroke axis, but only the plate's adds
    pitch inertia (the spar lies on the pitch axis, pitch_axis_fraction 0), which the pitch angle and
    the stoppers' contacts show. Simulated directly, the plate mass fits with twice the spar mass's
    evidence (about 17 600 against 9 200 at the top of the spar's range); on the 9-point screening grid
    alone the plate mass's interpolation error hid that and the bootstrap split between the two
    (docs/diagnose.md, "Vehicle parameters"). The split is decided at the leaders' refined resolution,
    so the plate mass is named, within the 5 % tolerance and with an interval that excludes the file's
    value, and the spar mass is not."""
    tr = trial("wing.plate_mass", noise=0.02, seed=3, kind="bench", value=0.11)
    assert tr.named == ["wing.plate_mass"], tr.result.verdict
    n = tr.result.named[0]
    fit = n["params"]["plate_mass"]
    assert abs(fit - 0.11) <= TOLERANCE * 0.11, fit
    lo, hi = n["ci"]["plate_mass"]
    assert lo <= fit <= hi and not (lo <= 0.085 <= hi), (lo, hi)
    r1 = {c["name"]: c for c in tr.result.rounds[0]["candidates"]}
    plate, spar = r1["wing.plate_mass"], r1["wing.spar_mass"]
    assert plate["evidence"] > 1.5 * spar["evidence"] and spar["inclusion"] < 0.05, (plate, spar)


@pytest.mark.slow
def test_no_change_names_no_parameter():
    tr = trial(None, noise=0.02, seed=4, kind="bench")
    assert tr.named == [], tr.result.verdict
    fitted = set(tr.result.parameters)
    assert {"flexure.stiffness", "actuator.motor_constant", "wing.plate_mass"} <= fitted
    # the ground does not touch a clamped half-system; the stopper restitution is stopper_rebound
    assert "ground.stiffness" in tr.result.inert and "flexure.stopper_restitution" not in fitted


@pytest.mark.slow
def test_cli_hidden_parameter_json_and_repaired_file(tmp_path, capsys):
    out = tmp_path / "stiff"
    assert main(["synth", "--experiment", "bench", "--hidden", "flexure.stiffness=3.0e-4", "--noise", "0.02",
                 "--seed", "3", "-o", str(out)]) == 0
    truth = json.loads((out / "truth.json").read_text())
    assert truth["hidden"] == [{"effect": "flexure.stiffness", "params": {"stiffness": 3.0e-4},
                                "unit": "N*m/rad", "file_value": 2.5e-4}]
    capsys.readouterr()
    assert main(["diagnose", str(out), "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert [n["effect"] for n in res["named"]] == ["flexure.stiffness"]
    n = res["named"][0]
    assert set(n) == {"effect", "params", "ci", "evidence", "unit", "fold_params"} and n["unit"] == "N*m/rad"
    assert n["params"]["stiffness"] == pytest.approx(3.0e-4, rel=TOLERANCE)
    # the repaired file sets the key (file unit), cites the diagnosis, and loads
    path = out / "repaired_vehicle.yaml"
    doc = yaml.safe_load(path.read_text())
    entry = doc["flexure"]["stiffness"]
    assert entry["unit"] == "N*m/rad" and entry["source"].startswith("fwmav-swarm diagnose")
    assert "effects" not in doc
    v = Vehicle.load(path)
    assert v.p["flexure"]["stiffness"] == pytest.approx(n["params"]["stiffness"], rel=1e-5)
    assert v.p["flexure"]["stopper_angle"] == pytest.approx(Vehicle.load("baseline").p["flexure"]["stopper_angle"])


@pytest.mark.parametrize("spec,match", [
    ("wing.plate_mass", "needs VALUE"),
    ("wing.plate_mass=abc", "needs VALUE"),
    ("wing.plate_mas=0.1", "no parameter wing.plate_mas"),
    ("body.inertia_diag=3", "not a number"),
    ("wing.plate_mass=-1", "wing.plate_mass"),
])
def test_synth_rejects_bad_parameter(tmp_path, capsys, spec, match):
    assert main(["synth", "--experiment", "bench", "--hidden", spec, "-o", str(tmp_path / "x")]) == 2
    assert match in capsys.readouterr().err
