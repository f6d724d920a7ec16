"""`fwmav-swarm diagnose`: find which library effect the model is missing, add it, show the gap shrink.

Candidates are the library effects that are off in the vehicle file and every `estimate:` parameter of
the file (candidates.py: key path, range in the file's unit; `SAME_AS_EFFECT` left out). A parameter is
a one-parameter candidate named by its key path; one that moves no channel at either end of its range
is inert (not fitted). When a parameter leads round 1, every two-parameter effect is first screened on
its joint grid (`_joint_screen`): a one-parameter stand-in must not win only because the screen holds
an effect's second parameter at its typical value.

0. Sensor nuisances first (nuisance.py, issue 16): one acquisition delay of the measured channels
   (fitted on the engine substep lattice, jointly with every first-batch candidate on short records)
   and per channel an offset, drift and gain (nuisance.TERMS: fewer for the thermal run's case
   temperature and free-flight positions), projected off every
   residual (scoring.Problem), so every score below is "with the nuisances fitted"; the delay and
   the gain reference are refitted with the repaired model and the search repeats while the delay
   changes (NUISANCE_ROUNDS).
1. Simulate the experiment with the baseline vehicle on the recorded inputs; describe the gap
   (localize.py).
2. One batched engine call holds the baseline and a grid of every candidate effect's first
   parameter (others at their typical values). Each candidate is fitted (grid + linear
   interpolation, scoring.py), scored by its blocked 5-fold held-out improvement and its
   evidence -dBIC/2, and bootstrapped over blocks of the record (about a wing beat each).
3. The best candidate (held-out score) is named only if it clears every preset margin:
   evidence >= EVIDENCE_MARGIN, held-out gain > 0, held-out effect size >= MIN_EFFECT of some
   channel's spread, and bootstrap inclusion probability >= INCLUSION_MARGIN (the share of block
   resamples in which it is the best candidate and clears the evidence margin). When the evidence
   is split (or a parameter leads), the leading candidates' grids are first densified about their
   fits with the same local grids (`_densified`) and all are rescored: at a high signal-to-noise
   ratio the coarse grid's interpolation error can exceed what tells two candidates apart. A named
   effect is refitted on two finer local grids (batched calls, lattice-aligned so repeated fits
   share simulations) and added to the model.
   Round 2 screens the remaining candidates on the residual, their grid deltas superposed on the
   named effect's (which is refitted alongside, over its local grid). If any candidate still has
   evidence past the margin, those with evidence past it (at most RESCORE_MAX) are simulated again
   with the named effect on (effects interact: a worn gearbox changes how the wing hits its
   stoppers), the leaders' grids densified, and rescored by the same rules. A second named effect is refined likewise, and the first is then refitted with it on.
   An effect with a second parameter is also fitted on a joint grid of both, then by a batched
   multi-start pattern search on direct simulations (`_second_parameter`, `_pattern_search`); the
   second is freed only if that clears the evidence margin by itself.
4. The final model and its held-out fold fits are simulated together (a last batched call) for
   the residual RMS per channel before and after, on the fit and on held-out blocks.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import effects as fx
from . import candidates as pc
from .measured import MeasuredData
from ..vehicle import Vehicle
from . import localize
from . import nuisance as nz
from .scoring import GridFit, Problem, base_sse, bootstrap_weights, fold_weights, objective
from .simulate import Design, fine_ok, simulate_cached
from .blas import one_blas_thread

GRID_POINTS = 9          # coarse grid per candidate in the first batched call
ZOOM_LEVELS = 2          # local grids for a named effect, each 4x finer than the last (9 points, +-1 old step)
K_FOLDS = 5              # blocked cross-validation folds
N_BOOT = 200             # block bootstrap resamples
EVIDENCE_MARGIN = 10.0   # -dBIC/2 in natural-log units (Bayes factor about e^10)
INCLUSION_MARGIN = 0.9   # bootstrap inclusion probability
MIN_EFFECT = 0.005       # held-out RMS explained, fraction of a channel's spread
MAX_EFFECTS = 2
RESCORE_TOP = 3          # leading candidates fitted further before a split is decided (second parameter, densified grid)
RESCORE_MAX = 8          # round 2: at most this many candidates with evidence past the margin on the superposed
                         # screen are re-simulated with the named effect on
SIMILAR = 0.9            # |cosine| of two fitted fingerprints above which they are hard to separate
PATTERN_STARTS = 2       # grid nodes in separate basins the two-parameter search also starts from
PATTERN_ITERATIONS = 14  # batched steps of that search (enough to shrink a step 64-fold with moves)
CLOSE_FLOOR = 0.01       # a repaired model closes the gap when no channel's residual exceeds the noise
                         # (localize.beyond_noise) by more than 1 % of the channel's spread
NUISANCE_ROUNDS = 3      # searches with the delay and gain reference re-estimated from the repaired model
BLOCK_SECONDS = {"bench": 0.05, "proof_mass": 0.05, "hover": 0.05, "thermal": 1.5}
LOG_AXIS = {"stroke_plane_compliance"}
# estimate: parameters left out of the time-series candidates because a library effect is the same
# term of the engine: stopper_rebound's restitution replaces e_stop (cpp/src/dynamics.cpp), so the two
# give identical predictions and no data can tell them apart; the library effect stands for both
SAME_AS_EFFECT = {"flexure.stopper_restitution": "stopper_rebound"}
INERT = 1e-6             # RMS change (fraction of a channel's spread) below which a parameter moved to
                         # either end of its range has no influence on the experiment: not a candidate


@dataclass(frozen=True)
class ParamSpec:
    """An `estimate:` vehicle parameter as a candidate (issue 13), shaped like an effects.EffectSpec:
    name = key path in the vehicle file, one parameter (its last key) in the file's unit."""
    name: str
    params: tuple
    unit: str
    source: str


_PARAMS: dict[str, ParamSpec] = {}   # key path -> spec, for the vehicle of the last run()


def parameter_specs(veh: Vehicle) -> list[ParamSpec]:
    """One candidate per `estimate:` parameter of veh (candidates.py: key paths, ranges in file units)."""
    return [ParamSpec(c.name, (fx.EffectParam(c.param, c.unit, c.typical, c.range),), c.unit, c.source)
            for c in pc.parameter_candidates(veh) if c.name not in SAME_AS_EFFECT]


def spec(name: str):
    """The library effect, or the vehicle-parameter candidate at key path `name`."""
    if pc.is_key_path(name):
        try:
            return _PARAMS[name]
        except KeyError:
            raise ValueError(f"unknown parameter candidate {name!r}: expected the key path SECTION.KEY of an "
                             f"`estimate:` parameter of the vehicle file ({', '.join(_PARAMS) or 'none registered'})") from None
    return fx.get(name)


def grid_values(eff, n: int = GRID_POINTS) -> np.ndarray:
    lo, hi = eff.params[0].range
    if eff.name in LOG_AXIS:
        return np.geomspace(lo, hi, n)
    return np.linspace(lo, hi, n)


def with_effects(base: Vehicle, effects: dict[str, float | list[float]]) -> Vehicle:
    """base with each named effect on: a number sets its first parameter (the others typical), a
    list sets all of them. A key path (`wing.plate_mass`) sets that vehicle parameter, in the file's unit."""
    v = base.copy()
    for name, x in effects.items():
        if pc.is_key_path(name):
            val = x[0] if isinstance(x, (list, tuple)) else x
            v = pc.set_param(v, name, float(val), spec(name).unit)
            continue
        e = fx.get(name)
        v.set_effect(name, True, list(x) if isinstance(x, (list, tuple)) else [x] + [q.typical for q in e.params[1:]])
    return v


def _first(params: float | list[float], x: float) -> list[float] | float:
    """The effect's parameters with the first replaced by x."""
    return [x] + list(params[1:]) if isinstance(params, (list, tuple)) else x


def _second_parameter(prob, design, veh, named, eff, values, J0, channels, say):
    """Joint grid of an effect's first two parameters (9 x 9, one batch), then a batched pattern
    search from its best points (`_pattern_search`). Returns (p0, p1, evidence, p1 grid) of the best
    point found, against J0 (second parameter at its typical value)."""
    q1 = eff.params[1]
    v0, v1 = values, np.linspace(q1.range[0], q1.range[1], GRID_POINTS)
    rest = [q.typical for q in eff.params[2:]]
    vs = [with_effects(veh, {**named, eff.name: [float(a), float(b)] + rest}) for a in v0 for b in v1]
    say(f"fitting {eff.params[0].name} and {q1.name} of {eff.name} together ({len(vs)} values in one batch)")
    P = np.nan_to_num(prob.normalise(simulate_cached(design, vs, channels)), nan=1e3).reshape(
        len(v0), len(v1), len(prob.channels), -1)
    ones, n_all = np.ones((1, prob.n_blocks)), prob.counts.sum(1)[None]
    best = (np.inf, None, None)
    for i in range(len(v0)):   # along p1 at each p0
        J, x, _, _ = GridFit.build(eff.name, v1, P[i], prob.y, prob).best(ones, n_all)
        if J[0] < best[0]:
            best = (float(J[0]), float(v0[i]), float(x[0]))
    for j in range(len(v1)):   # along p0 at each p1
        J, x, _, _ = GridFit.build(eff.name, v0, P[:, j], prob.y, prob, log_axis=eff.name in LOG_AXIS).best(ones, n_all)
        if J[0] < best[0]:
            best = (float(J[0]), float(x[0]), float(v1[j]))
    # starts of the direct search: the line fits' best point and the best grid nodes that are not
    # neighbours of a better one (separate basins: a rugged response can hide the true one)
    Jn = _direct_objective(prob, P.reshape((-1,) + P.shape[2:])).reshape(len(v0), len(v1))
    starts = [(best[1], best[2])]
    for k in np.argsort(Jn, axis=None):
        i, j = np.unravel_index(k, Jn.shape)
        if all(abs(i - a) > 1 or abs(j - b) > 1 for a, b in [(np.argmin(np.abs(v0 - x0)), np.argmin(np.abs(v1 - x1)))
                                                             for x0, x1 in starts]):
            starts.append((float(v0[i]), float(v1[j])))
        if len(starts) >= 1 + PATTERN_STARTS:
            break
    J, p0, p1 = _pattern_search(prob, design, veh, named, eff, values, v1, starts, channels, say)
    if J > best[0]:
        J, p0, p1 = best
    ev = (J0 - J - math.log(float(prob.counts.sum()))) / 2
    return p0, p1, ev, v1


def _joint_screen(prob, design, veh, names, values, J0, channels, say) -> list[tuple[str, float]]:
    """(effect, evidence with both parameters fitted) of every two-parameter library effect among
    names, from the line fits of a 9 x 9 grid of its first two parameters (all in one batch), best first."""
    effs = [fx.get(n) for n in names if not pc.is_key_path(n) and len(fx.get(n).params) > 1]
    if not effs:
        return []
    grids, vs = [], []
    for e in effs:
        v0, v1 = values[e.name], np.linspace(e.params[1].range[0], e.params[1].range[1], GRID_POINTS)
        rest = [q.typical for q in e.params[2:]]
        grids.append((v0, v1))
        vs += [with_effects(veh, {e.name: [float(a), float(b)] + rest}) for a in v0 for b in v1]
    say(f"screening {', '.join(e.name for e in effs)} in both parameters ({len(vs)} values in one batch)")
    P = np.nan_to_num(prob.normalise(simulate_cached(design, vs, channels)), nan=1e3)
    ones, n_all = np.ones((1, prob.n_blocks)), prob.counts.sum(1)[None]
    N = float(prob.counts.sum())
    out = []
    for k, (e, (v0, v1)) in enumerate(zip(effs, grids)):
        Pe = P[k * len(v0) * len(v1):(k + 1) * len(v0) * len(v1)].reshape(len(v0), len(v1), len(prob.channels), -1)
        J = min(min(float(GridFit.build(e.name, v1, Pe[i], prob.y, prob).best(ones, n_all)[0][0]) for i in range(len(v0))),
                min(float(GridFit.build(e.name, v0, Pe[:, j], prob.y, prob, log_axis=e.name in LOG_AXIS)
                          .best(ones, n_all)[0][0]) for j in range(len(v1))))
        out.append((e.name, (J0 - J - 2 * math.log(N)) / 2))
    return sorted(out, key=lambda t: -t[1])


def _direct_objective(prob: Problem, preds: np.ndarray) -> np.ndarray:
    """J of each normalised prediction (V, C, n) on all the data, without interpolation."""
    r = (prob.y[None] - preds) * prob.mask
    return objective(np.sum(r * r, -1), prob.counts.sum(1)[None])


def _pattern_search(prob, design, veh, named, eff, v0, v1, starts, channels, say):
    """Batched compass search over an effect's first two parameters from several starts: each
    iteration simulates the 8 neighbours (axis and diagonal steps) of every live start in one batch,
    moves a start to its best neighbour if that lowers J, else halves its steps; steps begin at one
    coarse grid step (the first parameter in log space on a log axis) and end below 1/64 of it.
    Returns (J, p0, p1) of the best point."""
    log0 = eff.name in LOG_AXIS
    (lo0, hi0), (lo1, hi1) = eff.params[0].range, eff.params[1].range
    u = (lambda x: math.log(x)) if log0 else (lambda x: x)
    uinv = (lambda x: math.exp(x)) if log0 else (lambda x: x)
    s0 = (u(v0[1]) - u(v0[0])) if log0 else v0[1] - v0[0]
    s1 = v1[1] - v1[0]
    rest = [q.typical for q in eff.params[2:]]

    def vehicle(a, b):
        return with_effects(veh, {**named, eff.name: [float(a), float(b)] + rest})

    def clip(a, b):
        return float(np.clip(uinv(a), lo0, hi0)), float(np.clip(b, lo1, hi1))

    pts = [clip(u(a), b) for a, b in starts]
    Js = list(_direct_objective(prob, np.nan_to_num(prob.normalise(
        simulate_cached(design, [vehicle(a, b) for a, b in pts], channels)), nan=1e3)))
    steps = [[s0, s1] for _ in pts]
    dirs = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]
    for it in range(PATTERN_ITERATIONS):
        live = [k for k in range(len(pts)) if steps[k][0] > s0 / 64 or steps[k][1] > s1 / 64]
        if not live:
            break
        cand = [(k, clip(u(pts[k][0]) + dx * steps[k][0], pts[k][1] + dy * steps[k][1]))
                for k in live for dx, dy in dirs]
        say(f"searching {eff.params[0].name} and {eff.params[1].name} of {eff.name} directly "
            f"(iteration {it + 1}, {len(cand)} simulations in one batch)")
        Jc = _direct_objective(prob, np.nan_to_num(prob.normalise(
            simulate_cached(design, [vehicle(a, b) for _, (a, b) in cand], channels)), nan=1e3))
        for k in live:
            idx = [i for i, (kk, _) in enumerate(cand) if kk == k]
            i = min(idx, key=lambda i: Jc[i])
            if Jc[i] < Js[k] - 1e-9:
                pts[k], Js[k] = cand[i][1], float(Jc[i])
            else:
                steps[k] = [steps[k][0] / 2, steps[k][1] / 2]
    k = int(np.argmin(Js))
    return float(Js[k]), pts[k][0], pts[k][1]


@dataclass
class Candidate:
    name: str
    value: float
    evidence: float
    heldout_gain: float
    effect_size: float
    inclusion: float = 0.0
    variant: int = 0               # index of the refitted value of the effect named before
    fold_variants: list[int] = field(default_factory=list)
    fold_values: list[float] = field(default_factory=list)


@dataclass
class Result:
    kind: str
    vehicle: Vehicle
    channels: list[str]
    gap_words: list[str]
    gap_numbers: dict
    named: list[dict]
    rounds: list[dict]
    gap_before: dict
    gap_after: dict
    heldout_before: dict
    heldout_after: dict
    repaired: Vehicle
    verdict: str
    t: np.ndarray = None
    data: dict = None
    base_pred: dict = None
    final_pred: dict = None
    heldout_pred: dict = None      # channel -> (n,) [SI]: each block predicted by the fold fit that did not see it
    phase: np.ndarray = None
    parameters: list = None        # estimate: parameters fitted as candidates (key paths)
    inert: list = None             # estimate: parameters with no influence on this experiment
    final_raw: dict = None         # channel -> (n,) [SI] the repaired model without the sensor nuisances
    base_raw: dict = None          # the same for the baseline
    delay: object = None           # nuisance.DelayFit of the last round
    sensor: dict = None            # {delay_s: {value, ci, ...}, channels: {c: {gain, offset, drift}}, rounds}
    nuisance_rounds: int = 0
    missing: list = None           # channels of the record with no usable sample (all empty or constant)

    def as_json(self) -> dict:
        out = {"named": self.named, "gap_before": self.gap_before, "gap_after": self.gap_after,
               "heldout_before": self.heldout_before, "heldout_after": self.heldout_after}
        if self.sensor is not None:
            out["sensor"] = self.sensor
        out["missing_channels"] = list(self.missing or [])
        return out


def _blocks(t: np.ndarray, kind: str) -> np.ndarray:
    b = np.floor((t - t[0]) / BLOCK_SECONDS[kind]).astype(int)
    return np.minimum(b, max(b.max(), 1))


def _interp_pred(grid: np.ndarray, values: np.ndarray, x: float, log_axis: bool) -> np.ndarray:
    """Linear interpolation of grid predictions (G, C, n) at parameter x."""
    xs = np.log(values) if log_axis else values
    xx = math.log(x) if log_axis else x
    g = int(np.clip(np.searchsorted(xs, xx) - 1, 0, len(xs) - 2))
    w = (xx - xs[g]) / (xs[g + 1] - xs[g])
    return grid[g] + w * (grid[g + 1] - grid[g])


def _current_fit(prob: Problem, y_eff: np.ndarray, base: np.ndarray, weights: np.ndarray,
                 test: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The current model (best variant) per weight row: (J (M,), SSE (M, C) on `test` or `weights`, variant (M,))."""
    cur = np.stack([base_sse(y, base, prob) for y in y_eff])          # (V, C, B)
    n = weights @ prob.counts.T                                        # (M, C)
    J = objective(np.einsum("vcb,mb->mvc", cur, weights), n[:, None, :])  # (M, V)
    v = J.argmin(1)
    s = np.einsum("vcb,mb->mvc", cur, test if test is not None else weights)[np.arange(len(v)), v]
    return J[np.arange(len(v)), v], s, v


def _score_round(prob: Problem, y_eff: np.ndarray, base: np.ndarray, grids: dict, values: dict,
                 rng: np.random.Generator, extra: dict | None = None) -> tuple[list[Candidate], dict]:
    """Fits every candidate to y_eff (V, C, n): the data minus the named effects' deltas, one row per
    variant of the last named effect's parameter (refitted with each candidate); base: the baseline.
    extra: name -> parameters fitted beyond the first (each costs another ln N / 2 of evidence)."""
    B = prob.n_blocks
    counts = prob.counts                               # (C, B)
    n_all = counts.sum(1)                              # (C,)
    N = float(n_all.sum())
    ones = np.ones((1, B))
    train, test = fold_weights(B, K_FOLDS)
    boot = bootstrap_weights(B, N_BOOT, rng)
    n_boot = boot @ counts.T
    J_cur, _, v_cur = _current_fit(prob, y_eff, base, ones)
    _, ho_cur, _ = _current_fit(prob, y_eff, base, train, test)
    ho_cur = ho_cur.sum(0)
    J_cur_boot, _, _ = _current_fit(prob, y_eff, base, boot)
    fits, cands, boot_ev = {}, [], []
    for name, grid in grids.items():
        gf = GridFit.build(name, values[name], grid, y_eff, prob, log_axis=name in LOG_AXIS)
        J, x, _, v = gf.best(ones, n_all[None])
        k = 1 + (extra or {}).get(name, 0)
        ev = (float(J_cur[0]) - float(J[0]) - k * math.log(N)) / 2
        _, xt, ho, vt = gf.best(train, train @ counts.T, test)   # each fold's fit, scored on its held-out blocks
        ho = ho.sum(0)
        ho_gain = float(objective(ho_cur, n_all)) - float(objective(ho, n_all))
        size = float(np.max(np.sqrt(np.maximum(ho_cur - ho, 0.0) / np.maximum(n_all, 1))))
        Jb, _, _, _ = gf.best(boot, n_boot)
        boot_ev.append((J_cur_boot - Jb - k * math.log(N)) / 2)
        fits[name] = gf
        cands.append(Candidate(name, float(x[0]), float(ev), float(ho_gain), size, variant=int(v[0]),
                               fold_values=[float(val) for val in xt], fold_variants=[int(i) for i in vt]))
    boot_ev = np.array(boot_ev)                         # (E, M)
    winner = boot_ev.argmax(0)
    for i, c in enumerate(cands):
        c.inclusion = float(np.mean((winner == i) & (boot_ev[i] >= EVIDENCE_MARGIN)))
    cands.sort(key=lambda c: -c.heldout_gain)
    return cands, {"J_current": float(J_cur[0]), "current_variant": int(v_cur[0]), "fits": fits}


def _fingerprints(prob: Problem, base: np.ndarray, grids: dict, values: dict, cands: list[Candidate]):
    """Pairs of candidates whose fitted deltas look alike (|cos| >= SIMILAR), among those with evidence."""
    live = [c for c in cands if c.evidence > 0][:6]
    d = {}
    for c in live:
        delta = (_interp_pred(grids[c.name], values[c.name], c.value, c.name in LOG_AXIS) - base) * prob.mask
        d[c.name] = delta.ravel()
    pairs = []
    for i, a in enumerate(live):
        for b in live[i + 1:]:
            na, nb = np.linalg.norm(d[a.name]), np.linalg.norm(d[b.name])
            if na > 0 and nb > 0:
                cos = float(d[a.name] @ d[b.name] / (na * nb))
                if abs(cos) >= SIMILAR:
                    pairs.append({"effects": [a.name, b.name], "cosine": cos})
    return pairs


def _pair_fit(prob: Problem, y_eff: np.ndarray, base: np.ndarray, grids: dict, values: dict,
              a: str, b: str, J_cur: float) -> dict:
    """Joint fit of two candidates on their coarse grids (superposed deltas): evidence of the pair."""
    n_all = prob.counts.sum(1)
    N = float(n_all.sum())
    ga, gb = grids[a] - base, grids[b] - base
    best = (np.inf, 0, 0)
    for i in range(ga.shape[0]):
        r = (y_eff - base - ga[i])[None] - gb
        sse = np.sum((r * prob.mask) ** 2, axis=-1)       # (G, C)
        J = objective(sse, n_all[None])
        j = int(J.argmin())
        if J[j] < best[0]:
            best = (float(J[j]), i, j)
    return {"effects": [a, b], "values": [float(values[a][best[1]]), float(values[b][best[2]])],
            "evidence": (J_cur - best[0] - 2 * math.log(N)) / 2}


def _zoom(vals: np.ndarray, x: float, eff, log_axis: bool) -> np.ndarray:
    """9 points 4x finer than `vals` (a uniform grid), spanning one old step either side of the old
    grid point nearest x, aligned to the old grid (so that repeated fits share simulations)."""
    lo, hi = eff.params[0].range
    u = np.log(vals) if log_axis else vals
    ux = math.log(x) if log_axis else x
    step = u[1] - u[0]
    c = u[int(np.argmin(np.abs(u - ux)))]
    new = c + step * np.linspace(-1.0, 1.0, 9)
    new = np.exp(new) if log_axis else new
    new = np.unique(np.clip(new, lo, hi))
    return new


def _densified(prob: Problem, design: Design, veh: Vehicle, named: dict, name: str, vals: np.ndarray,
               grid: np.ndarray, x: float, at, channels: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """A candidate's coarse grid (values, normalised predictions) with the named effect's local
    grids about its fit x merged in (ZOOM_LEVELS levels, each 4x finer and centred on the last
    level's fit; simulated with the effects named so far on, one batch per level). Between the
    coarse grid's 9 points a candidate's response can be far from linear (a wing's rebounds move
    with the stoppers' restitution, 0.12 apart on the coarse grid, within a few hundredths), so at
    a high signal-to-noise ratio the interpolation error of the coarse fit can exceed the
    difference between two candidates; merged, the grid keeps its whole range (bootstrap and fold
    fits) and resolves the fit like the named effect's refinement does."""
    eff = spec(name)
    log_axis = name in LOG_AXIS
    ones, n_all = np.ones((1, prob.n_blocks)), prob.counts.sum(1)[None]
    all_v, all_p = [np.asarray(vals, float)], [grid]
    local, xb = np.asarray(vals, float), x
    for _ in range(ZOOM_LEVELS):
        local = _zoom(local, xb, eff, log_axis)
        P = np.nan_to_num(prob.normalise(simulate_cached(
            design, [with_effects(veh, {**named, name: at(name, float(v))}) for v in local], channels)), nan=1e3)
        _, xx, _, _ = GridFit.build(name, local, P, prob.y, prob, log_axis=log_axis).best(ones, n_all)
        xb = float(xx[0])
        all_v.append(local)
        all_p.append(P)
    v = np.concatenate(all_v)
    P = np.concatenate(all_p)
    v, idx = np.unique(v, return_index=True)   # sorted; a value on several grids once
    return v, P[idx]


def _rescore_densified(prob, design, veh, named, cands, grids, values, at, channels, y, base, rng, extra=None):
    """Rescores a round after densifying the grids of its RESCORE_TOP leading candidates by evidence
    (`_densified`): the naming margins (inclusion above all) then compare the leaders at the
    resolution the winner is refined to, not at their coarse grids' interpolation errors. The
    coarse grids and values are left as they are (the named effect's refinement zooms from them).
    Returns (cands, aux, dense grids, dense values)."""
    lead = sorted(cands, key=lambda c: -c.evidence)[:RESCORE_TOP]
    g2, v2 = dict(grids), dict(values)
    for c in lead:
        v2[c.name], g2[c.name] = _densified(prob, design, veh, named, c.name, values[c.name], grids[c.name],
                                            c.value, at, channels)
    cands, aux = _score_round(prob, y, base, g2, v2, rng, extra)
    return cands, aux, g2, v2


def _rms(prob: Problem, pred: np.ndarray) -> np.ndarray:
    """Residual RMS per channel [SI] of a normalised prediction (C, n)."""
    r = (prob.y - pred) * prob.mask
    return np.sqrt(np.sum(r * r, -1) / np.maximum(prob.mask.sum(-1), 1)) * prob.scale


@one_blas_thread
def run(data: MeasuredData, vehicle: str | None = None, seed: int = 0, progress=None,
        nuisances: bool = True) -> Result:
    """The whole workflow on one data set. progress(message) is called between stages.

    nuisances: fit the acquisition's delay and each channel's offset, gain and drift (nuisance.py)
    with every model compared; False compares the model with the data as recorded."""
    say = progress or (lambda m: None)
    name = vehicle or data.vehicle
    beside = Path(data.path).parent / str(name)
    if vehicle is None and beside.suffix in (".yaml", ".yml") and beside.exists():
        name = beside  # a relative path in the metadata is relative to the data file
    veh = Vehicle.load(name)
    design0 = Design.from_data(data, veh)
    channels = [c for c in data.channels if np.any(np.isfinite(data.columns[c]))
                and np.nanstd(data.columns[c]) > 0]
    if not channels:
        raise ValueError(f"{data.path}: no measured channel varies; nothing to compare")
    from .synth import CHANNELS as KIND_CHANNELS
    missing = [{"channel": c, "reason": "empty (no finite sample)" if not np.any(np.isfinite(data.columns[c]))
                else "constant"} for c in data.channels if c not in channels]
    missing += [{"channel": c, "reason": "not in the record"} for c in KIND_CHANNELS.get(data.kind, [])
                if c not in data.columns]
    blocks = _blocks(data.time, data.kind)
    n_blocks = int(blocks.max()) + 1
    if not nuisances:
        prob = Problem.build(data.columns, channels, blocks)
        res = _search(data, veh, design0, prob, channels, seed, say)
        res.missing = missing
        return res
    boot_w = np.vstack([np.ones((1, n_blocks)), bootstrap_weights(n_blocks, N_BOOT, np.random.default_rng(seed + 1))])
    refs = [veh]
    if fine_ok(design0, channels):
        # short records are simulated at every substep: the first delay is fitted jointly with every
        # candidate of the first batch (a model without the missing effect would pull it)
        _, _, _, vehicles, ends = _first_batch(veh)
        refs = vehicles + ends
        say(f"simulating the baseline and {len(refs) - 1} candidates at every engine substep (any delay is then "
            f"a resampling) in one batch")
    prev = None
    for it in range(NUISANCE_ROUNDS):
        say(f"sensor nuisances, round {it + 1}: estimating the delay of the measured channels (0 to "
            f"{1e3 * nz.max_delay(data.time):.0f} ms) with each channel's offset, gain and drift"
            + (f", jointly with {len(refs)} models" if len(refs) > 1 else ""))
        delay, i = nz.estimate_delay(design0, refs, data.columns, channels, blocks, boot_w)
        if prev is not None and abs(delay.value - prev.delay.value) < 1e-12:
            break   # the same delay with the new model: the gain reference differs only to second order
        ref = refs[i]
        design = replace(design0, lag=delay.value)
        ref_pred = simulate_cached(design, [ref], channels)
        prob = Problem.build(data.columns, channels, blocks, t=data.time,
                             reference={c: ref_pred[c][0] for c in channels},
                             terms=lambda c: nz.terms(c, data.kind))
        res = _search(data, veh, design, prob, channels, seed, say)
        res.delay, res.nuisance_rounds = delay, it + 1
        prev = res
        lead = res.rounds[0]["candidates"][0]
        if not res.named and lead["evidence"] < EVIDENCE_MARGIN:
            break   # nothing beats the baseline
        # the next delay is fitted jointly with the repaired model and the grid of the candidate
        # that leads the last round unnamed: a model without a phase-shifting effect pulls the delay
        named = {n["effect"]: _named_params(n) for n in res.named}
        last = res.rounds[-1]["candidates"][0] if res.rounds[-1]["candidates"] else None
        nxt = last["name"] if last and last["name"] not in named and last["evidence"] >= EVIDENCE_MARGIN else None
        refs = [res.repaired] if res.named else []
        if nxt is not None:
            refs += [with_effects(veh, {**named, nxt: float(x)}) for x in grid_values(spec(nxt))]
        if not refs:
            break
    res = prev
    res.missing = missing
    final = {c: res.final_raw[c] for c in channels}
    fit = nz.fit_channels(data.columns, final, channels, data.time, blocks, boot_w, data.kind)
    # the channels' intervals also cover the named physics' own uncertainty: the fit is repeated with
    # each named parameter at either end of its 95 % interval (one batch) and the intervals joined
    named = {n["effect"]: _named_params(n) for n in res.named}
    ends = []
    for n in res.named:
        for j, (k, _) in enumerate(n["params"].items()):
            for x in n["ci"].get(k, []):
                p = named[n["effect"]]
                ends.append(with_effects(veh, {**named, n["effect"]: float(x) if not isinstance(p, list)
                                               else [float(x) if i == j else q for i, q in enumerate(p)]}))
    if ends:
        pe = simulate_cached(replace(design0, lag=res.delay.value), ends, channels)
        for m in range(len(ends)):
            other = nz.fit_channels(data.columns, {c: pe[c][m] for c in channels}, channels, data.time, blocks, boot_w,
                                    data.kind)
            for c in channels:
                for q in nz.ALL_TERMS:
                    ci = fit[c][q]["ci"]
                    ci[0], ci[1] = min(ci[0], other[c][q]["ci"][0]), max(ci[1], other[c][q]["ci"][1])
    res.sensor = {"delay_s": {"value": res.delay.value, "ci": res.delay.ci, "max_searched": res.delay.max_searched,
                              "step": res.delay.step, "sample_interval": res.delay.sample_interval},
                  "channels": fit, "rounds": res.nuisance_rounds}
    return res


def _named_params(n: dict) -> float | list[float]:
    """A named entry's parameters as with_effects takes them."""
    if pc.is_key_path(n["effect"]):
        return float(next(iter(n["params"].values())))
    return [float(n["params"][q.name]) for q in fx.get(n["effect"]).params]


def _first_batch(veh: Vehicle):
    """(effect candidates, estimate-parameter candidates, grid values by name, the baseline and every
    effect's grid as vehicles, every parameter at both ends of its range as vehicles)."""
    cand_effects = [e for e in fx.EFFECTS if not veh.effect_on(e.name)]
    pspecs = parameter_specs(veh)
    _PARAMS.clear()
    _PARAMS.update({q.name: q for q in pspecs})
    values = {e.name: grid_values(e) for e in cand_effects + pspecs}
    ends = [with_effects(veh, {q.name: float(x)}) for q in pspecs for x in q.params[0].range]
    vehicles = [veh] + [with_effects(veh, {e.name: float(x)}) for e in cand_effects for x in values[e.name]]
    return cand_effects, pspecs, values, vehicles, ends


def _search(data: MeasuredData, veh: Vehicle, design: Design, prob: Problem, channels: list[str], seed: int,
            say) -> Result:
    """Steps 1-4 (module docstring) for a design (its delay) and a problem (its nuisance projection)."""
    rng = np.random.default_rng(seed)
    cand_effects, pspecs, values, vehicles, ends = _first_batch(veh)
    say(f"simulating the baseline, {len(vehicles) - 1} effect candidates ({len(cand_effects)} effects x "
        f"{GRID_POINTS} values) and {len(pspecs)} estimate parameters at both ends of their ranges in one batch")
    raw = simulate_cached(design, vehicles + ends, channels)
    allp = np.nan_to_num(prob.normalise(raw), nan=1e3)   # (V, C, n); diverged candidates: far off
    base0 = allp[0]
    grids, k = {}, 1
    for e in cand_effects:
        grids[e.name] = allp[k:k + GRID_POINTS]
        k += GRID_POINTS
    # an estimate parameter that changes no channel at either end of its range (a ground contact on
    # the clamped bench) cannot be named from this experiment: it is listed as inert, not fitted
    live_p, inert = [], []
    for q in pspecs:
        d = (allp[k:k + 2] - base0[None]) * prob.mask
        k += 2
        ch = np.sqrt(np.sum(d * d, -1) / np.maximum(prob.mask.sum(-1), 1))   # (2, C), fraction of spread
        (live_p if float(ch.max()) >= INERT else inert).append(q)
    if live_p:
        say(f"simulating {len(live_p)} estimate parameters that move the prediction ({len(live_p)} x "
            f"{GRID_POINTS} values) in one batch")
        vs = [with_effects(veh, {q.name: float(x)}) for q in live_p for x in values[q.name]]
        rp = np.nan_to_num(prob.normalise(simulate_cached(design, vs, channels)), nan=1e3)
        for i, q in enumerate(live_p):
            grids[q.name] = rp[i * GRID_POINTS:(i + 1) * GRID_POINTS]
    base_raw = {c: raw[c][0] for c in channels}
    base_pred = prob.fitted(base_raw)       # with the channels' fitted offsets, drifts and gains
    words, numbers = localize.describe(data.time, {c: data.columns[c] for c in channels}, base_pred,
                                       design.drive, data.kind)
    named: dict[str, float] = {}
    named_info, rounds = [], []
    # the named effects' deltas from the baseline, one row per value of the last named effect's local
    # grid: that effect is refitted together with each new candidate
    variants = np.zeros((1,) + base0.shape)
    second: dict[str, float] = {}   # second parameters fitted while screening (evidence split in round 1)

    def at(name: str, x: float) -> float | list[float]:
        """An effect's parameters with the first at x: the others typical, or as fitted in screening."""
        if name not in second:
            return x
        return [x, second[name]] + [q.typical for q in spec(name).params[2:]]
    verdict = ""
    for rnd in range(MAX_EFFECTS):
        y_eff = prob.y[None] - variants
        live = {n: g for n, g in grids.items() if n not in named}
        if not live:
            break
        say(f"round {rnd + 1}: fitting {len(live)} candidates, {K_FOLDS}-fold blocked held-out, {N_BOOT} bootstraps")
        cands, aux = _score_round(prob, y_eff, base0, live, values, rng)
        similar = _fingerprints(prob, base0, live, values, cands)
        top = [c.name for c in cands if c.evidence > 0][:3]
        y_cur = y_eff[aux["current_variant"]]
        pairs = [_pair_fit(prob, y_cur, base0, live, values, a, b, aux["J_current"])
                 for i, a in enumerate(top) for b in top[i + 1:]]
        if rnd > 0 and max(c.evidence for c in cands) >= EVIDENCE_MARGIN:
            # evidence left after the first effect: superposed deltas miss how effects interact, so
            # the leading candidates are simulated again with the named effects on, and rescored
            # (every candidate with evidence past the margin, up to RESCORE_MAX: the superposed
            # screen's ranking is itself what the interaction distorts)
            ranked = sorted(cands, key=lambda c: -c.evidence)
            lead = [c for c in ranked if c.evidence >= EVIDENCE_MARGIN][:RESCORE_MAX] or ranked[:RESCORE_TOP]
            say(f"round {rnd + 1}: rescoring {', '.join(c.name for c in lead)} with {', '.join(named)} on")
            vs = [with_effects(veh, named)] + [with_effects(veh, {**named, c.name: at(c.name, float(x))})
                                               for c in lead for x in values[c.name]]
            rr = np.nan_to_num(prob.normalise(simulate_cached(design, vs, channels)), nan=1e3)
            real = {c.name: rr[1 + i * GRID_POINTS:1 + (i + 1) * GRID_POINTS] for i, c in enumerate(lead)}
            cands, aux = _score_round(prob, prob.y[None], rr[0], real, values, rng)
            # and the leaders' grids densified about their fits (with the named effects on)
            cands, aux, _, _ = _rescore_densified(prob, design, veh, named, cands, real, values, at, channels,
                                                  prob.y[None], rr[0], rng)
            for c in cands:
                c.variant = 0
        param_leads = pc.is_key_path(cands[0].name)
        if rnd == 0 and cands[0].evidence >= EVIDENCE_MARGIN and (cands[0].inclusion < INCLUSION_MARGIN or param_leads):
            # strong evidence split between candidates: an effect whose second parameter is far from
            # its typical value can lose to a look-alike on the first-parameter grid alone. The
            # leading two-parameter candidates are fitted in both parameters (joint grid + pattern
            # search), their grids rebuilt along the first at the fitted second, and all rescored
            lead = [c for c in sorted(cands, key=lambda c: -c.evidence)[:RESCORE_TOP] if len(spec(c.name).params) > 1]
            if param_leads or not lead:
                # a one-parameter candidate leads (an estimate: parameter, or the evidence splits
                # among them): a two-parameter effect can beat it once its second parameter is free
                # (twist lift and drag factors against the air density). Every two-parameter effect's
                # 9 x 9 joint grid (one batch) screens for that; those whose best grid point has more
                # evidence than the leader, with both parameters charged, join the lead
                top_ev = max(c.evidence for c in cands)
                have = {c.name for c in lead}
                for name, ev2 in _joint_screen(prob, design, veh, [c.name for c in cands], values,
                                               aux["J_current"], channels, say):
                    if ev2 > top_ev and name not in have and len(lead) < RESCORE_TOP:
                        lead.append(next(c for c in cands if c.name == name))
                        have.add(name)
            real, extra = dict(live), {}
            if lead:
                for c in lead:
                    e = fx.get(c.name)
                    say("round 1: " + ("an estimate parameter leads" if param_leads else "evidence is split") + f"; fitting both parameters of {c.name}")
                    _, second[c.name], _, _ = _second_parameter(prob, design, veh, named, e, values[c.name],
                                                                aux["J_current"], channels, say)
                    vs = [with_effects(veh, {c.name: at(c.name, float(x))}) for x in values[c.name]]
                    real[c.name] = np.nan_to_num(prob.normalise(simulate_cached(design, vs, channels)), nan=1e3)
                    extra[c.name] = 1
                cands, aux = _score_round(prob, y_eff, base0, real, values, rng, extra)
                grids.update({n: real[n] for n in extra})
            # the split is decided at the leaders' refined resolution: their grids densified about
            # their fits (the coarse grid's interpolation error can exceed what tells them apart)
            cands, aux, dense, dvals = _rescore_densified(prob, design, veh, named, cands, real, values, at,
                                                          channels, y_eff, base0, rng, extra)
            similar = _fingerprints(prob, base0, dense, dvals, cands)
            if extra:
                # a refitted effect's second parameter was fitted on all blocks, so its held-out gain
                # is optimistic: a candidate that clears the inclusion margin (at most one can) leads
                clear = [c for c in cands if c.inclusion >= INCLUSION_MARGIN]
                if clear and clear[0] is not cands[0]:
                    cands.remove(clear[0])
                    cands.insert(0, clear[0])
        best = cands[0]
        checks = {"evidence": best.evidence >= EVIDENCE_MARGIN, "heldout_gain": best.heldout_gain > 0,
                  "effect_size": best.effect_size >= MIN_EFFECT, "inclusion": best.inclusion >= INCLUSION_MARGIN}
        rounds.append({"round": rnd + 1, "candidates": [c.__dict__ for c in cands], "similar": similar,
                       "pairs": pairs, "best": best.name, "checks": checks})
        if not all(checks.values()):
            failed = ", ".join(k for k, ok in checks.items() if not ok)
            if rnd == 0:
                verdict = (f"no effect in the library explains the gap (nor does any estimate: parameter of the vehicle "
                           f"file): the best candidate, {best.name}, fails "
                           f"the margin on {failed} (evidence {best.evidence:.1f}, held-out gain {best.heldout_gain:.1f}, "
                           f"effect size {100 * best.effect_size:.2f} % of the spread, inclusion {best.inclusion:.2f})")
                split = [c for c in cands if c.inclusion >= 0.05]
                if not checks["inclusion"] and checks["evidence"] and len(split) > 1:
                    verdict += ("; the bootstrap splits between " + ", ".join(f"{c.name} ({c.inclusion:.2f})"
                                                                        for c in split)
                                + ": these data do not tell them apart")
                worst = max(numbers, key=lambda c: numbers[c]["rms"] ** 2 - numbers[c]["noise"] ** 2)
                w = numbers[worst]
                verdict += (f". The gap stays: largest in {worst}, residual RMS {w['rms']:.3g} "
                            f"({100 * w['relative_rms']:.1f} % of its spread) against a noise level of {w['noise']:.3g}")
            else:
                verdict += (f"; no second effect: the best remaining candidate, {best.name}, fails the margin on "
                            f"{failed} (evidence {best.evidence:.1f}, inclusion {best.inclusion:.2f})")
            break
        # refine the named effect on finer local grids, with the effects named so far on
        eff = spec(best.name)
        say(f"round {rnd + 1}: {best.name} clears the margins; refining {eff.params[0].name}")
        local, loc, x_best = values[best.name], None, best.value
        for level in range(ZOOM_LEVELS):
            local = _zoom(local, x_best, eff, best.name in LOG_AXIS)
            loc_raw = simulate_cached(design, [with_effects(veh, {**named, best.name: at(best.name, float(x))}) for x in local], channels)
            loc = np.nan_to_num(prob.normalise(loc_raw), nan=1e3)
            gf = GridFit.build(best.name, local, loc, prob.y, prob, log_axis=best.name in LOG_AXIS)
            Bn = prob.n_blocks
            counts = prob.counts
            _, x, _, _ = gf.best(np.ones((1, Bn)), counts.sum(1)[None])
            x_best = float(x[0])
            if level == 0:  # the widest local grid: the values this effect may take when refitted later
                wide, wide_local = loc, local
        boot = bootstrap_weights(Bn, N_BOOT, rng)
        train, _ = fold_weights(Bn, K_FOLDS)
        ones, n_all = np.ones((1, Bn)), counts.sum(1)[None]
        J0, x, _, _ = gf.best(ones, n_all)
        params = [float(x[0])] + [q.typical for q in eff.params[1:]]
        if best.name in second:
            params[1] = second[best.name]
        ci = {}
        folds = [[float(v)] + params[1:] for v in gf.best(train, train @ counts.T)[1]]
        if len(eff.params) > 1:
            p0, p1, ev1, v1 = _second_parameter(prob, design, veh, named, eff, values[best.name], float(J0[0]),
                                                channels, say)
            if best.name in second and ev1 < 0:  # the refined screening fit is the better point
                p0, p1 = params[0], params[1]
            if ev1 >= EVIDENCE_MARGIN or best.name in second:  # (screening already paid for it)
                # the searched point stands; 1-D local grids through it (+-1/4 coarse step, 9 values
                # each, one batch) give the bootstrap intervals and the fold fits
                q1 = eff.params[1]
                say(f"round {rnd + 1}: {q1.name} of {best.name} differs from its typical value ("
                    + ("fitted in screening" if best.name in second else f"evidence {ev1:.1f}") + ")")
                g1_vals = np.unique(np.clip(p1 + (v1[1] - v1[0]) / 4 * np.linspace(-1, 1, 9), *q1.range))
                vc = values[best.name]
                if best.name in LOG_AXIS:
                    local = np.exp(math.log(p0) + (math.log(vc[1]) - math.log(vc[0])) / 4 * np.linspace(-1, 1, 9))
                else:
                    local = p0 + (vc[1] - vc[0]) / 4 * np.linspace(-1, 1, 9)
                local = np.unique(np.clip(local, *eff.params[0].range))
                vs = ([with_effects(veh, {**named, best.name: [p0, float(y)] + params[2:]}) for y in g1_vals]
                      + [with_effects(veh, {**named, best.name: [float(v), p1] + params[2:]}) for v in local])
                rr = np.nan_to_num(prob.normalise(simulate_cached(design, vs, channels)), nan=1e3)
                g1 = GridFit.build(best.name, g1_vals, rr[:len(g1_vals)], prob.y, prob)
                gf = GridFit.build(best.name, local, rr[len(g1_vals):], prob.y, prob, log_axis=best.name in LOG_AXIS)
                params[0], params[1] = p0, p1
                ci[q1.name] = [float(q) for q in np.percentile(g1.best(boot, boot @ counts.T)[1], [2.5, 97.5])]
                folds = [[float(a), float(b)] + params[2:] for a, b in
                         zip(gf.best(train, train @ counts.T)[1], g1.best(train, train @ counts.T)[1])]
        pname = eff.params[0].name
        xb = gf.best(boot, boot @ counts.T)[1]
        ci = {pname: [float(q) for q in np.percentile(xb, [2.5, 97.5])], **ci}
        named[best.name] = params
        variants = wide - base0[None]
        named_info.append({"effect": best.name, "params": dict(zip([q.name for q in eff.params], params)),
                           "ci": ci,
                           "evidence": {"delta_bic_half": best.evidence, "heldout_gain": best.heldout_gain,
                                        "inclusion_probability": best.inclusion,
                                        "effect_size_fraction": best.effect_size},
                           "_folds": folds, "_wide": wide_local})
        if pc.is_key_path(best.name):   # a vehicle parameter: its value in the file's unit
            named_info[-1]["unit"] = eff.unit
        for prev in named_info[:-1]:
            # refit each effect named before with the new one on (its widest local grid, one batch)
            pn, pe = prev["effect"], spec(prev["effect"])
            say(f"round {rnd + 1}: refitting {pn} with {best.name} on")
            others = {k: v for k, v in named.items() if k != pn}
            rr = simulate_cached(design, [with_effects(veh, {**others, pn: _first(named[pn], float(x))})
                                          for x in prev["_wide"]], channels)
            gp = GridFit.build(pn, prev["_wide"], np.nan_to_num(prob.normalise(rr), nan=1e3), prob.y, prob,
                               log_axis=pn in LOG_AXIS)
            _, xp, _, _ = gp.best(np.ones((1, Bn)), counts.sum(1)[None])
            _, xpb, _, _ = gp.best(boot, boot @ counts.T)
            _, xpf, _, _ = gp.best(train, train @ counts.T)
            named[pn] = _first(named[pn], float(xp[0]))
            prev["params"][pe.params[0].name] = float(xp[0])
            prev["ci"][pe.params[0].name] = [float(q) for q in np.percentile(xpb, [2.5, 97.5])]
            prev["_folds"] = [_first(f, float(v)) for f, v in zip(prev["_folds"], xpf)]
        verdict = ("named " if rnd == 0 else verdict + "; then ") + f"{best.name} (" + ", ".join(
            f"{q.name} = {v:.4g} {q.unit}" for q, v in zip(eff.params, params) if q.name in ci) + ")"
        if rnd > 0:
            verdict += "; refitted " + ", ".join(f"{p['effect']} ({spec(p['effect']).params[0].name} = "
                                                 f"{named[p['effect']][0]:.4g})" for p in named_info[:-1])
    # final model, and each fold's model for the held-out residual, in one batch
    repaired = with_effects(veh, named)
    repaired.name = f"{veh.name}+{'+'.join(named)}" if named else veh.name
    fold_models = []
    for f in range(K_FOLDS):
        fold_models.append(with_effects(veh, {ni["effect"]: ni["_folds"][f] for ni in named_info}))
    say("simulating the repaired model and its held-out fold fits")
    fin_raw = simulate_cached(design, [repaired] + fold_models if named else [veh], channels)
    fin = np.nan_to_num(prob.normalise(fin_raw), nan=1e3)
    _, test = fold_weights(prob.n_blocks, K_FOLDS)
    fitted = prob.fitted(fin_raw)           # (models, n) per channel, nuisances fitted
    fin_fit = {c: fitted[c][0] for c in channels}
    heldout_pred = np.zeros_like(base0)
    heldout_si = {c: fitted[c][0].copy() for c in channels}
    if named:
        for f in range(K_FOLDS):
            sel = test[f][prob.block] > 0
            heldout_pred[:, sel] = fin[1 + f][:, sel]
            for c in channels:
                heldout_si[c][sel] = fitted[c][1 + f][sel]
    else:
        heldout_pred = fin[0]
    if named:
        # does the repaired model close the gap? A library effect can stand in for a missing one
        # (a stiffer spring "explained" by gearbox wear) and still leave a gap far beyond the noise
        left = {}
        for i, c in enumerate(channels):
            y = data.columns[c]
            differs, r_after, sig = localize.beyond_noise(y - fin_fit[c], float(np.nanstd(y)) or 1.0,
                                                          floor=CLOSE_FLOOR, coloured=True)
            if differs:
                left[c] = (r_after, sig)
        for ni in named_info:
            ni["evidence"]["closes_gap"] = not left
            ni["evidence"]["residual_over_noise"] = {c: a / s if s > 0 else math.inf for c, (a, s) in left.items()}
        if left:
            verdict += ("; but the named model does not close the gap: beyond the noise remains in "
                        + ", ".join(f"{c} (residual RMS {a:.3g}, {a / s:.1f} x the noise level)" if s > 0 else
                                    f"{c} (residual RMS {a:.3g})" for c, (a, s) in
                                    sorted(left.items(), key=lambda kv: -kv[1][0] / max(kv[1][1], 1e-300)))
                        + ": the library may lack the effect behind it; treat the fit as a stand-in")
    rms = lambda pred: {c: float(v) for c, v in zip(channels, _rms(prob, pred))}
    # the baseline has no fitted parameters: its held-out residual is its residual
    res = Result(kind=data.kind, vehicle=veh, channels=channels, gap_words=words, gap_numbers=numbers,
                 named=[{**{k: ni[k] for k in ("effect", "params", "ci", "evidence", "unit") if k in ni},
                         "fold_params": [list(f) if isinstance(f, (list, tuple)) else [f] for f in ni["_folds"]]}
                        for ni in named_info],
                 rounds=rounds, gap_before=rms(base0), gap_after=rms(fin[0]), heldout_before=rms(base0),
                 heldout_after=rms(heldout_pred), repaired=repaired, verdict=verdict, t=data.time,
                 data={c: data.columns[c] for c in channels}, base_pred=base_pred,
                 final_pred=fin_fit, heldout_pred=heldout_si, final_raw={c: fin_raw[c][0] for c in channels},
                 base_raw=base_raw,
                 phase=localize.beat_phase(data.time, design.drive, base_raw)[0],
                 parameters=[q.name for q in live_p], inert=[q.name for q in inert])
    return res
