"""Flight control of chapter 6 for every agent of a swarm, vectorised over agents.

Structure (docs/control.md):

    sensed pose --> position/velocity loop (x, y) --> desired roll, pitch (rotated by measured yaw)
                --> altitude PID ------------------> F_z  (+ weight feed-forward, / cos tilt)
                --> roll, pitch PIDs --------------> tau_x, tau_y
    (F_z, tau_x, tau_y) --> inverse calibration (sec. 6.2) --> V_pp per wing, V_b --> current loop

updated once per wing beat (23 Hz, sec. 6.3). Controllers see only `sensing.Measurement`s.
Gains are per agent (any field of `Gains` may be an (N,) array). `fly()` steps the engine in chunks
between mocap frames and control updates.

Thesis gains (eq. 6.19) and the unit reading used here (see docs/control.md):
    pitch  T_y = 0.002 theta_err                      -> read as N m / rad
    roll   T_x = 0.004 e + 0.002 de/dt + 1e-6 int e   -> N m / rad, N m s / rad, N m / (rad s)
    z      F_z = 0.01 e + 0.005 de/dt + 4e-5 int e    -> e in mm, F_z in mN: N / m, N s / m, N / (m s)
`THESIS_GAINS` holds them in SI under this reading; `Gains()` (the defaults) are the gains tuned in
simulation for this model, which are stable.
"""
from __future__ import annotations

from dataclasses import dataclass, field, fields, replace

import numpy as np

from .calibration import Calibration
from .sensing import Measurement, Sensors
from ..engine_params import MODES
from ..swarm import Swarm, euler_zyx
from ..motor_driver import DRIVER_NEUTRAL_V

G = 9.81


@dataclass
class Gains:
    """PID gains in SI, per agent (scalars broadcast). Attitude: torque per angle error."""
    roll_p: float | np.ndarray = 1.2e-3     # [N m / rad]
    roll_i: float | np.ndarray = 1.0e-3     # [N m / (rad s)]
    roll_d: float | np.ndarray = 1.6e-4     # [N m s / rad]
    pitch_p: float | np.ndarray = 1.2e-3
    pitch_i: float | np.ndarray = 1.0e-3
    pitch_d: float | np.ndarray = 1.6e-4
    z_p: float | np.ndarray = 0.05          # [N / m]
    z_i: float | np.ndarray = 0.04          # [N / (m s)]
    z_d: float | np.ndarray = 0.02          # [N s / m]
    # horizontal loops in the heading frame: desired acceleration [m/s^2] per error, forward (x, stroke
    # direction: strongly damped by the flapping counter-force) and lateral (y, along the span: weakly damped)
    fwd_p: float | np.ndarray = 5.0         # [(m/s^2) / m]
    fwd_i: float | np.ndarray = 1.5         # [(m/s^2) / (m s)]
    fwd_d: float | np.ndarray = 0.5         # [(m/s^2) / (m/s)]
    lat_p: float | np.ndarray = 5.0
    lat_i: float | np.ndarray = 1.0
    lat_d: float | np.ndarray = 3.0
    max_tilt: float | np.ndarray = 0.40     # [rad] limit of the desired roll and pitch
    max_torque: float | np.ndarray = 4e-4   # [N m] limit of the commanded tau_x, tau_y
    max_z_acc: float | np.ndarray = 3.0     # [m/s^2] limit of the altitude loop's demand
    i_limit_att: float | np.ndarray = 2e-4  # [N m] integrator limits (anti-windup), as output
    i_limit_z: float | np.ndarray = 5e-3    # [N]
    i_limit_xy: float | np.ndarray = 6.0    # [m/s^2]

    def broadcast(self, n: int) -> "Gains":
        return replace(self, **{f.name: np.broadcast_to(np.asarray(getattr(self, f.name), float), (n,)).copy()
                                for f in fields(self)})


# Stiffer gains for agents with the optional IMU (body rates from the gyro, no differentiation lag):
# used for gust rejection. With mocap-only rates these are unstable; the defaults are not.
# Forward loop: poles near (s + 3)^3 with the flapping counter-force's own damping (c/m ~ 5.8 1/s);
# altitude about twice as stiff as the default, so that the lift change in the wind is trimmed
# within a second (tuned over 20 seeds, docs/control.md "Gust rejection").
IMU_GAINS = Gains(roll_p=4e-3, pitch_p=4e-3, roll_d=4.5e-4, pitch_d=4.5e-4, fwd_p=32.0, fwd_i=35.0, fwd_d=3.6,
                  lat_p=20.0, lat_i=35.0, lat_d=8.0, z_p=0.12, z_i=0.25, z_d=0.04, max_torque=1e-3, max_tilt=0.5)

# eq. 6.19 (final gains) in SI under the reading stated in the module docstring
THESIS_GAINS = Gains(roll_p=0.004, roll_i=1e-6, roll_d=0.002, pitch_p=0.002, pitch_i=0.0, pitch_d=0.0,
                     z_p=0.01, z_i=4e-5, z_d=0.005)


@dataclass
class Mission:
    """Per-agent waypoint list followed by a landing.

    waypoints (N, K, 3) [m]; the set point moves to the next waypoint at `speed`; a waypoint counts
    as reached after the sensed position stays within `tolerance` of it for `hold` seconds. After the
    last one the agent descends at `land_speed` until its sensed height is `touchdown_z`, then cuts
    the motors."""
    waypoints: np.ndarray
    speed: float = 0.25          # [m/s]
    tolerance: float = 0.03      # [m]
    hold: float = 1.0            # [s]
    land: bool = True
    land_speed: float = 0.15     # [m/s]
    touchdown_z: float = 0.17    # [m] sensed CoM height at which the motors stop (feet at about 0.153 m)


@dataclass
class FlightLog:
    t: list = field(default_factory=list)
    pos: list = field(default_factory=list)       # true
    euler: list = field(default_factory=list)     # true
    setpoint: list = field(default_factory=list)
    vpp: list = field(default_factory=list)
    vb: list = field(default_factory=list)
    T_case: list = field(default_factory=list)
    events: list = field(default_factory=list)
    phase: list = field(default_factory=list)

    def arrays(self) -> dict:
        return {k: np.asarray(v) for k, v in self.__dict__.items()}


class Controller:
    """Vectorised cascaded PID for N agents through their own calibrations.

    The state arrays (`STATE`) are per agent and updated in place, so that `view(start, stop)` (a
    Controller over a range of agents sharing that state) stays valid: the vectorised env
    (envs.vector) runs one Controller over every agent of its copies, `group_size` agents per copy,
    and each copy sees its rows through a view."""

    HOVER, WAYPOINTS, LANDING, OFF = 0, 1, 2, 3
    LOOP_STATE = ("setpoint", "sp_vel", "phase", "wp_index", "wp_timer", "int_att", "int_z", "int_xy")  # update changes these
    STATE = LOOP_STATE + ("t_last", "att_offset", "enabled")

    def __init__(self, calib: Calibration, gains: Gains | None = None, setpoint=None, mission: Mission | None = None,
                 mass: float | None = None, case_guard: float | None = None, enabled=True, group_size: int | None = None):
        self.calib = calib
        self.group_size = group_size    # agents per copy (the inversion's early exit is per copy), None: one group
        self.n = calib.n
        self.g = (gains or Gains()).broadcast(self.n)
        self.mass = (calib.weight / G) if mass is None else mass
        self.setpoint = np.zeros((self.n, 3)) if setpoint is None else np.broadcast_to(np.asarray(setpoint, float), (self.n, 3)).copy()
        self.sp_vel = np.zeros((self.n, 3))
        self.mission = mission
        self.case_guard = case_guard  # [°C] land when a sensed case temperature reaches it
        self.enabled = np.broadcast_to(np.asarray(enabled, bool), (self.n,)).copy()  # False: open loop at trim
        self.phase = np.full(self.n, self.WAYPOINTS if mission is not None else self.HOVER)
        self.wp_index = np.zeros(self.n, dtype=int)
        self.wp_timer = np.zeros(self.n)
        self.int_att = np.zeros((self.n, 2))
        self.int_z = np.zeros(self.n)
        self.int_xy = np.zeros((self.n, 2))    # world frame [m/s^2]
        self.att_offset = np.zeros((self.n, 2))  # [rad] added to the desired roll, pitch (scripted tests)
        self.t_last = np.full(self.n, np.nan)    # [s] each agent's last update (nan: none yet)
        self.last_inversion = None
        self.trim_vpp = calib.v_trim.copy()

    def __setstate__(self, d):   # checkpoints of older versions: one scalar t_last (None before the first update)
        t = d.get("t_last")
        if not isinstance(t, np.ndarray):
            d["t_last"] = np.full(len(d["phase"]), np.nan if t is None else float(t))
        d.setdefault("group_size", None)
        self.__dict__.update(d)

    def view(self, start: int, stop: int) -> "Controller":
        """A Controller over agents start..stop-1 whose state arrays are views of this one's."""
        v = object.__new__(Controller)
        v.__dict__.update(self.__dict__)
        sl = slice(start, stop)
        for k in self.STATE + ("trim_vpp",):
            setattr(v, k, getattr(self, k)[sl])
        v.g = replace(self.g, **{f.name: getattr(self.g, f.name)[sl] for f in fields(self.g)})
        v.calib = self.calib.subset(np.arange(start, stop))
        v.n, v.group_size, v.last_inversion = stop - start, None, None
        return v

    def load(self, start: int, other: "Controller") -> None:
        """Copies the state of `other` (a Controller of other.n agents) into agents start.. of this one."""
        for k in self.STATE:
            getattr(self, k)[start:start + other.n] = getattr(other, k)

    # ------------------------------------------------------------------ mission logic (vectorised)
    def _mission(self, m: Measurement, dt: float) -> None:
        ms = self.mission
        if ms is None:
            return
        wps = np.broadcast_to(np.asarray(ms.waypoints, float), (self.n,) + np.asarray(ms.waypoints).shape[-2:])
        K = wps.shape[1]
        rows = np.arange(self.n)
        flying = self.phase == self.WAYPOINTS
        tgt = wps[rows, np.minimum(self.wp_index, K - 1)]
        d = tgt - self.setpoint
        dist = np.linalg.norm(d, axis=1)
        step = np.minimum(dist, ms.speed * dt)
        u = d / np.maximum(dist, 1e-12)[:, None]
        move = flying[:, None] & (dist[:, None] > 0)
        self.sp_vel[:] = np.where(move & (dist > ms.speed * dt)[:, None], u * ms.speed, 0.0)
        self.setpoint[:] = np.where(move, self.setpoint + u * step[:, None], self.setpoint)
        near = flying & (dist < 1e-9) & (np.linalg.norm(m.pos - tgt, axis=1) < ms.tolerance)
        self.wp_timer[:] = np.where(near, self.wp_timer + dt, 0.0)
        done = near & (self.wp_timer >= ms.hold)
        self.wp_index[:] = np.where(done, self.wp_index + 1, self.wp_index)
        self.wp_timer[:] = np.where(done, 0.0, self.wp_timer)
        finished = flying & (self.wp_index >= K)
        self.phase[:] = np.where(finished, self.LANDING if ms.land else self.HOVER, self.phase)
        landing = self.phase == self.LANDING
        self.sp_vel[landing] = [0.0, 0.0, -ms.land_speed]
        self.setpoint[landing, 2] = np.maximum(self.setpoint[landing, 2] - ms.land_speed * dt[landing], ms.touchdown_z - 0.05)
        touched = landing & (m.pos[:, 2] <= ms.touchdown_z)
        self.phase[:] = np.where(touched, self.OFF, self.phase)

    def _loops(self, m: Measurement, dt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The PID loops of every agent (F_z [N], tau_x, tau_y [N m]) from the measurement m and the
        update intervals dt (n,) [s]; the integrators (int_xy, int_att, int_z) advance in place. In C++
        (cpp/include/fwmav/pid.hpp); `_loops_numpy` is its twin."""
        from .. import _engine
        vals = [getattr(self.g, k) for k in _engine.PID_GAINS]
        if not all(np.shape(v) == (self.n,) for v in vals):     # Gains.broadcast makes them (n,) arrays
            vals = [np.broadcast_to(np.asarray(v, float), (self.n,)) for v in vals]
        gains = np.stack(vals).astype(float, copy=False)
        mass = np.broadcast_to(np.asarray(self.mass, float), (self.n,))
        F_z, tau_x, tau_y, self.int_xy[:], self.int_att[:], self.int_z[:] = _engine.pid_loops(
            self.setpoint, self.sp_vel, m.pos, m.vel, m.euler, m.euler_rate, self.att_offset, dt, mass, gains,
            self.int_xy, self.int_att, self.int_z, G)
        return F_z, tau_x, tau_y

    def _loops_numpy(self, m: Measurement, dt: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The NumPy twin of `_loops` (tests/test_control_units.py)."""
        g = self.g
        roll, pitch, yaw = m.euler.T
        droll, dpitch = m.euler_rate[:, 0], m.euler_rate[:, 1]
        # position / velocity loop -> desired horizontal acceleration (heading frame) -> tilt
        c, s = np.cos(yaw), np.sin(yaw)
        e_w = self.setpoint[:, :2] - m.pos[:, :2]
        ev_w = self.sp_vel[:, :2] - m.vel[:, :2]
        # world -> heading frame (rotate by the measured yaw: yaw is not actuated)
        e_h = np.stack([c * e_w[:, 0] + s * e_w[:, 1], -s * e_w[:, 0] + c * e_w[:, 1]], -1)
        ev_h = np.stack([c * ev_w[:, 0] + s * ev_w[:, 1], -s * ev_w[:, 0] + c * ev_w[:, 1]], -1)
        # the integrator is kept in the world frame (the wind and other disturbances it cancels are world-
        # fixed while the unactuated yaw drifts), with the heading frame's per-axis gains
        ki = np.stack([g.fwd_i, g.lat_i], -1)
        di_h = ki * e_h * dt[:, None]
        self.int_xy[:] = np.clip(self.int_xy + np.stack([c * di_h[:, 0] - s * di_h[:, 1], s * di_h[:, 0] + c * di_h[:, 1]], -1),
                              -g.i_limit_xy[:, None], g.i_limit_xy[:, None])
        i_h = np.stack([c * self.int_xy[:, 0] + s * self.int_xy[:, 1], -s * self.int_xy[:, 0] + c * self.int_xy[:, 1]], -1)
        a_fwd = g.fwd_p * e_h[:, 0] + g.fwd_d * ev_h[:, 0] + i_h[:, 0]
        a_left = g.lat_p * e_h[:, 1] + g.lat_d * ev_h[:, 1] + i_h[:, 1]
        pitch_des = np.clip(a_fwd / G, -g.max_tilt, g.max_tilt) + self.att_offset[:, 1]   # +pitch tilts the thrust forward
        roll_des = np.clip(-a_left / G, -g.max_tilt, g.max_tilt) + self.att_offset[:, 0]  # +roll tilts it to the right (-y)
        # attitude PIDs -> torques
        er, ep = roll_des - roll, pitch_des - pitch
        self.int_att[:, 0] = np.clip(self.int_att[:, 0] + g.roll_i * er * dt, -g.i_limit_att, g.i_limit_att)
        self.int_att[:, 1] = np.clip(self.int_att[:, 1] + g.pitch_i * ep * dt, -g.i_limit_att, g.i_limit_att)
        tau_x = np.clip(g.roll_p * er - g.roll_d * droll + self.int_att[:, 0], -g.max_torque, g.max_torque)
        tau_y = np.clip(g.pitch_p * ep - g.pitch_d * dpitch + self.int_att[:, 1], -g.max_torque, g.max_torque)
        # altitude PID -> F_z (weight feed-forward, tilt compensation)
        ez = self.setpoint[:, 2] - m.pos[:, 2]
        evz = self.sp_vel[:, 2] - m.vel[:, 2]
        self.int_z[:] = np.clip(self.int_z + g.z_i * ez * dt, -g.i_limit_z, g.i_limit_z)
        fz_pid = np.clip(g.z_p * ez + g.z_d * evz, -self.mass * g.max_z_acc, self.mass * g.max_z_acc) + self.int_z
        tilt = np.clip(np.cos(roll) * np.cos(pitch), 0.7, 1.0)
        F_z = (self.mass * G + fz_pid) / tilt
        return F_z, tau_x, tau_y

    # ------------------------------------------------------------------ one control update
    def update(self, m: Measurement) -> tuple[np.ndarray, np.ndarray]:
        """(V_pp (N,2), V_b (N,2)) for the next wing beat from a measurement. m.t and m.valid may be
        per agent ((N,) arrays: the stacked measurement of a vectorised env's copies). An agent without
        a valid measurement gets trim V_pp and neutral V_b and keeps its state (its update time
        advances)."""
        g, n = self.g, self.n
        t = np.broadcast_to(np.asarray(m.t, float), (n,))
        valid = np.broadcast_to(np.asarray(m.valid, bool), (n,))
        # dt per agent: 0 at an agent's first update (elementwise the same numbers as one scalar dt)
        dt = np.where(np.isnan(self.t_last), 0.0, t - self.t_last)
        self.t_last[:] = t
        keep = ~valid                              # agents whose state must not change
        trim, neutral = self.trim_vpp.copy(), np.full((n, 2), DRIVER_NEUTRAL_V)
        if keep.all():
            return trim, neutral
        saved = {k: getattr(self, k)[keep].copy() for k in self.LOOP_STATE} if keep.any() else None   # t_last: above
        if self.case_guard is not None:
            hot = (m.T_case.max(1) >= self.case_guard) & (self.phase != self.OFF) & ~keep
            if hot.any() and self.mission is None:
                self.mission = Mission(waypoints=self.setpoint[:, None, :].copy())
            self.phase[:] = np.where(hot, self.LANDING, self.phase)
        self._mission(m, dt)
        F_z, tau_x, tau_y = self._loops(m, dt)
        inv = self.calib.invert(F_z, tau_x, tau_y, group_size=self.group_size)
        self.last_inversion = inv
        vpp, vb = inv.vpp, inv.vb
        open_loop = ~self.enabled
        vpp = np.where(open_loop[:, None], self.trim_vpp, vpp)
        vb = np.where(open_loop[:, None], DRIVER_NEUTRAL_V, vb)
        off = self.phase == self.OFF
        vpp = np.where(off[:, None], 0.0, vpp)
        vb = np.where(off[:, None], DRIVER_NEUTRAL_V, vb)
        if saved is not None:
            for k, v in saved.items():
                getattr(self, k)[keep] = v
            vpp[keep], vb[keep] = trim[keep], neutral[keep]
        return vpp, vb


# ---------------------------------------------------------------------------- running
def hold_and_release(swarm: Swarm, calib: Calibration, positions, spinup: float = 0.6,
                     attitude_rpy=None) -> None:
    """Starts every agent held at `positions` (N, 3) with its wings spun up at trim on the current
    loop (the body clamped, as in a release from a holder), then releases them into free flight.
    attitude_rpy (N, 3) [rad]: initial roll, pitch, yaw."""
    n = swarm.n
    for i in range(n):  # once per flight, not per wing beat
        p = swarm.params(i)
        p.mode = MODES["bench"]
        swarm.set_params(i, p)
    swarm.reset(positions=positions)
    if attitude_rpy is not None:
        r, pch, y = np.asarray(attitude_rpy, float).T
        cr, sr, cp, sp, cy, sy = np.cos(r / 2), np.sin(r / 2), np.cos(pch / 2), np.sin(pch / 2), np.cos(y / 2), np.sin(y / 2)
        swarm.quat[:] = np.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                                  cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], -1)
    swarm.set_drive(vpp=calib.v_trim, vb=DRIVER_NEUTRAL_V, freq=calib.procedure.freq, current_loop=calib.procedure.current_loop)
    dt = swarm.dt
    n_stroke = int(round(1.0 / (calib.procedure.freq * dt)))
    swarm.step(max(int(round(spinup / dt)) - n_stroke, 0))
    # last stroke in the holder: the load-cell wrench gives the body's periodic velocity, so that the
    # release does not kick the body (releasing at rest would add the wing beat's velocity offset)
    F = np.empty((n_stroke, n, 3))
    T = np.empty((n_stroke, n, 3))
    for k in range(n_stroke):
        swarm.step(1)
        F[k] = swarm.lc_force
        T[k] = swarm.lc_torque
    masses, inertias = [], []
    for i in range(n):
        p = swarm.params(i)
        masses.append(p.body_mass + 2 * p.wing_mass)
        inertias.append(p.body_inertia[:3])
    v = np.cumsum(F - F.mean(0), 0) * dt / np.asarray(masses)[None, :, None]
    w = np.cumsum(T - T.mean(0), 0) * dt / np.asarray(inertias)[None]
    v0, w0 = v[-1] - v.mean(0), w[-1] - w.mean(0)
    for i in range(n):
        p = swarm.params(i)
        p.mode = MODES["free"]
        swarm.set_params(i, p)
    swarm.vel[:] = v0
    swarm.omega[:] = w0
    swarm.mode = "free"


def fly(swarm: Swarm, controller: Controller, seconds: float, sensors: Sensors | None = None,
        on_tick=None, log: FlightLog | None = None, progress: bool = False) -> FlightLog:
    """Steps the engine for `seconds`, taking a mocap frame every 1/rate s and updating the controller
    once per wing beat (1/f, f from the calibration). The engine runs one call (GIL released) per
    control period, the mocap frames inside it taken from its snapshots (Swarm.step_sampled). on_tick(t, swarm, controller): called before every control update
    (for gusts, scripted events). Returns the log (one row per control update)."""
    sensors = sensors or Sensors(swarm.n)
    log = log or FlightLog()
    dt = swarm.dt
    f = controller.calib.procedure.freq
    t0 = float(swarm.time.max())
    n_total = int(round(seconds / dt))
    k = 0
    next_frame = 0.0
    next_ctrl = 0.0
    bar = None
    if progress:
        from ..progress import progress_bar
        bar = progress_bar(n_total, unit="substep", unit_scale=True, leave=False, desc="fly")
    while k < n_total:
        t_rel = k * dt
        if t_rel >= next_frame - 1e-12:
            sensors.sample(swarm)
            next_frame += 1.0 / sensors.mocap.rate
        if t_rel >= next_ctrl - 1e-12:
            t = t0 + t_rel
            if on_tick is not None:
                on_tick(t, swarm, controller)
            m = sensors.read(t)
            vpp, vb = controller.update(m)
            swarm.set_drive(vpp=vpp, vb=vb)
            next_ctrl += 1.0 / f
            log.t.append(t)
            log.pos.append(swarm.pos.copy())
            log.euler.append(euler_zyx(swarm.quat))
            log.setpoint.append(controller.setpoint.copy())
            log.vpp.append(vpp)
            log.vb.append(vb[:, 0].copy())
            log.T_case.append(swarm.T_case.copy())
            log.events.append(swarm.events.copy())
            log.phase.append(controller.phase.copy())
        # one engine call up to the next control update; the mocap frames inside it from its snapshots
        k_end = min(n_total, max(k + 1, int(np.ceil(next_ctrl / dt - 1e-9))))
        frames = []
        while True:
            kf = max(k + 1, int(np.ceil(next_frame / dt - 1e-9)))
            if kf >= k_end:
                break
            frames.append(kf - k)
            next_frame += 1.0 / sensors.mocap.rate
        snaps = swarm.step_sampled(k_end - k, frames)
        for j in range(len(frames)):
            sensors.sample_snapshot(snaps, j)
        if bar is not None:
            bar.update(k_end - k)
        k = k_end
    if bar is not None:
        bar.close()
    return log
