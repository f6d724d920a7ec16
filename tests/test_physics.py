"""Physics checks against the thesis's own equations and numbers, and analytic solutions."""
import math

import numpy as np
import pytest
from scipy.linalg import expm

import fwmav_swarm as fs
from fwmav_swarm import _engine
from fwmav_swarm.engine_params import to_engine_params

N_STATE = _engine.N_STATE
SX = dict(pos=0, quat=3, vel=7, omega=10, theta=13, phi=15, theta_dot=17, phi_dot=19, Tw=21, Tc=23)


def dickinson(alpha_deg):
    cl = 0.225 + 1.58 * np.sin(np.radians(2.13 * alpha_deg - 7.20))
    cd = 1.92 - 1.55 * np.cos(np.radians(2.04 * alpha_deg - 9.82))
    return cl, cd


def rest_state(T=25.0):
    x = np.zeros(N_STATE)
    x[SX["quat"]] = 1.0
    x[SX["Tw"]:SX["Tw"] + 2] = T
    x[SX["Tc"]:SX["Tc"] + 2] = T
    return x


@pytest.mark.parametrize("t", [0.0031, 0.011, 0.0188, 0.024, 0.0405])
def test_blade_element_matches_thesis_equations_2_8_to_2_11(t):
    """Prescribed kinematics: the engine's wing force equals eq. 2.8-2.11 summed over its strips."""
    v = fs.Vehicle.load("thesis_3g2")
    P = to_engine_params(v, mode="prescribed")
    th = np.zeros(3); ph = np.zeros(3)
    w = 2 * math.pi * P.pk_freq
    A, kap = P.pk_phi_amp / math.tanh(P.pk_phi_sharpness), P.pk_phi_sharpness
    th = [P.pk_theta_amp * math.sin(w * t), P.pk_theta_amp * w * math.cos(w * t), -P.pk_theta_amp * w * w * math.sin(w * t)]
    c, s = math.cos(w * t), math.sin(w * t)
    T = math.tanh(kap * c)
    phi = A * T
    phid = A * (1 - T * T) * kap * (-w * s)
    phidd = A * kap * ((1 - T * T) * (-w * w * c) - 2 * T * (1 - T * T) * kap * (w * s) ** 2)
    _, out = _engine.derivative(P, {}, t, rest_state(), np.array([-1e9, -1e9]))
    r, ch, dr = map(np.array, (P.strip_r, P.strip_chord, P.strip_dr))
    rho = P.rho
    # thesis equations in this model's sign convention (phi > 0 = trailing edge back on the forward stroke)
    alpha = 90.0 - abs(math.degrees(phi))
    cl, cd = dickinson(alpha)
    U = r * abs(th[1]) - 0.5 * ch * phid * math.cos(phi) * np.sign(th[1])              # eq. 2.9
    Ftr = 0.5 * rho * U ** 2 * ch * dr * math.hypot(cl, cd) * np.sign(th[1] * math.cos(phi))  # eq. 2.8
    Frot = -math.pi * 0.75 * rho * np.abs(r * th[1]) * phid * ch ** 2 * dr               # eq. 2.10, x0 = 0
    a_n = -r * (th[2] * math.cos(phi) - th[1] * phid * math.sin(phi)) + 0.5 * ch * phidd
    Fair = -rho * math.pi / 4 * a_n * ch ** 2 * dr                                        # eq. 2.11, z_RA = 0
    Fn = np.sum(Ftr + Frot + Fair)
    lift = Fn * math.sin(phi)                 # normal n = -cos(phi) t + sin(phi) z
    drag_x = -Fn * math.cos(phi) * math.cos(th[0])  # normal x = -cos(phi) cos(theta)
    wf = np.array(out["wing_force"]).reshape(2, 3)
    assert wf[0, 2] == pytest.approx(lift, rel=1e-9, abs=1e-12)
    assert wf[0, 0] == pytest.approx(drag_x, rel=1e-9, abs=1e-12)
    assert wf[1, 2] == pytest.approx(lift, rel=1e-9, abs=1e-12)  # mirror image


def test_lift_coefficients_at_fixed_angles():
    for a in [0.0, 10.0, 45.0, 60.0, 90.0]:
        cl, cd = dickinson(a)
        assert _engine.lift_coefficient(math.radians(a)) == pytest.approx(cl, abs=1e-14)
        assert _engine.drag_coefficient(math.radians(a)) == pytest.approx(cd, abs=1e-14)
    assert _engine.lift_coefficient(math.radians(45.0)) == pytest.approx(1.80456, abs=1e-5)
    assert _engine.drag_coefficient(math.radians(90.0)) == pytest.approx(3.4609, abs=1e-3)
    assert _engine.rotational_coefficient(0.0) == pytest.approx(0.75 * math.pi)
    assert _engine.rotational_coefficient(0.15) == pytest.approx(0.6 * math.pi)


def test_beta_planform_fig_4_6():
    r1, p, q = fs.beta_planform(0.5)
    assert r1 == pytest.approx(0.4291, abs=5e-5)
    assert p == pytest.approx(1.1664, abs=5e-4)
    assert q == pytest.approx(1.5519, abs=5e-4)


def test_planform_area_and_moments():
    v = fs.Vehicle.load("thesis_3g2")
    g = fs.wing_geometry(v, n_strips=32)
    w = v.p["wing"]
    assert g["area"] == pytest.approx(w["length"] * w["mean_chord"], rel=1e-12)
    xi = (g["strip_r"] - w["offset"]) / w["length"]
    r2 = math.sqrt(np.sum(g["strip_chord"] * xi ** 2 * g["strip_dr"]) / g["area"])
    assert r2 == pytest.approx(w["r2_hat"], abs=0.01)


def test_thermal_rates_match_table_3_5_circuit():
    v = fs.Vehicle.load("thesis_3g2")
    P = to_engine_params(v)
    I, rpm, Tw, Tc = 0.24, 841.0, 60.0, 50.0
    dTw, dTc = _engine.thermal_rates(P, I, rpm, Tw, Tc)
    R = 12.5 * (1 + 3.42e-3 * (Tw - 25))
    R12 = max(33.29 - 0.034 * rpm, 1.0)
    q12 = (Tw - Tc) / R12
    assert dTw == pytest.approx((I * I * R - q12) / 0.057, rel=1e-12)
    assert dTc == pytest.approx((q12 + 5e-6 * rpm - (Tc - 25) / 154.76) / 0.381, rel=1e-12)


def test_thermal_linear_circuit_matches_analytic_solution():
    """With the effects off the circuit is linear: compare with the matrix exponential."""
    v = fs.Vehicle.load("baseline")
    P = to_engine_params(v)
    I = 0.24
    A = np.array([[-1 / (P.R12_0 * P.C1), 1 / (P.R12_0 * P.C1)],
                  [1 / (P.R12_0 * P.C23), -1 / (P.R12_0 * P.C23) - 1 / (P.R4 * P.C23)]])
    b = np.array([I * I * P.R0 / P.C1, 0.0])
    x_inf = -np.linalg.solve(A, b)  # temperature rise at steady state
    ts = np.linspace(0, 300, 30001)
    Tc = np.array([(x_inf - expm(A * t) @ x_inf)[1] for t in ts]) + 25.0
    t80 = np.interp(80.0, Tc, ts)
    t_engine = _engine.thermal_time_to_case_temp(P, I, 841.0, 80.0, 600.0, 1e-3)
    assert t_engine == pytest.approx(t80, rel=1e-4)
    assert 30 < t80 < 80  # the baseline circuit (R12 at rest, constant R) heats more slowly than 41 s


def test_stall_torque_table_3_1():
    """At stall, 6 V gives the GM15's 6.8 N mm at the output (Table 3.1), from which k_a was estimated."""
    v = fs.Vehicle.load("baseline")
    P = to_engine_params(v, mode="bench", wing_model="proof_mass", proof_mass_inertia=5e-7)
    _, out = _engine.derivative(P, {"raw": 1, "v_raw": [6.0, 6.0]}, 0.0, rest_state(), np.zeros(2))
    assert out["current"][0] == pytest.approx(6.0 / 12.5, rel=1e-12)
    assert out["motor_torque"][0] == pytest.approx(6.8e-3, rel=0.01)


def test_unloaded_current_reproduced():
    """Motor alone at 6 V DC reaches the mean unloaded current of sec. 3.2.1 (63.7 mA)."""
    v = fs.Vehicle.load("baseline")
    v.p["actuator"]["gearbox_current"] = 0.0
    v.p["actuator"]["spring_stiffness"] = 1e-12
    s = fs.Swarm(v, n=1, mode="bench", wing_model="proof_mass", proof_mass_inertia=1e-8)
    s.set_voltage([[6.0, 6.0]])
    s.step(int(1.0 / s.dt))
    assert s.current[0, 0] == pytest.approx(0.0637, rel=0.01)
    # output speed = motor speed / N: (6 - I0 R) / k_a / 25 ~ 2115 rpm (rated 2450 +- 350 with the gearhead)
    rpm = s.theta_dot[0, 0] * 60 / (2 * math.pi)
    assert 1900 < rpm < 2300


def test_driver_saturates_and_is_centred_at_2v5():
    v = fs.Vehicle.load("thesis_3g2")
    P = to_engine_params(v, mode="bench")
    x = rest_state()
    _, out = _engine.derivative(P, {"vpp": [0.0, 0.0], "vb": [2.5, 2.5]}, 0.0, x, np.zeros(2))
    assert out["voltage"] == pytest.approx([0.0, 0.0], abs=1e-15)
    x[27:29] = math.pi / 2  # drive phase at the crest
    _, out = _engine.derivative(P, {"vpp": [9.0, 1.0], "vb": [2.5, 2.5]}, 0.0, x, np.zeros(2))
    assert out["voltage"][0] == pytest.approx(P.V_supply)           # 2.5 + 4.5 V -> clipped
    assert out["voltage"][1] == pytest.approx(0.5 / 2.5 * P.V_supply)


def test_current_and_lift_fall_as_windings_heat():
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=2, mode="bench")
    s.set_drive(vpp=2.2, vb=2.5, freq=22.0)
    s.T_winding[1] = 85.0
    s.T_case[1] = 85.0
    s.step(int(0.6 / s.dt))
    s.reset_accumulators()
    s.step(int(0.2 / s.dt))
    m = s.means()
    assert m["current_rms"][1, 0] < 0.9 * m["current_rms"][0, 0]
    assert m["lc_force"][1, 2] < 0.95 * m["lc_force"][0, 2]


def test_symmetric_drive_gives_no_roll_or_yaw_on_the_load_cell():
    s = fs.Swarm(fs.Vehicle.load("thesis_3g2"), n=1, mode="bench")
    s.set_drive(vpp=2.2, vb=2.5, freq=22.0)
    s.step(int(0.5 / s.dt))
    s.reset_accumulators()
    s.step(int(0.2 / s.dt))
    m = s.means()
    Fz = m["lc_force"][0, 2]
    assert Fz > 0.02
    assert abs(m["lc_force"][0, 1]) < 1e-9 * Fz
    assert abs(m["lc_torque"][0, 0]) < 1e-9 and abs(m["lc_torque"][0, 2]) < 1e-9
    # the bias shifts the stroke forward: a pitch torque appears (sec. 6.1, Fig. 6.1)
    s.set_drive(vb=2.7)
    s.step(int(0.5 / s.dt))
    s.reset_accumulators()
    s.step(int(0.2 / s.dt))
    assert abs(s.means()["lc_torque"][0, 1]) > 5e-5


def test_stoppers_hold_the_pitch_near_45_degrees():
    s = fs.Swarm(fs.Vehicle.load("thesis_3g2"), n=1, mode="bench")
    s.set_drive(vpp=2.6, vb=2.5, freq=22.0)
    s.step(int(0.5 / s.dt))
    peak = 0.0
    for _ in range(400):
        s.step(1)
        peak = max(peak, abs(s.phi[0, 0]))
    assert math.radians(44) < peak < math.radians(52)
    assert s.events_of(0) == ["stopper_hit"]


def test_strip_count_converged():
    """Mean prescribed lift and aerodynamic power with the default strips are within 0.5 % of 32 strips."""
    v = fs.Vehicle.load("thesis_3g2")
    out = []
    for n in [int(v.p["wing"]["n_strips"]), 32]:
        P = to_engine_params(v, mode="prescribed", n_strips=n)
        s = fs.Swarm(v, mode="prescribed", params=[P])
        s.step(int(round(1 / 21 / s.dt)))
        s.reset_accumulators()
        s.step(int(round(2 / 21 / s.dt)))
        out.append((s.means()["lc_force"][0, 2], s.means()["p_aero"][0]))
    assert out[0][0] == pytest.approx(out[1][0], rel=5e-3)
    assert out[0][1] == pytest.approx(out[1][1], rel=5e-3)
