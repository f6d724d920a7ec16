"""The thesis reproduction checks of `fwmav-swarm validate` (fwmav_swarm.checks.thesis).

Every result must pass, except the ones below, which the model genuinely does not reproduce
(each result's `detail` gives the numbers and the reason). They are strict xfails: if a model
change makes one pass, the test fails and the entry must be removed.
"""
import json
import math

import pytest

from fwmav_swarm import checks as V
from fwmav_swarm.checks import thesis as T

# check name -> the results it returns, in order (the CLI and its users rely on these names)
RESULTS = {
    "aero_coefficients": ["aero_CL_45deg", "aero_CD_90deg", "aero_Crot_x0_0"],
    "beta_planform": ["beta_r1_hat", "beta_p", "beta_q"],
    "prescribed_lift": ["prescribed_lift_per_wing"],
    "resonance_sweep": ["resonance_eq2.6_frequency", "resonance_amplitude_peak", "resonance_current_minimum",
                        "resonance_peak_in_vacuo"],
    "table3.2_proof_mass": ["table3.2_rotor_inertia",
                            "table3.2_amplitude_resonant", "table3.2_current_resonant", "table3.2_torque_resonant",
                            "table3.2_efficiency_resonant",
                            "table3.2_amplitude_gm15", "table3.2_current_gm15", "table3.2_torque_gm15",
                            "table3.2_efficiency_gm15",
                            "table3.2_amplitude_ratio", "table3.2_efficiency_ratio"],
    "thermal_case_80C": ["thermal_case_80C", "thermal_case_80C_heatsink"],
    "pitch_oscillation": ["pitch_oscillation_no_dampers", "pitch_oscillation_damper_ratio"],
    "flight_open_loop": ["flight_open_loop_fall_time"],
    "flight_hover": ["flight_hover_position_rms", "flight_hover_attitude_rms"],
    "flight_waypoints": ["flight_waypoints_and_landing"],
    "flight_gust": ["flight_gust_0.5mps_error_after_2s"],
    "flight_thermal": ["hover_current", "hover_case_80c_time"],
}
SLOW = {"resonance_sweep", "table3.2_proof_mass", "pitch_oscillation",  # a few seconds each
        "flight_open_loop", "flight_hover", "flight_waypoints", "flight_gust", "flight_thermal"}

KNOWN_FAILURES = {
    "resonance_amplitude_peak":
        "with aerodynamics the flap-amplitude peak lies about 2 Hz below eq. 2.6 (added air mass and heavy "
        "quasi-steady drag damping, which eq. 2.6 leaves out); the current minimum and the in-vacuo peak agree",
    "pitch_oscillation_no_dampers":
        "scored at the default (flight) vehicle's own hover drive without dampers, the body pitch oscillates "
        "+-9.3 deg, not the thesis's +-50 deg; the 841 rpm drive at which it would reach +-34 deg is not a hover "
        "of the model (docs/real-vehicle-evidence.md)",
    "flight_gust_0.5mps_error_after_2s":
        "with the flight vehicle (lift factor 0.58: a larger hover stroke, more drag in a 0.5 m/s wind) the worst "
        "of 20 seeds is 22.7 mm 2 s after the step, above 20 mm; the forward gains were placed for the bench model",
    "table3.2_efficiency_gm15":
        "with the GM15 amplitude read from Table 3.3 (52.65 deg) the fit puts the GM15-alone current 12 % above "
        "the table's 0.299 A at its torque, so its efficiency comes out 3.6 % against 4.29 % (not fitted)",
}

_cache: dict = {}


def results_of(check):
    if check not in _cache:
        _cache[check] = V.run_checks([check])
    return _cache[check]


def _params():
    out = []
    for check, names in RESULTS.items():
        for name in names:
            marks = [pytest.mark.slow] if check in SLOW else []
            if name in KNOWN_FAILURES:
                marks.append(pytest.mark.xfail(strict=True, reason=KNOWN_FAILURES[name]))
            out.append(pytest.param(check, name, marks=marks, id=name))
    return out


def test_registry_matches_the_expected_checks():
    assert [n for n, _ in V.CHECKS] == list(RESULTS)


@pytest.mark.parametrize("check,name", _params())
def test_check_passes(check, name):
    rs = results_of(check)
    assert [r.name for r in rs] == RESULTS[check]
    r = next(r for r in rs if r.name == name)
    assert isinstance(r, V.CheckResult)
    assert isinstance(r.value, float) and math.isfinite(r.value)
    assert isinstance(r.target, float) and math.isfinite(r.target)
    assert r.tolerance and r.detail
    assert r.passed, f"{r.name}: {r.value:.4g} {r.unit} vs {r.target:.4g} ({r.tolerance}): {r.detail}"


def test_run_checks_selects_by_name_reports_progress_and_serialises():
    seen = []
    rs = V.run_checks(["thermal_case_80C", "beta_planform"], progress=seen.append)
    assert seen == ["beta_planform", "thermal_case_80C"]  # CHECKS order
    assert [r.name for r in rs] == RESULTS["beta_planform"] + RESULTS["thermal_case_80C"]
    json.dumps([{"name": r.name, "value": r.value, "target": r.target, "tolerance": r.tolerance,
                 "unit": r.unit, "passed": bool(r.passed)} for r in rs], allow_nan=False)


def test_run_checks_rejects_unknown_names():
    with pytest.raises(ValueError, match="known checks"):
        V.run_checks(["no_such_check"])


def test_prescribed_lift_states_the_pitch_time_course():
    r = results_of("prescribed_lift")[0]
    assert f"tanh({T.PITCH_KAPPA:g} cos" in r.detail and "d_w = 35 mm" in r.detail


def test_flip_fraction_of_the_tanh_pitch_law():
    # phi = tanh(k cos)/tanh(k): small kappa -> |cos| < 0.9 for 2 asin(0.9)/pi of the half-stroke
    assert T._flip_fraction(1e-4) == pytest.approx(2 / math.pi * math.asin(0.9), rel=1e-4)
    assert T._flip_fraction(2.0) == pytest.approx(0.46, abs=0.01)
    assert T._flip_fraction(8.0) < T._flip_fraction(2.0)


def test_harmonic_fit_derivatives():
    import numpy as np
    f = 20.0
    t = np.linspace(0.0, 0.2, 400, endpoint=False)
    y = (0.3 + 1.2 * np.sin(2 * np.pi * f * t + 0.4) + 0.1 * np.cos(6 * np.pi * f * t))[:, None]
    c = T._harmonic_fit(t, y, f)
    w = 2 * np.pi * f
    tt = np.array([0.0123])
    assert T._harmonic_eval(c, tt, f)[0, 0] == pytest.approx(
        0.3 + 1.2 * np.sin(w * tt[0] + 0.4) + 0.1 * np.cos(3 * w * tt[0]), abs=1e-12)
    assert T._harmonic_eval(c, tt, f, 1)[0, 0] == pytest.approx(
        1.2 * w * np.cos(w * tt[0] + 0.4) - 0.3 * w * np.sin(3 * w * tt[0]), rel=1e-10)
    assert T._harmonic_eval(c, tt, f, 2)[0, 0] == pytest.approx(
        -1.2 * w * w * np.sin(w * tt[0] + 0.4) - 0.9 * w * w * np.cos(3 * w * tt[0]), rel=1e-10)
