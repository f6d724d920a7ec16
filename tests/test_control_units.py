"""Sensing, controller and mission logic on synthetic inputs (fast; the flights are in test_control_flight.py)."""
from types import SimpleNamespace

import numpy as np
import pytest

from fwmav_swarm.control import calibration as cal
from fwmav_swarm.control import pid as C
from fwmav_swarm.control import sensing as S


def synthetic_calibration(n=3):
    """Per wing: F_z = 0.02 vpp, tau_x = +-0.078 F_z, tau_y = 5e-4 (vb - 2.5); weight 31.4 mN."""
    coef = np.zeros((n, 2, 3, 6))
    coef[:, :, 0, 1] = 0.02
    coef[:, 0, 1, 1], coef[:, 1, 1, 1] = 0.078 * 0.02, -0.078 * 0.02
    coef[:, :, 2, 2] = 5e-4
    P = 12
    vpp = np.tile(np.repeat(0.785 + np.array([0, .15, .3, .45]), 1), 3)
    vb = np.repeat([2.4, 2.5, 2.6], 4)
    pv = np.broadcast_to(vpp, (n, 2, P)).copy()
    pb = np.broadcast_to(vb, (n, 2, P)).copy()
    return cal.Calibration("synthetic", "", None, 0.0314, cal.Procedure(), np.full((n, 2), 0.785), coef,
                           np.zeros((n, 2, 3)), pv, pb, np.zeros((n, 2, P, 3)), np.zeros((n, 2, 3)))


def meas(n, pos=None, vel=None, euler=None, rate=None, t=1.0):
    z = np.zeros((n, 3))
    return S.Measurement(t, t - 0.01, z if pos is None else pos, z if vel is None else vel,
                         z if euler is None else euler, z if rate is None else rate,
                         np.full((n, 2), 30.0), np.zeros((n, 2)))


def test_controller_is_vectorised_and_signs_are_right():
    c = synthetic_calibration(4)
    ctl = C.Controller(c, setpoint=[0, 0, 1.0])
    ctl.update(meas(4, pos=np.tile([0, 0, 1.0], (4, 1)), t=0.0))
    eul = np.zeros((4, 3))
    eul[1, 0] = 0.05   # rolled right -> needs negative roll torque: left wing weaker
    eul[2, 1] = 0.05   # pitched forward -> negative pitch torque: V_b below 2.5
    pos = np.tile([0, 0, 1.0], (4, 1))
    pos[3, 2] = 0.9    # too low -> more lift
    vpp, vb = ctl.update(meas(4, pos=pos, euler=eul, t=1 / 23))
    assert vpp.shape == (4, 2) and vb.shape == (4, 2)
    assert np.allclose(vpp[0], 0.785, atol=1e-3) and np.allclose(vb[0], 2.5, atol=1e-3)
    assert vpp[1, 0] < vpp[1, 1]
    assert vb[2, 0] < 2.5
    assert vpp[3].sum() > vpp[0].sum()


def test_position_errors_are_rotated_by_the_measured_yaw():
    c = synthetic_calibration(2)
    ctl = C.Controller(c, setpoint=[[0.1, 0, 1.0], [0.1, 0, 1.0]])
    eul = np.array([[0, 0, 0.0], [0, 0, np.pi / 2]])  # agent 1 faces +y: +x world is to its right
    pos = np.tile([0, 0, 1.0], (2, 1))
    ctl.update(meas(2, pos=pos, euler=eul, t=0.0))
    vpp, vb = ctl.update(meas(2, pos=pos, euler=eul, t=1 / 23))
    assert vb[0, 0] > 2.5 + 1e-3 and abs(vpp[0, 0] - vpp[0, 1]) < 1e-4   # pitch forward
    assert abs(vb[1, 0] - 2.5) < 1e-3 and vpp[1, 0] > vpp[1, 1] + 1e-4   # roll right: left wing stronger


def test_open_loop_agents_get_trim_and_off_agents_stop():
    c = synthetic_calibration(2)
    ctl = C.Controller(c, setpoint=[0, 0, 1.0], enabled=[False, True])
    ctl.phase[1] = C.Controller.OFF
    vpp, vb = ctl.update(meas(2, pos=np.tile([0.3, 0, 0.5], (2, 1)), t=0.0))
    assert np.allclose(vpp[0], c.v_trim[0]) and np.allclose(vb, 2.5)
    assert np.all(vpp[1] == 0)


def test_mission_advances_and_lands():
    c = synthetic_calibration(1)
    ms = C.Mission(waypoints=np.array([[[0.0, 0.0, 1.0], [0.05, 0.0, 1.0]]]), speed=0.5, hold=0.1, tolerance=0.03)
    ctl = C.Controller(c, setpoint=[0, 0, 1.0], mission=ms)
    t = 0.0
    for _ in range(40):
        p = ctl.setpoint.copy()
        ctl.update(meas(1, pos=p, t=t))
        t += 1 / 23
    assert ctl.wp_index[0] == 2 and ctl.phase[0] == C.Controller.LANDING
    for _ in range(200):
        p = ctl.setpoint.copy()
        ctl.update(meas(1, pos=p, t=t))
        t += 1 / 23
    assert ctl.phase[0] == C.Controller.OFF


def test_thesis_gains_reading():
    g = C.THESIS_GAINS
    assert (g.pitch_p, g.roll_p, g.roll_d, g.roll_i) == (0.002, 0.004, 0.002, 1e-6)
    assert (g.z_p, g.z_d, g.z_i) == (0.01, 0.005, 4e-5)  # per mm in mN == per m in N


class FakeSwarm:
    def __init__(self, n):
        self.n = n
        self.time = np.zeros(n)
        self.pos = np.zeros((n, 3))
        self.quat = np.tile([1.0, 0, 0, 0], (n, 1))
        self.omega = np.zeros((n, 3))
        self.T_case = np.full((n, 2), 25.0)
        self.current = np.zeros((n, 2))


def test_mocap_latency_rate_fit_and_noise():
    n = 2000
    sw = FakeSwarm(n)
    cfg = S.MocapConfig(latency=0.02, pos_noise=0.0, att_noise=0.0)
    sens = S.Sensors(n, cfg, seed=0)
    v = np.array([0.3, -0.1, 0.05])
    for k in range(30):
        t = k / 120
        sw.time[:] = t
        sw.pos[:] = v * t
        sens.sample(sw)
    t_now = 29 / 120
    m = sens.read(t_now)
    assert m.valid and m.frame_time <= t_now - 0.02 + 1e-12 and m.frame_time > t_now - 0.02 - 1 / 120
    assert np.allclose(m.pos, v * m.frame_time) and np.allclose(m.vel, v)
    # noise: single frames scatter with the configured sigma
    sens2 = S.Sensors(n, S.MocapConfig(latency=0.0, pos_noise=1e-3, att_noise=np.radians(0.5), fit_window=0.0), seed=1)
    sens2.sample(sw)
    p = sens2.frames[-1][1] - sw.pos
    assert np.std(p) == pytest.approx(1e-3, rel=0.05)
    e = sens2.frames[-1][2]
    assert np.std(e[:, 0]) == pytest.approx(np.radians(0.5), rel=0.1)


@pytest.mark.parametrize("imu", [False, True])
def test_block_drawn_noise_is_the_per_frame_draws(imu):
    """The sensors fetch their noise NOISE_BLOCK_FRAMES frames at a time: frame after frame (across
    block boundaries, and through a pickle as a checkpoint takes it) the numbers are those of
    rng.normal called per frame, bit for bit."""
    import pickle
    n = 5
    cfg = S.MocapConfig(pos_noise=1e-3, att_noise=2e-3)
    icfg = S.ImuConfig(enabled=imu, gyro_noise=0.03, gyro_bias=0.01)
    sens = S.Sensors(n, cfg, icfg, seed=[3, 4])
    ref = np.random.default_rng([3, 4])
    assert np.array_equal(sens._bias, ref.normal(0.0, 0.01, (n, 3)))
    frames = 2 * S.Sensors.NOISE_BLOCK_FRAMES + 3
    for k in range(frames):
        if k == S.Sensors.NOISE_BLOCK_FRAMES + 1:
            sens = pickle.loads(pickle.dumps(sens))
        if k % 5 == 4:                        # several frames at once (sample_frames), across block ends too
            z = sens._unit_draws(3)
            for j in range(3):
                assert np.array_equal(1e-3 * z[j, 0], ref.normal(0.0, 1e-3, (n, 3)))
                assert np.array_equal(2e-3 * z[j, 1], ref.normal(0.0, 2e-3, (n, 3)))
                if imu:
                    assert np.array_equal(0.03 * z[j, 2], ref.normal(0.0, 0.03, (n, 3)))
            continue
        z = sens._unit_draws(1)[0]
        assert np.array_equal(1e-3 * z[0], ref.normal(0.0, 1e-3, (n, 3)))
        assert np.array_equal(2e-3 * z[1], ref.normal(0.0, 2e-3, (n, 3)))
        if imu:
            assert np.array_equal(0.03 * z[2], ref.normal(0.0, 0.03, (n, 3)))
        else:
            assert len(z) == 2


def test_imu_gives_body_rates_with_noise_and_bias():
    n = 500
    sw = FakeSwarm(n)
    sw.omega[:] = [0.1, -0.2, 0.3]
    sens = S.Sensors(n, S.MocapConfig(latency=0.0), S.ImuConfig(enabled=True, gyro_noise=0.01, gyro_bias=0.0), seed=2)
    for k in range(3):
        sw.time[:] = k / 120
        sens.sample(sw)
    m = sens.read(2 / 120)
    assert np.allclose(m.euler_rate.mean(0), [0.1, -0.2, 0.3], atol=3e-3)
    assert np.std(m.euler_rate[:, 0]) == pytest.approx(0.01, rel=0.15)


def test_noisy_euler_cpp_equals_numpy_twin():
    """The mocap frames' attitude in C++ (cpp/include/fwmav/mocap.hpp) against its NumPy twin: random
    attitudes (and near gimbal lock, where pitch is clipped) under noise rotations of all sizes,
    including zero."""
    from fwmav_swarm import _engine
    from fwmav_swarm.control.sensing import _noisy_euler_numpy
    rng = np.random.default_rng(8)
    q = rng.normal(size=(500, 4))
    q[:50] = [np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0]       # pitch +90 deg
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    rot = rng.normal(size=(500, 3)) * np.logspace(-15, 0, 500)[:, None]
    rot[::7] = 0.0
    got, want = _engine.noisy_euler(q, rot), _noisy_euler_numpy(q, rot)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
    assert np.all(np.abs(got[:, 1]) <= np.pi / 2)
    # a large call runs on threads (from 2000 rows): the same numbers as small one-thread calls
    qb, rb = np.tile(q, (10, 1)), np.tile(rot, (10, 1))
    assert np.array_equal(_engine.noisy_euler(qb, rb), np.concatenate([_engine.noisy_euler(qb[a:a + 500], rb[a:a + 500])
                                                                      for a in range(0, 5000, 500)]))


def test_pid_loops_cpp_equal_numpy_twin():
    """The controller's PID loops in C++ (Controller._loops, cpp/include/fwmav/pid.hpp) against their NumPy
    twin over 200 agents with per-agent gains, random errors, rates and integrators (many of them at
    their limits, so every clip acts), some at dt = 0 and some rows NaN: thrust, torques and the three
    integrators, bitwise where the C library's sin and cos are NumPy's (to 1e-12 elsewhere)."""
    import math

    from fwmav_swarm import _engine
    assert sorted(_engine.PID_GAINS) == sorted(C.Gains.__dataclass_fields__)     # one gain list for both
    rng = np.random.default_rng(7)
    n = 200
    gains = C.Gains(**{f: rng.uniform(0.5, 2.0, n) * getattr(C.Gains(), f) for f in C.Gains.__dataclass_fields__})
    a, b = (C.Controller(synthetic_calibration(n), gains=gains) for _ in range(2))
    for ctl in (a, b):
        r = np.random.default_rng(8)
        ctl.setpoint[:] = r.uniform(-3, 3, (n, 3))
        ctl.sp_vel[:] = r.normal(0, 1, (n, 3))
        ctl.att_offset[:] = r.normal(0, 0.02, (n, 2))
        ctl.int_xy[:] = r.normal(0, 8, (n, 2))
        ctl.int_att[:] = r.normal(0, 3e-4, (n, 2))
        ctl.int_z[:] = r.normal(0, 6e-3, n)
    m = meas(n, pos=rng.uniform(-3, 3, (n, 3)), vel=rng.normal(0, 1, (n, 3)),
             euler=rng.uniform(-0.8, 0.8, (n, 3)) * [1, 1, 4], rate=rng.normal(0, 2, (n, 3)))
    m.pos[:3] = np.nan
    dt = np.where(rng.random(n) < 0.1, 0.0, 1 / 23)
    got = a._loops(m, dt) + (a.int_xy, a.int_att, a.int_z)
    want = b._loops_numpy(m, dt) + (b.int_xy, b.int_att, b.int_z)
    x = m.euler.ravel()
    libm = all(np.array_equal(f(x), [g(v) for v in x]) for f, g in ((np.sin, math.sin), (np.cos, math.cos)))
    for u, w in zip(got, want):
        assert np.isnan(u[:3]).all() and np.isnan(w[:3]).all()
        if libm:
            assert np.array_equal(u, w, equal_nan=True)
        else:
            np.testing.assert_allclose(u, w, rtol=1e-12, atol=1e-300)
    F_z, tau_x, _ = got[:3]
    assert (np.abs(tau_x[3:]) == gains.max_torque[3:]).any() and (np.abs(a.int_xy[3:]) == gains.i_limit_xy[3:, None]).any()
