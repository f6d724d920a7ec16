"""Candidates beyond the effect library (issue 13): every vehicle parameter whose `source:` starts
with `estimate:`, and the flight payload.

A parameter candidate is named by its key path in the vehicle file (`wing.plate_mass`); its value is
in the file's unit (the unit the vehicle file gives, e.g. g), its range the physical bounds below or
+-RELATIVE_RANGE of the file's value. Excluded, with the reason:
  wing.n_strips   numerical resolution of the blade-element sum, not a property of the vehicle
  variation.*     vehicle-to-vehicle spreads, used only when a swarm samples its vehicles
Payload candidates: `payload.markers_and_tether` (five 0.15 g markers and the 0.35 g tether as printed in
sec. 6.3: a fixed candidate with no free parameter) and `payload.extra_mass` (unknown mass, range
[0, 3] g: twice the 1.5 g that sec. 6.3's "6 % of the total system weight" leaves beyond 3.2 g +
markers + tether).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from ..units import to_si
from ..vehicle import BENCH_VEHICLE, Vehicle, VehicleFileError, load_raw, resolve_vehicle_path

RELATIVE_RANGE = 0.5
EXCLUDED = {"wing.n_strips": "numerical resolution of the blade-element sum, not a property of the vehicle"}
EXCLUDED_SECTIONS = {"variation": "vehicle-to-vehicle spreads, used only when a swarm samples its vehicles"}
# physical bounds in the file's unit, where +-50 % would leave the physical range or the value is 0
BOUNDS = {
    "wing.pitch_axis_fraction": (0.0, 0.25),     # flexure at or behind the leading edge, at most a quarter chord
    "wing.cop_fraction": (0.25, 0.75),           # centre of pressure between quarter and three-quarter chord
    "flexure.stopper_restitution": (0.0, 0.9),   # plastic .. nearly elastic
    "payload.extra_height": (-30.0, 30.0),       # on the frame, within the motors' extent [mm]
    "payload.marker_height": (-20.0, 40.0),      # [mm]
    "payload.tether_height": (-40.0, 0.0),       # [mm]
    "actuator.winding_resistance": (12.5, 18.75),  # sec. 3.6.2 gives only R > 12.5 Ohm: the bound .. +50 % [Ohm]
}
MARKER_COUNT = 5            # sec. 6.3
EXTRA_MASS_RANGE = (0.0, 3.0)   # [g]


@dataclass(frozen=True)
class Candidate:
    name: str                    # effect name or key path
    kind: str                    # "parameter" | "payload"
    param: str                   # parameter name (last key)
    unit: str                    # file unit
    typical: float               # value in the base vehicle, file unit
    range: tuple[float, float]   # file unit
    n_free: int                  # fitted parameters (0 for the fixed payload)
    apply: Callable[[Vehicle, float | None], Vehicle]
    source: str = ""


def _file_units(v: Vehicle) -> dict:
    try:
        raw = load_raw(Path(v.path))
    except (VehicleFileError, OSError, TypeError):
        raw = load_raw(resolve_vehicle_path(BENCH_VEHICLE))
    return {f"{s}.{k}": e.get("unit", "-") for s, d in raw.items() if isinstance(d, dict)
            for k, e in d.items() if isinstance(e, dict) and "unit" in e}


def factor(unit: str) -> float:
    return float(to_si(1.0, unit))


def set_param(v: Vehicle, path: str, value_file_unit: float, unit: str) -> Vehicle:
    """Copy of v with the parameter at key path set (value in the file's unit); validated."""
    sec, key = path.split(".", 1)
    if sec not in v.p or key not in v.p[sec]:
        raise ValueError(f"unknown vehicle parameter {path!r}; expected SECTION.KEY of the vehicle file")
    out = v.copy()
    out.p[sec][key] = float(value_file_unit) * factor(unit)
    out.validate()
    return out


def parameter_candidates(v: Vehicle, bounds: bool = False) -> list[Candidate]:
    """One candidate per `estimate:` parameter of v (numeric scalars), ranges in the file's unit; with
    `bounds`, also every `bound:` parameter (a value the thesis gives only a bound for, e.g. the winding
    resistance's R > 12.5 Ohm). The figure diagnosis (`diagnose thesis`) searches those too; the
    time-series diagnose does not: on bench records the resistance trades off against the lift factor
    and the motor constant (the bootstrap splits between them), so it would blur what those records
    do identify."""
    units = _file_units(v)
    out = []
    for sec, d in v.sources.items():
        if sec in EXCLUDED_SECTIONS:
            continue
        for key, src in d.items():
            path = f"{sec}.{key}"
            x = v.p[sec][key]
            kind = src.strip().lower()
            if not (kind.startswith("estimate:") or (bounds and kind.startswith("bound:"))) or path in EXCLUDED:
                continue
            if isinstance(x, bool) or not isinstance(x, (int, float)):
                continue
            unit = units.get(path, "-")
            xf = x / factor(unit)
            lo, hi = BOUNDS.get(path, (xf * (1 - RELATIVE_RANGE), xf * (1 + RELATIVE_RANGE)))
            if lo > hi:
                lo, hi = hi, lo
            if lo == hi:
                continue
            out.append(Candidate(path, "parameter", key, unit, float(xf), (float(lo), float(hi)), 1,
                                 lambda veh, val, _p=path, _u=unit: set_param(veh, _p, val, _u), src))
    return out


def _markers_and_tether(v: Vehicle, _x=None) -> Vehicle:
    out = v.copy()
    out.p["payload"]["marker_count"] = MARKER_COUNT
    out.p["payload"]["tether_attached"] = True
    out.validate()
    return out


def payload_candidates(v: Vehicle) -> list[Candidate]:
    out = []
    pl = v.p["payload"]
    if not (int(pl["marker_count"]) == MARKER_COUNT and pl["tether_attached"]):
        out.append(Candidate("payload.markers_and_tether", "payload", "markers_and_tether", "-", 0.0, (0.0, 0.0), 0,
                             _markers_and_tether, "sec. 6.3: five 0.15 g markers and the 0.35 g tether"))
    xf = pl["extra_mass"] / 1e-3
    out.append(Candidate("payload.extra_mass", "payload", "extra_mass", "g", float(xf), EXTRA_MASS_RANGE, 1,
                         lambda veh, val: set_param(veh, "payload.extra_mass", val, "g"),
                         "unknown mass carried in flight (sec. 6.3: the tether is '6 % of the total system weight')"))
    return out


def grid(c: Candidate, n: int) -> list[float | None]:
    if c.n_free == 0:
        return [None]
    lo, hi = c.range
    return [lo + (hi - lo) * i / (n - 1) for i in range(n)]


def is_key_path(name: str) -> bool:
    return "." in name
