"""Batched equals sequential, on any thread count."""
import numpy as np
import pytest

import fwmav_swarm as fs


def make_batch(threads):
    v = fs.Vehicle.load()
    vs = []
    for i in range(6):
        vi = v.copy()
        if i % 2:
            vi.p["dampers"]["enabled"] = False
        if i == 3:
            vi.set_effect("spring_asymmetry", True)
        vs.append(vi)
    s = fs.Swarm(vs, mode="free", threads=threads, variation_seed=7)
    return s


def drive(s, idx):
    k = np.arange(s.n) if idx is None else np.array([idx])
    vpp = 1.8 + 0.1 * k[:, None] * np.ones((1, 2))
    return vpp, 2.45 + 0.02 * k[:, None] * np.ones((1, 2))


@pytest.mark.parametrize("threads", [1, 2])
def test_batched_matches_single_vehicle_runs(threads):
    s = make_batch(threads)
    s.reset(positions=np.tile([0.0, 0.0, 2.0], (s.n, 1)))
    vpp, vb = drive(s, None)
    s.set_drive(vpp=vpp, vb=vb, freq=23.0)
    steps = int(round(10 / 23 / s.dt))
    s.step(steps)
    for i in range(s.n):
        single = fs.Swarm([s.vehicles[i]], mode="free", params=[s.params(i)], threads=1)
        single.reset(positions=[[0.0, 0.0, 2.0]])
        vpp_i, vb_i = drive(s, i)
        single.set_drive(vpp=vpp_i, vb=vb_i, freq=23.0)
        single.step(steps)
        for name in ["pos", "quat", "vel", "omega", "theta", "phi", "theta_dot", "phi_dot", "T_winding", "T_case"]:
            a, b = getattr(s, name)[i], getattr(single, name)[0]
            scale = max(np.max(np.abs(b)), 1e-12)
            assert np.max(np.abs(a - b)) / scale <= 1e-9, (i, name, a, b)


def test_vehicle_variation_is_seeded_and_spread():
    v = fs.Vehicle.load()
    a = fs.Swarm(v, n=200, variation_seed=3)
    b = fs.Swarm(v, n=200, variation_seed=3)
    c = fs.Swarm(v, n=200)
    bm_a = np.array([a.params(i).b_m for i in range(a.n)])
    bm_b = np.array([b.params(i).b_m for i in range(b.n)])
    bm_c = np.array([c.params(i).b_m for i in range(c.n)])
    assert np.array_equal(bm_a, bm_b)
    assert np.ptp(bm_c) == 0.0
    # spread of friction follows the unloaded-current spread (8.1 / 63.7 ~ 13 %, plus the gearbox)
    rel = bm_a.std() / bm_a.mean()
    assert 0.08 < rel < 0.35, rel
