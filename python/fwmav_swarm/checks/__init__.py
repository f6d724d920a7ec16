"""Checks of the model against the thesis (`fwmav-swarm validate`).

- `thesis`: the model's own physics against the thesis's tables and figures (actuator, aerodynamics,
  thermal, pitch oscillation);
- `flight` / `missions`: the closed-loop flights of chapter 6 (calibrated vehicles on the PID stack);
- `result`: `CheckResult`, what every check returns.

`CHECKS` is the registry in the order `validate` runs them; `run_checks(names)` runs a selection.
"""
from __future__ import annotations

from typing import Callable

from .flight import FLIGHT_CHECKS
from .result import CheckResult
from .thesis import THESIS_CHECKS

CHECKS: list[tuple[str, Callable[[], list[CheckResult]]]] = list(THESIS_CHECKS) + list(FLIGHT_CHECKS)


def run_checks(names: list[str] | None = None,
               progress: Callable[[str], None] | None = None) -> list[CheckResult]:
    """Runs the named checks (all when None) in CHECKS order and returns their results."""
    known = [n for n, _ in CHECKS]
    if names is not None:
        unknown = [n for n in names if n not in known]
        if unknown:
            raise ValueError(f"unknown check(s) {', '.join(map(repr, unknown))}; known checks: {', '.join(known)}")
    results: list[CheckResult] = []
    for name, fn in CHECKS:
        if names is not None and name not in names:
            continue
        if progress is not None:
            progress(name)
        results.extend(fn())
    return results


__all__ = ["CHECKS", "CheckResult", "run_checks"]
