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
