"""One synthetic trial: hide an effect, synthesize noisy data, diagnose, compare with the truth.

Shared by tests/test_diagnose.py and benchmarks/bench_diagnose.py. The workflow sees only the data
(measured.MeasuredData); the truth is used here, afterwards, to score the result.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import effects as fx
from . import synth
from . import workflow


def revealing_experiment(effect: str) -> str:
    """The first experiment kind the library lists for the effect (the one it is tested with); the
    bench for a vehicle parameter (key path)."""
    if "." in effect:
        return "bench"
    return fx.get(effect).experiments[0]


@dataclass
class Trial:
    hidden: str | None
    kind: str
    noise: float
    seed: int
    named: list[str]
    affected: str | None
    heldout_before: float | None
    heldout_after: float | None
    wall_s: float
    result: workflow.Result
    error_before: float | None = None   # held-out RMS error vs the noise-free record, affected channel [SI]
    error_after: float | None = None
    signal_to_noise: float | None = None  # RMS of the hidden effect's change / RMS of the added noise
    params_true: dict | None = None     # every parameter of the hidden effect
    params_fit: dict | None = None      # as named by the workflow (None if not named)

    def param_errors(self) -> dict[str, float]:
        """Relative error of each parameter of the hidden effect (named trials only)."""
        if not self.params_fit:
            return {}
        return {k: abs(self.params_fit[k] - v) / abs(v) for k, v in self.params_true.items() if v}

    @property
    def correct(self) -> bool:
        return self.named == ([self.hidden] if self.hidden else [])

    def _first(self, params: dict | None) -> float | None:
        if not params:
            return None
        if "." in self.hidden:   # a vehicle parameter: params = {last key: value in the file's unit}
            return params[self.hidden.split(".", 1)[1]]
        return params[fx.get(self.hidden).params[0].name]

    @property
    def value_true(self) -> float | None:
        """The hidden effect's first parameter."""
        return self._first(self.params_true)

    @property
    def value_fit(self) -> float | None:
        """Its first parameter as named by the workflow (None if not named)."""
        return self._first(self.params_fit)

    @property
    def param_error(self) -> float | None:
        if self.value_fit is None or self.value_true is None:
            return None
        return abs(self.value_fit - self.value_true) / abs(self.value_true)

    @property
    def heldout_fall(self) -> float | None:
        if self.heldout_before is None or not self.heldout_before:
            return None
        return 1.0 - self.heldout_after / self.heldout_before

    @property
    def error_fall(self) -> float | None:
        """Fall of the held-out model error against the noise-free record (what the data residual
        approaches when the effect is well above the noise, and measures when it is not)."""
        if not self.error_before:
            return None
        return 1.0 - self.error_after / self.error_before


@lru_cache(maxsize=64)
def _clean(kind: str, effect: str | None, value: float | None, delay: float = 0.0):
    return synth.clean_record(kind, {effect: value} if effect else {}, delay=delay)


def affected_channel(kind: str, effect: str, value: float | None) -> str:
    """Channel the hidden effect changes most relative to the channel's RMS (the noise scale), noise-free."""
    d0, _ = _clean(kind, None, None)
    d1, _ = _clean(kind, effect, value)
    rel = {c: np.sqrt(np.mean((d1.columns[c] - d0.columns[c]) ** 2)) / max(np.sqrt(np.mean(d1.columns[c] ** 2)), 1e-300)
           for c in d1.channels}
    return max(rel, key=rel.get)


def run_trial(hidden: str | None, noise: float, seed: int, kind: str | None = None,
              value: float | tuple[float, ...] | None = None, sensor: synth.Sensor | None = None,
              nuisances: bool = True) -> Trial:
    """value: the hidden effect's first parameter, or a tuple of its first parameters (default typical);
    sensor: the acquisition's delay, offsets, gains, drifts and noise colour (synth.Sensor)."""
    kind = kind or (revealing_experiment(hidden) if hidden else "bench")
    delay = sensor.delay if sensor else 0.0
    clean, truth = _clean(kind, hidden, value, delay)
    data, truth = synth.with_noise(clean, truth, noise, seed, sensor)  # = synth.synthesize(...)
    t0 = time.perf_counter()
    res = workflow.run(data, seed=seed, nuisances=nuisances)
    wall = time.perf_counter() - t0
    tr = Trial(hidden, kind, noise, seed, [n["effect"] for n in res.named], None, None, None, wall, res)
    if hidden:
        tr.params_true = dict(truth["hidden"][0]["params"])
        tr.params_fit = next((dict(n["params"]) for n in res.named if n["effect"] == hidden), None)
        c = tr.affected = affected_channel(kind, hidden, value)
        tr.heldout_before, tr.heldout_after = res.heldout_before[c], res.heldout_after[c]
        y = _clean(kind, hidden, value, delay)[0].columns[c]
        y = synth.apply_sensor({c: y}, data.time, sensor)[c]   # the noise-free record as the sensor reads it
        rms = lambda r: float(np.sqrt(np.mean(r ** 2)))
        tr.error_before = rms(y - res.base_pred[c])
        tr.error_after = rms(y - res.heldout_pred[c])
        noise_rms = rms(data.columns[c] - y)
        tr.signal_to_noise = tr.error_before / noise_rms if noise_rms > 0 else float("inf")
    return tr
