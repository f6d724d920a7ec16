"""Issue 13 evidence: the engine's cooling after a hover heat run, against the thesis's 352 s (no
heatsink) and 260 s (heatsink) to return within 2 degC of room temperature (sec. 3.6.4, 3.6.5).
The bench runs at 23 Hz on open-loop voltage (1 ms substep: current and case temperature agree with
0.2 ms within 0.5 %, docs/diagnose.md) at the engine's 5.83 g hover drive until the left case reaches
80 degC, then the drive is switched off and the time to 27 degC is measured (ambient 25 degC).
Run: python benchmarks/real_vehicle/thermal_cooling.py   (under a minute)."""
from __future__ import annotations

import numpy as np

import fwmav_swarm as fs

VPP = 1.904   # [V] open-loop hover drive at 5.83 g (hover_operating_point.py)
DT = 1e-3


def main() -> None:
    vs = []
    for hs in (False, True):
        v = fs.Vehicle.load("thesis_3g2")
        v.p["thermal"]["heatsink"] = hs
        vs.append(v)
    s = fs.Swarm(vs, mode="bench", dt=DT)
    s.set_drive(vpp=np.full((2, 1), VPP), vb=2.5, freq=23.0, phase=0.0)
    t, t80, t_cool = 0.0, [None, None], [None, None]
    on = np.ones(2, bool)
    chunk = 100
    while t < 1500.0 and any(x is None for x in t_cool):
        s.step(chunk)
        t += chunk * DT
        for i in range(2):
            if t80[i] is None and s.T_case[i, 0] >= 80.0:
                t80[i] = t
                on[i] = False
                s.set_drive(vpp=np.where(on, VPP, 0.0)[:, None])
            elif t80[i] is not None and t_cool[i] is None and s.T_case[i, 0] <= 27.0:
                t_cool[i] = t - t80[i]
    for i, name in enumerate(("no heatsink", "heatsink")):
        print(f"{name}: case 80 degC after {t80[i]:.1f} s at vpp {VPP} V; back within 2 degC of 25 degC "
              f"{t_cool[i]:.1f} s after the drive stops (thesis: {'352' if i == 0 else '260'} s)")


if __name__ == "__main__":
    main()
