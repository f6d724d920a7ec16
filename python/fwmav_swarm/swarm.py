"""`Swarm`: N vehicles in the batched C++ engine, with validated inputs and zero-copy numpy views.

    from fwmav_swarm import Swarm, Vehicle
    s = Swarm(Vehicle.load(), n=100, mode="free")
    s.set_drive(vpp=1.9, vb=2.5, freq=23.0)
    s.step(100)                     # 100 substeps, GIL released, threads across vehicles
    s.pos, s.theta, s.T_case        # (N,3), (N,2), (N,2) views into the engine's memory
"""
from __future__ import annotations

import os

import numpy as np

from . import _engine
from .engine_params import to_engine_params
from .vehicle import Vehicle

# [s] 0.29985 ms: a 23 Hz wing beat (Table 6.1) in exactly 145 substeps, so that a control period of one beat is whole
# substeps and the updates do not drift through the stroke. The accuracy test (checks.accuracy, benchmarks/
# bench_accuracy.py) passes at every such substep of 140 or more per beat and fails at some below (docs/performance.md,
# "The default substep"); also tests/test_energy.py and tests/test_timestep.py
DEFAULT_DT = 1.0 / (23.0 * 145)
EVENT_BITS: dict[str, int] = dict(_engine.EVENT_BITS)
DriveMode = _engine.DriveMode  # sine (eq. 6.1), volts (raw motor volts), current_loop (sec. 6.2)


class Snapshots:
    """Snapshots returned by Swarm.step_sampled: `raw` is (K, N, SNAP_WIDTH); the named fields are views
    into it: time (K, N) [s], pos (K, N, 3) [m], quat (K, N, 4), omega (K, N, 3) [rad/s, body],
    theta, phi (K, N, 2) [rad], T_case (K, N, 2) [°C], current (K, N, 2) [A]."""

    def __init__(self, raw: np.ndarray):
        self.raw = raw
        for name, (c, w) in _engine.SNAP_FIELDS.items():
            setattr(self, name, raw[:, :, c] if w == 1 else raw[:, :, c:c + w])

    def __len__(self) -> int:
        return self.raw.shape[0]


def _array(name: str, value, shape: tuple[int, ...], lo: float = -np.inf, hi: float = np.inf,
           dtype=np.float64) -> np.ndarray:
    """Broadcasts `value` to `shape` as a C-contiguous array, or raises ValueError naming `name`."""
    try:
        a = np.asarray(value, dtype=dtype)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected numbers broadcastable to shape {shape}, got {value!r}") from None
    try:
        a = np.ascontiguousarray(np.broadcast_to(a, shape), dtype=dtype)
    except ValueError:
        raise ValueError(f"{name}: expected shape {shape} (or broadcastable to it), got shape {a.shape}") from None
    if a.dtype.kind == "f" and not np.all(np.isfinite(a)):
        raise ValueError(f"{name}: contains NaN or infinite values")
    if np.any(a < lo) or np.any(a > hi):
        raise ValueError(f"{name}: values must lie in [{lo}, {hi}], got min {a.min()}, max {a.max()}")
    return a


class Swarm:
    """N vehicles integrated together.

    vehicles: one Vehicle for all, or a list of N; mode: "free" | "bench" | "prescribed";
    wing_model: "plate" | "proof_mass"; variation_seed: sample each vehicle's motor friction and
    speed from the spreads of sec. 3.2.1; dt: substep [s]; threads: 0 = all cores; lanes:
    vehicles integrated together in SIMD lanes, 1 or Swarm.MAX_LANES (None = the widest; a speed
    setting, the trajectories are bitwise the same).
    """

    MAX_LANES = _engine.Engine.max_lanes

    def __init__(self, vehicles: Vehicle | list[Vehicle] | str | os.PathLike, n: int | None = None, mode: str = "free",
                 wing_model: str = "plate", proof_mass_inertia: float = 0.0, dt: float = DEFAULT_DT,
                 threads: int = 0, variation_seed: int | None = None, params: list | None = None,
                 lanes: int | None = None):
        if params is None:
            if isinstance(vehicles, (str, os.PathLike)):  # a shipped vehicle name or a YAML path
                vehicles = Vehicle.load(vehicles)
            if isinstance(vehicles, Vehicle):
                if n is None:
                    n = 1
                if not isinstance(n, (int, np.integer)) or n < 1:
                    raise ValueError(f"n: expected a positive integer number of vehicles, got {n!r}")
                vehicles = [vehicles] * int(n)
            else:
                vehicles = list(vehicles)
                if n is not None and n != len(vehicles):
                    raise ValueError(f"n = {n} but {len(vehicles)} vehicles were given")
                if not vehicles or not all(isinstance(v, Vehicle) for v in vehicles):
                    raise ValueError("vehicles: expected a Vehicle or a non-empty list of Vehicle")
            rng = np.random.default_rng(variation_seed) if variation_seed is not None else None
            params = [to_engine_params(v, mode, wing_model, proof_mass_inertia, rng) for v in vehicles]
        if not isinstance(threads, (int, np.integer)) or threads < 0:
            raise ValueError(f"threads: expected an integer >= 0 (0 = all cores), got {threads!r}")
        if not (isinstance(dt, (float, int)) and 0 < dt <= 0.01):
            raise ValueError(f"dt: expected a substep in (0, 0.01] s, got {dt!r}")
        self.vehicles = vehicles
        self.mode = mode
        self.threads = int(threads)
        self._e = _engine.Engine(params, float(dt))
        if lanes is not None:
            if lanes not in (1, self.MAX_LANES):
                raise ValueError(f"lanes: expected 1 or {self.MAX_LANES}, got {lanes!r}")
            self._e.lanes = int(lanes)
        self.n = self._e.n
        self._raw = np.full(self.n, int(DriveMode.sine), dtype=np.int32)  # DriveMode per vehicle
        self._vpp = np.zeros((self.n, 2))
        self._vb = np.full((self.n, 2), 2.5)
        self._freq = np.full((self.n, 2), 23.0)
        self._phase = np.zeros((self.n, 2))
        self._vraw = np.zeros((self.n, 2))
        self._wind = np.zeros((self.n, 3))
        self._current_loop = np.zeros(self.n, dtype=bool)
        self._push_drive()

    # ------------------------------------------------------------------ commands
    def _push_drive(self) -> None:
        self._e.set_drive_all(self._raw, self._vpp, self._vb, self._freq, self._phase, self._vraw, self._wind)

    def set_drive(self, vpp=None, vb=None, freq=None, phase=None, current_loop=None) -> None:
        """Sinusoidal driver input per motor (eq. 6.1): u = vpp/2 sin(2 pi f t + phase) + vb, in
        driver-input volts 0-5 V (2.5 V = zero). Arrays broadcast to (N, 2) [left, right]; phase in
        radians in wing coordinates (equal phases = mirror-symmetric stroke).

        current_loop: bool or (N,) bools; True drives the motors through the closed current loop of
        sec. 6.2 (digital PI per motor each substep, set point V_cmd/R0; gains VehicleParams.cl_kp,
        cl_ki); None keeps each vehicle's previous choice (initially off: open-loop voltage drive)."""
        n2 = (self.n, 2)
        if current_loop is not None:
            self._current_loop = _array("current_loop", current_loop, (self.n,), dtype=bool).copy()
        if vpp is not None:
            self._vpp = _array("vpp [V]", vpp, n2, 0.0, 10.0)
        if vb is not None:
            self._vb = _array("vb [V]", vb, n2, 0.0, 5.0)
        if freq is not None:
            self._freq = _array("freq [Hz]", freq, n2, 0.0, 200.0)
        if phase is not None:
            self._phase = _array("phase [rad]", phase, n2, -100.0, 100.0)
        self._raw[:] = np.where(self._current_loop, int(DriveMode.current_loop), int(DriveMode.sine))
        self._push_drive()

    def set_voltage(self, volts) -> None:
        """Raw motor terminal voltages [V], (N, 2); clipped by the driver at +-supply."""
        self._vraw = _array("volts [V]", volts, (self.n, 2), -100.0, 100.0)
        self._raw[:] = int(DriveMode.volts)
        self._push_drive()

    def set_wind(self, wind) -> None:
        """Uniform wind per vehicle in the world frame [m/s], (N, 3)."""
        self._wind = _array("wind [m/s]", wind, (self.n, 3), -50.0, 50.0)
        self._push_drive()

    def step(self, k: int = 1) -> None:
        """Advances all active vehicles by k substeps (GIL released, threads across vehicles)."""
        if not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"k: expected a non-negative integer number of substeps, got {k!r}")
        self._e.step(int(k), self.threads)

    def step_sampled(self, k: int, at) -> "Snapshots":
        """Advances like step(k) in ONE engine call and returns snapshots of every vehicle after each
        substep count in `at` (ascending integers in 1..k): time, pos, quat, omega, theta, phi,
        T_case, current, as (len(at), N, ...) arrays (see Snapshots). For sensor frames and wing
        samples inside a control period without splitting the call."""
        if not isinstance(k, (int, np.integer)) or k < 0:
            raise ValueError(f"k: expected a non-negative integer number of substeps, got {k!r}")
        raw = np.asarray(at).ravel()
        a = raw.astype(np.int64) if raw.dtype.kind in "iuf" else np.zeros(0, np.int64)
        if (raw.size and (raw.dtype.kind not in "iuf" or np.any(a != raw))) or (
                a.size and (a.min() < 1 or a.max() > k or np.any(np.diff(a) < 0))):
            raise ValueError(f"at: expected ascending substep counts in 1..{k}, got {a.tolist()}")
        return Snapshots(self._e.step_sampled(int(k), a.astype(int).tolist(), self.threads))

    def reset(self, positions=None, indices=None) -> None:
        """Puts vehicles back at rest, upright, at `positions` (M, 3) [m]."""
        idx = np.arange(self.n) if indices is None else np.asarray(indices, dtype=int).ravel()
        if idx.size and (idx.min() < 0 or idx.max() >= self.n):
            raise ValueError(f"indices: expected values in [0, {self.n}), got {idx}")
        pos = _array("positions [m]", np.zeros(3) if positions is None else positions, (idx.size, 3), -1e5, 1e5)
        for j, i in enumerate(idx):
            self._e.reset_vehicle(int(i), pos[j].tolist())

    def reset_accumulators(self) -> None:
        self._e.reset_accumulators()

    def energy(self, i: int = 0) -> float:
        """Mechanical energy of vehicle i [J] (kinetic, springs, flexures, stoppers, gravity)."""
        return self._e.energy(int(i))

    @property
    def dt(self) -> float:
        return self._e.dt

    @dt.setter
    def dt(self, value: float) -> None:
        if not (isinstance(value, (float, int)) and 0 < value <= 0.01):
            raise ValueError(f"dt: expected a substep in (0, 0.01] s, got {value!r}")
        self._e.dt = float(value)

    @property
    def lanes(self) -> int:
        """Vehicles integrated together in SIMD lanes (1 or Swarm.MAX_LANES)."""
        return self._e.lanes

    @lanes.setter
    def lanes(self, value: int) -> None:
        if value not in (1, self.MAX_LANES):
            raise ValueError(f"lanes: expected 1 or {self.MAX_LANES}, got {value!r}")
        self._e.lanes = int(value)

    def params(self, i: int):
        return self._e.params(int(i))

    def set_params(self, i: int, p) -> None:
        self._e.set_params(int(i), p)

    def set_prescribed(self, freq_hz, flap_amplitude_rad, pitch_amplitude_rad, pitch_sharpness,
                       flap_mean_rad=0.0) -> None:
        """Prescribed wing kinematics (mode "prescribed") of every vehicle, each argument a scalar or
        one value per vehicle: flap theta = mean + amplitude sin(2 pi f t) [rad] (amplitude = half the
        peak-to-peak stroke), pitch phi = A tanh(kappa cos(2 pi f t)) / tanh(kappa) [rad]."""
        cols = np.broadcast_arrays(*(np.asarray(x, float) * np.ones(self.n) for x in
                                     (freq_hz, flap_amplitude_rad, flap_mean_rad, pitch_amplitude_rad, pitch_sharpness)))
        for i in range(self.n):
            p = self.params(i)
            p.pk_freq, p.pk_theta_amp, p.pk_theta_mean, p.pk_phi_amp, p.pk_phi_sharpness = (float(c[i]) for c in cols)
            self.set_params(i, p)

    # ------------------------------------------------------------------ state (views, no copies)
    time = property(lambda s: s._e.time, doc="simulated time per vehicle [s], (N,)")
    pos = property(lambda s: s._e.pos, doc="world position of the body origin (CoM) [m], (N,3)")
    quat = property(lambda s: s._e.quat, doc="attitude quaternion w,x,y,z body->world, (N,4)")
    vel = property(lambda s: s._e.vel, doc="velocity in body coordinates [m/s], (N,3)")
    omega = property(lambda s: s._e.omega, doc="angular velocity in body coordinates [rad/s], (N,3)")
    theta = property(lambda s: s._e.theta, doc="flap angle [rad], (N,2) left,right; positive = forward")
    phi = property(lambda s: s._e.phi, doc="pitch angle [rad], (N,2); positive = trailing edge back")
    theta_dot = property(lambda s: s._e.theta_dot, doc="flap rate [rad/s], (N,2)")
    phi_dot = property(lambda s: s._e.phi_dot, doc="pitch rate [rad/s], (N,2)")
    T_winding = property(lambda s: s._e.T_w, doc="winding temperature [°C], (N,2)")
    T_case = property(lambda s: s._e.T_c, doc="case temperature [°C], (N,2)")
    omega_eff = property(lambda s: s._e.omega_eff, doc="effective speed, filtered |thetadot| [rpm], (N,2)")
    current = property(lambda s: s._e.current, doc="motor current [A], (N,2)")
    voltage = property(lambda s: s._e.voltage, doc="motor terminal voltage [V], (N,2)")
    p_elec = property(lambda s: s._e.p_elec, doc="electrical power V*I [W], (N,2)")
    motor_torque = property(lambda s: s._e.motor_torque, doc="actuator torque at the output [N m], (N,2)")
    p_aero = property(lambda s: s._e.p_aero, doc="aerodynamic power of both wings [W], (N,)")
    lc_force = property(lambda s: s._e.lc_force, doc="bench: force on the load cell, tared [N], (N,3)")
    lc_torque = property(lambda s: s._e.lc_torque, doc="bench: torque about the CoM, tared [N m], (N,3)")
    wing_force = property(lambda s: s._e.wing_force.reshape(s.n, 2, 3),
                          doc="aerodynamic force per wing, body frame [N], (N,2,3)")
    events = property(lambda s: s._e.events, doc="event bits per vehicle (see EVENT_BITS), (N,)")
    active = property(lambda s: s._e.active, doc="1 while integrated, 0 once diverged, (N,)")
    cl_integral = property(lambda s: s._e.cl_integral, doc="current loop: integral of the current error [A s], (N,2)")
    cl_voltage = property(lambda s: s._e.cl_voltage, doc="current loop: voltage held over the last substep [V], (N,2)")
    cl_i_ref = property(lambda s: s._e.cl_i_ref, doc="current loop: set point V_cmd/R0 at the last update [A], (N,2)")
    cl_i_meas = property(lambda s: s._e.cl_i_meas, doc="current loop: sensed current at the last update [A], (N,2)")
    current_loop = property(lambda s: s._current_loop.copy(), doc="current loop on per vehicle, (N,) bool")
    heave = property(lambda s: s._e.heave, doc="vertical wing heave (stroke_plane_compliance) [m], (N,2)")

    # ------------------------------------------------------------------ whole state (checkpoints)
    _DRIVE_ATTRS = ("_raw", "_vpp", "_vb", "_freq", "_phase", "_vraw", "_wind", "_current_loop")

    def get_state(self) -> dict:
        """A copy of the engine's whole state: every per-vehicle buffer (_engine.ENGINE_BUFFERS: the
        continuous state, time, stroke reversals, current loops, outputs, accumulators, event bits,
        active flags), the drive of every vehicle and every vehicle's parameters, and dt. set_state on
        a Swarm of the same vehicles restores it exactly: stepping both then gives the same bits."""
        e = self._e
        params = []
        for i in range(self.n):
            p = e.params(i)
            d = {k: getattr(p, k) for k in _engine.PARAM_FIELDS}
            d.update(effects_on=p.effects_on, effects_p0=p.effects_p0, effects_p1=p.effects_p1)
            params.append(d)
        return {"n": self.n, "dt": float(e.dt),
                "buffers": {k: np.array(getattr(e, k), copy=True) for k in _engine.ENGINE_BUFFERS},
                "drive": {k: np.array(getattr(self, k), copy=True) for k in self._DRIVE_ATTRS},
                "params": params}

    def set_state(self, state: dict) -> None:
        """Restores a get_state() copy (raises ValueError if it is for another number of vehicles or
        misses a buffer)."""
        if not isinstance(state, dict) or state.get("n") != self.n:
            raise ValueError(f"state: expected the state of {self.n} vehicle(s), got "
                             f"{state.get('n') if isinstance(state, dict) else type(state).__name__}")
        bufs, drive = state.get("buffers", {}), state.get("drive", {})
        missing = [k for k in _engine.ENGINE_BUFFERS if k not in bufs] + [k for k in self._DRIVE_ATTRS if k not in drive]
        if missing or len(state.get("params", ())) != self.n:
            raise ValueError(f"state: incomplete (missing {', '.join(missing) or 'the parameters of every vehicle'})")
        self.dt = state["dt"]
        for i, d in enumerate(state["params"]):
            p = self._e.params(i)
            for k, v in d.items():
                setattr(p, k, v)
            self._e.set_params(i, p)
        for k in _engine.ENGINE_BUFFERS:
            dst = getattr(self._e, k)
            src = np.asarray(bufs[k])
            if src.shape != dst.shape:
                raise ValueError(f"state: buffer {k} has shape {src.shape}, the engine's is {dst.shape}")
            dst[...] = src
        for k in self._DRIVE_ATTRS:
            setattr(self, k, np.array(drive[k], copy=True))
        self._push_drive()

    def events_of(self, i: int) -> list[str]:
        ev = int(self.events[i])
        return [name for name, bit in EVENT_BITS.items() if ev & bit]

    @property
    def diverged(self) -> np.ndarray:
        return (self.events & EVENT_BITS["diverged"]) != 0

    @property
    def vel_world(self) -> np.ndarray:
        """World-frame velocity [m/s], (N,3) (computed, a copy)."""
        return np.einsum("nij,nj->ni", rotation_matrices(self.quat), self.vel)

    def means(self) -> dict[str, np.ndarray]:
        """Time averages since reset_accumulators(), integrated with the RK4 weights."""
        e = self._e
        T = np.maximum(e.acc_time, 1e-300)
        return {
            "time": e.acc_time.copy(),
            "lc_force": e.acc_lc_force / T[:, None],
            "lc_torque": e.acc_lc_torque / T[:, None],
            "wing_force": (e.acc_wing_force / T[:, None]).reshape(self.n, 2, 3),
            "p_elec": e.acc_p_elec / T[:, None],
            "current_rms": np.sqrt(e.acc_current_sq / T[:, None]),
            "mean_abs_theta_dot": e.acc_abs_theta_dot / T[:, None],
            "p_aero": e.acc_p_aero / T,
        }


def rotation_matrices(q: np.ndarray) -> np.ndarray:
    """(N,4) quaternions w,x,y,z -> (N,3,3) rotation matrices body->world."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def euler_zyx(q: np.ndarray) -> np.ndarray:
    """(N,4) quaternions -> (N,3) roll, pitch, yaw [rad] (Z-Y-X, eq. 6.4)."""
    w, x, y, z = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
    roll = np.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = np.arcsin(np.clip(2 * (w * y - z * x), -1, 1))
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return np.stack([roll, pitch, yaw], -1)
