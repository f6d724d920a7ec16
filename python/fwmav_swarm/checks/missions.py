"""Batched flight scenarios of chapter 6 (used by tests/test_control_*.py and `fwmav-swarm validate`).

Every scenario runs all of its agents ("seeds": each agent has its own motors drawn with the
variation seed, its own calibration, its own initial attitude and sensor noise) in ONE Swarm.

    open_loop_fall   trim drive, no feedback (Table 6.3: 2.78 +- 0.48 s before falling)
    hover            closed loop at a set point, position and attitude RMS under sensor noise
    waypoints        5 waypoints 0.5 m apart, then landing
    gust             0.5 m/s wind step during hover
    thermal_hover    hover until a motor case reaches 80 degC, vs the thermal model's prediction
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _engine
from ..control.calibration import FAST_PROCEDURE, Calibration, Procedure, run_calibration  # noqa: F401  (FAST_PROCEDURE: also re-exported)
from ..control.pid import Controller, Gains, Mission, fly, hold_and_release
from ..control.sensing import ImuConfig, MocapConfig, Sensors
from ..swarm import EVENT_BITS, Swarm
from ..vehicle import DEFAULT_VEHICLE, Vehicle

HOVER_Z = 1.0  # [m] set point height (the thesis flew at 0.6-0.8 m above its floor; any height works here)


@dataclass
class Setup:
    vehicle: Vehicle
    calib: Calibration
    seed: int

    @property
    def n(self) -> int:
        return self.calib.n


def setup(n: int = 20, seed: int = 1, vehicle: Vehicle | str = DEFAULT_VEHICLE, procedure: Procedure | None = None,
          heatsink: bool = False) -> Setup:
    v = vehicle if isinstance(vehicle, Vehicle) else Vehicle.load(vehicle)
    if heatsink:
        v = v.copy()
        v.p["thermal"]["heatsink"] = True
    calib = run_calibration(v, n_vehicles=n, variation_seed=seed, procedure=procedure or FAST_PROCEDURE)
    return Setup(v, calib, seed)


def _swarm(st: Setup, idx=None) -> tuple[Swarm, Calibration]:
    idx = np.arange(st.n) if idx is None else np.asarray(idx, int)
    s = Swarm(st.vehicle, n=st.n, mode="free", variation_seed=st.seed)  # same draws as the calibration
    if len(idx) != st.n:
        s = Swarm([st.vehicle] * len(idx), mode="free", params=[s.params(int(i)) for i in idx])
    return s, st.calib.subset(idx)


def _start(s: Swarm, calib: Calibration, rng, att_sigma: float, z0: float = HOVER_Z):
    n = s.n
    rpy = np.c_[rng.normal(0.0, att_sigma, (n, 2)), rng.uniform(-np.pi, np.pi, n)]
    hold_and_release(s, calib, np.tile([0.0, 0.0, z0], (n, 1)), attitude_rpy=rpy)
    return rpy


# ---------------------------------------------------------------------------- open loop
def open_loop_fall(st: Setup, seconds: float = 6.0, att_sigma: float = np.radians(1.0), rng_seed: int = 0,
                   below_margin: float = 0.005, tilt_limit: float = np.radians(45.0)) -> dict:
    """Trim drive, no feedback (sensors running, unused), released from a holder at 1 m with a small
    random attitude. Fall time as the thesis measures flight time (sec. 6.4): the time the vehicle
    stays above its initial height (here: until `below_margin` under it), minus 0.25 s. Also the
    time until the tilt exceeds `tilt_limit`."""
    rng = np.random.default_rng(rng_seed)
    s, calib = _swarm(st)
    _start(s, calib, rng, att_sigma)
    ctl = Controller(calib, setpoint=[0.0, 0.0, HOVER_Z], enabled=False)
    log = fly(s, ctl, seconds, Sensors(s.n, seed=rng_seed + 1))
    a = log.arrays()
    t = a["t"] - a["t"][0]
    tilt = np.arccos(np.clip(np.cos(a["euler"][:, :, 0]) * np.cos(a["euler"][:, :, 1]), -1, 1))
    # thesis metric (sec. 6.4): time above the initial height, minus 0.25 s
    below = a["pos"][:, :, 2] < HOVER_Z - below_margin
    fallen = below.any(0)
    t_fall = np.where(fallen, t[np.argmax(below, 0)] - 0.25, seconds)
    tipped = tilt > tilt_limit
    t_tilt = np.where(tipped.any(0), t[np.argmax(tipped, 0)], seconds)
    return {"t_fall": t_fall, "fallen": fallen, "mean": float(t_fall.mean()), "std": float(t_fall.std()),
            "t_tilt": t_tilt, "mean_tilt": float(t_tilt.mean())}


# ---------------------------------------------------------------------------- hover (+ gust)
def hover(st: Setup, seconds: float = 30.0, settle: float = 3.0, rng_seed: int = 0, att_sigma: float = np.radians(2.0),
          mocap: MocapConfig | None = None, gains: Gains | None = None, gust: float | None = 0.5,
          gust_hold: float = 4.0, imu: ImuConfig | None = None) -> dict:
    """Closed-loop hover at (0, 0, 1 m): `settle` s after release, then `seconds` s of hover over
    which the RMS errors are taken (under sensor noise). With `gust`, a wind step of that speed
    (world x for even agents, y for odd ones) follows the hover window, and the response is
    followed for `gust_hold` s."""
    rng = np.random.default_rng(rng_seed)
    s, calib = _swarm(st)
    _start(s, calib, rng, att_sigma)
    sp = np.array([0.0, 0.0, HOVER_Z])
    ctl = Controller(calib, gains, setpoint=sp)
    sens = Sensors(s.n, mocap, imu, seed=rng_seed + 1)
    t_release = float(s.time[0])
    t_gust = t_release + settle + seconds
    wind = np.zeros((s.n, 3))
    if gust:
        wind[0::2, 0] = gust
        wind[1::2, 1] = gust

    def tick(t, sw, c):
        if gust and t >= t_gust - 1e-9 and not np.any(sw._wind):
            sw.set_wind(wind)

    log = fly(s, ctl, settle, sens, on_tick=tick)
    s.reset_accumulators()
    log = fly(s, ctl, seconds + (gust_hold if gust else 0.0), sens, on_tick=tick, log=log)
    a = log.arrays()
    t = a["t"]
    w = (t >= t_release + settle) & (t < t_gust)
    err = a["pos"][w] - sp
    pos_rms = np.sqrt((err ** 2).sum(2).mean(0))
    att_rms = np.degrees(np.sqrt((a["euler"][w][:, :, :2] ** 2).sum(2).mean(0)))
    out = {"pos_rms": pos_rms, "att_rms": att_rms, "pos_axis_rms": np.sqrt((err ** 2).mean(0)),
           "events": s.events.copy(), "t": t, "log": a, "T_case_max": a["T_case"][w].max()}
    if gust:
        g = t >= t_gust
        e = np.linalg.norm(a["pos"][g] - sp, axis=2)
        tg = t[g] - t_gust
        out["gust_peak"] = e.max(0)
        out["gust_after_2s"] = e[tg >= 2.0].max(0)
        out["gust_err_before"] = np.linalg.norm(a["pos"][w][-1] - sp, axis=1)
    return out


# ---------------------------------------------------------------------------- waypoints
WAYPOINTS = np.array([[0.5, 0.0, 1.0], [0.5, 0.5, 1.0], [0.0, 0.5, 1.0], [0.0, 0.5, 1.5], [0.0, 0.0, 1.5]])


def waypoints(st: Setup, waypoints_m: np.ndarray = WAYPOINTS, budget: float = 60.0, rng_seed: int = 0,
              att_sigma: float = np.radians(2.0), mission: Mission | None = None) -> dict:
    """From a hover at (0, 0, 1 m): visit the waypoints (consecutive ones 0.5 m apart), then land.
    Success per agent: every waypoint reached (within tolerance for the hold time), landed on the
    ground (engine event `landed`) without a crash, within `budget` s."""
    rng = np.random.default_rng(rng_seed)
    s, calib = _swarm(st)
    _start(s, calib, rng, att_sigma)
    ms = mission or Mission(waypoints=waypoints_m)
    ctl = Controller(calib, setpoint=[0.0, 0.0, HOVER_Z], mission=ms)
    sens = Sensors(s.n, seed=rng_seed + 1)
    log = None
    t_end = float(s.time[0]) + budget
    t_done = np.full(s.n, np.nan)
    while float(s.time[0]) < t_end - 1e-9:
        log = fly(s, ctl, 2.0, sens, log=log)
        landed = (s.events & EVENT_BITS["landed"]) != 0
        newly = np.isnan(t_done) & (ctl.phase == Controller.OFF) & landed
        t_done[newly] = s.time[newly]
        if np.all(~np.isnan(t_done)):
            break
    a = log.arrays()
    crashed = (s.events & EVENT_BITS["crashed"]) != 0
    landed = (s.events & EVENT_BITS["landed"]) != 0
    reached = ctl.wp_index >= len(waypoints_m)
    ok = reached & landed & ~crashed & (ctl.phase == Controller.OFF)
    return {"success": ok, "reached": ctl.wp_index, "landed": landed, "crashed": crashed,
            "t_done": t_done - a["t"][0], "final_pos": s.pos.copy(), "log": a}


# ---------------------------------------------------------------------------- thermal
def thermal_hover(st: Setup, budget: float = 240.0, rng_seed: int = 0, limit: float = 80.0) -> dict:
    """Hover until a motor case reaches `limit` (the controller reads the case temperature and lands
    then); compares the time with the thermal model alone (engine.thermal_time_to_case_temp) at the
    hover's own RMS current and effective speed, from ambient."""
    rng = np.random.default_rng(rng_seed)
    s, calib = _swarm(st)
    _start(s, calib, rng, np.radians(1.0))
    ctl = Controller(calib, setpoint=[0.0, 0.0, HOVER_Z], case_guard=limit)
    sens = Sensors(s.n, seed=rng_seed + 1)
    t0 = float(s.time[0])
    t_hit = np.full(s.n, np.nan)
    s.reset_accumulators()
    log = None
    i_rms = np.zeros((s.n, 2))
    rpm = np.zeros((s.n, 2))
    while float(s.time[0]) < t0 + budget:
        log = fly(s, ctl, 0.5, sens, log=log)
        hot = np.isnan(t_hit) & (s.T_case.max(1) >= limit)
        if hot.any():  # RMS current and mean speed of the hover up to this moment
            m = s.means()
            t_hit[hot] = s.time[hot]
            i_rms[hot] = m["current_rms"][hot]
            rpm[hot] = m["mean_abs_theta_dot"][hot] * 30 / np.pi
        if np.all(~np.isnan(t_hit)):
            break
    pred = np.zeros(s.n)
    for i in range(s.n):  # one thermal ODE per agent (cheap, once per flight)
        if np.isnan(t_hit[i]):
            pred[i] = np.nan
            continue
        motor = int(np.argmax(s.T_case[i]))
        p = s.params(i)
        pred[i] = _engine.thermal_time_to_case_temp(p, float(i_rms[i, motor]), float(rpm[i, motor]), limit,
                                                    budget * 3, 0.01)
    # time since the motors started (the spin-up in the holder heats them too; reset put time at 0)
    return {"t_hit": t_hit, "predicted": pred, "i_rms": i_rms, "rpm": rpm, "log": log.arrays(),
            "phase": ctl.phase.copy(), "events": s.events.copy()}
