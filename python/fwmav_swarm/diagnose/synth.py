"""Synthetic measured data from the full model (`fwmav-swarm synth`).

Simulates one experiment with chosen library effects switched on ("hidden") relative to a
baseline vehicle file, adds measurement noise (a fraction of each channel's RMS, Gaussian,
independent per sample), and writes the data set (measured.py format) plus `truth.json`, which
records the hidden effects and their parameters. The diagnose workflow never reads truth.json.
A vehicle parameter can be hidden too, by its key path (`wing.plate_mass=0.1`: the value in the unit
the vehicle file gives, here g); truth.json records it as {effect: key path, params: {key: value},
unit, file_value}, the form in which diagnose names it.

Experiment kinds (every record starts at rest, ambient temperature, at t = 0):
    bench       half-system (left actuator and wing) clamped to the six-axis load cell, 10 V
                driver supply; drive sweep over amplitude (3 levels at 23 Hz) and frequency (20 Hz)
    proof_mass  the actuator with a proof mass instead of the wing (sec. 3.4), same sweep
    thermal     long run (120 s): 20 s at a high bench drive level to heat the motor, then 100 s at a
                lower level near thermal equilibrium (case below 72 degC), where the small speed-driven
                heat terms accumulate
    hover       free flight from rest, both wings at a constant open-loop drive near hover
"""
from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import effects as fx
from .simulate import KIND_DT, PROOF_MASS_INERTIA, Design, simulate
from ..files import write_atomic
from .measured import DRIVE_FIELDS, EXPERIMENT_KINDS, MeasuredData, write
from ..vehicle import Vehicle, VehicleFileError
from .candidates import _file_units, factor, set_param
from ..motor_driver import BENCH_SUPPLY_V, vpp_for_motor_vrms


@dataclass(frozen=True)
class Segment:
    duration: float  # [s]
    vrms: float      # motor voltage RMS the drive asks for [V] (left motor; both in hover)
    freq: float      # [Hz]


# experiment designs: short enough that one diagnose takes seconds (see docs/diagnose.md)
SEGMENTS = {
    "bench": (Segment(0.35, 3.5, 23.0), Segment(0.35, 5.0, 23.0), Segment(0.35, 6.5, 23.0), Segment(0.35, 5.0, 20.0)),
    "proof_mass": (Segment(0.35, 2.5, 20.0), Segment(0.35, 3.5, 20.0), Segment(0.35, 4.5, 20.0), Segment(0.35, 3.5, 17.0)),
    # heat-up, then 100 s near equilibrium: bushing heat (m * speed, sec. 3.6.3) at its typical
    # magnitude adds only ~0.25 K to the case, resolvable against 2 % noise (~1.3 K per sample) only
    # over minutes of record (docs/diagnose.md, "Experiment design")
    "thermal": (Segment(20.0, 5.0, 23.0), Segment(100.0, 3.0, 23.0)),
    "hover": (Segment(0.5, 0.0, 23.0),),
}
SAMPLE_RATE = {"bench": 500.0, "proof_mass": 500.0, "thermal": 50.0, "hover": 500.0}  # [Hz]
HOVER_VPP = 1.55  # [V] driver input pk-pk for hover at the vehicle's supply (open loop, sec. 6.1)
DESCRIPTIONS = {
    "bench": "half-system (left actuator and wing) on the six-axis load cell, 10 V supply; drive sweep "
             "3.5/5.0/6.5 V RMS at 23 Hz, then 5.0 V RMS at 20 Hz",
    "proof_mass": "actuator with a proof mass instead of the wing, 10 V supply; 2.5/3.5/4.5 V RMS at 20 Hz, "
                  "then 3.5 V RMS at 17 Hz",
    "thermal": "half-system on the load cell, 23 Hz: 20 s at 5.0 V RMS to heat, then 100 s at 3.0 V RMS "
               "near thermal equilibrium (case below 72 degC)",
    "hover": "free flight from rest 0.5 m above the ground, both wings at a constant open-loop drive near hover",
}
CHANNELS = {
    "bench": ["voltage_left", "current_left", "theta_left", "phi_left", "force_x", "force_y", "force_z",
              "torque_x", "torque_y", "torque_z", "T_case_left"],
    "proof_mass": ["voltage_left", "current_left", "theta_left", "T_case_left"],
    "thermal": ["voltage_left", "current_left", "theta_left", "T_case_left"],  # no load cell: see KIND_DT
    "hover": ["voltage_left", "voltage_right", "current_left", "current_right", "theta_left", "theta_right",
              "phi_left", "phi_right", "pos_x", "pos_z", "pitch"],  # a symmetric vehicle: no roll, yaw or side motion
}


def design(kind: str, vehicle: Vehicle) -> Design:
    """The drive schedule and sample times of one synthetic experiment."""
    if kind not in EXPERIMENT_KINDS:
        raise ValueError(f"--experiment: expected one of {', '.join(EXPERIMENT_KINDS)}, got {kind!r}")
    segs, rate = SEGMENTS[kind], SAMPLE_RATE[kind]
    supply = vehicle.p["actuator"]["supply_voltage"] if kind == "hover" else BENCH_SUPPLY_V
    t_end = sum(s.duration for s in segs)
    t = np.arange(int(round(t_end * rate))) / rate
    drive = {f: np.zeros((t.size, 2)) for f in DRIVE_FIELDS}
    drive["vb"][:] = 2.5
    t0 = 0.0
    for s in segs:
        m = (t >= t0 - 1e-12) & (t < t0 + s.duration - 1e-12)
        drive["freq"][m] = s.freq
        if kind == "hover":
            drive["vpp"][m] = HOVER_VPP
        else:
            drive["vpp"][m, 0] = vpp_for_motor_vrms(s.vrms, supply)  # half-system: the left actuator only
        t0 += s.duration
    return Design(kind=kind, t=t, drive=drive, supply=supply,
                  proof_mass_inertia=PROOF_MASS_INERTIA if kind == "proof_mass" else 0.0, dt=KIND_DT[kind])


def parse_hidden(specs: list[str]) -> dict[str, float | tuple[float, ...] | None]:
    """'NAME', 'NAME=VALUE' (VALUE sets the effect's first parameter) or 'NAME=V1,V2' (its first
    parameters in order) -> {name: value, tuple of values, or None}."""
    out: dict[str, float | tuple[float, ...] | None] = {}
    for spec in specs:
        name, _, val = spec.partition("=")
        name = name.strip()
        if "." in name:   # a vehicle parameter by its key path, VALUE in the vehicle file's unit
            if name in out:
                raise ValueError(f"--hidden {spec!r}: parameter {name} given twice")
            try:
                x = float(val)
            except ValueError:
                raise ValueError(f"--hidden {spec!r}: a vehicle parameter needs VALUE, a number in the unit the "
                                 f"vehicle file gives for it (e.g. --hidden wing.plate_mass=0.1 for 0.1 g)") from None
            if not math.isfinite(x):
                raise ValueError(f"--hidden {spec!r}: VALUE must be a finite number")
            out[name] = x
            continue
        try:
            eff = fx.get(name)
        except ValueError as e:
            raise ValueError(f"--hidden {spec!r}: {e}") from None
        if name in out:
            raise ValueError(f"--hidden {spec!r}: effect {name} given twice")
        if not val:
            out[name] = None
            continue
        cells = val.split(",")
        if len(cells) > len(eff.params):
            raise ValueError(f"--hidden {spec!r}: {name} has {len(eff.params)} parameter(s) "
                             f"({', '.join(q.name for q in eff.params)}), got {len(cells)} values")
        xs = []
        for cell, q in zip(cells, eff.params):
            try:
                x = float(cell)
            except ValueError:
                raise ValueError(f"--hidden {spec!r}: VALUE must be a number ({q.name} [{q.unit}]), "
                                 f"or comma-separated numbers for the first parameters in order") from None
            lo, hi = q.range
            if not (math.isfinite(x) and lo <= x <= hi):
                raise ValueError(f"--hidden {spec!r}: {q.name} must lie in [{lo:g}, {hi:g}] {q.unit}")
            xs.append(x)
        out[name] = xs[0] if len(xs) == 1 else tuple(xs)
    return out


def hidden_vehicle(base: Vehicle, hidden: dict[str, float | tuple[float, ...] | None]) -> Vehicle:
    """The base vehicle with the hidden effects on: the given first parameter(s), the others typical."""
    v = base.copy()
    for name, val in hidden.items():
        if "." in name:
            v = _set_parameter(v, name, val)
            continue
        eff = fx.get(name)
        params = [q.typical for q in eff.params]
        if val is not None:
            given = val if isinstance(val, (tuple, list)) else (val,)
            params[:len(given)] = [float(x) for x in given]
        v.set_effect(name, True, params)
    return v


def _set_parameter(v: Vehicle, path: str, value: float) -> Vehicle:
    """v with the numeric vehicle parameter at key path set to value (in the vehicle file's unit)."""
    sec, key = path.split(".", 1)
    if sec not in v.p or key not in v.p[sec]:
        raise ValueError(f"--hidden {path}={value:g}: {v.path} has no parameter {path}; expected SECTION.KEY of "
                         f"the vehicle file (fwmav-swarm vehicle {v.name} lists them)")
    x = v.p[sec][key]
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ValueError(f"--hidden {path}={value:g}: {path} in {v.path} is not a number (a list or a switch); "
                         f"only numeric scalar parameters can be hidden")
    unit = file_unit(v, path)
    try:
        return set_param(v, path, value, unit)
    except (ValueError, VehicleFileError) as e:
        raise ValueError(f"--hidden {path}={value:g} [{unit}]: {e}") from None


def file_unit(v: Vehicle, path: str) -> str:
    """The unit the vehicle file (or the file it builds on) gives for the parameter at key path."""
    return _file_units(v).get(path, "-")


def add_noise(clean: dict[str, np.ndarray], fraction: float, rng: np.random.Generator,
              corr: float = 0.0, rms_of: dict[str, np.ndarray] | None = None) -> dict[str, np.ndarray]:
    """Gaussian noise of `fraction` times each channel's RMS (of rms_of[c] if given: the true
    signal, before the sensor's offset): independent per sample (corr = 0), or coloured, a
    stationary AR(1) sequence e_i = corr e_(i-1) + sqrt(1 - corr^2) w_i of the same RMS."""
    out = {}
    for c, y in clean.items():
        ref = y if rms_of is None else rms_of[c]
        rms = float(np.sqrt(np.mean(ref ** 2)))
        if fraction <= 0:
            out[c] = y.copy()
            continue
        w = rng.standard_normal(y.shape)
        if corr:
            from scipy.signal import lfilter
            e0 = w[0]
            w = lfilter([math.sqrt(1 - corr * corr)], [1.0, -corr], w[1:], zi=[corr * e0])[0]
            w = np.concatenate([[e0], w])
        out[c] = y + fraction * rms * w
    return out


@dataclass
class Sensor:
    """The acquisition's imperfections a synthetic record gets (docs/diagnose.md, "Sensor nuisances"):
    measured_c(t) = gain_c * true_c(t - delay) + offset_c + drift_c * t + noise_c(t)."""
    delay: float = 0.0                  # [s], measured channels lag the commanded drive
    offset: dict = None                 # channel -> [channel's SI unit]
    gain: dict = None                   # channel -> [-]
    drift: dict = None                  # channel -> [channel's SI unit / s]
    noise_corr: float = 0.0             # AR(1) coefficient of the noise between samples

    def as_json(self) -> dict:
        return {"delay_s": self.delay, "offset": dict(self.offset or {}), "gain": dict(self.gain or {}),
                "drift": dict(self.drift or {}), "noise_corr": self.noise_corr}


MAX_DELAY = 1.0   # [s] longest --delay accepted (and shorter than the record)


def parse_sensor(kind: str, delay: float = 0.0, offset: list[str] | None = None, gain: list[str] | None = None,
                 drift: list[str] | None = None, noise_corr: float = 0.0) -> Sensor:
    """Validates the synth flags --delay SECONDS, --offset CH=V, --gain CH=F, --drift CH=V/s and
    --noise-corr RHO for experiment `kind` (channels: CHANNELS[kind]; values in the channel's SI unit,
    as in the data file's header, docs/measured-data.md)."""
    if kind not in CHANNELS:
        raise ValueError(f"--experiment: expected one of {', '.join(CHANNELS)}, got {kind!r}")
    duration = sum(sg.duration for sg in SEGMENTS[kind])
    if not (isinstance(delay, (int, float)) and math.isfinite(delay) and 0 <= delay <= min(MAX_DELAY, duration / 2)):
        raise ValueError(f"--delay: expected the delay of the measured channels behind the commanded drive in seconds, "
                         f"0 to {min(MAX_DELAY, duration / 2):g} s for the {kind} experiment (e.g. 0.002 for one sample "
                         f"at {SAMPLE_RATE[kind]:g} Hz), got {delay!r}")
    if not (isinstance(noise_corr, (int, float)) and math.isfinite(noise_corr) and 0 <= noise_corr < 1):
        raise ValueError(f"--noise-corr: expected the AR(1) correlation of the noise between samples in [0, 1), "
                         f"got {noise_corr!r}")
    from .measured import COLUMNS

    def channel_values(specs, flag, unit_of, positive=False):
        out = {}
        for sp in specs or []:
            ch, eq, val = sp.partition("=")
            ch = ch.strip()
            if not eq or ch not in CHANNELS[kind]:
                raise ValueError(f"--{flag} {sp!r}: expected CH=VALUE with CH one of the {kind} experiment's channels "
                                 f"({', '.join(CHANNELS[kind])})")
            if ch in out:
                raise ValueError(f"--{flag} {sp!r}: channel {ch} given twice")
            try:
                x = float(val)
            except ValueError:
                x = math.nan
            if not math.isfinite(x) or (positive and x <= 0):
                raise ValueError(f"--{flag} {sp!r}: VALUE must be a {'positive' if positive else 'finite'} number "
                                 f"[{unit_of(ch)}], got {val!r}")
            out[ch] = x
        return out
    return Sensor(float(delay), channel_values(offset, "offset", lambda c: COLUMNS[c][0]),
                  channel_values(gain, "gain", lambda c: "-", positive=True),
                  channel_values(drift, "drift", lambda c: COLUMNS[c][0] + "/s"), float(noise_corr))


def synthesize(kind: str, hidden: dict[str, float | None], noise: float, seed: int,
               vehicle: str = "baseline", sensor: Sensor | None = None) -> tuple[MeasuredData, dict]:
    """Returns (data, truth). Raises ValueError for bad arguments."""
    if not (isinstance(noise, (int, float)) and math.isfinite(noise) and 0 <= noise <= 1):
        raise ValueError(f"--noise: expected a fraction of each channel's RMS in [0, 1], got {noise!r}")
    clean, truth = clean_record(kind, hidden, vehicle, delay=sensor.delay if sensor else 0.0)
    return with_noise(clean, truth, noise, seed, sensor)


def clean_record(kind: str, hidden: dict[str, float | None], vehicle: str = "baseline",
                 delay: float = 0.0) -> tuple[MeasuredData, dict]:
    """The noise-free record and its truth (without noise and seed); delay [s]: the measured
    channels are the state at t - delay (the engine read at that substep)."""
    base = Vehicle.load(vehicle)
    for name in hidden:
        if "." not in name and base.effect_on(name):
            raise ValueError(f"--hidden {name}: already on in the vehicle file {base.path}; hidden effects are "
                             f"switched on relative to a file that has them off")
    truth_v = hidden_vehicle(base, hidden)
    des = design(kind, base)
    des.lag = float(delay)
    clean = simulate(des, [truth_v], CHANNELS[kind])
    clean = {c: y[0] for c, y in clean.items()}
    if any(not np.all(np.isfinite(y)) for y in clean.values()):
        raise RuntimeError(f"the {kind} experiment diverged with hidden effects {hidden}; choose smaller values")
    cols = {"time": des.t.copy()}
    for f in DRIVE_FIELDS:
        for j, side in enumerate(("left", "right")):
            if f != "phase" and (kind == "hover" or side == "left"):
                cols[f"drive_{f}_{side}"] = des.drive[f][:, j].copy()
    cols.update(clean)
    meta = {"experiment": {"kind": kind, "supply_voltage": des.supply, "sim_dt": des.dt,
                           "description": DESCRIPTIONS[kind]},
            "vehicle": vehicle, "source": "synthetic (fwmav-swarm synth)"}
    if kind == "proof_mass":
        meta["experiment"]["proof_mass_inertia"] = des.proof_mass_inertia
    truth = {"experiment": kind, "vehicle": vehicle, "vehicle_path": base.path,
             "hidden": [_truth_entry(base, truth_v, n) for n in hidden]}
    return MeasuredData(columns=cols, kind=kind, vehicle=vehicle, meta=meta), truth


def _truth_entry(base: Vehicle, truth_v: Vehicle, name: str) -> dict:
    """{effect, params} of a hidden effect; of a hidden parameter also its unit and the file's value
    (params in the file's unit, as diagnose names it)."""
    if "." not in name:
        return {"effect": name, "params": dict(zip([q.name for q in fx.get(name).params],
                                                   truth_v.effects[name]["params"]))}
    sec, key = name.split(".", 1)
    unit = file_unit(base, name)
    f = factor(unit)
    return {"effect": name, "params": {key: float(f"{truth_v.p[sec][key] / f:.12g}")}, "unit": unit,
            "file_value": float(f"{base.p[sec][key] / f:.12g}")}


def apply_sensor(cols: dict[str, np.ndarray], t: np.ndarray, sensor: Sensor | None) -> dict[str, np.ndarray]:
    """gain * y + offset + drift * t per channel (the delay is applied when simulating)."""
    if sensor is None:
        return {c: y.copy() for c, y in cols.items()}
    return {c: (sensor.gain or {}).get(c, 1.0) * y + (sensor.offset or {}).get(c, 0.0) + (sensor.drift or {}).get(c, 0.0) * t
            for c, y in cols.items()}


def with_noise(clean: MeasuredData, truth: dict, noise: float, seed: int,
               sensor: Sensor | None = None) -> tuple[MeasuredData, dict]:
    """A copy of a clean record (its delay already simulated) with the sensor's gains, offsets and
    drifts, and noise (fraction of each channel's RMS before the sensor, seeded; AR(1) if
    sensor.noise_corr) on its output channels."""
    rng = np.random.default_rng(seed)
    chans = CHANNELS[clean.kind]
    true = {c: clean.columns[c] for c in chans}
    if sensor is None:
        noisy = add_noise(true, float(noise), rng)
    else:
        noisy = add_noise(apply_sensor(true, clean.time, sensor), float(noise), rng, sensor.noise_corr, rms_of=true)
    cols = {**clean.columns, **noisy}
    t = {**truth, "noise": float(noise), "seed": int(seed)}
    if sensor is not None:
        t["sensor"] = sensor.as_json()
    return MeasuredData(columns=cols, kind=clean.kind, vehicle=clean.vehicle, meta=copy.deepcopy(clean.meta)), t


def write_synthetic(data: MeasuredData, truth: dict, out_dir: str | Path, fmt: str = "csv") -> Path:
    d = Path(out_dir)
    path = write(data, d, fmt=fmt)
    write_atomic(d / "truth.json", json.dumps(truth, indent=2))
    return path
