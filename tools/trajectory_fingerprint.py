"""Dumps engine trajectories to an .npz file, or compares two dumps bit for bit.

For engine refactorings that must not change a single bit (issue 12's derivative() split):

    python tools/trajectory_fingerprint.py dump before.npz     # on the untouched tree
    python tools/trajectory_fingerprint.py dump after.npz      # after the change
    python tools/trajectory_fingerprint.py compare before.npz after.npz

Runs free flight (with ground contact and wind), the bench (sine drive, current loop, raw volts,
proof-mass wings) and prescribed kinematics, every library effect switched on in some vehicles,
for a few hundred substeps, and records every state, output and accumulator view after each call
plus step_sampled snapshots and single derivative() evaluations.
"""
from __future__ import annotations

import sys

import numpy as np

import fwmav_swarm as fs
from fwmav_swarm import _engine
from fwmav_swarm import effects as fx

VIEWS = ("time", "pos", "quat", "vel", "omega", "theta", "phi", "theta_dot", "phi_dot", "T_w", "T_c",
         "omega_eff", "drive_phase", "heave", "heave_dot", "wake_t_rev", "events", "active",
         "cl_integral", "cl_voltage", "cl_i_ref", "cl_i_meas", "voltage", "current", "p_elec",
         "motor_torque", "p_aero", "lc_force", "lc_torque", "wing_force", "acc_time", "acc_lc_force",
         "acc_lc_torque", "acc_wing_force", "acc_p_elec", "acc_current_sq", "acc_abs_theta_dot", "acc_p_aero")


def vehicles() -> list:
    base = fs.Vehicle.load()
    allfx = base.copy()
    for e in fx.EFFECTS:
        allfx.set_effect(e.name, True)
    nofx = base.copy()
    for e in fx.EFFECTS:
        nofx.set_effect(e.name, False)
    return [base, allfx, nofx]


def record(out: dict, tag: str, s) -> None:
    for v in VIEWS:
        out[f"{tag}/{v}"] = np.array(getattr(s._e, v))
    out[f"{tag}/energy"] = np.array([s.energy(i) for i in range(s.n)])


def run() -> dict:
    out: dict[str, np.ndarray] = {}
    vs = vehicles()
    # free flight: from 2 cm above the ground, one vehicle dropped to hit it, wind on some
    s = fs.Swarm(vs * 2, mode="free", variation_seed=3)
    s.reset(positions=[[0, 0, 0.3], [0.1, 0, 0.3], [0.2, 0, 0.01], [0, 0.1, 0.02], [0.1, 0.1, 0.3], [0.2, 0.1, 0.3]])
    s.set_drive(vpp=[[2.0, 2.1]] * 6, vb=2.6, freq=23.0, phase=[[0.0, 0.1]] * 6,
                current_loop=[False, True, False, True, False, False])
    s.set_wind([[0.3, -0.2, 0.0]] * 3 + [[0, 0, 0]] * 3)
    for j in range(3):
        s.step(150)
        record(out, f"free{j}", s)
    snaps = s.step_sampled(120, [1, 40, 41, 120])
    out["free/snaps"] = snaps.raw
    s.set_voltage([[3.0, -2.0]] * 6)
    s.step(100)
    record(out, "free_volts", s)
    # bench: sine, current loop, raw volts; proof-mass wings
    for wm in ("plate", "proof_mass"):
        b = fs.Swarm(vs, mode="bench", wing_model=wm, proof_mass_inertia=5.6e-7 if wm == "proof_mass" else 0.0)
        b.set_drive(vpp=2.2, vb=2.5, freq=22.0)
        b.step(200)
        record(out, f"bench_{wm}_sine", b)
        b.reset_accumulators()
        b.set_drive(current_loop=True)
        b.step(200)
        record(out, f"bench_{wm}_cl", b)
        b.set_voltage([[4.0, 4.0], [-3.0, 2.0], [1.0, 1.0]])
        b.step(150)
        record(out, f"bench_{wm}_volts", b)
    # prescribed kinematics
    p = fs.Swarm(vs, mode="prescribed")
    p.step(300)
    record(out, "prescribed", p)
    p.reset_accumulators()
    p.step(217)
    record(out, "prescribed2", p)
    # single derivative evaluations at a perturbed state (all outputs). Slot offsets (3:7 quaternion,
    # 21:25 temperatures) and drive codes (0 sine, 1 volts) are literals on purpose: the dump must
    # also run on trees from before _engine.STATE_LAYOUT and DriveMode existed.
    for name, sw in (("free", s), ("bench", b), ("presc", p)):
        for i in range(sw.n):
            x = np.zeros(_engine.N_STATE)
            rng = np.random.default_rng(i)
            x[:] = rng.normal(0, 0.3, x.size)
            x[3:7] /= np.linalg.norm(x[3:7])
            x[21:25] = 40.0 + rng.normal(0, 5, 4)
            for raw in (0, 1):
                dx, o = _engine.derivative(sw.params(i), {"raw": raw, "vpp": [2, 2], "v_raw": [1.5, -1.0],
                                                          "wind": [0.1, 0.2, -0.1]},
                                           0.0123, x, np.array([0.01, 0.011]))
                out[f"deriv/{name}{i}/{raw}/dx"] = dx
                for k, v in o.items():
                    out[f"deriv/{name}{i}/{raw}/{k}"] = np.array(v)
    return out


def compare(a_path: str, b_path: str) -> int:
    a, b = np.load(a_path), np.load(b_path)
    bad = [k for k in a.files if k not in b.files or not np.array_equal(a[k], b[k])]
    bad += [k for k in b.files if k not in a.files]
    if bad:
        for k in bad[:40]:
            d = np.max(np.abs(a[k] - b[k])) if k in a.files and k in b.files else "missing"
            print(f"DIFFERENT {k}: max |diff| {d}")
        print(f"{len(bad)} of {len(a.files)} arrays differ")
        return 1
    print(f"all {len(a.files)} arrays bitwise identical")
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "dump":
        np.savez(sys.argv[2], **run())
    elif len(sys.argv) == 4 and sys.argv[1] == "compare":
        sys.exit(compare(sys.argv[2], sys.argv[3]))
    else:
        sys.exit(__doc__)
