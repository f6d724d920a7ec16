"""Issue 13 evidence (b, continued): what load the thesis's "hover" point (0.24 A, 841 rpm) fits.
(1) The resonant actuator with the proof mass of Table 3.2 (5.57e-7 kg m^2, the value both Table 3.2
columns give with the GM15 amplitude read from Table 3.3) instead of a wing, no wing hub and the output
friction of validate's Table 3.2 fit (1e-5 N m s/rad), at 23 Hz and 20 Hz: the
current at 841 rpm. (2) The wing on the bench with every aerodynamic force scaled by the ratio of
Table 4.6's raw measured lift to the engine's lift at the same kinematics (air density scaled, which
scales lift and drag alike: a what-would-it-take test, not a fit), hover at 3.2 g and 5.83 g.
Run: python benchmarks/real_vehicle/hover_point_provenance.py   (about a minute)."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

import fwmav_swarm as fs
from fwmav_swarm.diagnose.figures import load_figures

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import DT, hover_points  # noqa: E402
from twist_factor import prescribed  # noqa: E402

F = load_figures("thesis")
G = 9.81
J_PM = F["t32_resonant_torque"].conditions["proof_mass_inertia_kg_m2"]
B_M_FIT = 1.0e-5  # [N m s/rad] output friction of validate's Table 3.2 fit (thesis_3g2.yaml rotor_inertia source)


def proof_mass(freq, vpps, loop=True, settle=0.6, beats=10):
    v = fs.Vehicle.load("thesis_3g2")
    s = fs.Swarm(v, n=len(vpps), mode="bench", wing_model="proof_mass", proof_mass_inertia=J_PM, dt=DT)
    for i in range(len(vpps)):  # as validate's Table 3.2 fit: no wing hub, its fitted output friction
        p = s.params(i)
        p.hub_inertia, p.b_m = 0.0, [B_M_FIT, B_M_FIT]
        s.set_params(i, p)
    s.reset()
    s.set_drive(vpp=np.asarray(vpps)[:, None], vb=2.5, freq=freq, phase=0.0, current_loop=loop)
    s.step(int(round(settle / DT)))
    s.reset_accumulators()
    s.step(int(round(beats / (freq * DT))))
    m = s.means()
    return m["mean_abs_theta_dot"][:, 0] * 30 / math.pi, m["current_rms"][:, 0]


def main() -> None:
    vpps = np.linspace(0.2, 3.0, 15)
    print(f"(1) proof mass {J_PM:.3g} kg m^2 instead of the wing (current loop on):")
    for f in (23.0, 20.0):
        rpm, cur = proof_mass(f, vpps)
        order = np.argsort(rpm)
        i841 = float(np.interp(841.0, rpm[order], cur[order]))
        print(f"    {f:g} Hz: 841 rpm at {i841:.3f} A RMS (sweep {rpm.min():.0f}-{rpm.max():.0f} rpm)")
    rpm, cur = proof_mass(20.0, vpps, loop=False)
    print(f"    20 Hz open loop: 1031 rpm (Table 3.2's 154.7 deg) at "
          f"{float(np.interp(1031.0, np.sort(rpm), cur[np.argsort(rpm)])):.3f} A RMS (Table 3.2: 0.222 A)")
    base = fs.Vehicle.load("thesis_3g2")
    L_eng, _ = prescribed([base])
    k = F["t46_rigid_lift_raw"].value * 1e-3 / float(L_eng[0])
    print(f"\n(2) engine lift at Table 4.6 kinematics {1e3 * L_eng[0]:.1f} mN per wing; raw measured "
          f"{F['t46_rigid_lift_raw'].value:g} mN: force factor {k:.3f} (air density x {k:.3f})")
    v = base.copy()
    v.p["environment"]["air_density"] *= k
    ms = (3.2, 0.35 / 0.06)
    hp = hover_points([v] * len(ms), [m * 1e-3 * G for m in ms], hi=4.5)
    for i, m in enumerate(ms):
        print(f"    hover {m:.2f} g: current {hp['current'][i]:.3f} A, {hp['rpm'][i]:.0f} rpm, stroke "
              f"{hp['stroke'][i]:.1f} deg, vpp {hp['vpp'][i]:.3f} V")


if __name__ == "__main__":
    main()
