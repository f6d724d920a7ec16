"""Independent, vectorised NumPy implementation of the engine's substep equations.

`ReferenceSwarm` integrates N vehicles with exactly the model of the C++ engine
(cpp/src/dynamics.cpp, cpp/src/engine.cpp), written again from the equations rather than from the
C++ code, so that the two can be compared (tests/test_reference.py) and so that the C++ speed-up can
be measured against a plain NumPy baseline (benchmarks/bench_engine.py).

    from fwmav_swarm import Swarm, Vehicle
    from fwmav_swarm.reference import ReferenceSwarm
    s = Swarm(Vehicle.load(), n=10)
    ref = ReferenceSwarm.from_swarm(s)      # same parameters, dt, drive and state
    ref.step(100); s.step(100)              # ref.state ~ s's state to round-off

Formulation (thesis sec. 2.2-2.3, 3.6, 6.1). The generalized speeds are
u = [v_B (3), omega_B (3), thetadot_L, phidot_L, thetadot_R, phidot_R], all vectors in body
coordinates. Every rigid part k (core body, two hubs, two wing plates) contributes through the
Jacobians of its centre of mass, V_k = Jv_k u, and of its angular velocity, w_k = Jw_k u. Its
inertial acceleration is A_k = Jv_k u' + (dJv_k/dt)_B u + omega x V_k, angular acceleration
alpha_k = Jw_k u' + (dJw_k/dt)_B u + omega x w_k (derivatives taken in the body frame). Kane's
equations then read

    M u' = Q + G - h,   M = sum m Jv^T Jv + Jw^T I Jw,
    h = sum m Jv^T A0_k + Jw^T (I alpha0_k + w_k x I w_k),   G = sum Jv^T m g_B,

with A0, alpha0 the accelerations at u' = 0, and Q = sum J_P^T F_P over every applied force F_P at
its point P. Wing-related Jacobians are built in an 8-column layout [v, omega, thetadot_i, phidot_i]
and scattered into the 10 columns.

Aerodynamics: per spanwise strip (arrays over vehicles x wings x strips, no loop), translational
force eq. 2.8 with U of eq. 2.9 taken as the mid-chord velocity projected on the strip's
translational velocity, rotational force eq. 2.10 (with the strip speed, the r of Sane & Dickinson),
both along the plate normal and applied at the chordwise centre of pressure. The added mass
eq. 2.11 is -m_a dV_n/dt n at each strip's mid-chord point, V_n the normal velocity relative to the
air; since dV_n/dt = b.u' + e it adds m_a b b^T to the mass matrix and m_a b e to h (b = the
partials of V_n, e = its velocity part).

Every quantity is SI; the state layout is the engine's (namespace sx in cpp/include/fwmav/dynamics.hpp).

Writing this reference found two places where the engine deviated from the equations (the worn
gearbox efficiency missing from the reflected rotor inertia, and the body's rotation missing from
the pitch rate of eq. 2.9/2.10 in free flight); both are fixed in the engine.
"""
from __future__ import annotations

import math

import numpy as np

from . import _engine
from .swarm import rotation_matrices  # plain quaternion algebra, shared with the Swarm API

# Bookkeeping read from the compiled engine (cpp/include/fwmav/fields.hpp), not copied: the state
# layout (first index of each slot), the mode / wing-model / drive codes, the effect indices and the
# event bits. The equations below are this module's own.
_SLOT = {name: off for name, (off, _w) in _engine.STATE_LAYOUT.items()}
POS, QUAT, VEL, OMEGA = _SLOT["pos"], _SLOT["quat"], _SLOT["vel"], _SLOT["omega"]
THETA, PHI, THETA_DOT, PHI_DOT = _SLOT["theta"], _SLOT["phi"], _SLOT["theta_dot"], _SLOT["phi_dot"]
TW, TC, OMEGA_EFF, DRIVE_PHASE = _SLOT["T_w"], _SLOT["T_c"], _SLOT["omega_eff"], _SLOT["drive_phase"]
HEAVE, HEAVE_DOT = _SLOT["heave"], _SLOT["heave_dot"]
N_STATE = _engine.N_STATE

FREE, BENCH, PRESCRIBED = (int(_engine.Mode.free), int(_engine.Mode.bench), int(_engine.Mode.prescribed))
PLATE, PROOF_MASS = int(_engine.WingModel.plate), int(_engine.WingModel.proof_mass)
SINE, VOLTS, CURRENT_LOOP = (int(_engine.DriveMode.sine), int(_engine.DriveMode.volts),
                             int(_engine.DriveMode.current_loop))

# effect indices (_engine.Effect; fwmav_swarm.effects)
_EF = _engine.Effect
E_WINDING_TEMP, E_BUSHING_HEAT, E_SPEED_CONV = (int(_EF.winding_temp_coeff), int(_EF.bushing_friction_heat),
                                                int(_EF.speed_dependent_convection))
E_SPRING_ASYM, E_SPRING_LIMIT, E_GEAR_WEAR = (int(_EF.spring_asymmetry), int(_EF.spring_deflection_limit),
                                              int(_EF.gearbox_wear))
E_HEAVE, E_TWIST, E_WAKE, E_REBOUND = (int(_EF.stroke_plane_compliance), int(_EF.twist_lift_factor),
                                       int(_EF.wake_capture), int(_EF.stopper_rebound))
N_EFFECTS = _engine.N_EFFECTS

EVENT_BITS = dict(_engine.EVENT_BITS)

# the scalar engine parameters (VehicleParams' int and double fields), except the array counts
_INT_FIELDS = [k for k, f in _engine.PARAM_FIELDS.items() if f["type"] == "int" and not k.startswith("n_")]
_SCALAR_FIELDS = [k for k, f in _engine.PARAM_FIELDS.items()
                  if f["type"] in ("int", "double") and not k.startswith("n_")]

_EYE3 = np.eye(3)


# ----------------------------------------------------------------------------- small vector algebra
def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack((a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0), axis=-1)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return (a * b).sum(-1)


def _skew(p: np.ndarray) -> np.ndarray:
    """[p]x such that [p]x w = p x w, shape (..., 3, 3)."""
    z = np.zeros(p.shape[:-1])
    x, y, w = p[..., 0], p[..., 1], p[..., 2]
    return np.stack((np.stack((z, -w, y), -1), np.stack((w, z, -x), -1), np.stack((-y, x, z), -1)), -2)


def _matvec(A: np.ndarray, x: np.ndarray) -> np.ndarray:
    return np.matmul(A, x[..., None])[..., 0]


def _T(A: np.ndarray) -> np.ndarray:
    return np.swapaxes(A, -1, -2)


def _sym3(I6: np.ndarray) -> np.ndarray:
    """(…,6) xx yy zz xy xz yz -> (…,3,3)."""
    xx, yy, zz, xy, xz, yz = (I6[..., k] for k in range(6))
    return np.stack((np.stack((xx, xy, xz), -1), np.stack((xy, yy, yz), -1), np.stack((xz, yz, zz), -1)), -2)


# ----------------------------------------------------------------------------- model pieces
def lift_coefficient(alpha: np.ndarray) -> np.ndarray:
    """Dickinson, Lehmann & Sane 1999: C_L = 0.225 + 1.58 sin(2.13 a - 7.20 deg), a in rad here."""
    return 0.225 + 1.58 * np.sin(2.13 * alpha - math.radians(7.20))


def drag_coefficient(alpha: np.ndarray) -> np.ndarray:
    """C_D = 1.92 - 1.55 cos(2.04 a - 9.82 deg)."""
    return 1.92 - 1.55 * np.cos(2.04 * alpha - math.radians(9.82))


def prescribed_kinematics(P: dict, t: np.ndarray):
    """theta = mean + A sin(wt), phi = A_phi tanh(k cos wt)/tanh(k): (angle, rate, acceleration)."""
    w = 2.0 * math.pi * P["pk_freq"]
    s, c = np.sin(w * t), np.cos(w * t)
    A = P["pk_theta_amp"]
    th = (P["pk_theta_mean"] + A * s, A * w * c, -A * w * w * s)
    k = P["pk_phi_sharpness"]
    B = P["pk_phi_amp"] / np.tanh(k)
    u = k * c                     # phi = B tanh(u)
    du, ddu = -k * w * s, -k * w * w * c
    T = np.tanh(u)
    S2 = 1.0 - T * T              # d tanh / du
    ph = (B * T, B * S2 * du, B * (S2 * ddu - 2.0 * T * S2 * du * du))
    return th, ph


def params_to_arrays(params) -> dict:
    """Converts a list of engine VehicleParams into (N, ...) numpy arrays (strips, dampers and
    contact points padded with zero-weight entries)."""
    params = list(params)
    n = len(params)
    if n < 1:
        raise ValueError("at least one vehicle is needed")
    S = max(p.n_strips for p in params)
    D = max(max(p.n_damper_plates for p in params), 1)
    C = max(max(p.n_contacts for p in params), 1)
    A: dict[str, np.ndarray] = {}
    for k in _SCALAR_FIELDS:
        A[k] = np.array([float(getattr(p, k)) for p in params])
    for k in _INT_FIELDS:
        A[k] = A[k].astype(np.int64)
    A["wing_model"] = np.array([list(p.wing_model) for p in params], dtype=np.int64)
    A["k_a"] = np.array([list(p.k_a) for p in params], dtype=float)
    A["b_m"] = np.array([list(p.b_m) for p in params], dtype=float)
    A["body_com"] = np.array([list(p.body_com) for p in params], dtype=float)
    A["body_I"] = _sym3(np.array([list(p.body_inertia) for p in params], dtype=float))
    A["hinge"] = np.array([list(p.hinge) for p in params], dtype=float)
    A["wing_com"] = np.array([list(p.wing_com) for p in params], dtype=float)
    A["wing_I"] = _sym3(np.array([list(p.wing_inertia) for p in params], dtype=float))
    r, c, dr = np.zeros((n, S)), np.zeros((n, S)), np.zeros((n, S))
    dc, dn, da = np.zeros((n, D, 3)), np.zeros((n, D, 3)), np.zeros((n, D))
    cp, cm = np.zeros((n, C, 3)), np.zeros((n, C), dtype=bool)
    for i, p in enumerate(params):
        m = p.n_strips
        r[i, :m], c[i, :m], dr[i, :m] = p.strip_r, p.strip_chord, p.strip_dr
        m = p.n_damper_plates
        if m:
            dc[i, :m] = np.reshape(p.damper_center, (m, 3))
            dn[i, :m] = np.reshape(p.damper_normal, (m, 3))
            da[i, :m] = p.damper_area
        m = p.n_contacts
        if m:
            cp[i, :m] = np.reshape(p.contact_points, (m, 3))
            cm[i, :m] = True
    A.update(strip_r=r, strip_chord=c, strip_dr=dr, damper_center=dc, damper_normal=dn,
             damper_area=da, contact_points=cp, contact_mask=cm)
    A["effects_on"] = np.array([list(p.effects_on) for p in params], dtype=bool)
    A["effects_p0"] = np.array([list(p.effects_p0) for p in params], dtype=float)
    A["effects_p1"] = np.array([list(p.effects_p1) for p in params], dtype=float)
    return A


def _take(P: dict, idx: np.ndarray) -> dict:
    return {k: v[idx] for k, v in P.items()}


# columns of the 10 generalized speeds seen by wing i in the 8-column layout [v, omega, thd_i, phd_i]
_W8 = np.array([[0, 1, 2, 3, 4, 5, 6, 7], [0, 1, 2, 3, 4, 5, 8, 9]])
_SIGMA = np.array([1.0, -1.0])  # left wing, right wing (mirror image in y)


def _scatter_vec(Q: np.ndarray, q8: np.ndarray) -> None:
    """Q (N,10) += q8 (N,2,8) scattered through _W8."""
    Q[:, :6] += q8[:, 0, :6] + q8[:, 1, :6]
    Q[:, 6:8] += q8[:, 0, 6:]
    Q[:, 8:10] += q8[:, 1, 6:]


def _scatter_mat(M: np.ndarray, m8: np.ndarray) -> None:
    """M (N,10,10) += m8 (N,2,8,8) scattered through _W8."""
    for i in range(2):
        ix = _W8[i]
        M[:, ix[:, None], ix[None, :]] += m8[:, i]


class ReferenceSwarm:
    """N vehicles integrated with the NumPy reference of the engine's equations (RK4 substeps).

    params: list of engine VehicleParams (e.g. [swarm.params(i) for i in range(swarm.n)]);
    dt: substep [s].
    """

    def __init__(self, params, dt: float):
        if not (0 < dt <= 0.01):
            raise ValueError(f"dt: expected a substep in (0, 0.01] s, got {dt!r}")
        self.P = params_to_arrays(params)
        self.n = n = len(self.P["mode"])
        self.dt = float(dt)
        self.state = np.zeros((n, N_STATE))
        self.time = np.zeros(n)
        self.wake_t_rev = np.full((n, 2), -1e9)
        self.events = np.zeros(n, dtype=np.int32)
        self.active = np.ones(n, dtype=np.int32)
        self.raw = np.full(n, SINE, dtype=np.int64)  # drive mode per vehicle (_engine.DriveMode)
        self.vpp = np.zeros((n, 2))
        self.vb = np.full((n, 2), 2.5)
        self.freq = np.full((n, 2), 23.0)
        self.phase = np.zeros((n, 2))
        self.v_raw = np.zeros((n, 2))
        self.wind = np.zeros((n, 3))
        # discrete current loop (drive mode CURRENT_LOOP, sec. 6.2), as Engine::cl_*
        self.cl_integral = np.zeros((n, 2))
        self.cl_voltage = np.zeros((n, 2))
        self.cl_i_ref = np.zeros((n, 2))
        self.cl_i_meas = np.zeros((n, 2))
        self.reset()
        self._outputs = self.derivative(self.time, self.state)[1]

    # ------------------------------------------------------------------ construction helpers
    @classmethod
    def from_swarm(cls, swarm, copy_state: bool = True) -> "ReferenceSwarm":
        """A reference with the parameters, dt, drive and (by default) the current state of a Swarm."""
        ref = cls([swarm.params(i) for i in range(swarm.n)], swarm.dt)
        # the drive Swarm last pushed to its engine (Swarm keeps it in these private arrays)
        for mine, theirs in (("raw", "_raw"), ("vpp", "_vpp"), ("vb", "_vb"), ("freq", "_freq"),
                             ("phase", "_phase"), ("v_raw", "_vraw"), ("wind", "_wind")):
            val = getattr(swarm, theirs, None)
            if val is not None:
                setattr(ref, mine, np.array(val, dtype=getattr(ref, mine).dtype))
        if copy_state:
            ref.copy_state_from(swarm)
        return ref

    def copy_state_from(self, swarm) -> None:
        """Copies state, time and stroke-reversal times from a Swarm (its engine views)."""
        e = swarm._e
        st = self.state
        st[:, POS:POS + 3], st[:, QUAT:QUAT + 4] = e.pos, e.quat
        st[:, VEL:VEL + 3], st[:, OMEGA:OMEGA + 3] = e.vel, e.omega
        for off, arr in ((THETA, e.theta), (PHI, e.phi), (THETA_DOT, e.theta_dot), (PHI_DOT, e.phi_dot),
                         (TW, e.T_w), (TC, e.T_c), (OMEGA_EFF, e.omega_eff), (DRIVE_PHASE, e.drive_phase),
                         (HEAVE, e.heave), (HEAVE_DOT, e.heave_dot)):
            st[:, off:off + 2] = arr
        self.time[:] = e.time
        self.wake_t_rev[:] = e.wake_t_rev
        for k in ("cl_integral", "cl_voltage", "cl_i_ref", "cl_i_meas"):
            getattr(self, k)[:] = getattr(e, k)
        self.events[:] = e.events
        self.active[:] = e.active
        self._outputs = self.derivative(self.time, self.state)[1]

    def reset(self, positions=None, indices=None) -> None:
        """Vehicles at rest, upright at `positions` (M,3); prescribed wings at their t = 0 kinematics."""
        idx = np.arange(self.n) if indices is None else np.asarray(indices, dtype=int).ravel()
        pos = np.zeros((idx.size, 3)) if positions is None else np.broadcast_to(np.asarray(positions, float), (idx.size, 3))
        x = np.zeros((idx.size, N_STATE))
        x[:, POS:POS + 3] = pos
        x[:, QUAT] = 1.0
        T = self.P["T_amb"][idx]
        x[:, TW:TW + 2] = T[:, None]
        x[:, TC:TC + 2] = T[:, None]
        Pi = _take(self.P, idx)
        pr = Pi["mode"] == PRESCRIBED
        if pr.any():
            th, ph = prescribed_kinematics(Pi, np.zeros(idx.size))
            for off, val in ((THETA, th[0]), (THETA_DOT, th[1]), (PHI, ph[0]), (PHI_DOT, ph[1])):
                x[pr, off:off + 2] = val[pr, None]
        self.state[idx] = x
        self.time[idx] = 0.0
        self.wake_t_rev[idx] = -1e9
        for k in ("cl_integral", "cl_voltage", "cl_i_ref", "cl_i_meas"):
            getattr(self, k)[idx] = 0.0
        self.events[idx] = 0
        self.active[idx] = 1

    # ------------------------------------------------------------------ commands (as swarm.Swarm)
    def set_drive(self, vpp=None, vb=None, freq=None, phase=None, current_loop=None) -> None:
        n2 = (self.n, 2)
        if current_loop is not None:
            self._current_loop = np.array(np.broadcast_to(current_loop, (self.n,)), dtype=bool)
        if vpp is not None:
            self.vpp = np.array(np.broadcast_to(vpp, n2), dtype=float)
        if vb is not None:
            self.vb = np.array(np.broadcast_to(vb, n2), dtype=float)
        if freq is not None:
            self.freq = np.array(np.broadcast_to(freq, n2), dtype=float)
        if phase is not None:
            self.phase = np.array(np.broadcast_to(phase, n2), dtype=float)
        self.raw[:] = np.where(getattr(self, "_current_loop", np.zeros(self.n, bool)), CURRENT_LOOP, SINE)

    def set_voltage(self, volts) -> None:
        self.v_raw = np.array(np.broadcast_to(volts, (self.n, 2)), dtype=float)
        self.raw[:] = VOLTS

    def set_wind(self, wind) -> None:
        self.wind = np.array(np.broadcast_to(wind, (self.n, 3)), dtype=float)

    def drive_dict(self, i: int) -> dict:
        """Drive of vehicle i in the form of fwmav_swarm._engine.derivative."""
        return {"raw": int(self.raw[i]), "vpp": self.vpp[i].tolist(), "vb": self.vb[i].tolist(),
                "freq": self.freq[i].tolist(), "phase": self.phase[i].tolist(),
                "v_raw": self.v_raw[i].tolist(), "wind": self.wind[i].tolist()}

    # ------------------------------------------------------------------ the equations
    def derivative(self, t, x: np.ndarray, wake_t_rev: np.ndarray | None = None,
                   idx: np.ndarray | None = None, extras: dict | None = None, stoppers=None):
        """State derivative dx = f(t, x) of all vehicles (or of the subset idx) and the outputs.
        stoppers: None (the contact rule at x decides) or (hold (N,), contact (N,2)): the pitch
        stoppers' contact state held in the rows `hold` (the integrator's event handling, step()).

        t: scalar or (N,); x: (N,33); wake_t_rev: (N,2) last stroke reversal times (default: the
        swarm's); extras: a dict that receives the mass matrix M, h, G, Q, u and u' (N,10[,10]).
        Returns (dx (N,33), outputs dict of (N,...) arrays)."""
        x = np.asarray(x, dtype=float)
        # the current loop's held voltage reaches the motor as raw volts (as Engine::step_vehicle)
        cl = self.raw == CURRENT_LOOP
        raw = np.where(cl, VOLTS, self.raw)
        v_raw = np.where(cl[:, None], self.cl_voltage, self.v_raw)
        if idx is None:
            P = self.P
            drv = (raw, self.vpp, self.vb, self.freq, self.phase, v_raw, self.wind)
            trev = self.wake_t_rev if wake_t_rev is None else wake_t_rev
        else:
            P = _take(self.P, idx)
            drv = tuple(a[idx] for a in (raw, self.vpp, self.vb, self.freq, self.phase, v_raw, self.wind))
            trev = self.wake_t_rev[idx] if wake_t_rev is None else wake_t_rev
        t = np.broadcast_to(np.asarray(t, dtype=float), (x.shape[0],))
        return _derivative(P, drv, t, x, np.asarray(trev, dtype=float), extras, stoppers)

    def _rk4(self, t, x, h, trev, sub, stoppers):
        """One classical RK4 step of length h (N,) from (t, x): the end state, the four stages' slopes
        and the first stage's outputs."""
        hc = h[:, None]
        k1, o1 = self.derivative(t, x, trev, sub, stoppers=stoppers)
        k2, _ = self.derivative(t + 0.5 * h, x + 0.5 * hc * k1, trev, sub, stoppers=stoppers)
        k3, _ = self.derivative(t + 0.5 * h, x + 0.5 * hc * k2, trev, sub, stoppers=stoppers)
        k4, _ = self.derivative(t + h, x + hc * k3, trev, sub, stoppers=stoppers)
        return x + hc / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), (k1, k2, k3, k4), o1

    def _substep(self, t, x, h, trev, sub, Pa):
        """One substep with the pitch stoppers as a switched system: the contact state of each wing
        (rule: plate wing, stoppers on, penetration > 0 and spring-damper push > 0) is held over an
        RK4 segment; where the rule at the segment's end differs, the first switch is located in the
        segment (_switch_fraction: a root on the segment's dense output), the row goes back to that instant on RK4's dense output
        b1 = th - 3/2 th^2 + 2/3 th^3, b2 = b3 = th^2 - 2/3 th^3, b4 = -th^2/2 + 2/3 th^3, and the
        rest of the substep is a new segment with that wing's contact toggled; at most 4 segments.
        Rows in prescribed mode use the rule at every stage."""
        n = x.shape[0]
        hold = Pa["mode"] != PRESCRIBED
        contact, _, _ = _stopper_rule(Pa, x)
        t_end = t + h
        hh = np.full(n, h)
        ta = t.copy()
        xs = x.copy()
        xn = x.copy()
        pending = np.ones(n, bool)
        o_first = None
        for seg in range(4):
            xe, (k1, k2, k3, k4), o1 = self._rk4(ta, xs, hh, trev, sub, (hold, contact))
            if o_first is None:
                o_first = o1
            c1, ex1, push1 = _stopper_rule(Pa, xe)
            evw = pending[:, None] & hold[:, None] & (c1 != contact)
            if seg == 3:
                evw[:] = False
            ev = evw.any(1)
            done = pending & ~ev
            xn[done] = xe[done]
            if not ev.any():
                break
            _, ex0, _ = _stopper_rule(Pa, xs)
            k_stop, c_stop = _stopper_params(Pa)
            fr = _switch_fraction(contact, xs, (k1, k2, k3, k4), xe[:, PHI:PHI + 2], xe[:, PHI_DOT:PHI_DOT + 2], ex0,
                                  push1, k_stop[:, None], c_stop[:, None], Pa["phi_stop"][:, None], hh[:, None])
            thw = np.where(evw, fr, 2.0)
            th = thw.min(1)
            trig = evw & (thw <= th[:, None] + 1e-9)  # switches within 1e-9 of the segment are one
            th2, th3 = th * th, th * th * th
            b1 = th - 1.5 * th2 + (2.0 / 3.0) * th3
            b23 = th2 - (2.0 / 3.0) * th3
            b4 = -0.5 * th2 + (2.0 / 3.0) * th3
            xt = xs + hh[:, None] * (b1[:, None] * k1 + b23[:, None] * (k2 + k3) + b4[:, None] * k4)
            xs = np.where(ev[:, None], xt, xs)
            ta = np.where(ev, ta + th * hh, ta)
            hh = np.where(ev, t_end - ta, hh)
            contact = np.where(trig, ~contact, contact)
            pending = ev
        return xn, o_first

    # ------------------------------------------------------------------ integration
    def step(self, k: int = 1) -> None:
        """Advances every active vehicle by k RK4 substeps of dt (as Engine::step_vehicle)."""
        if k < 0:
            raise ValueError("k must be >= 0")
        h = self.dt
        P = self.P
        for _ in range(int(k)):
            act = np.flatnonzero(self.active)
            if act.size == 0:
                break
            every = act.size == self.n
            sub = None if every else act
            Pa = P if every else _take(P, act)
            x = self.state if every else self.state[act]
            t = self.time if every else self.time[act]
            trev = self.wake_t_rev if every else self.wake_t_rev[act]
            self._current_loop_update(act, x, Pa, h)
            xn, o1 = self._substep(t, x, h, trev, sub, Pa)
            free = Pa["mode"] == FREE
            if free.any():
                q = xn[free, QUAT:QUAT + 4]
                xn[free, QUAT:QUAT + 4] = q / np.sqrt(np.sum(q * q, axis=1))[:, None]
            pr = Pa["mode"] == PRESCRIBED
            if pr.any():
                th, ph = prescribed_kinematics(_take(Pa, pr), t[pr] + h)
                for off, val in ((THETA, th[0]), (THETA_DOT, th[1]), (PHI, ph[0]), (PHI_DOT, ph[1])):
                    xn[pr, off:off + 2] = val[:, None]
            ok = _state_ok(xn)
            ev = self.events[act]
            if not ok.all():
                bad = ~ok
                xn[bad] = x[bad]
                ev[bad] |= EVENT_BITS["diverged"]
                self.active[act[bad]] = 0
            g = ok  # vehicles that completed this substep
            tn = t + h
            trev_n = trev.copy()
            flip = (x[:, THETA_DOT:THETA_DOT + 2] > 0) != (xn[:, THETA_DOT:THETA_DOT + 2] > 0)
            flip &= g[:, None]
            trev_n[flip] = np.broadcast_to(tn[:, None], flip.shape)[flip]
            ev[g & np.any(xn[:, TC:TC + 2] > Pa["case_limit_c"][:, None], axis=1)] |= EVENT_BITS["case_limit"]
            ev[g & np.any(xn[:, TW:TW + 2] > Pa["winding_limit_c"][:, None], axis=1)] |= EVENT_BITS["winding_limit"]
            ev[g & (o1["stopper"] != 0)] |= EVENT_BITS["stopper_hit"]
            fc = g & free
            cont = fc & (o1["contact"] != 0)
            first = cont & ((ev & EVENT_BITS["ground_contact"]) == 0) & (o1["contact_speed"] > Pa["crash_speed"])
            ev[first] |= EVENT_BITS["crashed"]
            ev[cont] |= EVENT_BITS["ground_contact"]
            sp = np.sum(xn[:, VEL:VEL + 3] ** 2, axis=1)
            sw = np.sum(xn[:, OMEGA:OMEGA + 3] ** 2, axis=1)
            still = (sp < 0.05 * 0.05) & (sw < 0.5 * 0.5)
            ev[cont & still] |= EVENT_BITS["landed"]
            ev[cont & ~still] &= ~EVENT_BITS["landed"]
            ev[fc & ~cont] &= ~(EVENT_BITS["ground_contact"] | EVENT_BITS["landed"])
            tn = np.where(g, tn, t)
            if every:
                self.state[:] = xn
                self.time[:] = tn
                self.wake_t_rev[:] = trev_n
                self.events[:] = ev
            else:
                self.state[act] = xn
                self.time[act] = tn
                self.wake_t_rev[act] = trev_n
                self.events[act] = ev
        self._outputs = self.derivative(self.time, self.state)[1]

    def _current_loop_update(self, act: np.ndarray, x: np.ndarray, Pa: dict, h: float) -> None:
        """Digital PI per motor at the start of a substep (Engine::step_vehicle, current_loop_update):
        i_ref = V_cmd/R0, e = i_ref - i_meas, V = clip(V_cmd + kp e + ki int e, +-V_supply), the
        integral frozen while the output saturates in the direction of the error."""
        cl = self.raw[act] == CURRENT_LOOP
        if not cl.any():
            return
        rows = act[cl]
        xc = x[cl]
        Vs = Pa["V_supply"][cl][:, None]
        eon, ep0 = Pa["effects_on"][cl], Pa["effects_p0"][cl]
        Tw = xc[:, TW:TW + 2]
        R = np.where(eon[:, E_WINDING_TEMP][:, None],
                     Pa["R0"][cl][:, None] * (1.0 + ep0[:, E_WINDING_TEMP][:, None] * (Tw - Pa["T0"][cl][:, None])),
                     Pa["R0"][cl][:, None])
        V_prev = np.clip(self.cl_voltage[rows], -Vs, Vs)
        emf = Pa["k_a"][cl] * Pa["gear_ratio"][cl][:, None] * xc[:, THETA_DOT:THETA_DOT + 2]
        i_meas = np.where((Pa["motor_connected"][cl] != 0)[:, None], (V_prev - emf) / R, 0.0)
        u_in = 0.5 * self.vpp[rows] * np.sin(xc[:, DRIVE_PHASE:DRIVE_PHASE + 2] + self.phase[rows]) + self.vb[rows]
        v_cmd = np.clip((u_in - 2.5) / 2.5, -1.0, 1.0) * Vs
        i_ref = v_cmd / Pa["R0"][cl][:, None]
        e = i_ref - i_meas
        integ = self.cl_integral[rows]
        trial = integ + e * h
        kp, ki = Pa["cl_kp"][cl][:, None], Pa["cl_ki"][cl][:, None]
        v_trial = v_cmd + kp * e + ki * trial
        frozen = ((v_trial > Vs) & (e > 0)) | ((v_trial < -Vs) & (e < 0))
        V = np.where(frozen, np.clip(v_cmd + kp * e + ki * integ, -Vs, Vs), np.clip(v_trial, -Vs, Vs))
        self.cl_integral[rows] = np.where(frozen, integ, trial)
        self.cl_voltage[rows] = V
        self.cl_i_ref[rows] = i_ref
        self.cl_i_meas[rows] = i_meas

    def compute_outputs(self) -> dict:
        self._outputs = self.derivative(self.time, self.state)[1]
        return self._outputs

    # ------------------------------------------------------------------ views with Swarm's names
    pos = property(lambda s: s.state[:, POS:POS + 3])
    quat = property(lambda s: s.state[:, QUAT:QUAT + 4])
    vel = property(lambda s: s.state[:, VEL:VEL + 3])
    omega = property(lambda s: s.state[:, OMEGA:OMEGA + 3])
    theta = property(lambda s: s.state[:, THETA:THETA + 2])
    phi = property(lambda s: s.state[:, PHI:PHI + 2])
    theta_dot = property(lambda s: s.state[:, THETA_DOT:THETA_DOT + 2])
    phi_dot = property(lambda s: s.state[:, PHI_DOT:PHI_DOT + 2])
    T_winding = property(lambda s: s.state[:, TW:TW + 2])
    T_case = property(lambda s: s.state[:, TC:TC + 2])
    omega_eff = property(lambda s: s.state[:, OMEGA_EFF:OMEGA_EFF + 2])
    drive_phase = property(lambda s: s.state[:, DRIVE_PHASE:DRIVE_PHASE + 2])
    heave = property(lambda s: s.state[:, HEAVE:HEAVE + 2])
    heave_dot = property(lambda s: s.state[:, HEAVE_DOT:HEAVE_DOT + 2])
    current = property(lambda s: s._outputs["current"])
    voltage = property(lambda s: s._outputs["voltage"])
    p_elec = property(lambda s: s._outputs["p_elec"])
    motor_torque = property(lambda s: s._outputs["motor_torque"])
    p_aero = property(lambda s: s._outputs["p_aero"])
    lc_force = property(lambda s: s._outputs["lc_force"])
    lc_torque = property(lambda s: s._outputs["lc_torque"])
    wing_force = property(lambda s: s._outputs["wing_force"])  # (N,2,3)

    @property
    def diverged(self) -> np.ndarray:
        return (self.events & EVENT_BITS["diverged"]) != 0


def from_swarm(swarm) -> ReferenceSwarm:
    """Shorthand for ReferenceSwarm.from_swarm."""
    return ReferenceSwarm.from_swarm(swarm)


def _stopper_params(P: dict):
    """Stopper stiffness k and damping c = 2 zeta sqrt(k I), zeta from the restitution (N,)."""
    eon, ep0 = P["effects_on"], P["effects_p0"]
    e_r = np.clip(np.where(eon[:, E_REBOUND], ep0[:, E_REBOUND], P["e_stop"]), 1e-6, 1.0)
    ln_e = np.log(e_r)
    zeta = -ln_e / np.sqrt(math.pi ** 2 + ln_e ** 2)
    return P["k_stop"], 2.0 * zeta * np.sqrt(P["k_stop"] * np.maximum(P["pitch_inertia"], 1e-30))


def _stopper_rule(P: dict, x: np.ndarray):
    """The stoppers' contact rule at states x (N,33): (contact (N,2), penetration |phi| - phi_stop,
    push k ex + c sign(phi) phidot)."""
    ph, phd = x[:, PHI:PHI + 2], x[:, PHI_DOT:PHI_DOT + 2]
    k, c = _stopper_params(P)
    ex = np.abs(ph) - P["phi_stop"][:, None]
    push = k[:, None] * ex + c[:, None] * np.where(ph > 0, 1.0, -1.0) * phd
    plate = P["wing_model"] != PROOF_MASS
    return plate & (P["stoppers_on"][:, None] != 0) & (ex > 0) & (push > 0), ex, push


def _switch_fraction(held, x0, ks, ph_end, phd_end, ex0, push1, k_stop, c_stop, phi_stop, hh):
    """Fraction of a segment at which a stopper contact switches, per row and wing (N,2): Newton
    on the segment's dense output (see _substep) from the linear guess of the end values, on the
    signed penetration s phi - phi_stop (a touch-down from outside, or a contact whose push stays
    positive) or on the push k (s phi - phi_stop) + c s phidot (otherwise); s = sign(phi) at the end."""
    s = np.where(ph_end > 0, 1.0, -1.0)
    on_ex = (~held & (ex0 <= 0)) | (held & (push1 > 0))
    wx = np.where(on_ex, 1.0, k_stop)
    wv = np.where(on_ex, 0.0, c_stop)
    P0, V0 = x0[:, PHI:PHI + 2], x0[:, PHI_DOT:PHI_DOT + 2]
    kp = [k[:, PHI:PHI + 2] for k in ks]
    kv = [k[:, PHI_DOT:PHI_DOT + 2] for k in ks]

    def g(th):
        b1, b23, b4 = th - 1.5 * th ** 2 + (2.0 / 3.0) * th ** 3, th ** 2 - (2.0 / 3.0) * th ** 3, -0.5 * th ** 2 + (2.0 / 3.0) * th ** 3
        d1, d23, d4 = 1.0 - 3.0 * th + 2.0 * th ** 2, 2.0 * th - 2.0 * th ** 2, -th + 2.0 * th ** 2
        p = P0 + hh * (b1 * kp[0] + b23 * (kp[1] + kp[2]) + b4 * kp[3])
        v = V0 + hh * (b1 * kv[0] + b23 * (kv[1] + kv[2]) + b4 * kv[3])
        dp = hh * (d1 * kp[0] + d23 * (kp[1] + kp[2]) + d4 * kp[3])
        dv = hh * (d1 * kv[0] + d23 * (kv[1] + kv[2]) + d4 * kv[3])
        return wx * (s * p - phi_stop) + wv * s * v, wx * s * dp + wv * s * dv

    g0 = wx * (s * P0 - phi_stop) + wv * s * V0
    g1 = wx * (s * ph_end - phi_stop) + wv * s * phd_end
    with np.errstate(divide="ignore", invalid="ignore"):
        th = np.where(g0 == g1, 1.0, np.clip(g0 / (g0 - g1), 0.0, 1.0))
        for _ in range(8):
            gv, dg = g(th)
            ok = np.abs(dg) > 0
            th = np.where(ok, np.clip(th - gv / np.where(ok, dg, 1.0), 0.0, 1.0), th)
    return th


def _state_ok(x: np.ndarray) -> np.ndarray:
    ok = np.all(np.isfinite(x), axis=1)
    with np.errstate(invalid="ignore"):
        ok &= np.all(np.abs(x[:, VEL:VEL + 3]) <= 1e3, axis=1)
        ok &= np.all(np.abs(x[:, OMEGA:OMEGA + 3]) <= 1e5, axis=1)
        ok &= np.all(np.abs(x[:, POS:POS + 3]) <= 1e6, axis=1)
        ok &= np.all(np.abs(x[:, THETA_DOT:THETA_DOT + 2]) <= 1e5, axis=1)
        ok &= np.all(np.abs(x[:, PHI_DOT:PHI_DOT + 2]) <= 1e6, axis=1)
        ok &= np.all(np.abs(x[:, THETA:THETA + 2]) <= 100.0, axis=1)
        ok &= np.all(np.abs(x[:, PHI:PHI + 2]) <= 100.0, axis=1)
        ok &= np.all(np.abs(x[:, TW:TW + 2]) <= 1e4, axis=1)
        ok &= np.all(np.abs(x[:, TC:TC + 2]) <= 1e4, axis=1)
    return ok


def _rigid_terms(m, I, Jv, Jw, V, A0, W, Al0, gB):
    """Kane terms of rigid parts with CoM Jacobian Jv (...,3,k), angular Jacobian Jw (...,3,k),
    CoM velocity V, velocity part A0 of the CoM's inertial acceleration, angular velocity W and the
    velocity part Al0 of its angular acceleration, all (...,3); m (...), I (...,3,3).
    Returns M (...,k,k), h (...,k), G (...,k)."""
    mJvT = _T(m[..., None, None] * Jv)
    JwT = _T(Jw)
    M = mJvT @ Jv + JwT @ (I @ Jw)
    euler = _matvec(I, Al0) + _cross(W, _matvec(I, W))
    h = _matvec(mJvT, A0) + _matvec(JwT, euler)
    G = _matvec(mJvT, gB)
    return M, h, G


def _derivative(P: dict, drv, t: np.ndarray, x: np.ndarray, trev: np.ndarray,
                extras: dict | None = None, stoppers=None):
    n = x.shape[0]
    raw, vpp, vb, freq, phase, v_raw, wind = drv
    mode = P["mode"]
    free = mode == FREE
    presc = mode == PRESCRIBED
    bench = mode == BENCH
    eon, ep0, ep1 = P["effects_on"], P["effects_p0"], P["effects_p1"]
    proof = P["wing_model"] == PROOF_MASS          # (N,2)
    plate = ~proof

    # ---------------------------------------------------------------- kinematics
    th = x[:, THETA:THETA + 2].copy()
    ph = x[:, PHI:PHI + 2].copy()
    thd = x[:, THETA_DOT:THETA_DOT + 2].copy()
    phd = x[:, PHI_DOT:PHI_DOT + 2].copy()
    ph[proof] = 0.0                                 # proof mass: no pitch DOF
    phd[proof] = 0.0
    thdd_p = np.zeros((n, 2))
    phdd_p = np.zeros((n, 2))
    if presc.any():
        (a0_, a1_, a2_), (b0_, b1_, b2_) = prescribed_kinematics(_take(P, presc), t[presc])
        for arr, val in ((th, a0_), (thd, a1_), (thdd_p, a2_), (ph, b0_), (phd, b1_), (phdd_p, b2_)):
            arr[presc] = val[:, None]
    v = np.where(free[:, None], x[:, VEL:VEL + 3], 0.0)
    om = np.where(free[:, None], x[:, OMEGA:OMEGA + 3], 0.0)
    Rq = rotation_matrices(x[:, QUAT:QUAT + 4])
    RqT = np.swapaxes(Rq, 1, 2)
    gB = _matvec(RqT, np.array([0.0, 0.0, -1.0])) * (P["g"] * P["gravity_on"])[:, None]
    windB = _matvec(RqT, wind)

    # wing frames: R = Rflap(theta) Ry(phi) B0. The flap rotation is about a = -sigma z (positive
    # theta swings the span forward, +x), the pitch about the span (the pitch axis b = Rflap y),
    # B0 the wing axes (span, chord LE->TE, normal) at rest: span +-y, chord hanging down.
    sg = _SIGMA[None, :]                            # (1,2)
    ct, st, cp, sp = np.cos(th), np.sin(th), np.cos(ph), np.sin(ph)
    zero = np.zeros_like(th)
    one = np.ones_like(th)
    # Rflap = rotation about z by -sigma theta
    Rf = np.stack((np.stack((ct, sg * st, zero), -1), np.stack((-sg * st, ct, zero), -1),
                   np.stack((zero, zero, one), -1)), -2)                      # (N,2,3,3)
    Ry = np.stack((np.stack((cp, zero, sp), -1), np.stack((zero, one, zero), -1),
                   np.stack((-sp, zero, cp), -1)), -2)
    B0 = np.zeros((2, 3, 3))
    B0[:, 1, 0] = _SIGMA                            # span (0, sigma, 0)
    B0[:, 2, 1] = -1.0                              # chord (0, 0, -1)
    B0[:, 0, 2] = -1.0                              # normal (-1, 0, 0)
    Rw = Rf @ Ry @ B0                                                         # wing -> body
    s_, c_, n_ = Rw[..., 0], Rw[..., 1], Rw[..., 2]                           # (N,2,3)
    a_ = np.zeros((n, 2, 3))
    a_[..., 2] = -sg
    b_ = Rf[..., 1]                                 # Rflap y: the pitch axis
    hinge = P["hinge"][:, None, :] * np.array([[1.0, 1.0, 1.0], [1.0, -1.0, 1.0]])  # (N,2,3), mirrored in y
    Om = thd[..., None] * a_ + phd[..., None] * b_  # wing angular velocity relative to the body
    bdot = thd[..., None] * _cross(a_, b_)          # body-frame rate of the pitch axis
    omw = om[:, None, :] + Om                       # absolute angular velocity of the plate
    u = np.concatenate((v, om, np.stack((thd[:, 0], phd[:, 0], thd[:, 1], phd[:, 1]), -1)), 1)  # (N,10)

    def wing_point(d, ex):
        """Wing-fixed points at offsets d from the hinge (N,2,...,3); ex = extra broadcast dims.
        Returns p, V (material velocity, no wind), the 8-column Jacobian parts (a x d, b x d) and A0."""
        shp = (slice(None), slice(None)) + (None,) * ex
        aa, bb, hh = a_[shp], b_[shp], hinge[shp]
        Omx, bd = Om[shp], bdot[shp]
        thd_, phd_ = thd[shp][..., None], phd[shp][..., None]
        omx = om[(slice(None), None) + (None,) * ex]
        vx = v[(slice(None), None) + (None,) * ex]
        p = hh + d
        pdot = _cross(Omx, d)                       # body-frame rate of p
        Vp = vx + _cross(omx, p) + pdot
        jt, jp = _cross(aa, d), _cross(bb, d)       # partial velocities of thetadot_i, phidot_i
        # (dJ/dt)_B u: omega column -[p]x -> omega x pdot; a x d -> a x pdot; b x d -> bdot x d + b x pdot
        Jdu = _cross(omx, pdot) + thd_ * _cross(aa, pdot) + phd_ * (_cross(bd, d) + _cross(bb, pdot))
        A0 = Jdu + _cross(omx, Vp)
        return p, Vp, jt, jp, A0

    M = np.zeros((n, 10, 10))
    h = np.zeros((n, 10))
    G = np.zeros((n, 10))

    # ---------------------------------------------------------------- core body (dampers folded in)
    pb = P["body_com"]
    Jv = np.zeros((n, 3, 6))
    Jv[:, :, :3] = _EYE3
    Jv[:, :, 3:6] = -_skew(pb)
    Jw = np.zeros((n, 3, 6))
    Jw[:, :, 3:6] = _EYE3
    Vb = v + _cross(om, pb)
    Mb, hb, Gb = _rigid_terms(P["body_mass"], P["body_I"], Jv, Jw, Vb, _cross(om, Vb), om,
                              np.zeros((n, 3)), gB)
    M[:, :6, :6] += Mb
    h[:, :6] += hb
    G[:, :6] += Gb

    # ---------------------------------------------------------------- hubs: inertia about the shaft only
    Jh = P["hub_inertia"][:, None] + np.where(proof, P["proof_mass_inertia"][:, None], 0.0)   # (N,2)
    Ih = Jh[..., None, None] * (a_[..., :, None] * a_[..., None, :])
    Jw8 = np.zeros((n, 2, 3, 8))
    Jw8[..., 3:6] = _EYE3
    Jw8[..., 6] = a_
    omh = om[:, None] + thd[..., None] * a_
    Mh, hh_, _ = _rigid_terms(np.zeros((n, 2)), Ih, np.zeros((n, 2, 3, 8)), Jw8, np.zeros((n, 2, 3)),
                              np.zeros((n, 2, 3)), omh, _cross(om[:, None], omh), np.zeros((n, 2, 3)))
    _scatter_mat(M, Mh)
    _scatter_vec(h, hh_)

    # ---------------------------------------------------------------- wing plates
    mw = np.where(plate & (P["wing_mass"][:, None] > 0), P["wing_mass"][:, None], 0.0)       # (N,2)
    d = _matvec(Rw, P["wing_com"][:, None, :])
    pc, Vc, jt, jp, A0c = wing_point(d, 0)
    Jv8 = np.zeros((n, 2, 3, 8))
    Jv8[..., :3] = _EYE3
    Jv8[..., 3:6] = -_skew(pc)
    Jv8[..., 6] = jt
    Jv8[..., 7] = jp
    Jw8p = Jw8.copy()
    Jw8p[..., 7] = b_
    Ip = Rw @ P["wing_I"][:, None] @ _T(Rw) * (mw > 0)[..., None, None]
    Al0 = phd[..., None] * bdot + _cross(om[:, None], omw)
    Mp, hp, Gp = _rigid_terms(mw, Ip, Jv8, Jw8p, Vc, A0c, omw, Al0, np.broadcast_to(gB[:, None], (n, 2, 3)))
    _scatter_mat(M, Mp)
    _scatter_vec(h, hp)
    _scatter_vec(G, Gp)

    # ---------------------------------------------------------------- reflected rotor inertia (eq. 2.4)
    eta = P["gear_eff"] * np.where(eon[:, E_GEAR_WEAR], 1.0 - ep0[:, E_GEAR_WEAR], 1.0)
    Jr = eta * P["gear_ratio"] ** 2 * P["J_m"]  # the same (possibly worn) gearbox as the torque
    M[:, 6, 6] += Jr
    M[:, 8, 8] += Jr

    Q = np.zeros((n, 10))
    out_wing = np.zeros((n, 2, 3))
    p_aero = np.zeros(n)

    # ---------------------------------------------------------------- aerodynamics, strips (eq. 2.8-2.11)
    aero = plate & (P["aero_on"][:, None] != 0)     # (N,2)
    if aero.any():
        r = P["strip_r"][:, None, :, None]          # (N,1,S,1)
        ch = P["strip_chord"][:, None, :]           # (N,1,S)
        dr = P["strip_dr"][:, None, :]
        x0 = P["x0_hat"][:, None, None]
        zc = (P["cop_hat"][:, None, None] - x0) * ch   # centre of pressure behind the pitch axis
        zm = (0.5 - x0) * ch                           # mid-chord behind the pitch axis
        rho = P["rho"][:, None, None]
        s4, c4, n4 = s_[:, :, None], c_[:, :, None], n_[:, :, None]
        a4, b4 = a_[:, :, None], b_[:, :, None]
        wind4 = windB[:, None, None]
        # pitch-axis point of each strip and its velocity relative to the air
        da = r * s4
        _, Va, _, _, _ = wing_point(da, 1)
        Va = Va - wind4
        vt = Va - _dot(Va, s4)[..., None] * s4      # drop the spanwise component
        Ut = np.sqrt(_dot(vt, vt))
        live = (Ut > 1e-12) & aero[:, :, None]
        Uts = np.where(live, Ut, 1.0)
        vn, vc = _dot(vt, n4), _dot(vt, c4)
        alpha = np.arctan2(np.abs(vn), np.abs(vc))
        CL, CD = lift_coefficient(alpha), drag_coefficient(alpha)
        # eq. 2.9: U = speed of the mid-chord point along the translational velocity
        # pitch rate of the plate relative to the air: phidot plus the body's rotation about the
        # pitch axis (zero on the bench, where the thesis writes phidot)
        phd_air = (phd + _dot(om[:, None], b_))[:, :, None]
        U = Ut + phd_air * zm * vn / Uts
        wake = np.ones((n, 2))
        if eon[:, E_WAKE].any():
            f = np.where(presc[:, None], P["pk_freq"][:, None], np.maximum(freq, 1e-3))
            tau = np.maximum(ep1[:, E_WAKE][:, None] / f, 1e-6)
            boost = ep0[:, E_WAKE][:, None] * np.exp(-np.maximum(t[:, None] - trev, 0.0) / tau)
            wake = np.where(eon[:, E_WAKE][:, None], 1.0 + boost, 1.0)
        Crot = math.pi * (0.75 - x0)                 # Sane & Dickinson 2002
        F_tr = 0.5 * rho * U * U * ch * dr * np.sqrt(CL * CL + CD * CD) * wake[:, :, None]   # eq. 2.8
        F_rot = Crot * rho * Ut * phd_air * ch * ch * dr                                       # eq. 2.10
        Fn = np.where(vn >= 0, -F_tr, F_tr) - F_rot  # the air pushes against the normal velocity
        Fn = np.where(live, Fn, 0.0)
        F = Fn[..., None] * n4                       # (N,2,S,3)
        if eon[:, E_TWIST].any():
            # twist_lift_factor (sec. 4.7.1): the translational force's drag part (along vt) and lift
            # part (across vt) scaled by L_correct and D_correct; the rotational force unscaled
            Ft = np.where(live, np.where(vn >= 0, -F_tr, F_tr), 0.0)[..., None] * n4
            ed = vt / Uts[..., None]
            Fd = _dot(Ft, ed)[..., None] * ed
            lf = ep0[:, E_TWIST][:, None, None, None]
            df = ep1[:, E_TWIST][:, None, None, None]
            Fr = -np.where(live, F_rot, 0.0)[..., None] * n4
            F = np.where(eon[:, E_TWIST][:, None, None, None], lf * (Ft - Fd) + df * Fd + Fr, F)
        dcp = da + zc[..., None] * c4
        pcp = hinge[:, :, None] + dcp
        Vcp = Va + _cross(omw[:, :, None], zc[..., None] * c4)
        p_aero = -np.sum(_dot(F, Vcp), axis=(1, 2))
        # generalized forces of the strip forces: J_cp^T F
        q8 = np.zeros((n, 2, 8))
        Fsum = F.sum(axis=2)
        q8[..., :3] = Fsum
        q8[..., 3:6] = _cross(pcp, F).sum(axis=2)
        q8[..., 6] = _dot(_cross(a4, dcp), F).sum(axis=2)
        q8[..., 7] = _dot(_cross(b4, dcp), F).sum(axis=2)
        _scatter_vec(Q, q8)
        out_wing += Fsum

        # added mass (eq. 2.11): -m_a dVn/dt n at the mid-chord point of each strip
        dm = da + zm[..., None] * c4
        pm, Vm, jtm, jpm, A0m = wing_point(dm, 1)
        bvec = np.zeros((n, 2, ch.shape[-1], 8))     # partials of Vn = n . V(mid-chord)
        bvec[..., :3] = n4
        bvec[..., 3:6] = _cross(pm, n4)
        bvec[..., 6] = _dot(jtm, n4)
        bvec[..., 7] = _dot(jpm, n4)
        e_n = _dot(A0m, n4) + _dot(_cross(omw[:, :, None], n4), Vm - wind4)   # n.A0 + ndot.(V - w)
        ma = np.where(aero[:, :, None], rho * math.pi / 4.0 * ch * ch * dr, 0.0)
        mb = ma[..., None] * bvec
        _scatter_mat(M, _T(mb) @ bvec)
        _scatter_vec(h, _matvec(_T(mb), e_n))
    else:
        ma = None

    # ---------------------------------------------------------------- stroke-plane compliance (heave)
    heave_on = eon[:, E_HEAVE] & (P["wing_mass"] > 0)
    heave_acc = np.zeros((n, 2))
    if heave_on.any():
        wn = 2.0 * math.pi * ep0[:, E_HEAVE][:, None]
        z, zd = x[:, HEAVE:HEAVE + 2], x[:, HEAVE_DOT:HEAVE_DOT + 2]
        mwh = np.where(heave_on, P["wing_mass"], 1.0)[:, None]
        acc = out_wing[..., 2] / mwh - wn * wn * z - 2.0 * ep1[:, E_HEAVE][:, None] * wn * zd
        heave_acc = np.where(heave_on[:, None], acc, 0.0)
        # the mount passes the lift less the inertial force of the heaving wing to the body
        Fh = np.zeros((n, 2, 3))
        Fh[..., 2] = -P["wing_mass"][:, None] * heave_acc
        Q[:, :3] += Fh.sum(1)
        Q[:, 3:6] += _cross(hinge, Fh).sum(1)

    # ---------------------------------------------------------------- dampers: quadratic plate drag
    pdmp, ndmp = P["damper_center"], P["damper_normal"]
    vr = v[:, None] + _cross(om[:, None], pdmp) - windB[:, None]
    vnd = _dot(ndmp, vr)
    Fd = (-0.5 * P["rho"][:, None] * P["damper_cd"][:, None] * P["damper_area"] * np.abs(vnd) * vnd)[..., None] * ndmp
    Q[:, :3] += Fd.sum(1)
    Q[:, 3:6] += _cross(pdmp, Fd).sum(1)

    # ---------------------------------------------------------------- ground contact (free flight)
    contact = np.zeros(n, dtype=np.int64)
    contact_speed = np.zeros(n)
    if free.any():
        pcn = P["contact_points"]
        pw = x[:, None, POS:POS + 3] + _matvec(Rq[:, None], pcn)
        pen = P["contact_mask"] & (pw[..., 2] < 0) & free[:, None]
        if pen.any():
            vw = _matvec(Rq[:, None], v[:, None] + _cross(om[:, None], pcn))
            contact = pen.any(1).astype(np.int64)
            contact_speed = np.max(np.where(pen, -vw[..., 2], 0.0), axis=1)
            contact_speed = np.maximum(contact_speed, 0.0)
            Fnrm = np.maximum(0.0, -P["ground_k"][:, None] * pw[..., 2] - P["ground_c"][:, None] * vw[..., 2])
            vts = np.sqrt(vw[..., 0] ** 2 + vw[..., 1] ** 2 + 1e-4)
            mu = P["ground_mu"][:, None]
            Fw = np.stack((-mu * Fnrm * vw[..., 0] / vts, -mu * Fnrm * vw[..., 1] / vts, Fnrm), -1)
            Fw = np.where(pen[..., None], Fw, 0.0)
            FB = _matvec(RqT[:, None], Fw)
            Q[:, :3] += FB.sum(1)
            Q[:, 3:6] += _cross(pcn, FB).sum(1)

    # ---------------------------------------------------------------- motors (eq. 2.4), springs, flexures
    Tw, Tc, weff = x[:, TW:TW + 2], x[:, TC:TC + 2], x[:, OMEGA_EFF:OMEGA_EFF + 2]
    Vs = P["V_supply"][:, None]
    u_in = 0.5 * vpp * np.sin(x[:, DRIVE_PHASE:DRIVE_PHASE + 2] + phase) + vb
    V = np.where(raw[:, None] != SINE, np.clip(v_raw, -Vs, Vs), np.clip((u_in - 2.5) / 2.5, -1.0, 1.0) * Vs)
    Rwind = P["R0"][:, None] * np.where(eon[:, E_WINDING_TEMP][:, None],
                                        1.0 + ep0[:, E_WINDING_TEMP][:, None] * (Tw - P["T0"][:, None]), 1.0)
    Ng, ka = P["gear_ratio"][:, None], P["k_a"]
    emf = ka * Ng * thd
    conn = (P["motor_connected"] != 0)[:, None]
    I = np.where(conn, (V - emf) / Rwind, 0.0)
    V = np.where(conn, V, emf)
    tau_m = eta[:, None] * Ng * ka * I - P["b_m"] * thd
    # torsional spring, optionally asymmetric and stiffening past its deflection limit
    Ks = P["K_s"][:, None]
    K = Ks * np.where(eon[:, E_SPRING_ASYM][:, None],
                      np.where(th >= 0, 1.0 + 0.5 * ep0[:, E_SPRING_ASYM][:, None], 1.0 - 0.5 * ep0[:, E_SPRING_ASYM][:, None]), 1.0)
    over = np.abs(th) - ep0[:, E_SPRING_LIMIT][:, None]
    tau_s = -K * th - np.where(eon[:, E_SPRING_LIMIT][:, None] & (over > 0),
                               ep1[:, E_SPRING_LIMIT][:, None] * Ks * over * np.where(th > 0, 1.0, -1.0), 0.0)
    # flexure and pitch stoppers (penalty contact with a damping from the restitution)
    ex = np.abs(ph) - P["phi_stop"][:, None]
    e_r = np.clip(np.where(eon[:, E_REBOUND], ep0[:, E_REBOUND], P["e_stop"]), 1e-6, 1.0)
    ln_e = np.log(e_r)
    zeta = -ln_e / np.sqrt(math.pi ** 2 + ln_e ** 2)
    c_stop = 2.0 * zeta * np.sqrt(P["k_stop"] * np.maximum(P["pitch_inertia"], 1e-30))
    sgn = np.where(ph > 0, 1.0, -1.0)
    push = P["k_stop"][:, None] * ex + c_stop[:, None] * sgn * phd
    # in contact where penetrating and pushing (the rule), or as the integrator holds it
    in_stop = (ex > 0) & (P["stoppers_on"][:, None] != 0) & plate & (push > 0)
    if stoppers is not None:
        hold, held = stoppers
        in_stop = np.where(hold[:, None], held, in_stop)
    tau_stop = np.where(in_stop, -sgn * push, 0.0)
    tau_flex = np.where(plate, -P["K_w"][:, None] * ph - P["b_w"][:, None] * phd + tau_stop, 0.0)
    Q[:, 6] += tau_m[:, 0] + tau_s[:, 0]
    Q[:, 8] += tau_m[:, 1] + tau_s[:, 1]
    Q[:, 7] += tau_flex[:, 0]
    Q[:, 9] += tau_flex[:, 1]

    # ---------------------------------------------------------------- thermal nodes (sec. 3.6)
    joule = I * I * Rwind
    R12 = P["R12_0"][:, None] - np.where(eon[:, E_SPEED_CONV][:, None], ep0[:, E_SPEED_CONV][:, None] * weff, 0.0)
    R12 = np.maximum(R12, P["R12_min"][:, None])
    bush = np.where(eon[:, E_BUSHING_HEAT][:, None], ep0[:, E_BUSHING_HEAT][:, None] * weff, 0.0)
    hs = P["heatsink"] != 0
    Rcase = np.where(hs, P["R4"] * P["R_fin"] / (P["R4"] + P["R_fin"]), P["R4"])[:, None]
    C23 = np.where(hs, P["C23_heatsink"], P["C23"])[:, None]
    q12 = (Tw - Tc) / R12

    dx = np.zeros_like(x)
    dx[:, TW:TW + 2] = (joule - q12) / P["C1"][:, None]
    dx[:, TC:TC + 2] = (q12 + bush - (Tc - P["T_amb"][:, None]) / Rcase) / C23
    dx[:, OMEGA_EFF:OMEGA_EFF + 2] = (np.abs(thd) * 30.0 / math.pi - weff) / P["omega_filter_tau"][:, None]
    dx[:, DRIVE_PHASE:DRIVE_PHASE + 2] = 2.0 * math.pi * freq
    dx[:, HEAVE:HEAVE + 2] = np.where(heave_on[:, None], x[:, HEAVE_DOT:HEAVE_DOT + 2], 0.0)
    dx[:, HEAVE_DOT:HEAVE_DOT + 2] = heave_acc

    # ---------------------------------------------------------------- accelerations
    rhs = Q + G - h
    ud = np.zeros((n, 10))
    lock = np.zeros((n, 10), dtype=bool)
    lock[:, 7] = proof[:, 0]
    lock[:, 9] = proof[:, 1]
    if free.any():
        Mf = M[free].copy()
        rf = rhs[free].copy()
        lk = lock[free]
        if lk.any():
            Mf[np.broadcast_to(lk[:, :, None], Mf.shape)] = 0.0
            Mf[np.broadcast_to(lk[:, None, :], Mf.shape)] = 0.0
            Mf[lk[:, :, None] & np.eye(10, dtype=bool)] = 1.0
            rf[lk] = 0.0
        ud[free] = np.linalg.solve(Mf, rf[..., None])[..., 0]
    if bench.any():
        Mw = M[bench][:, 6:, 6:].copy()
        rw = rhs[bench][:, 6:].copy()
        lk = lock[bench][:, 6:]
        if lk.any():
            Mw[np.broadcast_to(lk[:, :, None], Mw.shape)] = 0.0
            Mw[np.broadcast_to(lk[:, None, :], Mw.shape)] = 0.0
            Mw[lk[:, :, None] & np.eye(4, dtype=bool)] = 1.0
            rw[lk] = 0.0
        ud[bench, 6:] = np.linalg.solve(Mw, rw[..., None])[..., 0]
    if presc.any():
        ud[presc, 6:] = np.stack((thdd_p[:, 0], phdd_p[:, 0], thdd_p[:, 1], phdd_p[:, 1]), -1)[presc]

    # load cell: the clamp's reaction on the body rows, reversed, without gravity (tared)
    clamped = ~free
    W6 = Q[:, :6] - h[:, :6] - _matvec(M[:, :6, 6:], ud[:, 6:])
    W6 = np.where(clamped[:, None], W6, 0.0)

    # aerodynamic force per wing including the added-mass force
    if ma is not None:
        ud8 = ud[:, _W8]                                   # (N,2,8)
        an = _matvec(bvec, ud8) + e_n                       # normal acceleration dVn/dt per strip
        out_wing -= (ma * an).sum(-1)[..., None] * n_

    # ---------------------------------------------------------------- kinematic rates
    fr = free[:, None]
    q = x[:, QUAT:QUAT + 4]
    qw, qx, qy, qz = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    wx, wy, wz = om[:, 0], om[:, 1], om[:, 2]
    # qdot = 1/2 q (x) (0, omega_B)
    qd = 0.5 * np.stack((-qx * wx - qy * wy - qz * wz, qw * wx + qy * wz - qz * wy,
                         qw * wy + qz * wx - qx * wz, qw * wz + qx * wy - qy * wx), -1)
    dx[:, POS:POS + 3] = np.where(fr, _matvec(Rq, v), 0.0)
    dx[:, QUAT:QUAT + 4] = np.where(fr, qd, 0.0)
    dx[:, VEL:VEL + 3] = np.where(fr, ud[:, :3], 0.0)
    dx[:, OMEGA:OMEGA + 3] = np.where(fr, ud[:, 3:6], 0.0)
    npr = ~presc[:, None]
    dx[:, THETA:THETA + 2] = np.where(npr, thd, 0.0)
    dx[:, PHI:PHI + 2] = np.where(npr, phd, 0.0)
    dx[:, THETA_DOT:THETA_DOT + 2] = np.where(npr, ud[:, [6, 8]], 0.0)
    dx[:, PHI_DOT:PHI_DOT + 2] = np.where(npr, ud[:, [7, 9]], 0.0)

    if extras is not None:  # internals for diagnostics (momentum, energy checks)
        extras.update(M=M, h=h, G=G, Q=Q, u=u, ud=ud)
    outputs = {
        "voltage": V, "current": I, "p_elec": np.where(conn, V * I, 0.0), "motor_torque": tau_m,
        "p_aero": p_aero, "lc_force": W6[:, :3], "lc_torque": W6[:, 3:], "wing_force": out_wing,
        "contact": contact, "contact_speed": contact_speed,
        "stopper": in_stop.any(1).astype(np.int64),
    }
    return dx, outputs
