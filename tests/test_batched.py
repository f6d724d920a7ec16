"""Batched equals sequential, on any thread count."""
import numpy as np
import pytest

import fwmav_swarm as fs


def make_batch(threads):
    v = fs.Vehicle.load("thesis_3g2")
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
    v = fs.Vehicle.load("thesis_3g2")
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


@pytest.mark.parametrize("threads", [1, 2])
def test_step_sampled_snapshots_equal_split_stepping(threads):
    """One engine call with snapshots gives exactly the states that splitting the call gives (current
    loop on, a vehicle that diverges mid-call freezes in both)."""
    a, b = make_batch(threads), make_batch(threads)
    for s in (a, b):
        s.reset(positions=np.tile([0.0, 0.0, 1.0], (s.n, 1)))
        s.set_drive(*drive(s, None), freq=23.0, current_loop=True)
    at = [1, 37, 37, 100, 216, 217]
    snaps = a.step_sampled(217, at)
    assert len(snaps) == len(at) and snaps.raw.shape[1] == a.n
    done = 0
    for j, k in enumerate(at):
        b.step(k - done)
        done = k
        for name in ("time", "pos", "quat", "omega", "theta", "phi", "T_case", "current"):
            assert np.array_equal(getattr(snaps, name)[j], getattr(b, name)), (j, name)
    for name in ("pos", "quat", "vel", "theta", "current", "lc_force"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


def test_step_sampled_rejects_bad_substep_lists():
    s = make_batch(1)
    for bad in ([0], [5, 3], [218], [1.5]):
        with pytest.raises(ValueError, match="at: expected ascending substep counts"):
            s.step_sampled(217, bad)
    assert len(s.step_sampled(3, [])) == 0


def test_one_engine_call_per_control_period():
    """The runner's and the environment's period core (pollination.stepper.PeriodStepper) advances all vehicles
    in one engine call per control period, with every 120 Hz mocap frame still taken."""
    from fwmav_swarm.pollination.stepper import PeriodStepper, calibrate
    from fwmav_swarm.pollination.scenario import load_scenario

    scn = load_scenario("hover", {"duration": 1.0})
    vehicle = scn.load_vehicle()
    st = PeriodStepper(scn, vehicle, calibrate(scn, vehicle, None, False, lambda m: None))
    times = []
    sample_state = st.sensors.sample_state
    st.sensors.sample_state = lambda t, *a: (times.append(t), sample_state(t, *a))
    st.prime()
    for _ in range(23):
        st.advance(*st.ctl.update(st.measure()))
    assert st.engine_calls == 23
    # 23 control periods (one simulated second): frames at 0, 1/120, ..., each at the first substep at
    # or after its time; one due at the end of the last period is taken at the next period's start
    dt = st.dt
    ks = [int(np.ceil(k / 120.0 / dt - 1e-9)) for k in range(130)]
    expected = [kf * dt for kf in ks if kf < 23 * st.substeps]
    assert len(expected) == 120
    assert np.allclose(times, expected, atol=1e-12)


def test_reset_vehicle_reads_as_a_new_one():
    """Swarm.reset after flapping: state, current-loop state AND the last substep's outputs (current,
    voltage, powers, torques, wing and load-cell forces) are those of a new swarm, for the reset
    vehicles only, so sensors read the same before the first step."""
    v = fs.Vehicle.load()
    a = fs.Swarm(v, n=3, mode="bench")
    a.set_drive(vpp=9.0, vb=2.6, freq=23.0)
    a.step(400)
    out = ["voltage", "current", "p_elec", "motor_torque", "p_aero", "lc_force", "lc_torque", "wing_force"]
    before = {n: np.array(getattr(a._e, n), copy=True) for n in out}
    assert all(np.abs(before[n]).max() > 0 for n in ("current", "p_elec", "wing_force"))
    a.reset(indices=[1])
    fresh = fs.Swarm(v, n=3, mode="bench")
    for n in out:
        now = np.asarray(getattr(a._e, n)).reshape(3, -1)
        assert np.array_equal(now[1], np.asarray(getattr(fresh._e, n)).reshape(3, -1)[1]), n
        assert np.array_equal(now[[0, 2]], before[n].reshape(3, -1)[[0, 2]]), n
