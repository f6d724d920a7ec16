"""The averaged fidelity's C++ kernel (cpp/include/fwmav/averaged.hpp, `_engine.averaged_step`)
against its NumPy twin (`AveragedSwarm(..., reference=True)`, python/fwmav_swarm/averaged.py):
the same states, snapshots, events and accumulators over 40 control periods of tumbling, landing,
crashing, heating and frozen vehicles in wind; a vehicle's result independent of its batch and of the
thread count; the arrays it is handed checked by name."""
import numpy as np
import pytest

pytest.importorskip("pettingzoo")
from fwmav_swarm import _engine  # noqa: E402
from fwmav_swarm.averaged import averaged_swarm  # noqa: E402
from fwmav_swarm.envs import pollination_v0  # noqa: E402
from fwmav_swarm.swarm import EVENT_BITS  # noqa: E402

STATE = ("pos", "vel", "omega", "quat", "T_case", "T_winding", "time", "current", "p_elec", "omega_eff")
ACC = ("acc_time", "acc_p_elec", "acc_current_sq")
AT = [3, 40, 80, 120, 145]   # snapshot substep counts of a 145-substep period (one 23 Hz wing beat)


@pytest.fixture(scope="module")
def hover():
    env = pollination_v0.parallel_env("hover", max_cycles=5, overrides={
        "swarm.n_vehicles": 2, "simulation.threads": 1, "simulation.fidelity": "averaged"})
    return env.scenario, env.vehicle, env.calibration


def _scatter(s, seed):
    """Vehicles in the air and near the ground, tumbling, moving and warm (some cases near 80 C)."""
    r = np.random.default_rng(seed)
    n = s.n
    s.reset(positions=np.column_stack([r.uniform(-1, 1, n), r.uniform(-1, 1, n), r.uniform(0.05, 3.0, n)]))
    q = r.normal(size=(n, 4))
    s.quat[:] = q / np.linalg.norm(q, axis=1, keepdims=True)
    s.omega[:] = r.normal(0, 3, (n, 3))
    s.vel[:] = r.normal(0, 1, (n, 3))
    s.T_case[:] = r.uniform(25, 79.9, (n, 2))
    s.T_winding[:] = s.T_case + r.uniform(0, 10, (n, 2))


def _drive(s, cal, seed, first=None):
    """Random commands (from motors off to above the calibrated range) and wind for a period; `first`
    (vpp, vb, wind) replaces the leading rows. Returns (vpp, vb, wind)."""
    r = np.random.default_rng(seed)
    n = s.n
    vpp = r.uniform(0, 1.1, (n, 2)) * cal.vpp_range[:, :, 1].max()
    vb = r.uniform(2.3, 2.7, (n, 2))
    vpp[0], vb[0] = 0.0, 2.5                       # motors off: no force, no current
    wind = r.normal(0, 0.5, (n, 3))
    for x, y in zip((vpp, vb, wind), first or ()):
        x[:len(y)] = y
    s.set_drive(vpp=vpp, vb=vb, current_loop=True)
    s.set_wind(wind)
    return vpp, vb, wind


def test_kernel_equals_numpy_twin(hover):
    scn, veh, cal = hover
    a = averaged_swarm(scn, veh, cal, reps=8)                  # 16 vehicles
    b = averaged_swarm(scn, veh, cal, reps=8, reference=True)
    for s in (a, b):
        _scatter(s, 5)
        s.active[3] = 0                                          # a frozen vehicle stays as it is
        s.T_case[2] = s._case_limit[2] + 5.0                     # past both thermal limits
        s.T_winding[2] = s._wind_limit[2] + 5.0
    frozen = a.pos[3].copy()
    seen = 0
    for it in range(40):
        for s in (a, b):
            _drive(s, cal, 100 + it)
        sa, sb = a.step_sampled(145, AT), b.step_sampled(145, AT)
        np.testing.assert_allclose(sa.raw, sb.raw, rtol=1e-12, atol=1e-12)
        for nm in STATE:
            np.testing.assert_allclose(getattr(a, nm), getattr(b, nm), rtol=1e-12, atol=1e-12, err_msg=nm)
        for nm in ACC:
            np.testing.assert_allclose(getattr(a._e, nm), getattr(b._e, nm), rtol=1e-12, atol=1e-12, err_msg=nm)
        assert np.array_equal(a.events, b.events) and np.array_equal(a.active, b.active)
        seen |= np.bitwise_or.reduce(a.events)
    # the run went through the branches it is meant to check
    for ev in ("crashed", "landed", "ground_contact", "case_limit", "winding_limit"):
        assert seen & EVENT_BITS[ev], ev
    assert np.array_equal(a.pos[3], frozen) and a.time[3] == 0.0
    assert a.current[0].max() == 0.0 and a.time[0] == pytest.approx(40 * 145 * scn.dt)


def test_vehicle_independent_of_batch_and_threads(hover):
    """Vehicle rows of a 2000-vehicle batch on 2 threads (the kernel's threaded path) are bitwise the
    rows of a 16-vehicle batch on one thread."""
    scn, veh, cal = hover
    small = averaged_swarm(scn, veh, cal, reps=8, threads=1)
    big = averaged_swarm(scn, veh, cal, reps=1000, threads=2)
    _scatter(small, 9)
    _scatter(big, 9)
    for nm in STATE:
        getattr(big, nm)[:16] = getattr(small, nm)
    for it in range(5):
        _drive(big, cal, 60 + it, first=_drive(small, cal, 50 + it))
        ss, sb = small.step_sampled(145, AT), big.step_sampled(145, AT)
        assert np.array_equal(ss.raw, sb.raw[:, :16])
        for nm in STATE:
            assert np.array_equal(getattr(small, nm), getattr(big, nm)[:16]), nm
        assert np.array_equal(small.events, big.events[:16])


def test_kernel_arrays_checked_by_name(hover):
    scn, veh, cal = hover
    s = averaged_swarm(scn, veh, cal)
    e = s._e
    arrays = dict(s._kparams, vpp=s._vpp, vb=s._vb, wind=s._wind, pos=s.pos, vel=s.vel, omega=s.omega,
                  quat=s.quat, T_winding=s.T_winding, T_case=s.T_case, time=s.time, current=s.current,
                  p_elec=s.p_elec, omega_eff=s.omega_eff, acc_time=e.acc_time, acc_p_elec=e.acc_p_elec,
                  acc_current_sq=e.acc_current_sq, events=s.events, active=s.active)
    assert set(_engine.AVERAGED_FIELDS) | {"contacts", "events", "active"} == set(arrays)
    _engine.averaged_step(arrays, 10, scn.dt, 1, [5, 10])      # the complete set is accepted
    with pytest.raises(KeyError, match="'T_case' is missing"):
        _engine.averaged_step({k: v for k, v in arrays.items() if k != "T_case"}, 10, scn.dt, 1, [])
    with pytest.raises(TypeError, match="'events'.*int64"):
        _engine.averaged_step({**arrays, "events": s.events.astype(float)}, 10, scn.dt, 1, [])
    with pytest.raises(ValueError, match="'pos'.*C-contiguous"):
        _engine.averaged_step({**arrays, "pos": np.asfortranarray(np.zeros((2, 3)))}, 10, scn.dt, 1, [])
    with pytest.raises(ValueError, match="'vel'.*2 x 3"):
        _engine.averaged_step({**arrays, "vel": np.zeros((3, 3))}, 10, scn.dt, 1, [])
    with pytest.raises(ValueError, match="'contacts'.*shape"):
        _engine.averaged_step({**arrays, "contacts": np.zeros((2, 3))}, 10, scn.dt, 1, [])
    with pytest.raises(ValueError, match="ascending"):
        _engine.averaged_step(arrays, 10, scn.dt, 1, [6, 5])
    with pytest.raises(ValueError, match="n_sub"):
        _engine.averaged_step(arrays, 10, scn.dt, 0, [])
