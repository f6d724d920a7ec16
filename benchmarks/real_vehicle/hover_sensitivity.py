"""Issue 13 evidence (c): which `estimate:` parameters of thesis_3g2.yaml move the hover current from
the engine's ~0.16 A toward the thesis's 0.24 A, and by how much. Each parameter is changed by -30 %
and +30 % alone; the hover drive is found on the bench (current loop on, 23 Hz, cold motors) where
the mean lift equals the vehicle's own weight (Table 6.1, 3.2 g) and, in the same batch, the weight
of the flight configuration implied by the tether's "6 % of total system weight" (5.83 g). A few
sourced but uncertain parameters are run alongside for comparison (marked "sourced").
Run: python benchmarks/real_vehicle/hover_sensitivity.py   (about 1-2 min on one core)."""
from __future__ import annotations

import sys
from pathlib import Path


import fwmav_swarm as fs

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import hover_points  # noqa: E402

G = 9.81
MASSES_G = (3.2, 0.35 / 0.06)   # Table 6.1; tether 0.35 g = 6 % of the total (sec. 6.3)
REL = 0.30

# (section, key, kind, note); kind "estimate" = the vehicle file's source says estimate:
PARAMS = [
    ("body", "shaft_lateral_offset", "estimate", ""),
    ("dampers", "drag_coefficient", "estimate", "bench is clamped: dampers carry no air speed"),
    ("wing", "n_strips", "estimate", "numerical (rounded to an integer)"),
    ("wing", "pitch_axis_fraction", "estimate", "0 -> +0.15 only (15 % of chord, sec. 4.6.1); -30 % of 0 is 0"),
    ("wing", "cop_fraction", "estimate", ""),
    ("wing", "plate_mass", "estimate", ""),
    ("wing", "spar_mass", "estimate", ""),
    ("wing", "hub_inertia", "estimate", ""),
    ("actuator", "motor_constant", "estimate", ""),
    ("actuator", "rotor_inertia", "estimate", ""),
    ("flexure", "stiffness", "estimate", ""),
    ("flexure", "damping", "estimate", ""),
    ("flexure", "stopper_stiffness", "estimate", ""),
    ("flexure", "stopper_restitution", "estimate", ""),
    ("thermal", "speed_filter_tau", "estimate", "thermal only"),
    ("environment", "air_density", "estimate", ""),
    ("actuator", "gear_efficiency", "sourced", "sec. 3.4: 0.6, up to 0.688"),
    ("actuator", "unloaded_current", "sourced", "sec. 3.2.1: 63.7 +- 8.1 mA; flight motors < 55 mA"),
    ("actuator", "winding_resistance", "sourced", "sec. 3.6.2: 'R > 12.5 Ohm'"),
]


def variants():
    base = fs.Vehicle.load("thesis_3g2")
    out = [("baseline", "", 0.0, base)]
    for sec, key, kind, note in PARAMS:
        x0 = base.p[sec][key]
        if key == "pitch_axis_fraction":
            changes = [("+0.15", 0.15)]
        else:
            changes = [("-30%", x0 * (1 - REL)), ("+30%", x0 * (1 + REL))]
        for label, x in changes:
            if key == "n_strips":
                x = float(round(x))
            v = base.copy()
            v.p[sec][key] = x
            v.validate()
            out.append((f"{sec}.{key}", label, x, v))
    return out


def main() -> None:
    vs = variants()
    rows = {}
    for m in MASSES_G:
        w = m * 1e-3 * G
        hp = hover_points([v for *_, v in vs], [w] * len(vs))
        rows[m] = hp
    base = {m: rows[m]["current"][0] for m in MASSES_G}
    print("hover on the bench, current loop on, 23 Hz; baseline current "
          + ", ".join(f"{m:.2f} g: {base[m]:.4f} A ({rows[m]['rpm'][0]:.0f} rpm, {rows[m]['stroke'][0]:.1f} deg)" for m in MASSES_G))
    print(f"{'parameter':34s} {'change':>6s} {'value':>11s} | " + " | ".join(
        f"{m:.2f} g: I [A]  dI [%]  rpm  stroke" for m in MASSES_G))
    effect = {}
    for i, (name, label, x, _) in enumerate(vs[1:], start=1):
        cells = []
        for m in MASSES_G:
            r = rows[m]
            d = 100 * (r["current"][i] / base[m] - 1)
            cells.append(f"{r['current'][i]:.4f} {d:+7.2f} {r['rpm'][i]:4.0f} {r['stroke'][i]:5.1f}")
            if m == MASSES_G[0]:
                effect.setdefault(name, []).append(d)
        print(f"{name:34s} {label:>6s} {x:11.4g} | " + " | ".join(cells))
    print("\nranking by the largest |dI| at 3.2 g (either sign of the change):")
    kinds = {f"{s}.{k}": kind for s, k, kind, _ in PARAMS}
    for name, ds in sorted(effect.items(), key=lambda kv: -max(abs(d) for d in kv[1])):
        print(f"  {name:34s} [{kinds[name]}] " + ", ".join(f"{d:+.2f} %" for d in ds))


if __name__ == "__main__":
    main()
