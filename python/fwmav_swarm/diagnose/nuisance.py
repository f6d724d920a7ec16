"""The acquisition's own imperfections, fitted before any physics is named (issue 16).

Every bench records its channels through sensors and an acquisition chain that are not perfect:

    measured_c(t) = gain_c * true_c(t - delay) + offset_c + drift_c * t + noise_c(t)

with one delay [s] for all measured channels (the time from the commanded drive to the sample) and
per channel a gain [-], an offset [channel unit] and a slow drift [channel unit / s].

- The delay is estimated on the engine's substep lattice (0.2 ms on the bench, 1 ms in thermal runs)
  from 0 to `max_delay` (measured channels lag the command; a lead is not searched), from one
  simulation of the reference model read at every substep, with every channel's gain, offset and
  drift profiled at each trial delay; the candidates are then simulated with their outputs read at
  t - delay (simulate.Design.lag), which is exact on the lattice.
- Offset and drift enter linearly; the gain multiplies the model. In the candidate search
  (scoring.Problem) each channel's residual is projected off the span of {1, t, reference model}:
  offset and drift exactly, the gain linearised about the reference model (gain * p = p + (gain - 1)
  * reference + (gain - 1) * (p - reference); the last term, gain error times effect size, is
  neglected). The workflow re-estimates the delay and the reference with the repaired model and
  searches again until the named set repeats (workflow.NUISANCE_ROUNDS).
- The values reported (`fit_channels`) are the exact least-squares gain, offset and drift of the
  final model per channel, with 95 % block-bootstrap intervals, like the effects'.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from .scoring import objective
from .simulate import Design, fine_cached, fine_ok, simulate, vehicle_key, _design_key

ALL_TERMS = ("gain", "offset", "drift")
# Which nuisances a channel gets, by experiment kind, from the acquisition chain the thesis describes
# (sec. 2.3, 6.1: an ATI Nano17 Ti load cell, the flap and pitch angles tracked on high-speed video,
# the driver's voltage as an analogue signal and its current through an ACS712 Hall sensor):
# - load-cell forces and torques: an offset (the tare) and a drift (the strain gauges' thermal drift),
#   no gain: the cell is factory-calibrated, and a free gain per axis would absorb every effect that
#   scales the forces (a worn gearbox's smaller amplitude; the spar mass standing in for the plate mass
#   with a 26 % force gain, measured on the plate-mass record of test_wing_masses_told_apart_at_refined_resolution).
# - flap and pitch angles (video): an offset (the zero of the stroke) only; their scale is the image's
#   geometry, and with it the amplitude that tells a scaling effect from a sensor.
# - voltage and current (analogue, Hall sensor): gain, offset and drift (a Hall sensor's sensitivity
#   tolerance is a few percent, its zero drifts with temperature).
# - the case temperature on the bench: all three (in 1.4 s the case warms by a fraction of a kelvin:
#   its sensor's errors dominate that channel, and a heat term must not absorb them); in the thermal
#   run none: that run exists to measure the slow heat terms (bushing heat, speed-dependent
#   convection), which change the case temperature by a fraction of a kelvin in the shape of its own
#   rise, so a case-sensor gain or drift would absorb them entirely and an offset largely (with an
#   offset fitted, bushing heat at its typical 5e-6 W/rpm and 2 % noise was no longer named: evidence
#   -1.0). The record starts at rest at ambient temperature; a thermal run needs a calibrated sensor.
# - free-flight positions and attitudes (motion capture): an offset of the frame only; a gain or drift
#   would absorb the flight's own slow climb or sink.
_LOAD_CELL = {f"{q}_{a}": ("offset", "drift") for q in ("force", "torque") for a in "xyz"}
_VIDEO = {f"{q}_{s}": ("offset",) for q in ("theta", "phi") for s in ("left", "right")}
TERMS = {"bench": {**_LOAD_CELL, **_VIDEO}, "proof_mass": {**_LOAD_CELL, **_VIDEO},
         "thermal": {"T_case_left": (), "T_case_right": (), **_VIDEO},
         "hover": {**_VIDEO, **{c: ("offset",) for c in ("pos_x", "pos_y", "pos_z", "roll", "pitch", "yaw")}}}


def terms(channel: str, kind: str = "bench") -> tuple[str, ...]:
    """The nuisances fitted for a channel in an experiment of this kind."""
    return TERMS.get(kind, {}).get(channel, ALL_TERMS)


def _term_masks(channels: list[str], kind: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(C,) 1/0: gain fitted, drift fitted, offset fitted."""
    return tuple(np.array([1.0 if q in terms(c, kind) else 0.0 for c in channels]) for q in ("gain", "drift", "offset"))


MAX_DELAY_S = 0.02        # [s] longest delay searched ...
MAX_DELAY_SAMPLES = 5     # ... or this many sample intervals, whichever is longer
RIDGE = 1e-10             # relative ridge on the 3 x 3 normal equations (a constant channel)

_fine_cache: dict = {}


def max_delay(t: np.ndarray) -> float:
    """Longest delay searched [s] for a record with sample times t."""
    return max(MAX_DELAY_S, MAX_DELAY_SAMPLES * float(np.median(np.diff(t))))


def fine_predictions(design: Design, vehicles: list, channels: list[str]) -> list[dict[str, np.ndarray]]:
    """[channel -> (steps + 1,)] outputs of each vehicle at every engine substep (one batch for those
    not cached; short records share simulate's cache, long ones a small one here)."""
    if fine_ok(design, channels):
        return fine_cached(design, vehicles, channels)
    dk = _design_key(replace(design, lag=0.0), channels)
    keys = [(dk, vehicle_key(v)) for v in vehicles]
    todo = {k: v for k, v in zip(keys, vehicles) if k not in _fine_cache}
    if todo:
        out = simulate(replace(design, lag=0.0), list(todo.values()), channels, every_step=True)
        for j, k in enumerate(todo):
            _fine_cache[k] = {c: out[c][j] for c in channels}
        while len(_fine_cache) > 12:
            _fine_cache.pop(next(iter(_fine_cache)))
    return [_fine_cache[k] for k in keys]


def _block_sums(y: np.ndarray, p: np.ndarray, t: np.ndarray, mask: np.ndarray, block: np.ndarray, n_blocks: int,
                om: np.ndarray | None = None):
    """Per channel and block the sums of the normal equations of y ~ [p, 1, t]: XtX (C, B, 3, 3),
    Xty (C, B, 3), yty (C, B). y, p, mask (C, n), already scaled; t (n,) scaled."""
    C, n = y.shape
    one = np.ones_like(p) if om is None else np.ones_like(p) * om[:, None]
    X = np.stack([p, one, np.broadcast_to(t, p.shape)], -1) * mask[..., None]   # (C, n, 3)
    # a column that is all zero (a nuisance not fitted for the channel) gets coefficient 0 (ridge)
    yy = y * mask
    H = np.zeros((n, n_blocks))
    H[np.arange(n), block] = 1.0
    XX = (X[..., :, None] * X[..., None, :]).reshape(C, n, 9)
    XtX = (XX.transpose(0, 2, 1) @ H).transpose(0, 2, 1).reshape(C, n_blocks, 3, 3)
    Xty = ((X * yy[..., None]).transpose(0, 2, 1) @ H).transpose(0, 2, 1)
    yty = (yy * yy) @ H
    return XtX, Xty, yty


def _solve(XtX, Xty, yty, weights):
    """Weighted least squares per weight row and channel: (beta (M, C, 3), SSE (M, C))."""
    A = np.einsum("cbij,mb->mcij", XtX, weights)
    b = np.einsum("cbi,mb->mci", Xty, weights)
    s = np.einsum("cb,mb->mc", yty, weights)
    tr = np.trace(A, axis1=-2, axis2=-1)[..., None, None]
    A = A + RIDGE * np.maximum(tr, 1e-300) * np.eye(3)
    beta = np.linalg.solve(A, b[..., None])[..., 0]
    sse = np.maximum(s - np.einsum("mci,mci->mc", beta, b), 0.0)
    return beta, sse


@dataclass
class DelayFit:
    value: float              # [s]
    ci: list                  # [lo, hi] 95 % block bootstrap [s]
    max_searched: float       # [s]
    step: float               # [s] lattice (the engine substep)
    sample_interval: float    # [s]
    profile: np.ndarray       # (K,) J at each lattice delay (all data)


def estimate_delay(design: Design, vehicles: list, data_cols: dict, channels: list[str], block: np.ndarray,
                   weights: np.ndarray) -> tuple[DelayFit, int]:
    """The delay on the substep lattice that minimises J with every channel's gain, offset and drift
    profiled, jointly with the best of `vehicles` (the reference model and candidate grids: a model
    that lacks a phase-shifting effect pulls the delay); weights (M, B): row 0 all ones, the rest
    bootstrap resamples of blocks (their argmins, for the best vehicle, give the interval).
    Returns (fit, index of the best vehicle)."""
    t = design.t
    fines = fine_predictions(design, vehicles, channels)
    y = np.stack([data_cols[c] for c in channels])
    mask = np.isfinite(y).astype(float)
    scale = np.array([np.nanstd(r) if np.nanstd(r) > 0 else 1.0 for r in y])
    y = np.where(mask > 0, y, 0.0) / scale[:, None]
    ts = (t - t[0]) / max(t[-1] - t[0], 1e-300)
    k0 = np.rint(t / design.dt).astype(np.int64)
    K = int(np.floor(max_delay(t) / design.dt + 1e-9))
    F = np.stack([np.stack([np.nan_to_num(f[c], nan=1e3) for c in channels]) for f in fines]) / scale[None, :, None]
    gm, dm, om = _term_masks(channels, design.kind)
    T = ts[None] * dm[:, None] * mask                        # (C, n) the drift column per channel
    n_c = mask.sum(1)                                        # (C,)
    def profile(F, lags):
        J = np.full((F.shape[0], K + 1), np.inf)
        for k in lags:
            J[:, k] = _delay_J(F, k0, k, mask, y, gm, T, n_c, om)
        return J
    # every COARSE-th lag for all models, then every lag for the COARSE_KEEP best models
    J = profile(F, range(0, K + 1, COARSE))
    best = np.argsort(J.min(1))[:COARSE_KEEP]
    Jf = profile(F[best], range(K + 1))
    i = int(best[np.unravel_index(np.argmin(Jf), Jf.shape)[0]])
    fit = _delay_one(design, fines[i], data_cols, channels, block, weights)
    return fit, i


COARSE = 5        # lag stride of the first pass over all models (1 ms on the bench)
COARSE_KEEP = 4   # models whose profile is then evaluated at every lag


def _delay_J(F, k0, k, mask, y, gm, T, n_c, om):
    """J of each model (V,) at lag k substeps, every channel's gain, offset and drift profiled."""
    P = F[:, :, np.minimum(np.maximum(k0 - k, 0), F.shape[2] - 1)] * mask[None]      # (V, C, n)
    Yv = y[None] - P * (1 - gm)[None, :, None]           # a gain not fitted is 1: its model is subtracted
    Pg = P * gm[None, :, None]
    A = np.empty(P.shape[:2] + (3, 3))
    A[..., 0, 0] = np.sum(Pg * Pg, -1)
    A[..., 0, 1] = A[..., 1, 0] = Pg.sum(-1) * om
    A[..., 0, 2] = A[..., 2, 0] = np.einsum("vcn,cn->vc", Pg, T)
    A[..., 1, 1], A[..., 1, 2], A[..., 2, 2] = n_c * om, T.sum(1) * om, np.sum(T * T, 1)
    A[..., 2, 1] = A[..., 1, 2]
    bv = np.stack([np.sum(Pg * Yv, -1), Yv.sum(-1) * om, np.einsum("vcn,cn->vc", Yv, T)], -1)
    A = A + RIDGE * np.maximum(np.trace(A, axis1=-2, axis2=-1), 1e-300)[..., None, None] * np.eye(3)
    beta = np.linalg.solve(A, bv[..., None])[..., 0]
    sse = np.maximum(np.sum(Yv * Yv, -1) - np.einsum("vci,vci->vc", beta, bv), 0.0)
    return objective(sse, n_c[None])


def _delay_one(design, fine, data_cols, channels, block, weights) -> DelayFit:
    t = design.t
    y = np.stack([data_cols[c] for c in channels])
    mask = np.isfinite(y).astype(float)
    scale = np.array([np.nanstd(r) if np.nanstd(r) > 0 else 1.0 for r in y])
    y = np.where(mask > 0, y, 0.0) / scale[:, None]
    ts = (t - t[0]) / max(t[-1] - t[0], 1e-300)
    n_blocks = int(block.max()) + 1
    k0 = np.rint(t / design.dt).astype(np.int64)
    K = int(np.floor(max_delay(t) / design.dt + 1e-9))
    counts = np.einsum("cn,nb->cb", mask, np.eye(n_blocks)[block])
    n = weights @ counts.T                                   # (M, C)
    gm, dm, om = _term_masks(channels, design.kind)
    J = np.empty((weights.shape[0], K + 1))
    for k in range(K + 1):
        idx = np.maximum(k0 - k, 0)
        p = np.stack([np.nan_to_num(fine[c][idx], nan=1e3) for c in channels]) / scale[:, None]
        _, sse = _solve(*_block_sums(y - p * (1 - gm)[:, None], p * gm[:, None], ts[None] * dm[:, None], mask, block,
                                     n_blocks, om), weights)
        J[:, k] = objective(sse, n)
    best = J.argmin(1) * design.dt
    lo, hi = np.percentile(best[1:], [2.5, 97.5]) if weights.shape[0] > 1 else (best[0], best[0])
    return DelayFit(float(best[0]), [float(lo), float(hi)], K * design.dt, design.dt,
                    float(np.median(np.diff(t))), J[0])


def fit_channels(data_cols: dict, pred: dict, channels: list[str], t: np.ndarray, block: np.ndarray,
                 weights: np.ndarray, kind: str = "bench") -> dict[str, dict]:
    """Exact least-squares gain, offset [channel unit] and drift [channel unit / s] of each channel,
    measured ~ gain * pred + offset + drift * t; weights as in estimate_delay (row 0: the estimate,
    the rest: bootstrap resamples for the 95 % interval). Offsets and drifts in SI."""
    y = np.stack([data_cols[c] for c in channels])
    mask = np.isfinite(y).astype(float)
    y = np.where(mask > 0, y, 0.0)
    p = np.stack([np.nan_to_num(pred[c], nan=0.0) for c in channels])
    ys = np.array([np.std(r[m > 0]) if np.std(r[m > 0]) > 0 else 1.0 for r, m in zip(y, mask)])
    T = max(t[-1] - t[0], 1e-300)
    ts = (t - t[0]) / T
    gm, dm, om = _term_masks(channels, kind)
    beta, _ = _solve(*_block_sums((y - p * (1 - gm)[:, None]) / ys[:, None], p / ys[:, None] * gm[:, None],
                                  ts[None] * dm[:, None], mask, block, int(block.max()) + 1, om), weights)
    beta[..., 0] = np.where(gm[None] > 0, beta[..., 0], 1.0)   # a gain not fitted is 1
    g, o, r = beta[..., 0], beta[..., 1] * ys, beta[..., 2] * ys / T       # (M, C) in SI
    # the offset at t = 0 of the record (the drift term is r * (t - t0))
    o = o - r * t[0]
    out = {}
    for i, c in enumerate(channels):
        def est(a):
            lo, hi = np.percentile(a[1:, i], [2.5, 97.5]) if a.shape[0] > 1 else (a[0, i], a[0, i])
            return {"value": float(a[0, i]), "ci": [float(lo), float(hi)]}
        out[c] = {"gain": est(g), "offset": est(o), "drift": est(r)}
        for q in ALL_TERMS:
            out[c][q]["fitted"] = q in terms(c, kind)
    return out
