"""Sensor nuisances in the diagnosis (issue 16): the acquisition's delay, per-channel offset, gain and
drift and coloured noise are fitted before any physics is named.

The issue's measured failure: bench data whose measured channels lag the drive by one sample (2 ms),
gearbox wear hidden, 2 % noise, named twist_lift_factor and stopper_rebound (and, with the estimate:
parameters, actuator.rotor_inertia + a tiny gearbox wear) instead of gearbox_wear. With the nuisances
fitted diagnose names gearbox_wear, recovers the delay, offsets, gains and drifts within their 95 %
intervals, and names nothing on clean-physics data that carries the same nuisances.
"""
from functools import lru_cache

import numpy as np
import pytest

from fwmav_swarm.diagnose import synth
from fwmav_swarm.diagnose.trial import run_trial

SENSOR = dict(offset=["force_z=0.005", "current_left=0.01"], gain=["current_left=1.04", "voltage_left=0.97"],
              drift=["torque_x=0.0002"])


@lru_cache(maxsize=None)
def trial(hidden, delay, noise_corr=0.0, nuisances=True, seed=3):
    s = synth.parse_sensor("bench", delay=delay, noise_corr=noise_corr, **SENSOR)
    return run_trial(hidden, noise=0.02, seed=seed, kind="bench", sensor=s, nuisances=nuisances)


def test_one_sample_delay_without_nuisances_misnames():
    """The failure the issue measured, reproduced: compared as recorded, the 2 ms lag makes the
    workflow name something other than gearbox wear alone."""
    tr = run_trial("gearbox_wear", noise=0.02, seed=3, kind="bench",
                   sensor=synth.parse_sensor("bench", delay=0.002), nuisances=False)
    assert tr.named != ["gearbox_wear"], tr.result.verdict


@pytest.mark.parametrize("delay", [0.002, 0.006])
def test_names_gearbox_wear_and_recovers_the_sensor(delay):
    tr = trial("gearbox_wear", delay)
    assert tr.named == ["gearbox_wear"], tr.result.verdict
    assert tr.param_error <= 0.05, (tr.value_fit, tr.value_true)
    sen = tr.result.sensor
    lo, hi = sen["delay_s"]["ci"]
    assert lo - 1e-12 <= delay <= hi + 1e-12, sen["delay_s"]
    assert abs(sen["delay_s"]["value"] - delay) < 1e-9
    truth = {("force_z", "offset"): 0.005, ("current_left", "offset"): 0.01, ("current_left", "gain"): 1.04,
             ("voltage_left", "gain"): 0.97, ("torque_x", "drift"): 0.0002}
    for (c, k), v in truth.items():
        e = sen["channels"][c][k]
        assert e["ci"][0] <= v <= e["ci"][1], (c, k, v, e)
    # channels without a nuisance: gain 1 and zero offset and drift inside their intervals
    e = sen["channels"]["phi_left"]
    assert e["gain"]["ci"][0] <= 1.0 <= e["gain"]["ci"][1] and e["offset"]["ci"][0] <= 0.0 <= e["offset"]["ci"][1]
    assert tr.result.named[0]["evidence"]["closes_gap"], tr.result.verdict


@pytest.mark.parametrize("delay,noise_corr", [(0.006, 0.0), (0.004, 0.5)])
def test_no_false_discovery_with_nuisances(delay, noise_corr):
    """Clean physics (nothing hidden) recorded through the same imperfect sensor: nothing is named."""
    tr = trial(None, delay, noise_corr)
    assert tr.named == [], tr.result.verdict
    lo, hi = tr.result.sensor["delay_s"]["ci"]
    assert lo - 1e-12 <= delay <= hi + 1e-12


def test_missing_channel_is_reported(tmp_path):
    """A channel the experiment records but the data lack is listed (and said in the report)."""
    from fwmav_swarm.diagnose import report, workflow
    d, _ = synth.synthesize("bench", {}, 0.02, 5)
    del d.columns["force_y"]
    d.columns["torque_z"] = np.full(d.time.size, np.nan)
    res = workflow.run(d)
    assert {m["channel"]: m["reason"] for m in res.missing} == {"torque_z": "empty (no finite sample)",
                                                                 "force_y": "not in the record"}
    page = report.write_report(res, tmp_path, "test-data").read_text()
    assert "Channels not compared (2)" in page and "<b>force_y</b> [N]: not in the record" in page


def test_fit_channels_and_projection_are_exact_least_squares():
    """Noise-free y = g p + o + r t: fit_channels returns g, o, r exactly (intervals collapse); the
    Problem's projection leaves no residual for the reference model; in a thermal run the case
    temperature gets no nuisance (an offset of the case sensor stays in the residual)."""
    from fwmav_swarm.diagnose import nuisance as nz
    from fwmav_swarm.diagnose.scoring import Problem, bootstrap_weights
    t = np.arange(700) / 500.0
    p = {"force_z": 0.03 * np.sin(2 * np.pi * 23 * t) + 0.01, "T_case_left": 25 + 5 * t + np.sin(t)}
    y = {"force_z": 1.04 * p["force_z"] + 0.005 + 0.0003 * t, "T_case_left": p["T_case_left"]}
    block = np.minimum((t / 0.05).astype(int), 27)
    w = np.vstack([np.ones((1, 28)), bootstrap_weights(28, 50, np.random.default_rng(0))])
    fit = nz.fit_channels(y, p, ["force_z", "T_case_left"], t, block, w, kind="thermal")
    assert fit["force_z"]["gain"]["value"] == pytest.approx(1.04, rel=1e-9)
    assert fit["force_z"]["offset"]["value"] == pytest.approx(0.005, rel=1e-7)
    assert fit["force_z"]["drift"]["value"] == pytest.approx(0.0003, rel=1e-6)
    assert fit["T_case_left"]["gain"] == {"value": 1.0, "ci": [1.0, 1.0], "fitted": False}
    assert fit["T_case_left"]["offset"]["value"] == 0.0 and not fit["T_case_left"]["offset"]["fitted"]
    terms = lambda c: nz.terms(c, "thermal")
    prob = Problem.build(y, ["force_z", "T_case_left"], block, t=t, reference=p, terms=terms)
    assert np.max(np.abs(prob.y - prob.normalise(p))) < 1e-9
    y2 = {**y, "T_case_left": p["T_case_left"] + 0.3}
    prob2 = Problem.build(y2, ["force_z", "T_case_left"], block, t=t, reference=p, terms=terms)
    r = (prob2.y - prob2.normalise(p))[1] * prob2.scale[1]
    np.testing.assert_allclose(r, 0.3, rtol=1e-9)
