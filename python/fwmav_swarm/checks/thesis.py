"""Thesis reproduction checks (`fwmav-swarm validate`).

Every check simulates with the batched engine (or evaluates the engine's own functions) and
compares with a number printed in the thesis (../shared/seed, indexed in MODEL_REFERENCE.md):

    aero_coefficients      Dickinson C_L, C_D and C_rot of the engine vs the fits in Python (sec. 2.3)
    beta_planform          r1_hat, p, q for r2_hat = 0.5 (eq. 4.4-4.6, Fig. 4.6)
    prescribed_lift        mean lift per wing, rigid wing, 21 Hz, 132 deg, +-45 deg pitch (Table 4.6)
    resonance_sweep        bench frequency sweep vs eq. 2.6 (sec. 2.2, 4.7, Table 6.1)
    table3.2_proof_mass    fit of J_m, b_m and the proof mass to Table 3.2 (sec. 3.4, eq. 3.1-3.2)
    thermal_case_80C       time for the case to reach 80 degC at hover, with and without heatsink (sec. 3.6)
    pitch_oscillation      free-flight body pitch oscillation with and without dampers (sec. 5.4)

`run_checks()` returns one or more `CheckResult` per check. Vehicles are batched: every check builds
at most a few `Swarm`s, each holding all of its cases (frequencies, candidates, configurations).
Nothing here is tuned to the thesis's numbers; where the model cannot reproduce a number, the
result fails and its `detail` says why.
"""
from __future__ import annotations

import math
from typing import Callable

import numpy as np

from .. import _engine
from ..engine_params import to_engine_params
from ..swarm import DEFAULT_DT, Swarm, euler_zyx
from ..vehicle import BENCH_VEHICLE, Vehicle, beta_planform
from ..diagnose.figures import load_figures
from .result import CheckResult, absolute, relative
from ..motor_driver import BENCH_SUPPLY_V, DRIVER_NEUTRAL_V, vpp_for_motor_vrms



# ---------------------------------------------------------------------------- helpers
def _harmonics(t: np.ndarray, f: float, nh: int) -> np.ndarray:
    w = 2.0 * math.pi * f
    cols = [np.ones_like(t)]
    for k in range(1, nh + 1):
        cols += [np.cos(k * w * t), np.sin(k * w * t)]
    return np.stack(cols, -1)


def _harmonic_fit(t: np.ndarray, y: np.ndarray, f: float, nh: int = 5) -> np.ndarray:
    """Least-squares Fourier series at the drive frequency: y (n_t, n_series) -> coefficients."""
    coef, *_ = np.linalg.lstsq(_harmonics(t, f, nh), y, rcond=None)
    return coef


def _harmonic_eval(coef: np.ndarray, t: np.ndarray, f: float, deriv: int = 0) -> np.ndarray:
    """Evaluates the fitted series (or its first/second time derivative) at t."""
    nh = (coef.shape[0] - 1) // 2
    w = 2.0 * math.pi * f
    out = np.zeros((t.size,) + coef.shape[1:])
    if deriv == 0:
        out += coef[0]
    for k in range(1, nh + 1):
        a, b = coef[2 * k - 1], coef[2 * k]
        c, s = np.cos(k * w * t)[:, None], np.sin(k * w * t)[:, None]
        kw = k * w
        if deriv == 0:
            out += a * c + b * s
        elif deriv == 1:
            out += kw * (-a * s + b * c)
        else:
            out += -kw * kw * (a * c + b * s)
    return out


def _peak_frequency(f: np.ndarray, y: np.ndarray, minimum: bool = False) -> float:
    """Frequency of the maximum (or minimum) of y(f), refined by a parabola through 3 points."""
    yy = -y if minimum else y
    k = int(np.argmax(yy))
    if 0 < k < len(f) - 1:
        y0, y1, y2 = yy[k - 1], yy[k], yy[k + 1]
        den = y0 - 2 * y1 + y2
        if den < 0:
            return float(f[k] + 0.5 * (y0 - y2) / den * (f[1] - f[0]))
    return float(f[k])


# ---------------------------------------------------------------------------- 1. coefficients
def check_aero_coefficients() -> list[CheckResult]:
    """C_L, C_D (Dickinson, Lehmann & Sane 1999) and C_rot (Sane & Dickinson 2002) of the engine,
    against the published fits evaluated here independently (alpha in degrees)."""
    angles = [0.0, 45.0, 90.0]
    cl_py = [0.225 + 1.58 * math.sin(math.radians(2.13 * a - 7.20)) for a in angles]
    cd_py = [1.92 - 1.55 * math.cos(math.radians(2.04 * a - 9.82)) for a in angles]
    cl_en = [_engine.lift_coefficient(math.radians(a)) for a in angles]
    cd_en = [_engine.drag_coefficient(math.radians(a)) for a in angles]
    x0s = [0.0, 0.15, 0.25]
    cr_py = [math.pi * (0.75 - x) for x in x0s]
    cr_en = [_engine.rotational_coefficient(x) for x in x0s]
    tol = 1e-9

    def res(name, en, py, at, where, unit="-"):
        err = max(abs(a - b) for a, b in zip(en, py))
        detail = (f"engine vs Python at {where}: " + ", ".join(f"{a:.5f}/{b:.5f}" for a, b in zip(en, py))
                  + f"; max |difference| {err:.1e}")
        return CheckResult(name, float(en[at]), float(py[at]), f"±{tol:g} at every point", unit, err <= tol, detail)

    return [
        res("aero_CL_45deg", cl_en, cl_py, 1, "alpha = 0, 45, 90 deg (C_L = 0.225 + 1.58 sin(2.13 a - 7.20))"),
        res("aero_CD_90deg", cd_en, cd_py, 2, "alpha = 0, 45, 90 deg (C_D = 1.92 - 1.55 cos(2.04 a - 9.82))"),
        res("aero_Crot_x0_0", cr_en, cr_py, 0, "x0_hat = 0, 0.15, 0.25 (C_rot = pi (0.75 - x0_hat))"),
    ]


# ---------------------------------------------------------------------------- 2. beta planform
def check_beta_planform() -> list[CheckResult]:
    """Eq. 4.4-4.6 at r2_hat = 0.5 against the values printed in Fig. 4.6 (4 decimals)."""
    r1, p, q = beta_planform(0.5)
    d = "fwmav_swarm.beta_planform(0.5); Fig. 4.6 prints r1 = 0.4291, p = 1.1664, q = 1.5519"
    return [
        absolute("beta_r1_hat", r1, 0.4291, 5e-4, "-", d, "±5e-4"),
        absolute("beta_p", p, 1.1664, 5e-4, "-", d, "±5e-4"),
        absolute("beta_q", q, 1.5519, 5e-4, "-", d, "±5e-4"),
    ]


# ---------------------------------------------------------------------------- 3. prescribed lift
LIFT_TABLE_4_6 = 79.899188e-3   # [N] simulated mean lift per wing, rigid wing (Table 4.6)
DRAG_TABLE_4_6 = 114.570124e-3  # [N] simulated drag per wing (Table 4.6)
POWER_TABLE_4_6 = 1.122889      # [W] simulated aerodynamic power per wing (Table 4.6)
PITCH_KAPPA = 2.0  # tanh sharpness of the prescribed pitch reversal (see check_prescribed_lift)


def _flip_fraction(kappa: float, level: float = 0.9) -> float:
    """Fraction of each half-stroke during which |phi| < level * Phi for phi = Phi tanh(k cos)/tanh k."""
    c = math.atanh(level * math.tanh(kappa)) / kappa
    return 2.0 / math.pi * math.asin(min(c, 1.0))


def check_prescribed_lift() -> list[CheckResult]:
    """Table 4.6 / Fig. 2.9: rigid wing, 21 Hz, 132 deg pk-pk flap, +-45 deg pitch (the stopper angle).

    The pitch reversal is prescribed as phi = 45 deg tanh(kappa cos 2 pi f t) / tanh(kappa) with
    kappa = 2, chosen on physical grounds and not fitted to the table: each flip between +-90 % of
    the stopper angle then takes 46 % of a half-stroke (0.23 of the wing beat, about a quarter
    beat), a smooth, symmetric reversal like the Drosophila-like measured kinematics of Fig. 2.4
    ("rotation only slightly delayed"). kappa = 1 and 3 are simulated in the same batch and reported.
    The vehicle's own d_w (35 mm) is used; Table 4.6 used 38 mm (sec. 4.7), which raises lift."""
    v = Vehicle.load(BENCH_VEHICLE)
    f, amp, pitch = 21.0, math.radians(66.0), math.radians(45.0)
    kappas = [PITCH_KAPPA, 1.0, 3.0]
    steps_per_beat = 240
    dt = 1.0 / (f * steps_per_beat)  # integer substeps per beat, close to the default substep
    s = Swarm(v, n=len(kappas), mode="prescribed", dt=dt)
    s.set_prescribed(f, amp, pitch, kappas)
    s.reset()
    s.step(steps_per_beat)  # one beat: nothing to settle, but start the average at a clean phase
    s.reset_accumulators()
    n_beats = 4
    horiz = np.zeros((len(kappas), 2))
    for _ in range(n_beats * steps_per_beat):
        s.step(1)
        horiz += np.hypot(s.wing_force[:, :, 0], s.wing_force[:, :, 1])
    horiz /= n_beats * steps_per_beat
    m = s.means()
    lift = m["wing_force"][:, :, 2].mean(1)  # per wing, both wings alike (mirror image)
    power = m["p_aero"] / 2.0
    sens = ", ".join(f"kappa {k:g}: {1e3 * L:.1f} mN (flip {100 * _flip_fraction(k):.0f} % of a half-stroke)"
                     for k, L in zip(kappas, lift))
    detail = (f"pitch phi(t) = 45 deg tanh({PITCH_KAPPA:g} cos 2 pi f t)/tanh({PITCH_KAPPA:g}), flap theta = 66 deg "
              f"sin 2 pi f t, f = 21 Hz, rigid wing, d_w = {1e3 * v.p['wing']['offset']:.0f} mm; each flip between "
              f"+-90 % of the stopper angle takes {100 * _flip_fraction(PITCH_KAPPA):.0f} % of a half-stroke. "
              f"Lift per wing {1e3 * lift[0]:.1f} mN vs {1e3 * LIFT_TABLE_4_6:.1f} mN; drag (mean |horizontal force|) "
              f"{1e3 * horiz[0].mean():.1f} mN vs {1e3 * DRAG_TABLE_4_6:.1f} mN; aerodynamic power {power[0]:.3f} W vs "
              f"{POWER_TABLE_4_6:.3f} W per wing (Table 4.6 simulation column, d_w = 38 mm). Sensitivity: {sens}.")
    return [relative("prescribed_lift_per_wing", 1e3 * lift[0], 1e3 * LIFT_TABLE_4_6, 0.15, "mN", detail)]


# ---------------------------------------------------------------------------- 4. resonance sweep
SWEEP_V_RMS = 4.9  # [V] constant motor voltage of the thesis's frequency sweep (sec. 4.7)


def check_resonance_sweep() -> list[CheckResult]:
    """Bench frequency sweep 14-30 Hz (0.5 Hz steps) at a constant 4.9 V RMS (sec. 4.7, 10 V bench
    supply), every frequency a vehicle of one batched Swarm, measured after a 0.6 s start-up.

    A second set of the same vehicles without aerodynamics (in vacuo) shares the batch: it is what
    eq. 2.6 describes (J_total and K_s only). With aerodynamics, the added air mass lowers the
    natural frequency and the drag damps the flap heavily; a damped oscillator's amplitude peaks
    at f_n sqrt(1 - 2 zeta^2), below f_n, while its velocity peak and current minimum stay near f_n.
    Results: eq. 2.6 in 21-23 Hz; amplitude peak, current minimum and in-vacuo peak each within
    1 Hz of eq. 2.6."""
    v = Vehicle.load(BENCH_VEHICLE)
    f26 = v.resonance_frequency()
    freqs = np.arange(14.0, 30.0 + 1e-9, 0.5)
    params, F = [], []
    for aero in (1, 0):
        for fi in freqs:
            p = to_engine_params(v, "bench")
            p.V_supply, p.aero_on = BENCH_SUPPLY_V, aero
            params.append(p)
            F.append(fi)
    nf = len(freqs)
    s = Swarm(v, params=params)
    s.set_drive(vpp=vpp_for_motor_vrms(SWEEP_V_RMS, BENCH_SUPPLY_V), vb=DRIVER_NEUTRAL_V, freq=np.array(F)[:, None], phase=0.0)
    s.step(int(round(0.6 / s.dt)))
    s.reset_accumulators()
    lo = s.theta[:, 0].copy()
    hi = lo.copy()
    for _ in range(int(round(0.4 / s.dt / 2))):
        s.step(2)
        np.minimum(lo, s.theta[:, 0], out=lo)
        np.maximum(hi, s.theta[:, 0], out=hi)
    m = s.means()
    amp = np.degrees(hi - lo)
    cur = m["current_rms"][:, 0]
    speed = m["mean_abs_theta_dot"][:, 0]
    a_air, a_vac = amp[:nf], amp[nf:]
    f_peak = _peak_frequency(freqs, a_air)
    f_imin = _peak_frequency(freqs, cur[:nf], minimum=True)
    f_speed = _peak_frequency(freqs, speed[:nf])
    f_vac = _peak_frequency(freqs, a_vac)
    k26 = int(np.argmin(abs(freqs - f26)))
    flat = freqs[a_air >= 0.98 * a_air.max()]
    sweep = (f"sweep {freqs[0]:g}-{freqs[-1]:g} Hz, {nf} frequencies, {SWEEP_V_RMS} V RMS at the motor, "
             f"{BENCH_SUPPLY_V:g} V bench supply; eq. 2.6 gives {f26:.2f} Hz "
             f"(J_m = {v.p['actuator']['rotor_inertia']:.3g} kg m^2, K_s = {v.p['actuator']['spring_stiffness']:.3g} N m/rad)")
    d_peak = (f"{sweep}. With aerodynamics the flap amplitude peaks at {f_peak:.2f} Hz ({a_air.max():.1f} deg pk-pk); "
              f"the curve is flat, within 2 % of its maximum from {flat.min():g} to {flat.max():g} Hz, and still "
              f"{a_air[k26]:.1f} deg at {freqs[k26]:g} Hz. In vacuo (same vehicles, aerodynamics off) the peak is at "
              f"{f_vac:.2f} Hz, so the engine's inertia and spring agree with eq. 2.6; the shift comes from what eq. 2.6 "
              f"leaves out: the added air mass (eq. 2.11) lowers the natural frequency and the heavy quasi-steady "
              f"drag damping moves the amplitude peak of a damped oscillator further below it, while its velocity "
              f"peak and current minimum stay near f_n: RMS current minimum at {f_imin:.2f} Hz, mean flap speed peak "
              f"at {f_speed:.2f} Hz. The thesis chose the resonant frequency by the minimum current (sec. 4.7) and "
              f"reports the amplitude maximum at the same frequency, within its 1 Hz steps.")
    amp_curve = "amplitude [deg] " + " ".join(f"{x:.0f}" for x in a_air)
    cur_curve = "RMS current [mA] " + " ".join(f"{1e3 * x:.0f}" for x in cur[:nf])
    return [
        CheckResult("resonance_eq2.6_frequency", f26, 22.0, "21–23 Hz", "Hz", bool(21.0 <= f26 <= 23.0),
                    f"{sweep}; sec. 4.7 found 21-23 Hz, Table 6.1 operates at 23 Hz."),
        absolute("resonance_amplitude_peak", f_peak, f26, 1.0, "Hz", d_peak + " " + amp_curve),
        absolute("resonance_current_minimum", f_imin, f26, 1.0, "Hz",
                  f"{sweep}. RMS current minimum at {f_imin:.2f} Hz ({1e3 * cur[:nf].min():.0f} mA). " + cur_curve),
        absolute("resonance_peak_in_vacuo", f_vac, f26, 1.0, "Hz",
                  f"{sweep}. Aerodynamics off: amplitude peak {a_vac.max():.0f} deg pk-pk at {f_vac:.2f} Hz "
                  f"(electrical and friction damping only)."),
    ]


# ---------------------------------------------------------------------------- 5. Table 3.2
# Table 3.2 (proof mass, 20 Hz, maximal performance): value, spread, read from the shipped thesis
# figures (data/measured/thesis/figures.yaml). The GM15 amplitude is the data set's 52.65 deg, the
# amplitude Table 3.3's effective speed of the same test (351 rpm) means; Table 3.2 prints 100 deg,
# which no other number of the column agrees with (the figure's notes give the evidence).
def _table_3_2() -> dict:
    fig = load_figures("thesis")

    def col(c: str) -> dict:
        g = lambda n: (fig[f"t32_{c}_{n}"].value, fig[f"t32_{c}_{n}"].uncertainty)  # noqa: E731
        tq = g("torque")
        return dict(torque=(tq[0] * 1e-3, tq[1] * 1e-3), eff=g("efficiency"), amp=g("amplitude_pkpk"),
                    vrms=g("vrms"), irms=g("irms"))

    return {"gm15": dict(label="GM15 alone", spring=False, **col("gm15")),
            "resonant": dict(label="resonant actuator", spring=True, **col("resonant"))}


TABLE_3_2 = _table_3_2()
TABLE_3_2_FREQ = 20.0  # [Hz]


def _proof_mass_batch(v: Vehicle, cases: list[dict], dt: float, settle: float = 0.4, beats: int = 4) -> dict:
    """Simulates proof-mass bench cases at 20 Hz in one Swarm. Each case: column ('gm15'|'resonant'),
    J_m, b_m, I_pm. Returns arrays over cases: pk-pk amplitude [deg], peak angular acceleration,
    RMS current and voltage, mean electrical power, and the fitted flap angle series."""
    params = []
    for c in cases:
        p = to_engine_params(v, "bench", "proof_mass", c["I_pm"])
        p.hub_inertia = 0.0  # no wing base, flexure or offset rod: the proof mass replaces the wing assembly
        p.J_m, p.b_m, p.V_supply = c["J_m"], [c["b_m"], c["b_m"]], BENCH_SUPPLY_V
        if not TABLE_3_2[c["col"]]["spring"]:
            p.K_s = 0.0
        params.append(p)
    s = Swarm(v, params=params, dt=dt)
    vrms_cmd = np.array([TABLE_3_2[c["col"]]["vrms"][0] for c in cases])
    s.set_drive(vpp=vpp_for_motor_vrms(1.0, BENCH_SUPPLY_V) * vrms_cmd[:, None], vb=DRIVER_NEUTRAL_V, freq=TABLE_3_2_FREQ, phase=0.0)
    s.step(int(round(settle / dt)))
    s.reset_accumulators()
    n = int(round(beats / TABLE_3_2_FREQ / dt))
    t, th, vv = [], [], []
    for _ in range(n // 2):
        s.step(2)
        t.append(s.time[0])
        th.append(s.theta[:, 0].copy())
        vv.append(s.voltage[:, 0].copy())
    t, th, vv = np.array(t), np.array(th), np.array(vv)
    coef = _harmonic_fit(t, th, TABLE_3_2_FREQ)
    tt = t[0] + np.linspace(0.0, 1.0 / TABLE_3_2_FREQ, 721)
    th_f = _harmonic_eval(coef, tt, TABLE_3_2_FREQ)
    w_f = _harmonic_eval(coef, tt, TABLE_3_2_FREQ, 1)
    a_f = _harmonic_eval(coef, tt, TABLE_3_2_FREQ, 2)
    m = s.means()
    return dict(amp=np.degrees(th_f.max(0) - th_f.min(0)), alpha_peak=np.abs(a_f).max(0), omega=w_f, alpha=a_f,
                irms=m["current_rms"][:, 0], vrms=np.sqrt(np.mean(vv ** 2, 0)), p_el=m["p_elec"][:, 0],
                T_w=s.T_winding[:, 0].copy(), diverged=s.diverged.copy())


def _split_inertia(J_tot: float, alpha: dict, eta_N2: float) -> tuple[float, float, float]:
    """Proof-mass inertia from the torque row (tau = I_pm alpha, eq. 3.2, weighted by the table's
    spreads) and the rotor inertia from the rest of J_tot = I_pm + eta N^2 J_m. Returns
    (I_pm, J_m, torque chi^2)."""
    num = sum(alpha[k] * TABLE_3_2[k]["torque"][0] / TABLE_3_2[k]["torque"][1] ** 2 for k in alpha)
    den = sum(alpha[k] ** 2 / TABLE_3_2[k]["torque"][1] ** 2 for k in alpha)
    I_pm = min(num / den, J_tot)
    J_m = (J_tot - I_pm) / eta_N2
    chi2 = sum(((I_pm * alpha[k] - TABLE_3_2[k]["torque"][0]) / TABLE_3_2[k]["torque"][1]) ** 2 for k in alpha)
    return I_pm, J_m, chi2


def _fit_grid(v: Vehicle, J_list, b_list, eta_N2: float, dt: float):
    """One batch: every (J_tot, b_m) candidate for both columns. J_m and I_pm enter the proof-mass
    bench dynamics only through J_tot = I_pm + eta N^2 J_m, so each candidate is simulated with
    J_m = 0, I_pm = J_tot, and split afterwards by the torque row. Returns the best candidate
    (chi^2 of amplitude, RMS current and torque of both columns, weighted by the table's spreads;
    J_tot, b_m, I_pm, J_m), the best (chi^2, J_tot, b_m) of each column alone, and the batch size."""
    pairs = [(J, b) for J in J_list for b in b_list]
    cases = [dict(col=col, J_m=0.0, b_m=b, I_pm=J) for J, b in pairs for col in ("gm15", "resonant")]
    r = _proof_mass_batch(v, cases, dt)
    best = None
    per_column = {}  # best (chi^2 of amplitude and current, J_tot, b_m) of each column alone
    for i, (J, b) in enumerate(pairs):
        idx = {"gm15": 2 * i, "resonant": 2 * i + 1}
        if r["diverged"][idx["gm15"]] or r["diverged"][idx["resonant"]]:
            continue
        chi2 = 0.0
        for k, j in idx.items():
            c = ((r["amp"][j] - TABLE_3_2[k]["amp"][0]) / TABLE_3_2[k]["amp"][1]) ** 2
            c += ((r["irms"][j] - TABLE_3_2[k]["irms"][0]) / TABLE_3_2[k]["irms"][1]) ** 2
            if k not in per_column or c < per_column[k][0]:
                per_column[k] = (c, J, b)
            chi2 += c
        I_pm, J_m, chi2_t = _split_inertia(J, {k: r["alpha_peak"][j] for k, j in idx.items()}, eta_N2)
        chi2 += chi2_t
        if best is None or chi2 < best[0]:
            best = (chi2, J, b, I_pm, J_m)
    return best, per_column, len(cases)


def check_table3_2() -> list[CheckResult]:
    """Table 3.2: proof mass (a pure inertia, no aerodynamics) on the GM15 alone (K_s = 0) and on the
    resonant actuator (K_s of the vehicle), 20 Hz, 10 V bench supply, the table's own RMS voltages.

    Free parameters: rotor inertia J_m, output friction b_m and the proof mass's inertia I_pm.
    Weighted least squares (weights = the table's spreads) over amplitude, RMS current and torque
    (tau = I_pm * peak angular acceleration, eq. 3.2) of both columns, on two batched grids (coarse,
    then fine), then one run of the fitted model at the default substep gives the reported numbers.
    Efficiency (eq. 3.1-3.2) is not fitted. It is computed, as the thesis's Table 3.2 numbers are,
    from peak powers: eta = max_t(I_pm alpha omega) / (2 V_rms I_rms), the peak mechanical power
    over the peak electrical power of in-phase sinusoids (this reproduces the resonant column from
    its own torque, amplitude, voltage and current: 1.007 W / 2.087 W = 48.2 %; and the
    "just over 1 W" of mechanical power in sec. 3.4). The mean positive mechanical power over the
    mean electrical power is reported in the detail."""
    v = Vehicle.load(BENCH_VEHICLE)
    a = v.p["actuator"]
    eta_N2 = a["gear_efficiency"] * a["gear_ratio"] ** 2
    dt_grid = 4.0e-4  # pure inertia, spring and motor: 125 RK4 substeps per 20 Hz cycle are ample
    # stage 1: coarse grid
    J1 = np.geomspace(2.5e-7, 1.6e-6, 15)
    b1 = np.array([2.5, 5.0, 7.5, 10.0, 12.5, 15.0, 20.0]) * 1e-6
    best1, alone, n1 = _fit_grid(v, J1, b1, eta_N2, dt_grid)
    # stage 2: fine grid around the best coarse candidate
    J2 = best1[1] * (1.0 + 0.01 * np.arange(-6, 7))
    b2 = best1[2] * np.array([0.7, 0.8, 0.9, 1.0, 1.1, 1.2, 1.35])
    best2, _, n2 = _fit_grid(v, J2, b2, eta_N2, dt_grid)
    chi2, J_tot, b_m, I_pm, J_m = best2
    # the fitted model, at the default substep
    cases = [dict(col=k, J_m=J_m, b_m=b_m, I_pm=I_pm) for k in ("gm15", "resonant")]
    r = _proof_mass_batch(v, cases, DEFAULT_DT)
    P = I_pm * r["alpha"] * r["omega"]  # inverse dynamics, eq. 3.2
    eta_peak = 100.0 * P.max(0) / (2.0 * r["vrms"] * r["irms"])
    eta_mean = 100.0 * np.maximum(P, 0.0).mean(0) / r["p_el"]
    torque = I_pm * r["alpha_peak"]
    sim = {k: dict(amp=r["amp"][i], irms=r["irms"][i], vrms=r["vrms"][i], eta=eta_peak[i], eta_mean=eta_mean[i],
                   torque=torque[i], T_w=r["T_w"][i]) for i, k in enumerate(("gm15", "resonant"))}
    g, res = sim["gm15"], sim["resonant"]
    J_file = a["rotor_inertia"]
    f_n = math.sqrt(a["spring_stiffness"] / J_tot) / (2 * math.pi)
    fit = (f"fit ({n1} + {n2} candidate vehicles in two batches, chi^2 = {chi2:.1f} over 6 numbers): "
           f"J_m = {J_m:.3g} kg m^2, b_m = {b_m:.3g} N m s/rad (sec. 3.2.1 unloaded currents give "
           f"{to_engine_params(v, 'bench').b_m[0]:.3g}), proof mass I_pm = {I_pm:.3g} kg m^2; "
           f"total J = I_pm + eta N^2 J_m = {J_tot:.3g} kg m^2, so the resonant actuator's natural frequency "
           f"is {f_n:.1f} Hz (sec. 3.4: torque and power peak at 21 Hz)")
    tab = "; ".join(
        f"{TABLE_3_2[k]['label']}: amplitude {sim[k]['amp']:.1f} vs {TABLE_3_2[k]['amp'][0]:g} deg, RMS current "
        f"{sim[k]['irms']:.3f} vs {TABLE_3_2[k]['irms'][0]:g} A, RMS voltage {sim[k]['vrms']:.2f} vs "
        f"{TABLE_3_2[k]['vrms'][0]:g} V, torque {1e3 * sim[k]['torque']:.2f} vs {1e3 * TABLE_3_2[k]['torque'][0]:g} N mm, "
        f"efficiency {sim[k]['eta']:.2f} vs {TABLE_3_2[k]['eff'][0]:g} % (mean positive power / mean VI: "
        f"{sim[k]['eta_mean']:.2f} %), windings at {sim[k]['T_w']:.0f} degC"
        for k in ("gm15", "resonant"))
    # what each column implies on its own: load inertia from tau = I alpha of a sinusoid, the peak-power
    # efficiency from the column's own numbers, and the best (J_tot, b_m) of the coarse grid
    w = 2.0 * math.pi * TABLE_3_2_FREQ
    own = {}
    for k, t in TABLE_3_2.items():
        A = math.radians(t["amp"][0]) / 2.0
        own[k] = dict(I=t["torque"][0] / (A * w * w),
                      eta=100.0 * (t["torque"][0] * A * w / 2.0) / (2.0 * t["vrms"][0] * t["irms"][0]))
    fig = load_figures("thesis")
    gm_amp, t33 = fig["t32_gm15_amplitude_pkpk"], fig["t33_gm15_gearmotor_effective_speed"]
    inconsistent = (
        f"Table 3.2 prints the GM15 amplitude as {gm_amp.printed_value:g} deg; this check uses {gm_amp.value:g} deg, "
        f"what Table 3.3's effective speed of the same test ({t33.value:g} rpm = 2 x pk-pk x 20 Hz) means. With "
        f"{gm_amp.value:g} deg both columns give one sinusoidal load: tau = I alpha gives I = {own['gm15']['I']:.2g} kg m^2 "
        f"from the GM15 column and {own['resonant']['I']:.2g} from the resonant column, and the column's own peak-power "
        f"efficiency is {own['gm15']['eta']:.2f} % (printed 4.29 %; resonant {own['resonant']['eta']:.1f} %, printed "
        f"48.14 %); with {gm_amp.printed_value:g} deg neither would hold. Fitted alone (coarse grid) the GM15 column "
        f"wants J_total ~ {alone['gm15'][1]:.2g} kg m^2, b_m ~ {alone['gm15'][2]:.2g}, the resonant one "
        f"~ {alone['resonant'][1]:.2g} kg m^2, {alone['resonant'][2]:.2g}.")
    fit_short = (f"fitted J_m = {J_m:.3g} kg m^2, b_m = {b_m:.3g} N m s/rad, I_pm = {I_pm:.3g} kg m^2 "
                 f"(J_total {J_tot:.3g} kg m^2, chi^2 {chi2:.1f}; details in table3.2_rotor_inertia)")
    out = [
        relative("table3.2_rotor_inertia", J_file, J_m, 0.15, "kg m^2",
                  f"vehicle file actuator.rotor_inertia = {J_file:.3g} vs the fitted {J_m:.3g} kg m^2 (the proof-mass "
                  f"test has no wing hub: hub_inertia = 0). {fit}. {tab}. {inconsistent}"),
    ]
    rows = (("amplitude", "amp", "amp", 1.0, "deg", "{:.1f}"), ("current", "irms", "irms", 1.0, "A", "{:.3f}"),
            ("torque", "torque", "torque", 1e3, "N mm", "{:.2f}"), ("efficiency", "eta", "eff", 1.0, "%", "{:.2f}"))
    for k in ("resonant", "gm15"):
        tgt = TABLE_3_2[k]
        for row, skey, tkey, scale, unit, fmt in rows:
            val, ref = scale * sim[k][skey], scale * tgt[tkey][0]
            d = (f"{tgt['label']} at 20 Hz, {sim[k]['vrms']:.2f} V RMS: {row} {fmt.format(val)} vs "
                 f"{fmt.format(ref)} {unit}")
            if row == "efficiency":
                d += (f" (peak mechanical / peak electrical power; mean positive mechanical power / mean V I gives "
                      f"{sim[k]['eta_mean']:.2f} %). The efficiency is not fitted: the model draws "
                      f"{sim[k]['irms']:.3f} A where the table measured {tgt['irms'][0]:g} A "
                      f"({100 * (sim[k]['irms'] / tgt['irms'][0] - 1):+.0f} %) at {sim[k]['vrms']:.2f} V RMS and a torque "
                      f"{100 * (sim[k]['torque'] / tgt['torque'][0] - 1):+.0f} % off the table's, which moves the "
                      f"efficiency about in proportion")
            d += f"; {fit_short}."
            if k == "gm15":
                d += " " + inconsistent
            out.append(relative(f"table3.2_{row}_{k}", val, ref, 0.15, unit, d))
    ratio_amp = res["amp"] / g["amp"]
    ratio_eta = res["eta"] / g["eta"]
    dv = abs(res["vrms"] - g["vrms"]) / g["vrms"]
    out += [
        CheckResult("table3.2_amplitude_ratio", ratio_amp, TABLE_3_2["resonant"]["amp"][0] / TABLE_3_2["gm15"]["amp"][0],
                    "> 1 at RMS voltages within 5 %", "-",
                    bool(ratio_amp > 1.0 and dv < 0.05),
                    f"resonant / GM15 pk-pk amplitude {res['amp']:.1f} / {g['amp']:.1f} deg at "
                    f"{res['vrms']:.2f} / {g['vrms']:.2f} V RMS (thesis {TABLE_3_2['resonant']['amp'][0]:g} / "
                    f"{TABLE_3_2['gm15']['amp'][0]:g} deg at 4.70 / 4.53 V, the GM15 amplitude from Table 3.3); {fit_short}."),
        CheckResult("table3.2_efficiency_ratio", ratio_eta, 48.14 / 4.29, "≥ 5×", "-", bool(ratio_eta >= 5.0),
                    f"resonant / GM15 efficiency {res['eta']:.1f} / {g['eta']:.2f} % (peak-power definition; with "
                    f"mean positive power / mean VI {res['eta_mean']:.1f} / {g['eta_mean']:.2f} % = "
                    f"{res['eta_mean'] / g['eta_mean']:.1f}x); thesis 48.14 / 4.29 % = 11.2x; {fit_short}."),
    ]
    return out


# ---------------------------------------------------------------------------- 6. thermal
def check_thermal() -> list[CheckResult]:
    """Sec. 3.6.4-3.6.5: at the hover point (0.24 A, 841 rpm) from 25 degC the case reaches 80 degC in
    41 s, and in 83 s with the heatsink, using the engine's thermal model with the default vehicle's
    effects (winding temperature coefficient, bushing friction heat, speed-dependent convection)."""
    v = Vehicle.load(BENCH_VEHICLE)
    p = to_engine_params(v, "bench")
    on = [e for e, st in v.effects.items() if st["on"]]
    out = []
    for hs, target, name in ((0, 41.0, "thermal_case_80C"), (1, 83.0, "thermal_case_80C_heatsink")):
        p.heatsink = hs
        t = _engine.thermal_time_to_case_temp(p, 0.24, 841.0, 80.0, 3600.0, 0.01)
        out.append(relative(name, t, target, 0.10, "s",
                             f"thermal_time_to_case_temp(0.24 A, 841 rpm, 25 -> 80 degC, heatsink={hs}); "
                             f"effects on: {', '.join(on) or 'none'}"))
    return out


# ---------------------------------------------------------------------------- 7. pitch oscillation
FLIGHT_FREQ = 23.0   # [Hz] operating frequency (Table 6.1)
HOVER_SPEED = 841.0  # [rpm] effective speed (mean |theta_dot|) at the thesis's hover point (sec. 3.6.4)


def _running_mean(x: np.ndarray, n: int) -> np.ndarray:
    c = np.cumsum(np.concatenate([[0.0], x]))
    return (c[n:] - c[:-n]) / n


def check_pitch_oscillation() -> list[CheckResult]:
    """Sec. 5.4: without dampers the body pitch oscillates at the wing-beat frequency (about
    +-50 deg in the thesis); the crossed dampers remove the oscillation.

    1. Bench (one batch): mean lift and effective speed vs driver amplitude at 23 Hz; for each
       configuration (dampers on, dampers off) the amplitude whose lift equals its own weight.
    2. Free flight (one batch), released at rest at z = 1 m with the drive on: both configurations
       at their hover drive, and, for comparison, both at the drive that gives the thesis's hover
       effective speed of 841 rpm on the bench. The wings reach their amplitude within about one
       beat. Pitch = Z-Y-X Euler pitch (euler_zyx); oscillation = half the peak-to-peak of the pitch
       minus its running mean over one wing beat, over beats 1-3 (beat 0 is the wing start-up; the
       undamped body is unstable and pitches over within a few beats, sec. 5.4)."""
    v_on = Vehicle.load()
    v_off = v_on.copy()
    v_off.p["dampers"]["enabled"] = False
    dt = DEFAULT_DT
    n_beat = int(round(1.0 / (FLIGHT_FREQ * dt)))
    # 1. bench: lift and effective speed vs drive amplitude (clamped, the dampers make no difference)
    vpps = np.linspace(0.5, 4.5, 17)
    s = Swarm(v_on, n=len(vpps), mode="bench", dt=dt)
    s.set_drive(vpp=vpps[:, None], vb=DRIVER_NEUTRAL_V, freq=FLIGHT_FREQ, phase=0.0)
    s.step(int(round(0.6 / dt)))
    s.reset_accumulators()
    s.step(10 * n_beat)
    m = s.means()
    lift = m["lc_force"][:, 2]
    rpm = m["mean_abs_theta_dot"][:, 0] * 30.0 / math.pi
    g = v_on.p["environment"]["gravity"]
    weights = [v.flight_mass() * g for v in (v_on, v_off)]
    trim = [float(np.interp(w, lift, vpps)) for w in weights]
    v841 = float(np.interp(HOVER_SPEED, rpm, vpps))
    lift841 = float(np.interp(v841, vpps, lift))
    i841 = float(np.interp(v841, vpps, m["current_rms"][:, 0]))
    # 2. free flight from rest at z = 1 m
    cases = [(v_on, trim[0]), (v_off, trim[1]), (v_on, v841), (v_off, v841)]
    s = Swarm([c[0] for c in cases], mode="free", dt=dt)
    s.reset(positions=[[0.0, 0.0, 1.0]] * len(cases))
    s.set_drive(vpp=np.array([c[1] for c in cases])[:, None], vb=DRIVER_NEUTRAL_V, freq=FLIGHT_FREQ, phase=0.0)
    first, last = 1, 4  # window: beats 1, 2, 3
    pitch, theta = [], []
    for _ in range((last + 1) * n_beat):
        s.step(1)
        pitch.append(euler_zyx(s.quat)[:, 1])
        theta.append(s.theta[:, 0].copy())
    pitch, theta = np.degrees(np.array(pitch)), np.degrees(np.array(theta))
    osc, fund, mean_pitch, stroke = [], [], [], []
    for i in range(len(cases)):
        x = pitch[:, i]
        rm = _running_mean(x, n_beat)               # rm[j] = mean of x[j : j + n_beat]
        j0 = first * n_beat - n_beat // 2
        j1 = last * n_beat - n_beat // 2
        det = x[first * n_beat: last * n_beat] - rm[j0:j1]
        osc.append(0.5 * float(det.max() - det.min()))
        t = np.arange(det.size) * dt
        c = _harmonic_fit(t, det[:, None], FLIGHT_FREQ, nh=3)
        fund.append(float(np.hypot(c[1, 0], c[2, 0])))
        mean_pitch.append([float(x[b * n_beat:(b + 1) * n_beat].mean()) for b in range(last + 1)])
        stroke.append(float(np.ptp(theta[first * n_beat: last * n_beat, i])))
    z_end = s.pos[:, 2].copy()

    def describe(i):
        return (f"+-{osc[i]:.2f} deg (wing-beat harmonic {fund[i]:.2f} deg; stroke {stroke[i]:.0f} deg pk-pk; "
                f"mean pitch per beat " + "/".join(f"{p:.0f}" for p in mean_pitch[i]) + f" deg; z {z_end[i]:.2f} m)")
    detail = (f"bench at {FLIGHT_FREQ:g} Hz: lift = weight at vpp {trim[0]:.3f} V with dampers ({1e3 * weights[0]:.1f} mN) "
              f"and {trim[1]:.3f} V without ({1e3 * weights[1]:.1f} mN); {HOVER_SPEED:g} rpm effective speed (the thesis's "
              f"hover point, 0.24 A) at {v841:.3f} V, where the bench lift is {1e3 * lift841:.0f} mN "
              f"({lift841 / weights[0]:.1f}x the weight) and the RMS current {i841:.3f} A. Free flight from rest at z = 1 m, pitch oscillation over beats "
              f"{first}-{last - 1} (one-beat running mean removed): without dampers {describe(1)}; with dampers "
              f"{describe(0)}. At the {HOVER_SPEED:g} rpm drive: without dampers {describe(3)}; with dampers "
              f"{describe(2)}. Thesis: about +-50 deg without dampers. The model hovers with a small stroke (its "
              f"quasi-steady lift per stroke amplitude is high: the thesis measured 0.61 of the simulated lift raw, "
              f"Table 4.6, and the model needs only the stroke above to carry the weight), and without the dampers the vehicle weighs only "
              f"{1e3 * v_off.flight_mass():.2f} g, so the hover stroke and the wings' fore-aft forces that rock the "
              f"body are small; the oscillation grows about in proportion to the stroke.")
    # Scored at the vehicle's own hover drive (lift = weight, with and without dampers): that is where
    # the thesis flew. The thesis's 841 rpm point (about 110 deg pk-pk) is not a hover of the model
    # (docs/real-vehicle-evidence.md); the oscillation there is reported in the detail only.
    ratio = osc[1] / max(osc[0], 1e-12)
    return [
        CheckResult("pitch_oscillation_no_dampers", osc[1], 50.0, "≥ ±10 deg", "deg", bool(osc[1] >= 10.0),
                    f"at the vehicle's own hover drive without dampers: {describe(1)}; at the thesis's "
                    f"{HOVER_SPEED:g} rpm drive it would be +-{osc[3]:.2f} deg. " + detail),
        CheckResult("pitch_oscillation_damper_ratio", ratio, 5.0, "≥ 5×", "-", bool(ratio >= 5.0),
                    f"no dampers / dampers = {osc[1]:.2f} / {osc[0]:.3f} deg at the hover drives "
                    f"({osc[3] / max(osc[2], 1e-12):.0f}x at the {HOVER_SPEED:g} rpm drive). " + detail),
    ]


# ---------------------------------------------------------------------------- registry
THESIS_CHECKS: list[tuple[str, Callable[[], list[CheckResult]]]] = [
    ("aero_coefficients", check_aero_coefficients),
    ("beta_planform", check_beta_planform),
    ("prescribed_lift", check_prescribed_lift),
    ("resonance_sweep", check_resonance_sweep),
    ("table3.2_proof_mass", check_table3_2),
    ("thermal_case_80C", check_thermal),
    ("pitch_oscillation", check_pitch_oscillation),
]
