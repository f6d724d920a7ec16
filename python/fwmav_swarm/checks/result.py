"""The result of one `fwmav-swarm validate` check: value against the thesis's target."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass
class CheckResult:
    name: str
    value: float
    target: float
    tolerance: str  # human readable, e.g. "±15 %" or "≥ 5×"
    unit: str
    passed: bool
    detail: str = ""


def relative(name: str, value: float, target: float, frac: float, unit: str, detail: str = "") -> CheckResult:
    ok = bool(abs(value - target) <= frac * abs(target))
    return CheckResult(name, float(value), float(target), f"±{frac * 100:g} %", unit, ok, detail)


def absolute(name: str, value: float, target: float, tol: float, unit: str, detail: str = "",
              tol_text: str | None = None) -> CheckResult:
    ok = bool(abs(value - target) <= tol)
    return CheckResult(name, float(value), float(target), tol_text or f"±{tol:g} {unit}".rstrip(), unit, ok, detail)
