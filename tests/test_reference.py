"""The C++ engine against the independent NumPy reference (fwmav_swarm.reference).

Over one full wing beat (110 substeps of 0.4 ms at 23 Hz) in every mode, the two must agree to
1e-9 in a norm-based relative error per group of state components (and per output), measured on
the change of the state from its initial value so that large constant offsets (1 m altitude,
25 °C) cannot hide a disagreement. A small absolute floor keeps groups that stay ~0 (heave with
the effect off, body velocity on the bench) from dividing by zero.
"""
import math
import zlib

import numpy as np
import pytest

import fwmav_swarm as fs
from fwmav_swarm import _engine
from fwmav_swarm import effects as fx
from fwmav_swarm.engine_params import to_engine_params
from fwmav_swarm.reference import N_STATE, ReferenceSwarm

DT = 4.0e-4
BEAT = 110        # substeps: one 23 Hz wing beat is 108.7
CHUNK = 11        # compare every 11 substeps (10 checkpoints), so step(k > 1) is exercised too
TOL = 1e-9
FLOOR = 1e-9      # absolute floor of the norm of a group [SI]

GROUPS = {"pos": (0, 3), "quat": (3, 7), "vel": (7, 10), "omega": (10, 13), "theta": (13, 15),
          "phi": (15, 17), "theta_dot": (17, 19), "phi_dot": (19, 21), "T_winding": (21, 23),
          "T_case": (23, 25), "omega_eff": (25, 27), "drive_phase": (27, 29), "heave": (29, 31),
          "heave_dot": (31, 33)}
OUTPUTS = ("current", "voltage", "p_elec", "motor_torque", "lc_force", "lc_torque", "wing_force", "p_aero")
assert N_STATE == _engine.N_STATE == 33


def engine_state(s: fs.Swarm) -> np.ndarray:
    e = s._e
    return np.concatenate([e.pos, e.quat, e.vel, e.omega, e.theta, e.phi, e.theta_dot, e.phi_dot,
                           e.T_w, e.T_c, e.omega_eff, e.drive_phase, e.heave, e.heave_dot], axis=1)


def rel_err(a, b, floor=FLOOR) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), floor))


def run_pair(s: fs.Swarm, ref: ReferenceSwarm, n_sub=BEAT, chunk=CHUNK):
    """Steps both; returns trajectories of (state - initial state) and outputs at each checkpoint."""
    x0 = engine_state(s)
    assert np.array_equal(x0, ref.state)
    tc, tr = [], []
    oc = {k: [] for k in OUTPUTS}
    orr = {k: [] for k in OUTPUTS}
    for _ in range(n_sub // chunk):
        s.step(chunk)
        ref.step(chunk)
        tc.append(engine_state(s) - x0)
        tr.append(ref.state - x0)
        for k in OUTPUTS:
            oc[k].append(np.array(getattr(s, k)).reshape(s.n, -1))
            orr[k].append(np.array(getattr(ref, k)).reshape(ref.n, -1))
        assert np.array_equal(s.time, ref.time)
        assert np.array_equal(s.events, ref.events)
        assert np.array_equal(s.active, ref.active)
    return np.array(tc), np.array(tr), {k: np.array(v) for k, v in oc.items()}, {k: np.array(v) for k, v in orr.items()}


def errors(tc, tr, oc, orr) -> dict:
    err = {g: rel_err(tr[..., a:b], tc[..., a:b]) for g, (a, b) in GROUPS.items()}
    err.update({"out:" + k: rel_err(orr[k], oc[k]) for k in OUTPUTS})
    return err


def assert_agree(tc, tr, oc, orr, tol=TOL):
    err = errors(tc, tr, oc, orr)
    bad = {k: v for k, v in err.items() if not v <= tol}
    assert not bad, f"C++ and reference disagree (relative error > {tol}): {bad}"
    return err


# ------------------------------------------------------------------------------------------- cases
def drive(s: fs.Swarm, vpp=((2.0, 2.0), (1.6, 2.3), (2.6, 2.2))):
    n = s.n
    s.set_drive(vpp=np.array(vpp)[:n], vb=np.array([[2.5, 2.5], [2.6, 2.4], [2.45, 2.55]])[:n],
                freq=np.array([[23.0, 23.0], [22.0, 22.0], [24.0, 24.0]])[:n],
                phase=np.array([[0.0, 0.0], [0.3, 0.3], [-0.2, 0.1]])[:n])


def tilt(s: fs.Swarm):
    """A small initial attitude, velocity and rotation rate per vehicle."""
    n = s.n
    roll, pitch, yaw = 0.08, -0.05, 0.3
    q = np.array([math.cos(roll / 2) * math.cos(pitch / 2) * math.cos(yaw / 2) + math.sin(roll / 2) * math.sin(pitch / 2) * math.sin(yaw / 2),
                  math.sin(roll / 2) * math.cos(pitch / 2) * math.cos(yaw / 2) - math.cos(roll / 2) * math.sin(pitch / 2) * math.sin(yaw / 2),
                  math.cos(roll / 2) * math.sin(pitch / 2) * math.cos(yaw / 2) + math.sin(roll / 2) * math.cos(pitch / 2) * math.sin(yaw / 2),
                  math.cos(roll / 2) * math.cos(pitch / 2) * math.sin(yaw / 2) - math.sin(roll / 2) * math.sin(pitch / 2) * math.cos(yaw / 2)])
    s.quat[:] = q
    s.vel[:] = np.array([[0.2, -0.1, 0.05], [-0.3, 0.2, 0.1], [0.0, 0.15, -0.2]])[:n]
    s.omega[:] = np.array([[0.5, -0.4, 0.2], [-1.0, 0.3, 0.6], [0.2, 0.8, -0.5]])[:n]


def all_effects(v: fs.Vehicle) -> fs.Vehicle:
    v = v.copy()
    for e in fx.EFFECTS:
        v.set_effect(e.name, True)
    # a deflection limit inside the stroke of one beat, so that the stiffening acts
    v.set_effect("spring_deflection_limit", True, [0.5, 5.0])
    return v


def no_dampers(v: fs.Vehicle) -> fs.Vehicle:
    v = v.copy()
    v.p["dampers"]["enabled"] = False
    return v


def heatsink(v: fs.Vehicle) -> fs.Vehicle:
    v = v.copy()
    v.p["thermal"]["heatsink"] = True
    return v


def make(case: str):
    """(swarm, reference) for a named case."""
    v = fs.Vehicle.load("thesis_3g2")
    kw = dict(n=3, dt=DT, threads=1, variation_seed=11)
    wind = None
    if case in ("free", "free_one_diverges"):
        s = fs.Swarm(v, mode="free", **kw)
    elif case == "free_wind_attitude":
        s = fs.Swarm(v, mode="free", **kw)
        wind = [[0.8, -0.4, 0.3], [-1.0, 0.5, 0.0], [0.0, 0.0, -0.6]]
    elif case == "free_no_dampers":
        s = fs.Swarm(no_dampers(v), mode="free", **kw)
        wind = [[0.8, -0.4, 0.3], [-1.0, 0.5, 0.0], [0.0, 0.0, -0.6]]
    elif case == "bench":
        s = fs.Swarm(v, mode="bench", **kw)
    elif case == "bench_heatsink":
        s = fs.Swarm(heatsink(v), mode="bench", **kw)
    elif case == "bench_raw_voltage":
        s = fs.Swarm(v, mode="bench", **kw)
    elif case == "bench_current_loop":
        s = fs.Swarm(v, mode="bench", **kw)
    elif case == "free_current_loop":
        s = fs.Swarm(v, mode="free", **kw)
    elif case == "prescribed":
        s = fs.Swarm(v, mode="prescribed", **kw)
    elif case == "proof_mass_bench":
        s = fs.Swarm(v, mode="bench", wing_model="proof_mass", proof_mass_inertia=5e-7, **kw)
    elif case == "proof_mass_free":
        s = fs.Swarm(v, mode="free", wing_model="proof_mass", proof_mass_inertia=5e-7, **kw)
    elif case == "all_effects_bench":
        s = fs.Swarm(all_effects(v), mode="bench", **kw)
    elif case == "all_effects_free":
        s = fs.Swarm(all_effects(v), mode="free", **kw)
        wind = [[0.8, -0.4, 0.3], [-1.0, 0.5, 0.0], [0.0, 0.0, -0.6]]
    elif case == "mixed_modes":
        params = [to_engine_params(v, "free"), to_engine_params(all_effects(v), "bench"),
                  to_engine_params(heatsink(v), "prescribed")]
        s = fs.Swarm(None, params=params, dt=DT, threads=1)
    else:
        raise KeyError(case)
    s.reset(positions=np.tile([0.0, 0.0, 1.0], (s.n, 1)))  # 1 m up: no ground contact
    drive(s)
    if case in ("bench_current_loop", "free_current_loop"):
        s.set_drive(current_loop=[True, True, False])  # vehicle 2 stays on the open-loop sine
        s.step(7)  # start from a running loop (non-zero integral and held voltage)
    if case == "bench_raw_voltage":
        s.set_voltage([[6.0, -4.0], [3.0, 3.0], [20.0, -20.0]])  # the last one saturates at the supply
    if wind is not None:
        s.set_wind(wind)
    if case in ("free_wind_attitude", "free_no_dampers", "all_effects_free"):
        tilt(s)
    if case == "free_one_diverges":  # vehicle 1 leaves the valid range (|pos| <= 1e6 m) at once
        s.pos[1] = [0.0, 0.0, 1e6 - 1e-3]
        s.vel[1] = [0.0, 0.0, 10.0]
    ref = ReferenceSwarm.from_swarm(s)
    return s, ref


CASES = ["free", "free_one_diverges", "free_wind_attitude", "free_no_dampers", "bench", "bench_heatsink", "bench_raw_voltage",
         "bench_current_loop", "free_current_loop",
         "prescribed", "proof_mass_bench", "proof_mass_free", "all_effects_bench", "all_effects_free",
         "mixed_modes"]

# groups that must actually move in a case (so that agreement is not agreement of zeros)
MOVING = {
    "free": ["pos", "vel", "omega", "theta", "phi", "theta_dot", "T_winding"],
    "bench": ["theta", "phi", "theta_dot", "phi_dot", "T_winding", "T_case", "omega_eff"],
    "prescribed": ["theta", "phi", "theta_dot", "T_winding"],
    "proof": ["theta", "theta_dot", "T_winding"],
}


@pytest.mark.parametrize("case", CASES)
def test_engine_matches_reference_over_one_wing_beat(case):
    s, ref = make(case)
    tc, tr, oc, orr = run_pair(s, ref)
    kind = "proof" if case.startswith("proof") else ("free" if "free" in case else
                                                      "prescribed" if case == "prescribed" else "bench")
    if case == "mixed_modes":
        kind = "prescribed"
    for g in MOVING[kind]:
        a, b = GROUPS[g]
        assert np.linalg.norm(tc[..., a:b]) > 1e3 * FLOOR, f"{g} does not move in case {case}"
    if kind in ("bench", "prescribed"):
        assert np.linalg.norm(oc["lc_force"]) > 1e-3  # the load cell sees the wings
    if kind != "proof":
        assert np.linalg.norm(oc["wing_force"]) > 1e-3
    if case == "free_one_diverges":
        assert list(s.active) == [1, 0, 1] and s.diverged[1] and s.time[1] == 0.0
    if case.startswith("all_effects"):
        assert np.linalg.norm(tc[..., 29:31]) > 1e-7  # the wings heave
    assert_agree(tc, tr, oc, orr)


def test_comparison_detects_a_small_parameter_change():
    """The agreement test can fail: a 1e-6 relative change of the air density in the reference
    alone (or of the spring) shows up at least 100 times above the tolerance."""
    for key in ("rho", "K_s"):
        s, ref = make("free_wind_attitude")
        ref.P[key] = ref.P[key] * (1.0 + 1e-6)
        tc, tr, oc, orr = run_pair(s, ref)
        err = errors(tc, tr, oc, orr)
        assert max(err.values()) > 1e2 * TOL, (key, err)


# Writing the reference found two deviations of the engine from the equations, since fixed: the
# worn gearbox efficiency in the reflected rotor inertia, and the body rotation in the pitch rate
# of eq. 2.9/2.10. These set-ups exercise exactly those terms.
def test_worn_gearbox_reflected_inertia_agrees():
    v = fs.Vehicle.load("thesis_3g2").copy()
    v.set_effect("gearbox_wear", True)
    s = fs.Swarm(v, n=1, mode="bench", dt=DT, threads=1)
    drive(s)
    assert_agree(*run_pair(s, ReferenceSwarm.from_swarm(s)))


def test_pitch_rate_relative_to_air_agrees_in_rotating_flight():
    s, ref = make("free_wind_attitude")
    assert_agree(*run_pair(s, ref))


# -------------------------------------------------------------------- single derivative, random states
def random_states(rng, m, mode):
    X = np.zeros((m, N_STATE))
    X[:, 0:2] = rng.uniform(-1, 1, (m, 2))
    X[:, 2] = rng.uniform(-0.05, 0.4, m) if mode == "free" else 1.0  # some contact points below ground
    q = rng.normal(size=(m, 4))
    q[:, 0] += 3.0                                                # mostly near upright
    X[:, 3:7] = q / np.linalg.norm(q, axis=1)[:, None]
    X[:, 7:10] = rng.uniform(-1.5, 1.5, (m, 3))
    X[:, 10:13] = rng.uniform(-8, 8, (m, 3))
    X[:, 13:15] = rng.uniform(-1.3, 1.3, (m, 2))
    X[:, 15:17] = rng.uniform(-1.1, 1.1, (m, 2))                  # beyond the 45 deg stoppers too
    X[:, 17:19] = rng.uniform(-150, 150, (m, 2))
    X[:, 19:21] = rng.uniform(-400, 400, (m, 2))
    X[:, 21:23] = rng.uniform(25, 110, (m, 2))
    X[:, 23:25] = rng.uniform(25, 85, (m, 2))
    X[:, 25:27] = rng.uniform(0, 1500, (m, 2))
    X[:, 27:29] = rng.uniform(0, 50, (m, 2))
    X[:, 29:31] = rng.uniform(-3e-4, 3e-4, (m, 2))
    X[:, 31:33] = rng.uniform(-0.05, 0.05, (m, 2))
    return X


@pytest.mark.parametrize("mode,wing_model,effects_on", [
    ("free", "plate", True), ("free", "plate", False), ("bench", "plate", True),
    ("prescribed", "plate", True), ("free", "proof_mass", True), ("bench", "proof_mass", False)])
def test_single_derivative_matches_reference_at_random_states(mode, wing_model, effects_on):
    rng = np.random.default_rng(zlib.crc32(f"{mode}/{wing_model}/{effects_on}".encode()))
    v = fs.Vehicle.load("thesis_3g2")
    if effects_on:
        v = all_effects(v)
        v.set_effect("stopper_rebound", True, [0.6])
    P = to_engine_params(v, mode, wing_model, 5e-7 if wing_model == "proof_mass" else 0.0)
    m = 24
    X = random_states(rng, m, mode)
    t = rng.uniform(0, 2, m)
    trev = t[:, None] - rng.uniform(0, 0.02, (m, 2))
    ref = ReferenceSwarm([P] * m, DT)
    ref.set_drive(vpp=rng.uniform(0, 4, (m, 2)), vb=rng.uniform(1.5, 3.5, (m, 2)),
                  freq=rng.uniform(15, 30, (m, 2)), phase=rng.uniform(-3, 3, (m, 2)))
    ref.set_wind(rng.uniform(-2, 2, (m, 3)))
    ref.raw[: m // 4] = 1                                         # a quarter in raw-voltage mode
    ref.v_raw = rng.uniform(-25, 25, (m, 2))
    dx_r, out_r = ref.derivative(t, X, trev)
    dx_c = np.zeros_like(X)
    out_c = {k: [] for k in ("current", "voltage", "lc_force", "lc_torque", "wing_force", "p_aero")}
    flags_c = {"stopper": [], "contact": []}
    for i in range(m):
        d, o = _engine.derivative(P, ref.drive_dict(i), float(t[i]), X[i].copy(), trev[i].copy())
        dx_c[i] = d
        for k in out_c:
            out_c[k].append(np.ravel(o[k]))
        for k in flags_c:
            if k in o:
                flags_c[k].append(o[k])
    for g, (a, b) in GROUPS.items():
        assert rel_err(dx_r[:, a:b], dx_c[:, a:b]) <= TOL, g
    for k, vals in out_c.items():
        assert rel_err(np.reshape(out_r[k], (m, -1)), np.array(vals)) <= TOL, k
    for k, vals in flags_c.items():
        if vals:
            assert np.array_equal(out_r[k], np.array(vals)), k
    # the random states do exercise the non-smooth parts
    assert np.any(np.abs(X[:, 15:17]) > P.phi_stop)
    if mode == "free":
        assert out_r["contact"].any() and not out_r["contact"].all()
    if mode != "free":
        assert np.linalg.norm(out_r["lc_force"]) > 1e-3


def test_reference_rejects_bad_dt():
    with pytest.raises(ValueError, match="dt"):
        ReferenceSwarm([to_engine_params(fs.Vehicle.load("thesis_3g2"))], 0.5)


def test_current_loop_state_matches_reference():
    """The discrete PI of the current loop (sec. 6.2) in C++ and in the reference, over one beat."""
    for case in ("bench_current_loop", "free_current_loop"):
        s, ref = make(case)
        assert np.any(s.cl_integral[:2] != 0) and np.all(s.cl_integral[2] == 0)
        run_pair(s, ref)
        for k in ("cl_integral", "cl_voltage", "cl_i_ref", "cl_i_meas"):
            a, b = np.asarray(getattr(s, k)), getattr(ref, k)
            assert np.max(np.abs(a - b)) <= TOL * max(np.max(np.abs(b)), 1e-12), (case, k)
