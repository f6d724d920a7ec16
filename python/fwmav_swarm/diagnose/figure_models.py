"""Figure predictors: the simulator's prediction of each summary figure (figures.py) for many candidate
vehicles at once (issue 13). Every prediction is simulated with the public engine from the figure's
`conditions`, batched in one Swarm per experiment over all vehicles that need it, and cached by the
engine parameters that experiment depends on (so candidates that only change, say, the ground contact
do not re-run the bench).

    from fwmav_swarm.diagnose import figure_models as fm
    pred = fm.predict([veh_a, veh_b], ["hover_current", "t46_rigid_lift_raw"])   # {name: (2,) array}

Experiments (units as in the figure file; docs/real-vehicle.md):
  hover       bench hover trim: whole vehicle clamped to the load cell, both wings alike, 23 Hz
              (Table 6.1), vb = 2.5 V, the vehicle's flight supply, current loop (sec. 6.2, as in flight
              and the calibration), cold motors, 0.6 s start-up then 6 beats averaged; the hover drive
              is where the mean lift equals the FLIGHT weight (flight_mass(), payload included), found by
              a power-law interpolation of a 4-drive sweep and a 2-drive refinement
              (benchmarks/real_vehicle/common.py, ported). hover_current = RMS current per motor,
              hover_effective_speed = mean |theta_dot| x 30/pi.
  thermal     the two-node thermal model (`_engine.thermal_time_to_case_temp`) at the hover's RMS current
              and effective speed from 25 degC: time to a case of 80 degC, without / with the heatsink
              (sec. 3.6.4-3.6.5); cooling: from that state with the drive off (I = 0, speed 0), time to
              within 2 degC of ambient (RK4 on `_engine.thermal_rates`, 0.05 s steps).
  peak        bench at 23 Hz, current loop: the lift at a 132 deg pk-pk stroke (the spring's deflection
              limit, sec. 5.2) over the 3.2 g weight of the figure's condition (Table 5.2's vehicle).
  t46         prescribed kinematics of Table 4.6 (21 Hz, 132 deg pk-pk flap, 45 deg pitch, one wing):
              mean lift per wing (raw and processed figures alike: the engine's mean force).
  t46_power   bench at 21 Hz, open-loop voltage drive, the vehicle's 17.5 V supply (Table 4.6's drives
              reach 7.2 V RMS = 10.2 V amplitude, beyond the 10 V bench supply), at the drive that gives
              a 132 deg stroke: mean electrical power per motor (Table 4.6's "input less inertial
              power"; the inertial power has zero mean over whole strokes).
  resonance   bench, 4.9 V RMS motor voltage (10 V supply, open loop), 18..24 Hz in 1 Hz steps: the
              frequency of the largest stroke (parabola through the three best).
  proof_mass  Table 3.2 / 3.3 rig: proof mass 5.57e-7 kg m^2 instead of the wing (no hub), 20 Hz,
              10 V supply, the table's RMS voltages; GM15 column without the spring. Amplitude pk-pk,
              RMS current, torque = I_pm x peak angular acceleration (eq. 3.2), efficiency = peak
              mechanical over peak electrical power (as checks/thesis.py check_table3_2), effective
              speed = mean |theta_dot| x 30/pi. The vehicle's own J_m and b_m (no refit).
  no_load     motor with gearbox, no spring and no load, 6 V DC: output shaft speed (Table 3.1 rating).
  damping     bench at the hover drive (current loop), uniform wind -/+0.5 m/s along body x, y, z
              standing in for the body moving through still air: -dF/dv of the mean load-cell force
              (benchmarks/real_vehicle/damping.py), mN/(m/s).
  mass        tether_weight_fraction = the tether's 0.35 g over the model's flight mass with the tether.
"""
from __future__ import annotations

import hashlib
import math
from typing import Callable

import numpy as np

from .. import _engine
from ..engine_params import to_engine_params
from ..motor_driver import BENCH_SUPPLY_V, DRIVER_NEUTRAL_V, vpp_for_motor_vrms
from ..swarm import Swarm
from ..vehicle import Vehicle

DT = 2.0e-4             # [s] engine substep (the diagnosis workflow's, diagnose.simulate.DIAGNOSE_DT)
HOVER_FREQ = 23.0       # [Hz] Table 6.1
SETTLE = 0.6            # [s] wing start-up before averaging (as benchmarks/real_vehicle/common.py)
BEATS = 6               # averaged wing beats (the last 2 also give the stroke)
STROKE_LIMIT = 132.0    # [deg] pk-pk, spring deflection limit (sec. 5.2) and Table 4.6's flap amplitude
PEAK_MASS = 3.2e-3      # [kg] peak_lift_to_weight's vehicle (Table 5.2: 3.2 g + 8.72 g payload = 116.9 mN)
T46_FREQ = 21.0         # [Hz] Table 4.6 rigid wing (sec. 2.4, Fig. 2.9-2.10)
T46_PITCH = 45.0        # [deg] pitch amplitude on the stoppers (sec. 2.4)
RES_VRMS = 4.9          # [V] rigid_wing_resonance_frequency's motor voltage
RES_FREQS = np.arange(18.0, 24.5, 1.0)
PM_FREQ = 20.0          # [Hz] Table 3.2
PM_INERTIA = 5.57e-7    # [kg m^2] Table 3.2 proof mass (t32_* conditions)
PM_VRMS = {"gm15": 4.53, "resonant": 4.70}
NO_LOAD_V = 6.0         # [V] Table 3.1 rating voltage
WIND = 0.5              # [m/s] damping probe
CASE_LIMIT = 80.0       # [degC] sec. 3.6.4
COOL_WITHIN = 2.0       # [K] sec. 3.6.4 "within 2 degC"
TETHER_MASS = 0.35e-3   # [kg] sec. 6.3
HORIZON = 3600.0        # [s] thermal runs stop here: a case that never reaches 80 degC is reported as 3600 s

# figure -> (experiment, unit the prediction is in). A figure file giving another unit is an error.
PREDICTORS: dict[str, tuple[str, str]] = {
    "hover_current": ("hover", "A"),
    "hover_effective_speed": ("hover", "rpm"),
    "hover_case_80c_time": ("thermal", "s"),
    "hover_heatsink_case_80c_time": ("thermal", "s"),
    "hover_cool_within_2c_time": ("cooling", "s"),
    "hover_heatsink_cool_within_2c_time": ("cooling", "s"),
    "peak_lift_to_weight": ("peak", "-"),
    "t46_rigid_lift_raw": ("t46", "mN"),
    "t46_rigid_lift_processed": ("t46", "mN"),
    "t46_rigid_power": ("t46_power", "W"),
    "rigid_wing_resonance_frequency": ("resonance", "Hz"),
    "t32_gm15_amplitude_pkpk": ("proof_mass", "deg"),
    "t32_gm15_irms": ("proof_mass", "A"),
    "t32_gm15_torque": ("proof_mass", "N*mm"),
    "t32_gm15_efficiency": ("proof_mass", "%"),
    "t32_resonant_amplitude_pkpk": ("proof_mass", "deg"),
    "t32_resonant_irms": ("proof_mass", "A"),
    "t32_resonant_torque": ("proof_mass", "N*mm"),
    "t32_resonant_efficiency": ("proof_mass", "%"),
    "t33_gm15_gearmotor_effective_speed": ("proof_mass", "rpm"),
    "t33_resonant_effective_speed": ("proof_mass", "rpm"),
    "motor_no_load_speed": ("no_load", "rpm"),
    "damping_forward_x": ("damping", "mN/(m/s)"),
    "damping_lateral_y": ("damping", "mN/(m/s)"),
    "damping_vertical_z": ("damping", "mN/(m/s)"),
    "tether_weight_fraction": ("mass", "%"),
}

_INPUT = "an input of the model, not a prediction: "
_FLIGHT = ("the flight with its controller, tether interaction and wear (sec. 6.3-6.5); a simulator without "
           "the tether and the 2015 calibration reproduces it only in part, so it is not scored")
NOT_SIMULATED: dict[str, str] = {
    "t32_gm15_vrms": _INPUT + "the proof-mass drive is set to this RMS voltage",
    "t32_resonant_vrms": _INPUT + "the proof-mass drive is set to this RMS voltage",
    "t33_resonant_power_density": "derived in the thesis from torque, speed and actuator mass: scoring it would count "
                                  "t32_resonant_torque and t33_resonant_effective_speed twice",
    "t33_gm15_gearmotor_power_density": "derived in the thesis from torque, speed and mass: counts the GM15 torque and "
                                        "speed twice",
    "resonant_efficiency_40pct_amplitude_pkpk": "initial experiment set read from a sweep figure; its drive is not printed",
    "resonant_max_mech_power_17hz": "initial experiment set; the drive of the maximum is not printed",
    "gm15_max_mech_power_17hz": "initial experiment set; the drive of the maximum is not printed",
    "motor_unloaded_current_6v": _INPUT + "actuator.unloaded_current is this figure and the output friction is built "
                                 "to reproduce it exactly (engine_params.motor_friction)",
    "gearbox_added_current_3v": _INPUT + "actuator.gearbox_current is this figure (engine_params.motor_friction)",
    "t46_twist_v1_lift_processed": "flexible Twist v1 wing: not the model's rigid wing; its amplitude is not printed",
    "t46_twist_v1_lift_raw": "flexible Twist v1 wing: not the model's rigid wing; its amplitude is not printed",
    "t46_twist_v1_power": "flexible Twist v1 wing: not the model's rigid wing; its amplitude is not printed",
    "t46_twist_v2_lift_processed": "flexible Twist v2 wing: not the model's rigid wing; its amplitude is not printed",
    "t46_twist_v2_lift_raw": "flexible Twist v2 wing: not the model's rigid wing; its amplitude is not printed",
    "t46_twist_v2_power": "flexible Twist v2 wing: not the model's rigid wing; its amplitude is not printed",
    "t44_rigid_lift_per_input_power": "fit slope of an earlier system without the shaft bearing (sec. 4.6.4)",
    "total_mass": _INPUT + "body.total_mass is this figure (Table 6.1); what it includes is the question the "
                  "payload candidates ask",
    "damper_mass_each": _INPUT + "dampers.mass_each",
    "marker_mass_each": _INPUT + "payload.marker_mass_each",
    "tether_mass": _INPUT + "payload.tether_mass",
    "heatsink_mass_each": _INPUT + "thermal.heatsink_mass_each (on each motor's body position when thermal.heatsink is "
                          "on); the heatsink figures are bench runs at the hover point, where the mass does not enter",
    "rigid_wing_assembly_mass": "includes base, flexure, offset and stopper, which the model holds as hub_inertia, not "
                                "as a mass",
    "resonant_actuator_mass": "the actuator's mass is part of body.total_mass, not a separate model quantity",
    "pitch_oscillation_no_dampers": "free flight without dampers at an unprinted stroke and mass; " + _FLIGHT,
    "open_loop_flight_time": _FLIGHT,
    "roll_pd_flight_time": _FLIGHT,
    "roll_pitch_flight_time": _FLIGHT,
    "full_pid_flight_time": _FLIGHT,
    "full_pid_longest_flight": _FLIGHT,
    "open_loop_roll_mse": _FLIGHT + "; unit not printed",
    "open_loop_pitch_mse": _FLIGHT + "; unit not printed",
    "full_pid_roll_mse": _FLIGHT,
    "full_pid_pitch_mse": _FLIGHT,
}

_CACHE: dict[tuple[str, str], dict[str, float]] = {}
_FIELDS = None
# engine fields that cannot act on a clamped vehicle (ground contact only in free flight; the load cell
# force of a clamped body holds no body inertia term and gravity is tared). Every experiment here is clamped.
_BENCH_IRRELEVANT = {f for f in _engine.PARAM_FIELDS                 # clamped: the body does not move
                     if f.startswith(("ground_", "body_")) or f in ("crash_speed", "contact_points", "n_contacts")}


def clear_cache() -> None:
    _CACHE.clear()


def _key(P, extra=()) -> str:
    global _FIELDS
    if _FIELDS is None:
        _FIELDS = sorted(a for a in dir(P) if not a.startswith("_") and not callable(getattr(P, a)))
    h = hashlib.sha1()
    for f in _FIELDS:
        if f in _BENCH_IRRELEVANT:
            continue
        x = getattr(P, f)
        h.update(f.encode())
        h.update(np.asarray(x, dtype=float).tobytes())
    h.update(np.asarray(extra, dtype=float).tobytes())
    return h.hexdigest()


def _weight(v: Vehicle) -> float:
    return v.flight_mass() * v.p["environment"]["gravity"]


def _bench(params: list, vpp: np.ndarray, freq: float, current_loop: bool, wind: np.ndarray | None = None,
           settle: float = SETTLE, beats: int = BEATS) -> dict:
    """One Swarm of bench runs: params[i] at driver amplitude vpp[i] (V pk-pk, vb 2.5 V), cold start.
    Returns per run: lift [N] (both wings), wing force [N] per wing z, current [A RMS, left], rpm,
    stroke [deg pk-pk, left, last 2 beats], p_elec [W, left motor], lc_force (N, 3) [N]."""
    s = Swarm(None, params=list(params), dt=DT)
    s.set_drive(vpp=np.asarray(vpp, float)[:, None], vb=DRIVER_NEUTRAL_V, freq=freq, phase=0.0,
                current_loop=current_loop)
    if wind is not None:
        s.set_wind(wind)
    nb = int(round(1.0 / (freq * DT)))
    s.step(int(round(settle / DT)))
    s.reset_accumulators()
    s.step((beats - 2) * nb)
    snaps = s.step_sampled(2 * nb, list(range(1, 2 * nb + 1)))
    th = snaps.theta[:, :, 0]
    m = s.means()
    return {"lift": m["lc_force"][:, 2].copy(), "lc_force": m["lc_force"].copy(),
            "current": m["current_rms"][:, 0].copy(), "rpm": m["mean_abs_theta_dot"][:, 0] * 30.0 / math.pi,
            "stroke": np.degrees(th.max(0) - th.min(0)), "p_elec": m["p_elec"][:, 0].copy(),
            "diverged": s.diverged.copy()}


def _solve_power_law(x: np.ndarray, y: np.ndarray, target: float) -> float:
    """x where a piecewise power law through the points (x ascending, y > 0) reaches target."""
    lx, ly = np.log(x), np.log(np.maximum(y, 1e-12))
    lt = math.log(target)
    order = np.argsort(ly)
    lx, ly = lx[order], ly[order]
    if lt <= ly[0]:
        i = 0
    elif lt >= ly[-1]:
        i = len(ly) - 2
    else:
        i = int(np.searchsorted(ly, lt) - 1)
    i = min(max(i, 0), len(ly) - 2)
    if ly[i + 1] == ly[i]:
        return float(math.exp(lx[i]))
    return float(math.exp(lx[i] + (lt - ly[i]) * (lx[i + 1] - lx[i]) / (ly[i + 1] - ly[i])))


def _interp2(x: np.ndarray, y: np.ndarray, x0: float) -> float:
    """Linear through two points (extrapolates); NaN if the points coincide in x."""
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))) or x[1] == x[0]:
        return math.nan
    return float(y[0] + (x0 - x[0]) * (y[1] - y[0]) / (x[1] - x[0]))


def _drive_at(xs: np.ndarray, drives: np.ndarray, target: float, fallback: float) -> float:
    """Drive where the quantity xs (at the two drives) reaches target: linear between the two, kept
    within a factor 1.5 of them (else the power-law estimate `fallback`)."""
    v = _interp2(xs, drives, target)
    if not math.isfinite(v) or not (drives.min() / 1.5 <= v <= drives.max() * 1.5):
        v = fallback
    return v


# ------------------------------------------------------------------ experiments (each: list of vehicles -> rows)
def _run_hover(vs: list[Vehicle]) -> list[dict]:
    """Hover trim and the stroke-limit lift at 23 Hz (current loop), in two batched calls."""
    W = np.array([_weight(v) for v in vs])
    P = [to_engine_params(v, "bench") for v in vs]
    guess = 0.845 * (W / 0.0314) ** 0.72            # 3.2 g hover drive 0.845 V (docs/real-vehicle-evidence.md)
    grid = np.clip(guess[:, None] * np.array([0.75, 1.2, 2.0, 3.2])[None, :], 0.05, 5.0)
    ng = grid.shape[1]
    r = _bench([p for p in P for _ in range(ng)], grid.ravel(), HOVER_FREQ, True)
    lift, stroke = r["lift"].reshape(-1, ng), r["stroke"].reshape(-1, ng)
    vh = np.array([_solve_power_law(grid[i], lift[i], W[i]) for i in range(len(vs))])
    vs132 = np.array([_solve_power_law(grid[i], stroke[i], STROKE_LIMIT) for i in range(len(vs))])
    fine = np.stack([vh * 0.97, vh * 1.03, vs132 * 0.98, vs132 * 1.02], 1).clip(0.05, 5.0)
    r2 = _bench([p for p in P for _ in range(4)], fine.ravel(), HOVER_FREQ, True)
    out = []
    for i in range(len(vs)):
        sl = slice(4 * i, 4 * i + 2)
        v_h = _drive_at(r2["lift"][sl], fine[i, :2], W[i], float(vh[i]))
        row = {"vpp": v_h}
        for k in ("current", "rpm", "stroke", "p_elec"):
            row[k] = _interp2(fine[i, :2], r2[k][sl], v_h)
        s2 = slice(4 * i + 2, 4 * i + 4)
        v_p = _drive_at(r2["stroke"][s2], fine[i, 2:], STROKE_LIMIT, float(vs132[i]))
        row["peak_lift"] = _interp2(fine[i, 2:], r2["lift"][s2], v_p)
        # a hover beyond the driver's 5 V input span, or a diverged run, has no operating point
        row["ok"] = bool(0.0 < v_h <= 5.0 and all(math.isfinite(row[k]) for k in ("current", "rpm"))
                         and not (r["diverged"][ng * i:ng * (i + 1)].any() or r2["diverged"][4 * i:4 * i + 4].any()))
        out.append(row)
    return out


def _hover_key(v: Vehicle) -> str:
    return _key(to_engine_params(v, "bench"), [_weight(v)])


def _run_t46(vs: list[Vehicle]) -> list[dict]:
    spb = 240
    s = Swarm(vs, mode="prescribed", dt=1.0 / (T46_FREQ * spb))
    s.set_prescribed(T46_FREQ, math.radians(STROKE_LIMIT / 2), math.radians(T46_PITCH), 2.0)
    s.reset()
    s.step(spb)
    s.reset_accumulators()
    s.step(3 * spb)
    m = s.means()
    return [{"lift": float(x)} for x in m["wing_force"][:, :, 2].mean(1)]


def _t46_key(v: Vehicle) -> str:
    return _key(to_engine_params(v, "prescribed"))


def _bench_supply(v: Vehicle):
    p = to_engine_params(v, "bench")
    p.V_supply = BENCH_SUPPLY_V
    return p


def _run_t46_power(vs: list[Vehicle]) -> list[dict]:
    P = [to_engine_params(v, "bench") for v in vs]   # flight supply: Table 4.6's 7.2 V RMS exceeds 10 V
    grid = np.array([1.5, 2.5, 3.5, 4.8])
    r = _bench([p for p in P for _ in grid], np.tile(grid, len(vs)), T46_FREQ, False)
    S = r["stroke"].reshape(-1, len(grid))
    v1 = np.array([_solve_power_law(grid, S[i], STROKE_LIMIT) for i in range(len(vs))])
    fine = np.stack([v1 * 0.98, v1 * 1.02], 1).clip(0.05, 5.0)
    r2 = _bench([p for p in P for _ in range(2)], fine.ravel(), T46_FREQ, False)
    out = []
    for i in range(len(vs)):
        sl = slice(2 * i, 2 * i + 2)
        v_p = _drive_at(r2["stroke"][sl], fine[i], STROKE_LIMIT, float(v1[i]))
        out.append({"p_elec": _interp2(fine[i], r2["p_elec"][sl], v_p), "vpp": v_p})
    return out


def _supply_key(v: Vehicle) -> str:
    return _key(_bench_supply(v))


def _run_resonance(vs: list[Vehicle]) -> list[dict]:
    P = [_bench_supply(v) for v in vs]
    vpp = vpp_for_motor_vrms(RES_VRMS, BENCH_SUPPLY_V)
    nf = len(RES_FREQS)
    out_s = np.empty((len(vs), nf))
    for j, f in enumerate(RES_FREQS):   # one Swarm per frequency (drive frequency is per vehicle, but the
        r = _bench(P, np.full(len(vs), vpp), float(f), False, beats=4)   # substep count per beat differs)
        out_s[:, j] = r["stroke"]
    out = []
    for i in range(len(vs)):
        k = int(np.clip(np.argmax(out_s[i]), 1, nf - 2))
        y0, y1, y2 = out_s[i, k - 1:k + 2]
        den = y0 - 2 * y1 + y2
        off = 0.5 * (y0 - y2) / den if den < 0 else 0.0
        out.append({"f_res": float(RES_FREQS[k] + np.clip(off, -1.0, 1.0))})
    return out


def _pm_params(v: Vehicle, col: str):
    p = to_engine_params(v, "bench", "proof_mass", PM_INERTIA)
    p.hub_inertia = 0.0      # the proof mass replaces the wing assembly (as checks/thesis.py)
    p.V_supply = BENCH_SUPPLY_V
    if col == "gm15":
        p.K_s = 0.0
    return p


def _run_proof_mass(vs: list[Vehicle]) -> list[dict]:
    cols = ("gm15", "resonant")
    P = [_pm_params(v, c) for v in vs for c in cols]
    s = Swarm(None, params=P, dt=DT)
    vpp = np.array([vpp_for_motor_vrms(PM_VRMS[c], BENCH_SUPPLY_V) for _ in vs for c in cols])
    s.set_drive(vpp=vpp[:, None], vb=DRIVER_NEUTRAL_V, freq=PM_FREQ, phase=0.0)
    s.step(int(round(0.4 / DT)))
    s.reset_accumulators()
    n = int(round(4 / PM_FREQ / DT))
    snaps = s.step_sampled(n, list(range(2, n + 1, 2)))
    t, th = snaps.time[:, 0], snaps.theta[:, :, 0]
    m = s.means()
    w = 2 * math.pi * PM_FREQ
    # harmonic fit (mean + 5 harmonics) of the flap angle: amplitude, peak acceleration and velocity
    X = [np.ones_like(t)]
    for k in range(1, 6):
        X += [np.sin(k * w * t), np.cos(k * w * t)]
    X = np.stack(X, 1)
    coef = np.linalg.lstsq(X, th, rcond=None)[0]
    tt = t[0] + np.linspace(0.0, 1.0 / PM_FREQ, 721)
    th_f = np.ones((tt.size, 1)) * coef[0]
    om_f = np.zeros((tt.size, th.shape[1]))
    al_f = np.zeros((tt.size, th.shape[1]))
    for k in range(1, 6):
        a, b = coef[2 * k - 1], coef[2 * k]
        sk, ck = np.sin(k * w * tt)[:, None], np.cos(k * w * tt)[:, None]
        th_f = th_f + a * sk + b * ck
        om_f += k * w * (a * ck - b * sk)
        al_f += -(k * w) ** 2 * (a * sk + b * ck)
    vrms = np.array([PM_VRMS[c] for _ in vs for c in cols])
    irms = m["current_rms"][:, 0]
    amp = np.degrees(th_f.max(0) - th_f.min(0))
    torque = PM_INERTIA * np.abs(al_f).max(0)
    P_mech = PM_INERTIA * al_f * om_f
    eff = 100.0 * P_mech.max(0) / (2.0 * vrms * irms)
    rpm = m["mean_abs_theta_dot"][:, 0] * 30.0 / math.pi
    out = []
    for i in range(len(vs)):
        row = {}
        for j, c in enumerate(cols):
            q = 2 * i + j
            row.update({f"{c}_amp": amp[q], f"{c}_irms": irms[q], f"{c}_torque": 1e3 * torque[q],
                        f"{c}_eff": eff[q], f"{c}_rpm": rpm[q]})
        out.append(row)
    return out


def _pm_key(v: Vehicle) -> str:
    return _key(_pm_params(v, "resonant"))


def _nl_params(v: Vehicle):
    p = to_engine_params(v, "bench", "proof_mass", 0.0)
    p.hub_inertia, p.K_s = 0.0, 0.0
    return p


def _run_no_load(vs: list[Vehicle]) -> list[dict]:
    s = Swarm(None, params=[_nl_params(v) for v in vs], dt=DT)
    s.set_voltage(np.full((len(vs), 2), NO_LOAD_V))
    s.step(int(round(0.3 / DT)))
    s.reset_accumulators()
    s.step(int(round(0.1 / DT)))
    m = s.means()
    return [{"rpm": float(x * 30.0 / math.pi)} for x in m["mean_abs_theta_dot"][:, 0]]


def _nl_key(v: Vehicle) -> str:
    return _key(_nl_params(v))


def _run_damping(vs: list[Vehicle], vpp: list[float]) -> list[dict]:
    P = [to_engine_params(v, "bench") for v in vs]
    params, drives, wind = [], [], []
    for p, u in zip(P, vpp):
        for axis in range(3):
            for sign in (-1.0, 1.0):
                w = np.zeros(3)
                w[axis] = -sign * WIND            # wind -v == body moving +v
                params.append(p)
                drives.append(u)
                wind.append(w)
    r = _bench(params, np.array(drives), HOVER_FREQ, True, wind=np.array(wind))
    F = r["lc_force"]
    out = []
    for i in range(len(vs)):
        row = {}
        for axis in range(3):
            im, ip = 6 * i + 2 * axis, 6 * i + 2 * axis + 1
            row["xyz"[axis]] = -1e3 * (F[ip, axis] - F[im, axis]) / (2 * WIND)
        out.append(row)
    return out


def _thermal_params(v: Vehicle, heatsink: bool):
    p = to_engine_params(v, "bench")
    p.heatsink = int(heatsink)
    return p


def _time_to_80(v: Vehicle, current: float, rpm: float, heatsink: bool) -> float:
    t = _engine.thermal_time_to_case_temp(_thermal_params(v, heatsink), float(current), float(rpm),
                                          CASE_LIMIT, HORIZON, 0.01)
    return float(t) if t >= 0 else HORIZON


def _cooling_time(v: Vehicle, current: float, rpm: float, heatsink: bool, dt: float = 0.05) -> float:
    """Heat at (current, rpm) from ambient until the case reaches 80 degC, then drive off: time until the
    case is within 2 degC of ambient."""
    p = _thermal_params(v, heatsink)
    rates = _engine.thermal_rates

    def rk4(Tw, Tc, I, n):
        a1, b1 = rates(p, I, n, Tw, Tc)
        a2, b2 = rates(p, I, n, Tw + 0.5 * dt * a1, Tc + 0.5 * dt * b1)
        a3, b3 = rates(p, I, n, Tw + 0.5 * dt * a2, Tc + 0.5 * dt * b2)
        a4, b4 = rates(p, I, n, Tw + dt * a3, Tc + dt * b3)
        return Tw + dt / 6 * (a1 + 2 * a2 + 2 * a3 + a4), Tc + dt / 6 * (b1 + 2 * b2 + 2 * b3 + b4)
    Tw = Tc = p.T_amb
    t = 0.0
    while Tc < CASE_LIMIT:
        Tw, Tc = rk4(Tw, Tc, float(current), float(rpm))
        t += dt
        if t > HORIZON:
            return HORIZON
    t = 0.0
    while Tc > p.T_amb + COOL_WITHIN:
        Tw, Tc = rk4(Tw, Tc, 0.0, 0.0)
        t += dt
        if t > HORIZON:
            return HORIZON
    return t


# experiment -> (key function, runner)
_EXPERIMENTS: dict[str, tuple[Callable, Callable]] = {
    "hover": (_hover_key, _run_hover),
    "t46": (_t46_key, _run_t46),
    "t46_power": (lambda v: _key(to_engine_params(v, "bench")), _run_t46_power),
    "resonance": (_supply_key, _run_resonance),
    "proof_mass": (_pm_key, _run_proof_mass),
    "no_load": (_nl_key, _run_no_load),
}


def _rows(exp: str, vs: list[Vehicle], progress=None) -> list[dict]:
    """Rows of one experiment for every vehicle, simulating only the ones not cached, in one batch."""
    keyf, run = _EXPERIMENTS[exp]
    keys = [keyf(v) for v in vs]
    pending = {}
    for k, v in zip(keys, vs):
        if (exp, k) not in _CACHE and k not in pending:
            pending[k] = v
    if pending:
        if progress:
            progress(f"simulating {exp} for {len(pending)} vehicles in one batch")
        rows = run(list(pending.values()))
        for k, r in zip(pending, rows):
            _CACHE[(exp, k)] = r
    return [_CACHE[(exp, k)] for k in keys]


def experiments_for(names) -> set[str]:
    return {PREDICTORS[n][0] for n in names}


def predict(vehicles: list[Vehicle], names, progress=None) -> dict[str, np.ndarray]:
    """Prediction of each named figure (in PREDICTORS' unit) for every vehicle: {name: (V,) array}.
    NaN where a vehicle diverged."""
    names = list(names)
    unknown = [n for n in names if n not in PREDICTORS]
    if unknown:
        raise ValueError(f"no predictor for figure(s) {', '.join(unknown)}; simulated figures: "
                         f"{', '.join(PREDICTORS)}")
    exps = experiments_for(names)
    V = len(vehicles)
    out = {n: np.full(V, np.nan) for n in names}
    need_hover = exps & {"hover", "thermal", "cooling", "peak", "damping"}
    hov = _rows("hover", vehicles, progress) if need_hover else None
    for n in names:
        exp = PREDICTORS[n][0]
        for i, v in enumerate(vehicles):
            h = hov[i] if hov else None
            if h is not None and not h["ok"] and exp in ("hover", "thermal", "cooling", "peak", "damping"):
                continue
            if n == "hover_current":
                out[n][i] = h["current"]
            elif n == "hover_effective_speed":
                out[n][i] = h["rpm"]
            elif n in ("hover_case_80c_time", "hover_heatsink_case_80c_time"):
                out[n][i] = _time_to_80(v, h["current"], h["rpm"], "heatsink" in n)
            elif n in ("hover_cool_within_2c_time", "hover_heatsink_cool_within_2c_time"):
                ck = ("cooling", _hover_key(v) + str(int("heatsink" in n)))
                if ck not in _CACHE:
                    _CACHE[ck] = {"t": _cooling_time(v, h["current"], h["rpm"], "heatsink" in n)}
                out[n][i] = _CACHE[ck]["t"]
            elif n == "peak_lift_to_weight":
                out[n][i] = h["peak_lift"] / (PEAK_MASS * v.p["environment"]["gravity"])
            elif n == "tether_weight_fraction":
                m = v.flight_mass() + (0.0 if v.p["payload"]["tether_attached"] else TETHER_MASS)
                out[n][i] = 100.0 * TETHER_MASS / m
    if "t46" in exps:
        rows = _rows("t46", vehicles, progress)
        for n in ("t46_rigid_lift_raw", "t46_rigid_lift_processed"):
            if n in out:
                out[n][:] = [1e3 * r["lift"] for r in rows]
    if "t46_power" in exps:
        out["t46_rigid_power"][:] = [r["p_elec"] for r in _rows("t46_power", vehicles, progress)]
    if "resonance" in exps:
        out["rigid_wing_resonance_frequency"][:] = [r["f_res"] for r in _rows("resonance", vehicles, progress)]
    if "proof_mass" in exps:
        rows = _rows("proof_mass", vehicles, progress)
        m = {"amplitude_pkpk": "amp", "irms": "irms", "torque": "torque", "efficiency": "eff"}
        for n in names:
            if n.startswith("t32_"):
                col = "gm15" if n.startswith("t32_gm15") else "resonant"
                q = m[n.split(f"t32_{col}_")[1]]
                out[n][:] = [r[f"{col}_{q}"] for r in rows]
            elif n == "t33_gm15_gearmotor_effective_speed":
                out[n][:] = [r["gm15_rpm"] for r in rows]
            elif n == "t33_resonant_effective_speed":
                out[n][:] = [r["resonant_rpm"] for r in rows]
    if "no_load" in exps:
        out["motor_no_load_speed"][:] = [r["rpm"] for r in _rows("no_load", vehicles, progress)]
    if "damping" in exps:
        keys = [("damping", _hover_key(v)) for v in vehicles]
        pending = {}
        for i, k in enumerate(keys):
            if k not in _CACHE and k not in pending and hov[i]["ok"]:
                pending[k] = i
        if pending:
            if progress:
                progress(f"simulating damping for {len(pending)} vehicles in one batch")
            rows = _run_damping([vehicles[i] for i in pending.values()], [hov[i]["vpp"] for i in pending.values()])
            for k, r in zip(pending, rows):
                _CACHE[k] = r
        for i, k in enumerate(keys):
            if k in _CACHE:
                for n, ax in (("damping_forward_x", "x"), ("damping_lateral_y", "y"), ("damping_vertical_z", "z")):
                    if n in out:
                        out[n][i] = _CACHE[k][ax]
    return out


def check_units(figs) -> None:
    """Raises ValueError naming the figure file and figure if a predicted figure's unit differs."""
    for f in figs:
        if f.name in PREDICTORS and f.unit != PREDICTORS[f.name][1]:
            raise ValueError(f"{getattr(figs, 'path', '?')}: figure {f.name!r}, key 'unit': expected "
                             f"{PREDICTORS[f.name][1]!r} (the predictor's unit), got {f.unit!r}")


def status(fig) -> str:
    """'simulated', or the reason the figure is not simulated / not scored."""
    if fig.name in PREDICTORS:
        return "simulated"
    if not fig.scorable:
        return "model-derived: comparison only, never scored"
    return NOT_SIMULATED.get(fig.name, "no predictor: the figure's conditions are not an experiment the simulator runs")
