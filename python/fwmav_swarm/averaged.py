"""`simulation.fidelity: averaged`: a stroke-averaged vehicle model for fast training (docs/model.md,
"Averaged fidelity").

Instead of the wings, flexures and motors every 0.2 ms substep, each vehicle is a rigid body driven
per control period by
- its own calibrated stroke-averaged wrench map (control.calibration, thesis sec. 6.2: F_z, tau_x,
  tau_y of each wing as quadratic surfaces in (V_pp, V_b), fitted on the full engine's load cell with
  the vehicle's own motor variation); below the calibrated V_pp range the wrench falls off as
  (V_pp / V_pp,min)^k to zero with the motors off, k per vehicle from the full engine's lift at
  V_trim - 0.6 V; F_z scaled by each vehicle's free-flight / bench lift ratio at the trim drive
  (~1.03: a free body moving with the wings lets them beat wider than the clamped load cell; measured
  from the vertical acceleration of the rate probes' reference flight);
- the body damping the full engine shows, measured from it per vehicle (`fit_averaged_model`): the
  stroke-averaged force and torque per unit air velocity in the body frame (bench, uniform wind of
  +-0.5 m/s along each body axis, as benchmarks/real_vehicle/damping.py) and the decay of a body-rate
  perturbation in free flight (pairs of identical vehicles, one spun up by 2 rad/s about one axis);
- gravity, the rigid-body equations with the body plus the stroke-averaged wing inertia, and a
  ground that stops the vehicle upright at its resting height (crash above the crash speed, as the
  engine's event);
- the motors' stroke-rms current, electrical power and effective speed as quadratic surfaces in
  (V_pp, V_b) per wing, fitted on the full engine's load cell on a wider grid (speed and power then
  scaled by each motor's free-flight / bench ratio at the trim drive, measured in the rate probes'
  reference flight), driving the same two-node thermal model as the engine (eq. 3.3-3.5,
  cpp/include/fwmav/thermal_lanes.hpp).

`AveragedSwarm` has the Swarm interface the PeriodStepper, sensors, task model and environments use
(state arrays, set_drive, set_wind, step_sampled with snapshots, reset, means), so the same scenario
runs at either fidelity. The error against the full engine is measured by
benchmarks/averaged_error.py and documented in docs/model.md.
"""
from __future__ import annotations

import dataclasses
import time as _time
from dataclasses import dataclass, field
from types import SimpleNamespace

import numpy as np

from . import _engine
from .motor_driver import DRIVER_NEUTRAL_V
from .swarm import EVENT_BITS, DriveMode, Snapshots, Swarm, _array, rotation_matrices

FIDELITIES = ("full", "averaged")
H_MAX = 15.0e-3          # [s] longest integration step of the averaged body (semi-implicit Euler; 3 per 23 Hz period)
WIND_PROBE = 0.5         # [m/s] air speed of the damping probe (as benchmarks/real_vehicle/damping.py)
RATE_PROBE = 2.0         # [rad/s] body-rate perturbation of the rate-damping probe
MAP_STROKES = 20         # strokes averaged per point of the current / power / speed maps
MAP_VPP_OFFSETS = (-0.6, -0.3, 0.0, 0.3, 0.6)   # [V] around the vehicle's mean trim (and V_pp = 0)
MAP_VB = (2.3, 2.5, 2.7)  # [V]


def _qmul(a, b):
    w1, x1, y1, z1 = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    w2, x2, y2, z2 = b[:, 0], b[:, 1], b[:, 2], b[:, 3]
    return np.stack([w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                     w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2], -1)


def _effect(p, name: str) -> tuple[bool, float]:
    i = int(getattr(_engine.Effect, name))
    return bool(p.effects_on[i]), float(p.effects_p0[i])


def effective_inertia(p, flap_amplitude_rad: float = 0.8) -> np.ndarray:
    """(3,) principal inertia [kg m^2] of body plus both wings (point masses at their centres of mass,
    averaged over a flap stroke of +-flap_amplitude_rad, plus the wings' own inertia)."""
    I = np.array(p.body_inertia[:3], float)
    com = np.array(p.wing_com, float)
    hinge = np.array(p.hinge, float)
    wi = np.array(p.wing_inertia[:3], float)
    th = np.linspace(-flap_amplitude_rad, flap_amplitude_rad, 41)
    acc = np.zeros(3)
    for side in (1.0, -1.0):
        # wing frame: x chordwise back, y along the span (mirrored for the right wing), z up
        for t in th:
            c, s = np.cos(t), np.sin(t)
            r = np.array([hinge[0] + c * com[1] + s * com[0], side * (hinge[1] + c * com[0] - s * com[1]), hinge[2] + com[2]])
            acc += p.wing_mass * np.array([r[1] ** 2 + r[2] ** 2, r[0] ** 2 + r[2] ** 2, r[0] ** 2 + r[1] ** 2]) / len(th)
    return I + acc + 2 * wi


@dataclass
class AveragedModel:
    """Per-vehicle quantities of the averaged model, fitted from the full engine (fit_averaged_model)."""
    mass: np.ndarray               # (N,) [kg] flight mass
    inertia: np.ndarray            # (N, 3) [kg m^2] principal, body + stroke-averaged wings
    low_exponent: np.ndarray       # (N,) wrench ~ (V_pp / V_pp,min)^k below the calibrated range
    flight_lift: np.ndarray        # (N,) free-flight / bench lift at the trim drive (F_z of the map scaled by it)
    force_damping: np.ndarray      # (N, 3, 3) [N/(m/s)] d F_body / d v_air,body (v_air = body velocity - wind)
    torque_velocity: np.ndarray    # (N, 3, 3) [N m/(m/s)] d tau_body / d v_air,body
    rate_damping: np.ndarray       # (N, 3) [N m/(rad/s)] d tau / d omega per body axis (negative)
    current_sq: np.ndarray         # (N, 2, 6) stroke mean of I^2 [A^2] per wing, quadratic basis in (V_pp, V_b)
    p_elec: np.ndarray             # (N, 2, 6) [W] stroke-mean electrical power per motor
    omega_eff: np.ndarray          # (N, 2, 6) [rpm] effective speed per motor
    map_vpp: np.ndarray            # (N, P) [V] the map grid (both wings at the same command)
    map_vb: np.ndarray             # (N, P) [V]
    map_fz_full: np.ndarray        # (N, P) [N] the full engine's mean F_z (both wings) at the grid points
    freq: float = 23.0             # [Hz] the maps' flapping frequency
    current_loop: bool = True
    meta: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return len(self.mass)

    def tile(self, reps: int) -> "AveragedModel":
        """The model of `reps` copies of these vehicles, one after the other."""
        d = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            d[f.name] = np.concatenate([v] * reps) if isinstance(v, np.ndarray) else v
        return AveragedModel(**d)


def _map(coef, vpp, vb):
    from .control.calibration import basis
    return np.einsum("nwk,nwk->nw", coef, basis(vpp, vb))


def fit_averaged_model(vehicle, calib, threads: int = 0, log=None) -> AveragedModel:
    """Measures the averaged model of the calibrated vehicles on the full engine (module docstring):
    one bench swarm (the current/power/speed map grid and the six damping probes per vehicle) and one
    free-flight swarm (the three body-rate probes and a reference per vehicle)."""
    from .control.calibration import fit_surface, vehicle_params
    say = log or (lambda m: None)
    t0 = _time.perf_counter()
    proc = calib.procedure
    N = calib.n
    g = vehicle.p["environment"]["gravity"]
    bench = vehicle_params(vehicle, N, calib.variation_seed, "bench")
    free = vehicle_params(vehicle, N, calib.variation_seed, "free")
    trim = calib.v_trim
    vt = trim.mean(1)
    offsets = [(dv, b) for dv in MAP_VPP_OFFSETS for b in MAP_VB]
    P = 1 + len(offsets)                       # motors off, then the grid around the trim
    slots, vpp, vb, wind = [], [], [], []
    for i in range(N):
        for j, (v, b) in enumerate([(0.0, DRIVER_NEUTRAL_V)] + [(max(vt[i] + dv, 0.0), b) for dv, b in offsets]):
            slots.append(bench[i]); vpp.append([v, v]); vb.append([b, b]); wind.append(np.zeros(3))
        for axis in range(3):
            for sign in (-1.0, 1.0):
                w = np.zeros(3)
                w[axis] = -sign * WIND_PROBE          # wind -v == the body moving +v through still air
                slots.append(bench[i]); vpp.append(trim[i]); vb.append([DRIVER_NEUTRAL_V] * 2); wind.append(w)
    vpp = np.array(vpp)
    s = Swarm([vehicle] * len(slots), mode="bench", dt=proc.dt, threads=threads, params=slots)
    s.set_drive(vpp=vpp, vb=np.array(vb), freq=proc.freq, current_loop=proc.current_loop)
    s.set_wind(np.array(wind))
    say(f"averaged model: bench, {len(slots)} slots ...")
    s.step(proc.strokes_to_steps(proc.startup_strokes))
    s.reset_accumulators()
    k_av = proc.strokes_to_steps(MAP_STROKES)
    om = np.zeros((len(slots), 2))
    n_om = 8
    for j in range(n_om):                      # the effective speed sampled over the window
        s.step(k_av // n_om if j < n_om - 1 else k_av - (n_om - 1) * (k_av // n_om))
        om += s.omega_eff / n_om
    m = s.means()
    stride = P + 6
    idx_map = np.array([i * stride + j for i in range(N) for j in range(P)])
    mv = vpp[idx_map].reshape(N, P, 2)[..., 0]
    mb = np.array(vb)[idx_map].reshape(N, P, 2)[..., 0]
    isq = (m["current_rms"] ** 2)[idx_map].reshape(N, P, 2)
    pel = m["p_elec"][idx_map].reshape(N, P, 2)
    omr = om[idx_map].reshape(N, P, 2)
    fz_full = m["lc_force"][idx_map, 2].reshape(N, P)
    # below the calibrated V_pp range: F ~ (V_pp / V_pp,min)^k, k per vehicle from the full engine's lift
    # at the lowest grid amplitude (trim - 0.6 V, at V_b = 2.5) against the map at the range's bottom
    lo = calib.vpp_range[:, :, 0].mean(1)
    j1 = 1 + MAP_VB.index(DRIVER_NEUTRAL_V)
    v1 = mv[:, j1]
    f_lo = calib.wrench(calib.vpp_range[:, :, 0], np.full((N, 2), DRIVER_NEUTRAL_V))[:, 0]
    ok = (v1 > 0) & (v1 < lo) & (fz_full[:, j1] > 0)
    low_exp = np.where(ok, np.log(np.maximum(fz_full[:, j1], 1e-12) / f_lo) / np.log(np.where(ok, v1 / lo, 0.5)), 2.0)
    cs, cp, co = (np.zeros((N, 2, 6)) for _ in range(3))
    for i in range(N):
        for w in range(2):
            cs[i, w] = fit_surface(mv[i], mb[i], isq[i, :, w])[0]
            cp[i, w] = fit_surface(mv[i], mb[i], pel[i, :, w])[0]
            co[i, w] = fit_surface(mv[i], mb[i], omr[i, :, w])[0]
    Dv = np.zeros((N, 3, 3))
    Cv = np.zeros((N, 3, 3))
    for i in range(N):
        for axis in range(3):
            a, b = i * stride + P + 2 * axis, i * stride + P + 2 * axis + 1
            Dv[i, :, axis] = (m["lc_force"][b] - m["lc_force"][a]) / (2 * WIND_PROBE)
            Cv[i, :, axis] = (m["lc_torque"][b] - m["lc_torque"][a]) / (2 * WIND_PROBE)
    # ---- free flight: body-rate decay of perturbed pairs
    inertia = np.array([effective_inertia(free[i]) for i in range(N)])
    fs = [free[i] for i in range(N) for _ in range(4)]
    f = Swarm([vehicle] * len(fs), mode="free", dt=proc.dt, threads=threads, params=fs)
    f.reset(positions=np.tile([0.0, 0.0, 5.0], (len(fs), 1)))
    f.set_drive(vpp=np.repeat(trim, 4, 0), vb=DRIVER_NEUTRAL_V, freq=proc.freq, current_loop=proc.current_loop)
    say("averaged model: free-flight rate probes ...")
    f.step(proc.strokes_to_steps(proc.startup_strokes))
    om = f.omega
    for axis in range(3):
        om[axis + 1::4, axis] += RATE_PROBE
    k2 = proc.strokes_to_steps(2)
    f.reset_accumulators()
    base = np.arange(N) * 4
    vz0 = f.vel_world[base, 2].copy()
    z0 = f.pos[base, 2].copy()
    f.step(k2)
    T = k2 * proc.dt
    # free-flight lift at the trim drive (the reference vehicles, whole strokes): m (dv_z/dt + g) less
    # the vertical damping force at the mean sink rate, against the bench map's lift
    vz1 = f.vel_world[base, 2]
    v_mean = (f.pos[base, 2] - z0) / T
    m_f = vehicle.flight_mass()
    lift_flight = m_f * ((vz1 - vz0) / T + g) - Dv[:, 2, 2] * v_mean
    lift_ratio = lift_flight / calib.trim_wrench()[:, 0]
    # free flight vs the clamped bench at the trim drive: the wings beat faster relative to a body that
    # moves with them (effective speed ~6 % higher, electrical power ~4 %): the speed and power maps are
    # scaled by each vehicle's ratio (the current, set by the current loop, is the same)
    vb_n = np.full((N, 2), DRIVER_NEUTRAL_V)
    om_ratio = f.omega_eff[base] / np.maximum(_map(co, trim, vb_n), 1e-9)
    pe_ratio = f.means()["p_elec"][base] / np.maximum(_map(cp, trim, vb_n), 1e-12)
    co = co * om_ratio[:, :, None]
    cp = cp * pe_ratio[:, :, None]
    Dw = np.zeros((N, 3))
    w = f.omega.reshape(N, 4, 3)
    for axis in range(3):
        d = (w[:, axis + 1, axis] - w[:, 0, axis]) / RATE_PROBE
        rate = -np.log(np.clip(d, 1e-6, None)) / T          # [1/s] decay rate of the perturbation
        Dw[:, axis] = -rate * inertia[:, axis]
    say(f"averaged model fitted in {_time.perf_counter() - t0:.1f} s")
    mass = np.full(N, vehicle.flight_mass())
    return AveragedModel(mass=mass, inertia=inertia, low_exponent=low_exp, flight_lift=lift_ratio, force_damping=Dv, torque_velocity=Cv, rate_damping=Dw,
                         current_sq=cs, p_elec=cp, omega_eff=co, map_vpp=mv, map_vb=mb, map_fz_full=fz_full,
                         freq=float(proc.freq), current_loop=bool(proc.current_loop),
                         meta={"gravity": float(g), "probe_wind_mps": WIND_PROBE, "probe_rate_radps": RATE_PROBE,
                               "flight_speed_ratio": om_ratio.tolist(), "flight_power_ratio": pe_ratio.tolist(),
                               "flight_lift_ratio": lift_ratio.tolist()})


_MODELS: dict = {}


def cached_model(vehicle, calib, threads: int = 0) -> AveragedModel:
    """fit_averaged_model, once per process for the same vehicle file, calibration and count."""
    from .vehicle import vehicle_hash
    key = (vehicle_hash(vehicle), calib.variation_seed, calib.n, calib.procedure.dt, float(calib.v_trim.sum()))
    if key not in _MODELS:
        _MODELS[key] = fit_averaged_model(vehicle, calib, threads)
    return _MODELS[key]


def map_wrench(calib, vpp, vb, low_exponent=2.0) -> np.ndarray:
    """(N, 3) stroke-averaged (F_z, tau_x, tau_y) of the calibration map at commands vpp, vb (N, 2):
    the fitted surfaces inside and above the calibrated V_pp range, falling off as
    (V_pp / V_pp,min)^low_exponent ((N,) or a number) below it (zero with the motors off)."""
    lo = calib.vpp_range[:, :, 0]
    v = np.maximum(vpp, lo)
    ww = calib.wing_wrench(v, vb)                                  # (N, 2, 3)
    k = np.broadcast_to(np.asarray(low_exponent, float), (len(lo),))[:, None]
    scale = np.where(vpp < lo, (np.maximum(vpp, 0.0) / lo) ** k, 1.0)
    return (ww * scale[..., None]).sum(1)


class AveragedSwarm:
    """N vehicles at averaged fidelity with the Swarm interface (module docstring). `calib` and
    `model` hold the N vehicles' calibration and AveragedModel (row i = vehicle i)."""

    MAX_LANES = 1
    lanes = 1

    def __init__(self, vehicles, params: list, calib, model: AveragedModel, dt: float, threads: int = 0,
                 reference: bool = False):
        N = len(params)
        self.reference = bool(reference)   # True: the NumPy twin of the C++ kernel (tests/test_averaged_kernel.py)
        if calib.n != N or model.n != N:
            raise ValueError(f"AveragedSwarm: {N} vehicles but the calibration holds {calib.n} and the model {model.n}")
        self.n = N
        self.vehicles = vehicles if isinstance(vehicles, list) else [vehicles] * N
        self.mode = "free"
        self.threads = int(threads)
        self._dt = float(dt)
        self._params = list(params)
        self.calib, self.model = calib, model
        p = params
        col = lambda name: np.array([float(getattr(q, name)) for q in p])  # noqa: E731
        self._R0, self._T0, self._Tamb = col("R0"), col("T0"), col("T_amb")
        self._R12_0, self._R12_min, self._C1 = col("R12_0"), col("R12_min"), col("C1")
        hs = col("heatsink") != 0
        R4, Rfin = col("R4"), col("R_fin")
        self._Rcase = np.where(hs, R4 * Rfin / (R4 + Rfin), R4)
        self._C23 = np.where(hs, col("C23_heatsink"), col("C23"))
        eff = [[_effect(q, n) for q in p] for n in ("winding_temp_coeff", "speed_dependent_convection", "bushing_friction_heat")]
        self._alpha, self._conv, self._bush = (np.array([c[1] if c[0] else 0.0 for c in e]) for e in eff)
        self._case_limit, self._wind_limit = col("case_limit_c"), col("winding_limit_c")
        self._crash = col("crash_speed")
        self._g = col("g") * (col("gravity_on") != 0)
        self._contacts = np.array([np.array(q.contact_points, float).reshape(-1, 3)[:int(q.n_contacts)] for q in p])
        self._rest = -self._contacts[:, :, 2].min(1)
        # state
        z2 = lambda: np.zeros((N, 2))  # noqa: E731
        self.time = np.zeros(N)
        self.pos, self.vel, self.omega = np.zeros((N, 3)), np.zeros((N, 3)), np.zeros((N, 3))
        self.quat = np.tile([1.0, 0.0, 0.0, 0.0], (N, 1))
        self.theta, self.phi, self.theta_dot, self.phi_dot = z2(), z2(), z2(), z2()
        self.T_winding, self.T_case = np.tile(self._Tamb[:, None], 2), np.tile(self._Tamb[:, None], 2)
        self.omega_eff, self.current, self.voltage, self.p_elec, self.motor_torque = z2(), z2(), z2(), z2(), z2()
        self.heave, self.cl_integral, self.cl_voltage, self.cl_i_ref, self.cl_i_meas = z2(), z2(), z2(), z2(), z2()
        self.p_aero = np.zeros(N)
        self.wing_force = np.zeros((N, 2, 3))
        self.lc_force, self.lc_torque = np.zeros((N, 3)), np.zeros((N, 3))
        self.events = np.zeros(N, np.int64)
        self.active = np.ones(N, np.int64)
        self._raw = np.full(N, int(DriveMode.sine), dtype=np.int32)
        self._vpp, self._vb, self._freq = z2(), np.full((N, 2), 2.5), np.full((N, 2), 23.0)
        self._phase, self._vraw, self._wind = z2(), z2(), np.zeros((N, 3))
        self._current_loop = np.zeros(N, dtype=bool)
        self._e = SimpleNamespace(acc_time=np.zeros(N), acc_p_elec=z2(), acc_current_sq=z2())
        c = np.ascontiguousarray
        self._kparams = {   # the C++ kernel's parameters (_engine.AVERAGED_FIELDS, kind "param")
            "mass": c(model.mass, float), "inertia": c(model.inertia, float),
            "force_damping": c(model.force_damping.reshape(N, 9), float),
            "torque_velocity": c(model.torque_velocity.reshape(N, 9), float),
            "rate_damping": c(model.rate_damping, float), "gravity": c(self._g, float),
            "rest_height": c(self._rest, float), "crash_speed": c(self._crash, float),
            "wrench_coef": c(calib.coef.reshape(N, 36), float), "vpp_lo": c(calib.vpp_range[:, :, 0], float),
            "low_exponent": c(model.low_exponent, float), "flight_lift": c(model.flight_lift, float),
            "current_sq_coef": c(model.current_sq.reshape(N, 12), float),
            "p_elec_coef": c(model.p_elec.reshape(N, 12), float),
            "omega_eff_coef": c(model.omega_eff.reshape(N, 12), float),
            "R0": self._R0, "T0": self._T0, "T_amb": self._Tamb, "alpha": c(self._alpha, float),
            "R12_0": self._R12_0, "convection": c(self._conv, float), "R12_min": self._R12_min, "C1": self._C1,
            "bushing_heat": c(self._bush, float), "R_case": c(self._Rcase, float), "C23": c(self._C23, float),
            "case_limit": self._case_limit, "winding_limit": self._wind_limit, "contacts": c(self._contacts, float)}
        self.reset()

    # ------------------------------------------------------------------ Swarm interface
    @property
    def dt(self) -> float:
        return self._dt

    def params(self, i: int):
        return self._params[int(i)]

    def _push_drive(self) -> None:
        """Nothing to push: the commands are read at the next step."""

    set_drive = Swarm.set_drive     # the same validation and DriveMode bookkeeping; _push_drive is a no-op here

    def set_voltage(self, volts) -> None:
        raise ValueError("simulation.fidelity averaged: raw motor voltages (Swarm.set_voltage) are not modelled; "
                         "drive the vehicles with set_drive (V_pp, V_b)")

    def set_wind(self, wind) -> None:
        self._wind = _array("wind [m/s]", wind, (self.n, 3), -50.0, 50.0)

    def reset(self, positions=None, indices=None) -> None:
        idx = np.arange(self.n) if indices is None else np.asarray(indices, dtype=int).ravel()
        if idx.size and (idx.min() < 0 or idx.max() >= self.n):
            raise ValueError(f"indices: expected values in [0, {self.n}), got {idx}")
        pos = _array("positions [m]", np.zeros(3) if positions is None else positions, (idx.size, 3), -1e5, 1e5)
        self.pos[idx] = pos
        self.quat[idx] = [1.0, 0.0, 0.0, 0.0]
        for a in (self.vel, self.omega, self.theta, self.phi, self.theta_dot, self.phi_dot, self.omega_eff,
                  self.current, self.voltage, self.p_elec, self.motor_torque, self.p_aero, self.wing_force,
                  self.lc_force, self.lc_torque, self.heave, self.cl_integral, self.cl_voltage, self.cl_i_ref,
                  self.cl_i_meas):
            a[idx] = 0.0
        self.T_winding[idx] = self._Tamb[idx, None]
        self.T_case[idx] = self._Tamb[idx, None]
        self.time[idx] = 0.0
        self.events[idx] = 0
        self.active[idx] = 1

    def reset_accumulators(self) -> None:
        e = self._e
        e.acc_time[:] = 0.0
        e.acc_p_elec[:] = 0.0
        e.acc_current_sq[:] = 0.0

    def means(self) -> dict[str, np.ndarray]:
        e = self._e
        T = np.maximum(e.acc_time, 1e-300)
        z3 = np.zeros((self.n, 3))
        return {"time": e.acc_time.copy(), "p_elec": e.acc_p_elec / T[:, None],
                "current_rms": np.sqrt(e.acc_current_sq / T[:, None]), "lc_force": z3, "lc_torque": z3.copy()}

    def get_state(self) -> dict:
        """A copy of the whole state (run checkpoints, pollination/checkpoint.py): every array this
        object holds (the state, the drive, the accumulators and the arrays derived from the parameters,
        which never change after construction) and dt. set_state on an AveragedSwarm of the same
        vehicles restores it exactly."""
        arrays = {k: np.array(v, copy=True) for k, v in vars(self).items() if isinstance(v, np.ndarray)}
        acc = {k: np.array(v, copy=True) for k, v in vars(self._e).items()}
        return {"n": self.n, "fidelity": "averaged", "dt": self._dt, "arrays": arrays, "accumulators": acc}

    def set_state(self, state: dict) -> None:
        """Restores a get_state() copy (ValueError naming what does not fit)."""
        if not isinstance(state, dict) or state.get("n") != self.n or state.get("fidelity") != "averaged":
            raise ValueError(f"state: expected the averaged-fidelity state of {self.n} vehicle(s)")
        arrays, acc = state.get("arrays", {}), state.get("accumulators", {})
        mine = {k: v for k, v in vars(self).items() if isinstance(v, np.ndarray)}
        missing = sorted(set(mine) - set(arrays)) + sorted(set(vars(self._e)) - set(acc))
        if missing:
            raise ValueError(f"state: incomplete (missing {', '.join(missing)})")
        for k, v in mine.items():
            if np.shape(arrays[k]) != v.shape:
                raise ValueError(f"state: array {k} has shape {np.shape(arrays[k])}, this swarm's is {v.shape}")
        self._dt = float(state["dt"])
        for k in mine:
            setattr(self, k, np.array(arrays[k], copy=True))
        for k in vars(self._e):
            setattr(self._e, k, np.array(acc[k], copy=True))

    events_of = Swarm.events_of     # the same arrays (events, quat, vel) under the same names
    diverged = Swarm.diverged
    vel_world = Swarm.vel_world

    def energy(self, i: int = 0) -> float:
        raise ValueError("simulation.fidelity averaged: the mechanical energy of the wings is not modelled")

    def step(self, k: int = 1) -> None:
        self.step_sampled(k, [])

    # ------------------------------------------------------------------ the model
    def _check_current_loop(self) -> None:
        if np.any(self._current_loop != self.model.current_loop):
            raise ValueError("simulation.fidelity averaged: the maps were measured with current_loop="
                             f"{self.model.current_loop}; drive the vehicles the same way")

    def _period_inputs(self):
        """Wrench (N, 3) and motor quantities (N, 2) for the held commands."""
        vpp, vb = self._vpp, self._vb
        W = map_wrench(self.calib, vpp, vb, self.model.low_exponent)
        W[:, 0] *= self.model.flight_lift
        m = self.model
        isq = np.maximum(_map(m.current_sq, vpp, vb), 0.0)
        pel = np.maximum(_map(m.p_elec, vpp, vb), 0.0)
        om = np.maximum(_map(m.omega_eff, vpp, vb), 0.0)
        off = vpp <= 0.0
        isq = np.where(off & (vb == DRIVER_NEUTRAL_V), 0.0, isq)
        return W, isq, pel, om

    def _integrate(self, h: float, W, isq, om, live):
        m = self.model
        R = rotation_matrices(self.quat)
        v, w = self.vel, self.omega
        v_air = v - np.einsum("nji,nj->ni", R, self._wind)
        g_body = -self._g[:, None] * R[:, 2, :]                     # R^T (0, 0, -g)
        F = np.einsum("nij,nj->ni", m.force_damping, v_air)
        F[:, 2] += W[:, 0]
        acc = F / m.mass[:, None] + g_body - np.cross(w, v)
        I = m.inertia
        tau = np.einsum("nij,nj->ni", m.torque_velocity, v_air) + m.rate_damping * w - np.cross(w, I * w)
        tau[:, 0] += W[:, 1]
        tau[:, 1] += W[:, 2]
        wn = w + h * tau / I
        vn = v + h * acc
        half = 0.5 * h * wn
        ang = np.linalg.norm(half, axis=1)
        s = np.where(ang > 1e-12, np.sin(ang) / np.maximum(ang, 1e-12), 1.0)
        dq = np.concatenate([np.cos(ang)[:, None], half * s[:, None]], 1)
        q = _qmul(self.quat, dq)
        q /= np.linalg.norm(q, axis=1, keepdims=True)
        pn = self.pos + h * np.einsum("nij,nj->ni", R, vn)
        # thermal nodes (eq. 3.3-3.5 with the stroke-mean I^2 and effective speed)
        Tw, Tc = self.T_winding, self.T_case
        Rw = self._R0[:, None] * (1.0 + self._alpha[:, None] * (Tw - self._T0[:, None]))
        R12 = np.maximum(self._R12_0[:, None] - self._conv[:, None] * om, self._R12_min[:, None])
        q12 = (Tw - Tc) / R12
        dTw = (isq * Rw - q12) / self._C1[:, None]
        dTc = (q12 + self._bush[:, None] * om - (Tc - self._Tamb[:, None]) / self._Rcase[:, None]) / self._C23[:, None]
        L = live[:, None]
        self.omega = np.where(L, wn, w)
        self.vel = np.where(L, vn, v)
        self.quat = np.where(L, q, self.quat)
        self.pos = np.where(L, pn, self.pos)
        self.T_winding = np.where(L, Tw + h * dTw, Tw)
        self.T_case = np.where(L, Tc + h * dTc, Tc)
        self._ground(live)

    def _ground(self, live):
        """Contact: the lowest contact point below z = 0 puts the vehicle upright at rest at its
        resting height (yaw kept); a first contact faster than the crash speed is a crash."""
        R = rotation_matrices(self.quat)
        cz = np.einsum("nj,nkj->nk", R[:, 2, :], self._contacts)    # (N, C) world z offsets of the contacts
        low = self.pos[:, 2] + cz.min(1)
        touch = live & (low <= 0.0)
        ev = self.events
        gc, ld, cr = EVENT_BITS["ground_contact"], EVENT_BITS["landed"], EVENT_BITS["crashed"]
        if touch.any():
            vz = np.einsum("nj,nj->n", R[:, 2, :], self.vel)
            first = touch & ((ev & gc) == 0)
            ev[first & (-vz > self._crash)] |= cr
            i = np.flatnonzero(touch)
            qq = self.quat[i]
            yaw = np.arctan2(2 * (qq[:, 0] * qq[:, 3] + qq[:, 1] * qq[:, 2]), 1 - 2 * (qq[:, 2] ** 2 + qq[:, 3] ** 2))
            self.quat[i] = np.stack([np.cos(yaw / 2), 0 * yaw, 0 * yaw, np.sin(yaw / 2)], -1)
            self.pos[i, 2] = self._rest[i]
            self.vel[i] = 0.0
            self.omega[i] = 0.0
            ev[i] |= gc | ld
        ev[live & ~touch] &= ~(gc | ld)

    def step_sampled(self, k: int, at) -> Snapshots:
        """Advances k substeps (k dt) with the held commands and returns snapshots after each substep
        count in `at` (as Swarm.step_sampled; theta, phi are zero: no wings). The period runs in the C++
        kernel (cpp/include/fwmav/averaged.hpp, GIL released), or in its NumPy twin with reference=True."""
        if not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"k: expected a non-negative integer number of substeps, got {k!r}")
        a = np.asarray(at, dtype=np.int64).ravel()
        if a.size and (a.min() < 1 or a.max() > k or np.any(np.diff(a) < 0)):
            raise ValueError(f"at: expected ascending substep counts in 1..{k}, got {a.tolist()}")
        self._check_current_loop()
        # n equal integration steps over the k substeps; the snapshots interpolated linearly between
        # the step ends (quaternions normalised)
        n_sub = max(1, int(np.ceil(k * self._dt / H_MAX - 1e-9))) if k else 0
        if self.reference:
            return self._step_numpy(int(k), a, n_sub)
        e, c = self._e, np.ascontiguousarray
        arrays = dict(self._kparams, vpp=c(self._vpp, float), vb=c(self._vb, float), wind=c(self._wind, float),
                      pos=self.pos, vel=self.vel, omega=self.omega, quat=self.quat, T_winding=self.T_winding,
                      T_case=self.T_case, time=self.time, current=self.current, p_elec=self.p_elec,
                      omega_eff=self.omega_eff, acc_time=e.acc_time, acc_p_elec=e.acc_p_elec,
                      acc_current_sq=e.acc_current_sq, events=self.events, active=self.active)
        return Snapshots(_engine.averaged_step(arrays, int(k), self._dt, n_sub, a, self.threads))

    def _step_numpy(self, k: int, a: np.ndarray, n_sub: int) -> Snapshots:
        """The NumPy twin of the C++ kernel's period (step_sampled with reference=True)."""
        W, isq, pel, om = self._period_inputs()
        live = self.active.astype(bool)
        h = k * self._dt / n_sub if n_sub else 0.0
        self.current = np.sqrt(isq)
        F = _engine.SNAP_FIELDS
        names = ("pos", "quat", "omega", "T_case")
        hist = [{nm: getattr(self, nm).copy() for nm in names}] if a.size else []
        for _ in range(n_sub):
            self._integrate(h, W, isq, om, live)
            if a.size:
                hist.append({nm: getattr(self, nm).copy() for nm in names})
        t0 = self.time.copy()
        self.time = self.time + np.where(live, k * self._dt, 0.0)
        raw = np.zeros((a.size, self.n, _engine.SNAP_WIDTH))
        if a.size:   # every snapshot at once: the same arithmetic per element as one at a time
            x = a / k * n_sub
            lo = np.minimum(np.floor(x).astype(np.int64), n_sub - 1)
            f = (x - lo)[:, None, None]
            for nm in names:
                H = np.stack([hs[nm] for hs in hist])                   # (n_sub + 1, N, width)
                v = (1.0 - f) * H[lo] + f * H[lo + 1]
                if nm == "quat":
                    v = v / np.linalg.norm(v, axis=2, keepdims=True)
                c, w = F[nm]
                raw[:, :, c:c + w] = v
            c, _ = F["time"]
            raw[:, :, c] = t0 + np.where(live, (a * self._dt)[:, None], 0.0)
            c, w = F["current"]
            raw[:, :, c:c + w] = self.current
        # events of the thermal limits and divergence, as the engine's
        ev = self.events
        ev[live & (self.T_case.max(1) > self._case_limit)] |= EVENT_BITS["case_limit"]
        ev[live & (self.T_winding.max(1) > self._wind_limit)] |= EVENT_BITS["winding_limit"]
        bad = live & ~(np.all(np.isfinite(self.pos), 1) & np.all(np.isfinite(self.quat), 1) & np.all(np.isfinite(self.vel), 1))
        ev[bad] |= EVENT_BITS["diverged"]
        self.active[bad] = 0
        T = k * self._dt
        e = self._e
        e.acc_time += np.where(live, T, 0.0)
        e.acc_p_elec += np.where(live[:, None], pel * T, 0.0)
        e.acc_current_sq += np.where(live[:, None], isq * T, 0.0)
        self.p_elec = pel
        self.omega_eff = om
        return Snapshots(raw)


def averaged_swarm(scn, vehicle, calib, reps: int = 1, threads: int | None = None,
                   reference: bool = False) -> AveragedSwarm:
    """The scenario's vehicles (reps times over) at averaged fidelity, at the origin (reset them to
    their start spots); reference True: stepped by the NumPy twin of the C++ kernel."""
    from .control.calibration import vehicle_params
    model = cached_model(vehicle, calib, scn.simulation.threads if threads is None else threads)
    # the flight vehicles' parameters, drawn as build_swarm's Swarm(..., variation_seed) draws them
    params = vehicle_params(vehicle, scn.swarm.n_vehicles, scn.variation_seed, "free") * reps
    c = calib if reps == 1 else calib.subset(np.tile(np.arange(calib.n), reps))
    return AveragedSwarm(vehicle, params, c, model if reps == 1 else model.tile(reps), scn.dt,
                         scn.simulation.threads if threads is None else threads, reference=reference)
