"""Lane groups (issue 14): the engine integrates Swarm.MAX_LANES vehicles at once in SIMD lanes. The
trajectories must not depend on it: lanes = 1 and lanes = MAX_LANES bitwise equal over 10 wing beats,
with different parameters, modes and drive commands inside one lane group, and a diverging vehicle
leaving its neighbours bit-identical to a run without it."""
from __future__ import annotations

import numpy as np
import pytest

import fwmav_swarm as fs
from fwmav_swarm.engine_params import MODES, to_engine_params

W = fs.Swarm.MAX_LANES
BEATS10 = int(round(10 / (23.0 * fs.DEFAULT_DT)))  # substeps of 10 wing beats at 23 Hz and the default substep (1450)
FIELDS = ("pos", "quat", "vel", "omega", "theta", "phi", "theta_dot", "phi_dot", "T_case", "T_winding")


def _state(s: fs.Swarm) -> dict:
    out = {f: np.array(getattr(s, f), copy=True) for f in FIELDS if hasattr(s, f)}
    out.update({k: np.array(v, copy=True) for k, v in s.means().items()})
    out["events"] = np.array(s.events, copy=True)
    return out


def _mixed_params(n: int) -> list:
    """n vehicles that differ: modes, wing models, effects, strip counts, parameter values."""
    v = fs.Vehicle.load()
    rng = np.random.default_rng(3)
    out = []
    for i in range(n):
        mode = ("free", "bench", "prescribed")[i % 3]
        p = to_engine_params(v, mode, "proof_mass" if i % 5 == 4 else "plate", 2e-8, rng)
        p.K_w = p.K_w * (1.0 + 0.05 * i)
        on, p0, p1 = list(p.effects_on), list(p.effects_p0), list(p.effects_p1)
        eff = fs._engine.Effect
        if i % 4 == 1:
            on[int(eff.twist_lift_factor)], p0[int(eff.twist_lift_factor)], p1[int(eff.twist_lift_factor)] = 1, 0.7, 1.5
        if i % 4 == 2:
            on[int(eff.wake_capture)], p0[int(eff.wake_capture)], p1[int(eff.wake_capture)] = 1, 0.3, 0.1
        if i % 4 == 3:
            on[int(eff.stroke_plane_compliance)], p0[int(eff.stroke_plane_compliance)], p1[int(eff.stroke_plane_compliance)] = 1, 150.0, 0.2
            on[int(eff.spring_asymmetry)], p0[int(eff.spring_asymmetry)] = 1, 0.2
        p.effects_on, p.effects_p0, p.effects_p1 = on, p0, p1
        assert p.mode == MODES[mode]
        out.append(p)
    return out


def _mixed_swarm(lanes: int, n: int) -> fs.Swarm:
    s = fs.Swarm(None, params=_mixed_params(n), lanes=lanes, threads=1)
    pos = np.zeros((n, 3))
    pos[:, 2] = 1.0
    s.reset(positions=pos)
    s.set_drive(vpp=np.linspace(1.6, 2.4, n)[:, None], vb=2.5, freq=np.linspace(21.0, 24.0, n)[:, None],
                current_loop=np.arange(n) % 3 == 1)
    return s


def test_lanes_are_a_speed_setting_only():
    assert W >= 1
    s = fs.Swarm(fs.Vehicle.load(), n=3)
    assert s.lanes == W
    s.lanes = 1
    assert s.lanes == 1
    with pytest.raises(ValueError):
        s.lanes = 3


def test_one_lane_and_w_lanes_bitwise_equal_over_10_beats_mixed_group():
    n = W + 3  # a full lane group and a partial one
    a, b = _mixed_swarm(1, n), _mixed_swarm(W, n)
    for s in (a, b):
        s.reset_accumulators()
        s.step(BEATS10 // 2)
        s.step(BEATS10 - BEATS10 // 2)
    sa, sb = _state(a), _state(b)
    for k in sa:
        assert np.array_equal(sa[k], sb[k]), k
    assert np.all(a.active == 1)
    assert np.ptp(sa["theta"][:, 0]) > 0.1  # the vehicles really differ


def test_sine_current_loop_and_raw_volts_in_one_group():
    def run(lanes):
        s = fs.Swarm(fs.Vehicle.load(), n=W, mode="bench", lanes=lanes, threads=1)
        s.set_drive(vpp=2.0, vb=2.5, freq=23.0, current_loop=np.arange(W) % 2 == 0)
        s.step(300)
        s.set_voltage(np.linspace(-3.0, 3.0, W)[:, None] * np.array([1.0, -0.5]))  # raw volts for all
        s.step(100)
        return _state(s)
    a, b = run(1), run(W)
    for k in a:
        assert np.array_equal(a[k], b[k]), k


def test_sampled_steps_equal_across_lanes():
    a, b = _mixed_swarm(1, W), _mixed_swarm(W, W)
    at = [26, 52, 78, 217]
    ra, rb = a.step_sampled(217, at).raw, b.step_sampled(217, at).raw
    assert np.array_equal(ra, rb)


def test_diverging_vehicle_leaves_its_lane_neighbours_bit_identical():
    n = W
    bad = 3  # a free-flying vehicle

    def run(diverge: bool):
        params = _mixed_params(n)
        if diverge:
            params[bad].K_w = -1e-2  # a negative flexure stiffness, no stoppers: the pitch runs away
            params[bad].stoppers_on = 0
        s = fs.Swarm(None, params=params, lanes=W, threads=1)
        pos = np.zeros((n, 3))
        pos[:, 2] = 1.0
        s.reset(positions=pos)
        s.set_drive(vpp=np.linspace(1.6, 2.4, n)[:, None], vb=2.5, freq=np.linspace(21.0, 24.0, n)[:, None],
                    current_loop=np.arange(n) % 3 == 1)
        s.reset_accumulators()
        s.step(BEATS10)
        return s

    ref, div = run(False), run(True)
    assert div.active[bad] == 0 and div.events[bad] & fs.EVENT_BITS["diverged"]
    assert np.all(np.delete(div.active, bad) == 1)
    sr, sd = _state(ref), _state(div)
    others = np.arange(n) != bad
    for k in sr:
        assert np.array_equal(sr[k][others], sd[k][others]), k
