"""Issue 13 evidence (d): what the twist_lift_factor effect does today with Table 4.6's correction
factors. The engine multiplies C_L by the lift factor and C_D by the drag factor inside the normal-force
model, F_n ~ sqrt(C_L^2 + C_D^2) along the plate normal (cpp/src/dynamics.cpp), so a drag factor also
raises the force's vertical component. Measured here: (1) prescribed kinematics (aerodynamics alone:
lift and aerodynamic power per wing at Table 4.6's 21 Hz / 132 deg), (2) the bench at a fixed drive
(the 3.2 g hover drive and a larger one), open-loop voltage and current loop, mean lift and electrical
power. The drag factor 2.6192 is outside the effect's declared range [0.5, 2.0], which
Vehicle.set_effect refuses, so the effect entry is written directly (the engine takes any value).
Run: python benchmarks/real_vehicle/twist_factor.py   (under a minute)."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

import fwmav_swarm as fs
from fwmav_swarm.diagnose.figures import load_figures

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import bench  # noqa: E402

F = load_figures("thesis")
LC, DC = F["t46_rigid_l_correct"].value, F["t46_rigid_d_correct"].value
CASES = [("effect off", None), ("on, lift 1, drag 1", (1.0, 1.0)), ("on, lift 1, drag 2.0", (1.0, 2.0)),
         (f"on, lift 1, drag {DC}", (1.0, DC)), (f"on, lift {LC}, drag {DC}", (LC, DC)),
         (f"on, lift {LC}, drag 1", (LC, 1.0))]


def vehicle(params):
    v = fs.Vehicle.load("thesis_3g2")
    if params is not None:
        v.effects["twist_lift_factor"] = {"on": True, "params": [float(params[0]), float(params[1])]}
    return v


def prescribed(vs, f=21.0, pp=132.0):
    spb = 240
    s = fs.Swarm(vs, mode="prescribed", dt=1.0 / (f * spb))
    s.set_prescribed(f, math.radians(pp / 2), math.radians(45.0), 2.0)
    s.reset()
    s.step(spb)
    s.reset_accumulators()
    s.step(4 * spb)
    m = s.means()
    return m["wing_force"][:, :, 2].mean(1), m["p_aero"] / 2.0


def main() -> None:
    vs = [vehicle(p) for _, p in CASES]
    L, P = prescribed(vs)
    print("(1) prescribed kinematics, 21 Hz, 132 deg pk-pk, pitch 45 deg: per wing")
    for (name, _), l, p in zip(CASES, L, P):
        print(f"    {name:34s} lift {1e3 * l:6.1f} mN ({100 * (l / L[0] - 1):+6.1f} %), aero power {p:.3f} W ({100 * (p / P[0] - 1):+6.1f} %)")
    for loop, vpps in ((False, (1.272, 1.904)), (True, (0.845, 1.300))):
        vv = [v for v in vs for _ in vpps]
        r = bench(vv, np.tile(vpps, len(vs)), current_loop=loop)
        print(f"\n(2) bench, 23 Hz, {'current loop on' if loop else 'open-loop voltage drive'}, fixed vpp {vpps} V "
              f"(hover drives of 3.2 g and 5.83 g): lift (both wings), P_elec (both motors), current, stroke")
        k = len(vpps)
        for i, (name, _) in enumerate(CASES):
            cells = []
            for j in range(k):
                a, b = i * k + j, j
                cells.append(f"{1e3 * r['lift'][a]:6.1f} mN ({100 * (r['lift'][a] / r['lift'][b] - 1):+6.1f} %), "
                             f"{r['p_elec'][a]:.3f} W ({100 * (r['p_elec'][a] / r['p_elec'][b] - 1):+6.1f} %), "
                             f"{r['current'][a]:.3f} A, {r['stroke'][a]:.1f} deg")
            print(f"    {name:34s} " + " | ".join(cells))


if __name__ == "__main__":
    main()
