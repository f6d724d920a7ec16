"""Issue 13 evidence: the engine's stroke-averaged translational damping at hover against Table 6.2's
pendulum-measured X, Y, Z = 3.0, 4.5, 2.9 (printed "nM/m/s", read as mN/(m/s)). The vehicle is clamped
on the bench at its hover drive (current loop, 23 Hz) and a uniform wind of -/+0.5 m/s along body x,
y or z stands in for the body moving at +/-0.5 m/s through still air; damping = -dF/dv from the mean
load-cell force (central difference), with the dampers on and off (their flat-plate drag is quadratic).
Run: python benchmarks/real_vehicle/damping.py   (under a minute)."""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import fwmav_swarm as fs

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import DT, FREQ, SETTLE  # noqa: E402

DRIVES = {"3.20 g hover": 0.845, "5.83 g hover": 1.300}   # [V] current-loop hover drives (hover_operating_point.py)
V = 0.5  # [m/s]


def main() -> None:
    rows = []
    vs, vpp, wind = [], [], []
    for dampers in (True, False):
        veh = fs.Vehicle.load("thesis_3g2")
        veh.p["dampers"]["enabled"] = dampers
        for name, u in DRIVES.items():
            for axis in range(3):
                for sign in (-1.0, 1.0):
                    w = np.zeros(3)
                    w[axis] = -sign * V          # wind -v  ==  body moving +v
                    vs.append(veh)
                    vpp.append(u)
                    wind.append(w)
                    rows.append((dampers, name, axis, sign))
    s = fs.Swarm(vs, mode="bench", dt=DT)
    s.set_drive(vpp=np.array(vpp)[:, None], vb=2.5, freq=FREQ, phase=0.0, current_loop=True)
    s.set_wind(np.array(wind))
    s.step(int(round(SETTLE / DT)))
    s.reset_accumulators()
    s.step(int(round(10 / (FREQ * DT))))
    F = s.means()["lc_force"]
    print("engine damping -dF/dv [mN/(m/s)] at +-0.5 m/s (Table 6.2: X 3.0, Y 4.5, Z 2.9)")
    for dampers in (True, False):
        for name in DRIVES:
            out = []
            for axis in range(3):
                i_m = rows.index((dampers, name, axis, -1.0))
                i_p = rows.index((dampers, name, axis, 1.0))
                d = -(F[i_p, axis] - F[i_m, axis]) / (2 * V)
                out.append(f"{'XYZ'[axis]} {1e3 * d:5.1f}")
            print(f"  dampers {'on ' if dampers else 'off'} {name}: " + ", ".join(out))


if __name__ == "__main__":
    main()
