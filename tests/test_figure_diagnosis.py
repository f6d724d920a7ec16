"""The diagnosis on the thesis's summary figures (issue 13): predictors against independent numbers,
the payload section, a withheld figure, the JSON contract and bad input."""
import json
import subprocess
import sys
from pathlib import Path

import pytest

import fwmav_swarm as fs
from fwmav_swarm.diagnose import figure_diagnosis as fd
from fwmav_swarm.diagnose import figure_models as fm
from fwmav_swarm.diagnose.figures import FiguresFileError, load_figures
from fwmav_swarm.vehicle import VehicleFileError

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks" / "real_vehicle"))


def _at_mass(total_g: float) -> fs.Vehicle:
    v = fs.Vehicle.load("thesis_3g2")
    v.p["payload"]["extra_mass"] = total_g * 1e-3 - v.flight_mass()
    v.validate()
    return v


def test_hover_predictor_against_the_independent_bench_solver_and_the_evidence_page():
    """Hover current at the tether-implied 5.83 g. docs/real-vehicle-evidence.md, table (a), measured
    with benchmarks/real_vehicle/common.py (10 beats, a 9 + 3 point sweep): 0.253 A, 552 rpm. The
    predictor averages 6 beats after the same 0.6 s start-up and interpolates a 4 + 2 point sweep; both
    are steady-state means of the same engine, so they must agree within 2 % (the doc rounds to 3
    digits). Run here against common.hover_points directly as well."""
    from common import hover_points
    v = _at_mass(5.83)
    p = fm.predict([v], ["hover_current", "hover_effective_speed"])
    assert abs(p["hover_current"][0] / 0.253 - 1) < 0.02, p["hover_current"]
    assert abs(p["hover_effective_speed"][0] / 552.0 - 1) < 0.02, p["hover_effective_speed"]
    ref = hover_points([v], [v.flight_mass() * 9.81])
    assert abs(p["hover_current"][0] / ref["current"][0] - 1) < 0.01


def test_table46_lift_and_tether_share_predictors():
    """Prescribed Table 4.6 kinematics: the evidence page's 89.4 mN per wing (twist_factor.py);
    the tether's share of the Table 6.1 vehicle plus the tether: 0.35 / 3.55 g."""
    p = fm.predict([fs.Vehicle.load("thesis_3g2")], ["t46_rigid_lift_raw", "tether_weight_fraction"])
    assert abs(p["t46_rigid_lift_raw"][0] - 89.4) < 0.5
    assert abs(p["tether_weight_fraction"][0] - 100 * 0.35 / 3.55) < 1e-9


def test_payload_adds_mass_to_the_body_and_validates():
    v = fs.Vehicle.load("thesis_3g2")
    assert v.payload_mass() == 0.0
    v.p["payload"]["marker_count"] = 5
    v.p["payload"]["tether_attached"] = True
    assert abs(v.flight_mass() - 4.30e-3) < 1e-12          # 3.2 g + 5 x 0.15 g + 0.35 g (sec. 6.3)
    from fwmav_swarm.engine_params import to_engine_params
    P0, P1 = to_engine_params(fs.Vehicle.load("thesis_3g2")), to_engine_params(v)
    assert abs((P1.body_mass - P0.body_mass) - 1.10e-3) < 1e-12
    assert P1.body_inertia[0] > P0.body_inertia[0]          # markers off the axis add roll inertia
    v.p["payload"]["marker_count"] = 2.5
    with pytest.raises(VehicleFileError, match="payload.marker_count"):
        v.validate()


def test_the_shipped_flight_vehicle_predicts_withheld_figures_better_than_the_bench_vehicle():
    """hover_heatsink_case_80c_time (83 s) and hover_effective_speed (841 rpm) are held out of the fit
    (figure_diagnosis.FIT_FIGURES); the repaired vehicle predicts both closer than the baseline."""
    F = load_figures("thesis")
    names = ["hover_heatsink_case_80c_time", "hover_effective_speed"]
    assert not set(names) & set(fd.FIT_FIGURES)
    p = fm.predict([fs.Vehicle.load("thesis_3g2"), fs.Vehicle.load("thesis_3g2_flight")], names)
    for n in names:
        assert abs(p[n][1] - F[n].value) < abs(p[n][0] - F[n].value), (n, p[n])


@pytest.fixture(scope="module")
def small_run():
    """The workflow with three candidates only (about 30 s)."""
    return fd.run("thesis", only=["twist_lift_factor", "payload.markers_and_tether", "actuator.winding_resistance"],
                  max_rounds=2)


def test_small_run_names_the_lift_factor_and_withholds_figures(small_run):
    r = small_run
    assert [n["effect"] for n in r.named][:1] == ["twist_lift_factor"]
    lf = r.named[0]["params"]["lift_factor"]
    lo, hi = r.named[0]["ci"]["lift_factor"]
    assert lo <= lf <= hi and 0.5 <= lf <= 0.7
    n = "hover_heatsink_case_80c_time"       # withheld, and predicted better
    assert n in r.heldout and n not in r.fit
    m = r.figset[n].value
    assert abs(r.final[n] - m) < abs(r.baseline[n] - m)


def test_closest_candidate_is_searched_over_its_whole_range(small_run):
    """Table 3.2's resonant column is ~9 % high in the model; the winding resistance (the thesis gives only
    R > 12.5 Ohm) moves its RMS current onto the measurement somewhere inside its range, past it at the
    range's end. The report must name that candidate with what it reaches, not claim nothing moves it."""
    u = {x["name"]: x for x in small_run.unexplained}
    n = "t32_resonant_irms"
    assert n in u, sorted(u)
    e = u[n]
    m = small_run.figset[n].value
    assert e["closest"] == "actuator.winding_resistance"
    assert 12.5 < e["closest_value"] < 18.75
    assert abs(e["closest_prediction"] - m) < 0.25 * abs(e["model"] - m)
    assert "no candidate moves" not in e["why_not_enough"]
    assert "winding_resistance" in e["why_not_enough"] and "chi^2" in e["why_not_enough"]


def test_json_contract(small_run):
    j = json.loads(json.dumps(small_run.as_json()))
    for k in ("named", "gap_before", "gap_after", "heldout_before", "heldout_after", "figures", "verdict",
              "heldout_improved", "unexplained", "not_simulated"):
        assert k in j
    F = load_figures("thesis")
    names = set()
    for f in j["figures"]:
        assert set(f) >= {"name", "unit", "measured", "uncertainty", "baseline", "repaired", "used_for",
                          "provenance", "source"}
        assert f["used_for"] in ("fit", "heldout")
        assert f["provenance"] != "model-derived"
        assert f["measured"] == F[f["name"]].value and f["unit"] == F[f["name"]].unit
        names.add(f["name"])
    assert {f["name"] for f in j["figures"] if f["used_for"] == "fit"} == set(fd.FIT_FIGURES)
    # every figure is either scored or listed with a reason
    assert names | {x["name"] for x in j["not_simulated"]} == set(F.names())
    assert all(x["reason"] for x in j["not_simulated"])
    e = j["named"][0]
    assert e["effect"] == "twist_lift_factor" and isinstance(e["params"]["lift_factor"], float)


def _cli(*args):
    code = "import sys; from fwmav_swarm.cli import main; sys.exit(main(sys.argv[1:]))"
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True)


def test_unknown_set_name_is_an_error_naming_the_shipped_sets():
    r = _cli("diagnose", "no_such_set", "--json")
    assert r.returncode == 2 and "thesis" in r.stderr


def test_malformed_figures_name_the_file_and_key(tmp_path):
    p = tmp_path / "figures.yaml"
    p.write_text("format_version: 1\nfigures:\n  - name: hover_current\n    value: 0.24\n    unit: A\n"
                 "    uncertainty_source: printed\n    source: x\n    provenance: bench-measured\n    conditions: {}\n")
    with pytest.raises(FiguresFileError, match="hover_current.*'uncertainty'"):
        load_figures(p)
    r = _cli("diagnose", str(p))
    assert r.returncode == 2 and "uncertainty" in r.stderr
    p.write_text("format_version: 1\nfigures:\n  - name: hover_current\n    value: 240\n    unit: mA\n"
                 "    uncertainty: 20\n    uncertainty_source: printed\n    source: x\n    provenance: bench-measured\n"
                 "    conditions: {}\n")
    with pytest.raises(ValueError, match="hover_current.*'unit'.*'A'"):
        fm.check_units(load_figures(p))
