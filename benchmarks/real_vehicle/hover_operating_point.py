"""Issue 13 evidence (a), (b): the engine's hover at the Table 6.1 mass and at the flight masses, the
drive that gives the thesis's 841 rpm, the case-heating time at each hover, and Table 4.6's measured
lift scaled to the hover strokes. Run: python benchmarks/real_vehicle/hover_operating_point.py
(about 1-2 min on one core). Numbers quoted in docs/real-vehicle-evidence.md."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

import fwmav_swarm as fs
from fwmav_swarm.diagnose.figures import load_figures

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import FREQ, bench, hover_points  # noqa: E402

F = load_figures("thesis")
G = 9.81


def masses() -> dict:
    m0 = F["total_mass"].value
    markers = F["marker_mass_each"].value * F["marker_mass_each"].conditions["count"]
    tether = F["tether_mass"].value
    frac = F["tether_weight_fraction"].value / 100.0
    return {
        "Table 6.1 (3.2 g)": m0,
        "+ markers + tether": m0 + markers + tether,
        "tether = 6 % of total": tether / frac,
    }


def table46_scaling(ms: dict) -> None:
    print("\n(b) Table 4.6 rigid-wing lift per wing at 21 Hz, 132 deg pk-pk, scaled by (f x stroke)^2")
    for key in ("t46_rigid_lift_raw", "t46_rigid_lift_processed", "t46_rigid_sim_lift"):
        L0 = F[key].value * 1e-3
        per = L0 / (21.0 * 132.0) ** 2
        at841 = per * (FREQ * 841.0 * 6 / (2 * FREQ)) ** 2   # 841 rpm at 23 Hz -> 109.7 deg
        row = [f"{key} {1e3 * L0:.1f} mN: two wings at 841 rpm / 23 Hz (109.7 deg) lift "
               f"{2e3 * at841:.1f} mN = {2 * at841 / G * 1e3:.2f} g-force"]
        for name, m in ms.items():
            stroke = math.sqrt(m * 1e-3 * G / 2 / per) / FREQ
            row.append(f"hover {m:.2f} g -> {stroke:.1f} deg")
        print("   " + "; ".join(row))


def prescribed_lift(cases: list[tuple[float, float]]) -> np.ndarray:
    """Engine lift per wing with prescribed kinematics (as validate's prescribed_lift: pitch 45 deg,
    kappa 2) at (frequency Hz, stroke deg pk-pk)."""
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=len(cases), mode="prescribed", dt=1.0 / (21.0 * 240))
    s.set_prescribed([f for f, _ in cases], [math.radians(pp / 2) for _, pp in cases], math.radians(45.0), 2.0)
    s.reset()
    s.step(240)
    s.reset_accumulators()
    s.step(4 * 240)
    m = s.means()
    return m["wing_force"][:, :, 2].mean(1), m["p_aero"] / 2.0


def case_time(vpps, heatsinks, t_max: float = 250.0, dt: float = 2e-4) -> list[float]:
    """Bench at 23 Hz with the current loop on (sec. 6.2), from 25 degC: time for the left case to
    reach 80 degC (inf if not within t_max)."""
    vs = []
    for hs in heatsinks:
        v = fs.Vehicle.load("thesis_3g2")
        v.p["thermal"]["heatsink"] = bool(hs)
        vs.append(v)
    s = fs.Swarm(vs, mode="bench", dt=dt)
    s.set_drive(vpp=np.asarray(vpps)[:, None], vb=2.5, freq=FREQ, phase=0.0, current_loop=True)
    t_hit = np.full(len(vs), np.inf)
    chunk = int(round(0.5 / dt))
    t = 0.0
    while t < t_max and np.isinf(t_hit).any():
        s.step(chunk)
        t += chunk * dt
        hit = (s.T_case[:, 0] >= 80.0) & np.isinf(t_hit)
        t_hit[hit] = t
    return list(t_hit)


def main() -> None:
    ms = masses()
    print("(a) masses: " + ", ".join(f"{k}: {m:.3f} g" for k, m in ms.items()))
    v = fs.Vehicle.load("thesis_3g2")
    names = list(ms)
    weights = np.array([ms[k] * 1e-3 * G for k in names])
    hp_open = hover_points([v] * len(names), weights, current_loop=False)
    hp = hover_points([v] * len(names), weights)
    print(f"    engine bench hover, thesis_3g2, {FREQ:g} Hz, cold motors, vb 2.5 V, open-loop voltage drive:")
    for i, k in enumerate(names):
        print(f"    {k:24s} weight {1e3 * weights[i]:5.1f} mN: vpp {hp_open['vpp'][i]:.3f} V, current {hp_open['current'][i]:.3f} A RMS, "
              f"{hp_open['rpm'][i]:.0f} rpm, stroke {hp_open['stroke'][i]:.1f} deg pk-pk, P_elec {hp_open['p_elec'][i]:.3f} W (both motors)")
    print("    ... with the current loop on (sec. 6.2, as in flight):")
    for i, k in enumerate(names):
        print(f"    {k:24s} weight {1e3 * weights[i]:5.1f} mN: vpp {hp['vpp'][i]:.3f} V, current {hp['current'][i]:.3f} A RMS, "
              f"{hp['rpm'][i]:.0f} rpm, stroke {hp['stroke'][i]:.1f} deg pk-pk, P_elec {hp['p_elec'][i]:.3f} W (both motors)")
    # the drive that gives 841 rpm
    grid = np.linspace(0.5, 4.5, 17)
    r = bench([v] * len(grid), grid)
    v841 = float(np.interp(841.0, r["rpm"], grid))
    r841 = bench([v], [v841])
    print(f"    841 rpm on the bench at vpp {v841:.3f} V: rpm {r841['rpm'][0]:.0f}, stroke {r841['stroke'][0]:.1f} deg, "
          f"current {r841['current'][0]:.3f} A, lift {1e3 * r841['lift'][0]:.1f} mN = {r841['lift'][0] / G * 1e3:.2f} g-force, "
          f"P_elec {r841['p_elec'][0]:.3f} W")
    print(f"    bench sweep vpp 0.5-4.5 V: max lift {1e3 * r['lift'].max():.1f} mN = {r['lift'].max() / G * 1e3:.2f} g-force "
          f"(lift/weight {r['lift'].max() / weights[0]:.2f} at 3.2 g), current there {r['current'][np.argmax(r['lift'])]:.3f} A")
    ro = bench([v] * len(grid), grid, current_loop=False)
    print(f"    same sweep, open-loop voltage drive: max lift {1e3 * ro['lift'].max():.1f} mN = {ro['lift'].max() / G * 1e3:.2f} g-force "
          f"(lift/weight {ro['lift'].max() / weights[0]:.2f} at 3.2 g), stroke there {ro['stroke'][np.argmax(ro['lift'])]:.1f} deg")
    table46_scaling(ms)
    cases = [(21.0, 132.0), (FREQ, 109.7)] + [(FREQ, float(s)) for s in hp["stroke"]]
    L, P = prescribed_lift(cases)
    print("\n    engine, prescribed kinematics (pitch 45 deg, kappa 2), lift per wing:")
    for (f, pp), l, p in zip(cases, L, P):
        print(f"      {f:g} Hz, {pp:.1f} deg pk-pk: {1e3 * l:.1f} mN, aero power {p:.3f} W")
    t80 = case_time(list(hp["vpp"]) + [v841, v841], [False] * len(names) + [False, True])
    print("\n    time for the case to reach 80 degC on the bench, current loop on, from 25 degC:")
    for i, k in enumerate(names):
        print(f"      hover {k}: {t80[i]:.1f} s")
    print(f"      at the 841 rpm drive: {t80[-2]:.1f} s, with heatsink {t80[-1]:.1f} s   (thesis: 41 s, 83 s)")


if __name__ == "__main__":
    main()
