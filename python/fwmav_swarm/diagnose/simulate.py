"""Simulates an experiment on its recorded inputs, for many candidate vehicles in one batched call.

The measured data hold the commanded drive per sample (piecewise constant vpp, vb, freq, phase per
motor). `simulate` replays exactly that drive in one `Swarm` holding every candidate vehicle (each
with its own effects and parameters) and samples every output channel at the record's time stamps
(at the nearest engine substep). The record starts with the vehicle at rest at ambient temperature
when the drive starts (t = 0); on the bench the half-system is clamped to the load cell, in hover
the vehicle starts at rest `HOVER_START_HEIGHT` above the ground.
"""
from __future__ import annotations

import hashlib
import json
from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from ..engine_params import to_engine_params
from .measured import DRIVE_FIELDS, MeasuredData
from ..swarm import Swarm, euler_zyx
from ..vehicle import Vehicle
from ..motor_driver import BENCH_SUPPLY_V, DRIVER_NEUTRAL_V

HOVER_START_HEIGHT = 0.5  # [m]
# engine substep per experiment kind [s]. The long thermal run uses 1 ms (43 substeps per 23 Hz beat):
# over the first 5 s its current, flap angle and case temperature stay within 0.5 % RMS of the 0.2 ms
# step, but the instantaneous load-cell force does not (39 % RMS: stopper impacts), so thermal
# records carry no load-cell channels (synth.CHANNELS).
# The other kinds keep the 0.2 ms substep the diagnosis workflow's fits and tests were made with
# (the engine's default moved to 0.29985 ms for swarm speed; fitting is not where the time goes).
DIAGNOSE_DT = 2.0e-4
KIND_DT = {"bench": DIAGNOSE_DT, "proof_mass": DIAGNOSE_DT, "hover": DIAGNOSE_DT, "thermal": 1.0e-3}
PROOF_MASS_INERTIA = 1.3e-6  # [kg m^2], default proof mass (Table 3.2 rig, sec. 3.4)


@dataclass
class Design:
    """What to simulate: experiment kind, sample times [s], per-sample drive (2 motors) and rig."""

    kind: str
    t: np.ndarray                 # (n,) sample times [s]
    drive: dict[str, np.ndarray]  # field -> (n, 2) [left, right]
    supply: float                 # motor driver supply [V]
    proof_mass_inertia: float = 0.0
    dt: float = DIAGNOSE_DT
    lag: float = 0.0              # [s] acquisition delay: the measured channels at t are the state at t - lag

    @classmethod
    def from_data(cls, data: MeasuredData, vehicle: Vehicle) -> "Design":
        n = data.time.size
        drive = {f: np.zeros((n, 2)) for f in DRIVE_FIELDS}
        drive["vb"][:] = DRIVER_NEUTRAL_V
        for j, side in enumerate(("left", "right")):
            d = data.drive(side)
            if d is not None:
                for f in DRIVE_FIELDS:
                    drive[f][:, j] = d[f]
        exp = data.meta.get("experiment", {})
        default_supply = vehicle.p["actuator"]["supply_voltage"] if data.kind == "hover" else BENCH_SUPPLY_V
        return cls(kind=data.kind, t=data.time.copy(), drive=drive,
                   supply=float(exp.get("supply_voltage", default_supply)),
                   proof_mass_inertia=float(exp.get("proof_mass_inertia", PROOF_MASS_INERTIA)),
                   dt=float(exp.get("sim_dt", KIND_DT[data.kind])))


def engine_params(design: Design, vehicles: list[Vehicle]) -> list:
    mode = "free" if design.kind == "hover" else "bench"
    wing = "proof_mass" if design.kind == "proof_mass" else "plate"
    out = []
    for v in vehicles:
        p = to_engine_params(v, mode, wing, design.proof_mass_inertia if wing == "proof_mass" else 0.0)
        p.V_supply = design.supply
        if wing == "proof_mass":
            p.hub_inertia = 0.0  # the proof mass replaces the wing assembly (as in validation.py)
        out.append(p)
    return out


def _read(s: Swarm, kind: str) -> dict[str, np.ndarray]:
    """All channels of the current state, each (N,)."""
    ch = {}
    for j, side in enumerate(("left", "right")):
        ch[f"voltage_{side}"] = s.voltage[:, j].copy()
        ch[f"current_{side}"] = s.current[:, j].copy()
        ch[f"theta_{side}"] = s.theta[:, j].copy()
        ch[f"phi_{side}"] = s.phi[:, j].copy()
        ch[f"T_case_{side}"] = s.T_case[:, j].copy()
    if kind == "hover":
        for a, k in zip("xyz", range(3)):
            ch[f"pos_{a}"] = s.pos[:, k].copy()
        e = euler_zyx(s.quat)
        for k, name in enumerate(("roll", "pitch", "yaw")):
            ch[name] = e[:, k].copy()
    else:
        for a, k in zip("xyz", range(3)):
            ch[f"force_{a}"] = s.lc_force[:, k].copy()
            ch[f"torque_{a}"] = s.lc_torque[:, k].copy()
    return ch


def sample_steps(design: Design) -> np.ndarray:
    """(n,) engine substep at which each sample is read: the one nearest t - lag (0 before the start)."""
    return np.maximum(np.rint((design.t - design.lag) / design.dt).astype(np.int64), 0)


def simulate(design: Design, vehicles: list[Vehicle], channels: list[str] | None = None,
             threads: int = 0, every_step: bool = False) -> dict[str, np.ndarray]:
    """Channel -> (N, n) predictions for N vehicles on the design's inputs (one batched Swarm).

    The drive of sample i is applied from the substep nearest t_i; the outputs of sample i are read
    at the substep nearest t_i - design.lag (the acquisition delay). every_step: read the outputs at
    every substep from 0 to the last drive or sample step instead, (N, steps + 1) (diagnose.nuisance
    resamples these for any delay). Diverged vehicles give NaN in every sample."""
    params = engine_params(design, vehicles)
    s = Swarm(vehicles, params=params, dt=design.dt, threads=threads)
    n_veh = len(vehicles)
    if design.kind == "hover":
        s.reset(positions=np.tile([0.0, 0.0, HOVER_START_HEIGHT], (n_veh, 1)))
    drive_steps = np.rint(design.t / design.dt).astype(np.int64)
    d = design.drive
    change = np.ones(design.t.size, dtype=bool)
    change[1:] = np.any(np.stack([np.any(np.diff(d[f], axis=0) != 0, axis=1) for f in DRIVE_FIELDS]), axis=0)
    if every_step:
        read_steps = np.arange(int(max(drive_steps.max(), sample_steps(design).max())) + 1)
    else:
        read_steps = sample_steps(design)
    # events in time order; at the same substep the drive is set before the outputs are read
    ev = sorted([(int(k), 0, i) for i, k in enumerate(drive_steps) if change[i]]
                + [(int(k), 1, i) for i, k in enumerate(read_steps)])
    out: dict[str, np.ndarray] = {}
    k_now = 0
    for k, kind, i in ev:
        if k > k_now:
            s.step(int(k - k_now))
            k_now = k
        if kind == 0:
            s.set_drive(vpp=d["vpp"][i], vb=d["vb"][i], freq=d["freq"][i], phase=d["phase"][i])
            continue
        ch = _read(s, design.kind)
        if not out:
            names = [c for c in ch if channels is None or c in channels]
            out = {c: np.empty((n_veh, read_steps.size)) for c in names}
        for c in out:
            out[c][:, i] = ch[c]
    dead = s.diverged
    if np.any(dead):
        for c in out:
            out[c][dead] = np.nan
    return out


# ---------------------------------------------------------------------------- cache
CACHE_MAX_BYTES = 400e6
_cache: "OrderedDict[tuple, dict[str, np.ndarray]]" = OrderedDict()
_cache_bytes = 0.0


def _design_key(design: Design, channels: list[str] | None) -> str:
    h = hashlib.sha1()
    h.update(json.dumps([design.kind, design.supply, design.proof_mass_inertia, design.dt, design.lag,
                         channels]).encode())
    h.update(np.ascontiguousarray(design.t).tobytes())
    for f in DRIVE_FIELDS:
        h.update(np.ascontiguousarray(design.drive[f]).tobytes())
    return h.hexdigest()


def vehicle_key(v: Vehicle) -> str:
    return hashlib.sha1(json.dumps([v.p, v.effects], sort_keys=True, default=float).encode()).hexdigest()


FINE_MAX_BYTES = 1.5e6      # a vehicle's outputs at every substep are cached when they take at most this
_fine: "OrderedDict[tuple, dict[str, np.ndarray]]" = OrderedDict()
_fine_bytes = 0.0
FINE_CACHE_MAX_BYTES = 1.5e9


def fine_ok(design: Design, channels: list[str]) -> bool:
    """Whether this design's outputs are cached at every substep (then any delay costs no simulation)."""
    steps = int(np.rint(design.t[-1] / design.dt)) + 1
    return steps * len(channels) * 8 <= FINE_MAX_BYTES


def fine_cached(design: Design, vehicles: list[Vehicle], channels: list[str]) -> list[dict[str, np.ndarray]]:
    """[channel -> (steps + 1,)] each vehicle's outputs at every engine substep of the design (its lag
    ignored), simulated in one batch for those not cached before in this process."""
    global _fine_bytes
    from dataclasses import replace
    d0 = replace(design, lag=0.0)
    dk = _design_key(d0, channels)
    keys = [(dk, vehicle_key(v)) for v in vehicles]
    pending = list(OrderedDict((k, v) for k, v in zip(keys, vehicles) if k not in _fine).items())
    if pending:
        out = simulate(d0, [v for _, v in pending], channels, every_step=True)
        for j, (k, _) in enumerate(pending):
            _fine[k] = {c: out[c][j].copy() for c in channels}
            _fine_bytes += sum(a.nbytes for a in _fine[k].values())
        while _fine_bytes > FINE_CACHE_MAX_BYTES and len(_fine) > len(keys):
            _, old = _fine.popitem(last=False)
            _fine_bytes -= sum(a.nbytes for a in old.values())
    for k in keys:
        _fine.move_to_end(k)
    return [_fine[k] for k in keys]


def simulate_cached(design: Design, vehicles: list[Vehicle], channels: list[str]) -> dict[str, np.ndarray]:
    """Like simulate(), but remembers each vehicle's predictions for this design in this process:
    only vehicles not simulated before on the same inputs go to the engine (in one batch). The
    candidate grids of the first batched call are the same for every data set recorded with the
    same inputs, so repeated diagnoses (tests, benchmarks) simulate them once. A vehicle simulated
    at every substep before (fine_cached: the first batch of a short record) is resampled at this
    design's delay instead; the others are cached per delay."""
    global _cache_bytes
    from dataclasses import replace
    idx = sample_steps(design)
    fk = _design_key(replace(design, lag=0.0), channels)
    dk = _design_key(design, channels)
    keys = [(dk, vehicle_key(v)) for v in vehicles]
    fine = {k: (fk, k[1]) for k in keys if (fk, k[1]) in _fine}
    pending = list(OrderedDict((k, v) for k, v in zip(keys, vehicles) if k not in _cache and k not in fine).items())
    if pending:
        out = simulate(design, [v for _, v in pending], channels)
        for j, (k, _) in enumerate(pending):
            _cache[k] = {c: out[c][j].copy() for c in channels}
            _cache_bytes += sum(a.nbytes for a in _cache[k].values())
        while _cache_bytes > CACHE_MAX_BYTES and len(_cache) > len(keys):
            _, old = _cache.popitem(last=False)
            _cache_bytes -= sum(a.nbytes for a in old.values())

    def get(k, c):
        if k in fine:
            f = _fine[fine[k]][c]
            return f[np.minimum(idx, f.size - 1)]
        return _cache[k][c]
    for k in keys:
        if k in fine:
            _fine.move_to_end(fine[k])
        else:
            _cache.move_to_end(k)
    return {c: np.stack([get(k, c) for k in keys]) for c in channels}
