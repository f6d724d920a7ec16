"""Unit conversion at the edges: every parameter file names its units; inside everything is SI."""
from __future__ import annotations

import math

# factor to SI for each accepted unit string
_FACTORS = {
    "-": 1.0, "": 1.0,
    "m": 1.0, "mm": 1e-3, "cm": 1e-2,
    "kg": 1.0, "g": 1e-3, "mg": 1e-6,
    "s": 1.0, "ms": 1e-3,
    "rad": 1.0, "deg": math.pi / 180.0,
    "hz": 1.0, "rpm": 1.0,
    "n": 1.0, "mn": 1e-3,
    "v": 1.0, "a": 1.0, "ma": 1e-3, "ohm": 1.0, "w": 1.0,
    "j/k": 1.0, "k/w": 1.0, "w/rpm": 1.0, "k/w/rpm": 1.0, "1/k": 1.0,
    "degc": 1.0,
    "kg*m^2": 1.0, "g*mm^2": 1e-9,
    "n*m/a": 1.0, "n*m/rad": 1.0, "n*mm/rad": 1e-3, "mn*mm/rad": 1e-6,
    "n*m*s/rad": 1.0,
    "kg/m^3": 1.0, "m/s^2": 1.0, "m/s": 1.0, "n/m": 1.0, "n*s/m": 1.0,
}


def to_si(value, unit: str, where: str = ""):
    """Converts a number or list of numbers from `unit` to SI. Temperatures stay in °C."""
    key = str(unit).strip().lower().replace(" ", "")
    if key not in _FACTORS:
        raise ValueError(f"{where}: unknown unit {unit!r}; expected one of {sorted(k for k in _FACTORS if k)}")
    f = _FACTORS[key]
    if isinstance(value, bool):
        return value
    if isinstance(value, (list, tuple)):
        return [float(v) * f for v in value]
    return float(value) * f

