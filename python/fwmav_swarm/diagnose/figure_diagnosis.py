"""`fwmav-swarm diagnose thesis`: the diagnosis workflow on summary figures (issue 13).

The unit is a figure. Each figure i has a measured value m_i, an uncertainty s_i and a weight w_i
(figure_weights.py, docs/real-vehicle-evidence.md); its standardised gap is z_i = (p_i - m_i) / s_i and
it adds w_i z_i^2 to a chi^2 (the uncertainty inflated by 1/sqrt(w)). Model-derived figures are never
scored; figures without a predictor are listed with the reason (figure_models.NOT_SIMULATED).

The split is FIXED in advance by a rule (FIT_FIGURES): the fit set is the hover operating point's
current and its time to 80 degC (no heatsink), and every rigid-wing lift figure (Table 4.6 raw and
processed lift, peak lift/weight); every other simulated measurement is held out. Reason: these are
the figures issue 13 is about (what a hover costs) and the ones the evidence page reads as the flight
mass and the lift per stroke; everything else - a second thermal configuration, cooling, the actuator
bench of ch. 3, damping, the resonance, the tether's share, and the 841 rpm that conflicts with every
lift figure - tests whatever the fit names.

Candidates: every library effect not on in the vehicle (first parameter over its range, the others
typical), every `estimate:` parameter (candidates.py; key path, file unit) and the payload
(markers + tether as printed: fixed, no free parameter; `payload.extra_mass` in [0, 3] g).

Greedy rounds (as workflow.py): one batched call predicts the fit figures for every candidate on a
GRID_POINTS grid on top of the current model; each candidate's chi^2 is minimised along its grid
(linear interpolation of the predictions); evidence = (chi^2_current - chi^2_min) / 2 - k ln(N_fit) / 2
(k fitted parameters). The leading candidates (evidence >= EVIDENCE_MARGIN, at most TOP) are simulated
at their fitted values for every figure in one batch; the first of them, in order of evidence, whose
directly simulated evidence still clears the margin AND whose held-out chi^2 is lower than the current
model's is named. The held-out figures therefore take part in the decision as a veto (the rule of
issue 13): the held-out comparison below is not a fully independent test of the named set, and the
report says so. The effects named before are refitted with the new one on (one pass along their
grids); interval: parametric bootstrap (N_BOOT redraws of the fit figures within their weighted
uncertainties, refit on the grid) - 2.5 / 97.5 percentiles. Stop when nothing is named.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from .. import effects as fx
from ..vehicle import BENCH_VEHICLE, Vehicle
from . import candidates as cmod
from . import figure_models as fm
from .figure_weights import weight
from .figures import FigureSet, load_figures

FIT_FIGURES = ("hover_current", "hover_case_80c_time", "t46_rigid_lift_raw", "t46_rigid_lift_processed",
               "peak_lift_to_weight")
GRID_POINTS = 5
FINE = 200                 # interpolation points between grid ends
EVIDENCE_MARGIN = 3.0      # ln Bayes factor (about e^3 = 20: "strong", Kass & Raftery 1995)
TOP = 4
N_BOOT = 200
MAX_ROUNDS = 4
UNEXPLAINED_Z = 2.0        # |z| above which a figure stays unexplained
SAME_TOL = 1e-3            # a change below 0.1 % of a figure's uncertainty is no change


@dataclass
class Cand:
    name: str
    kind: str                  # effect | parameter | payload
    param: str
    unit: str
    range: tuple[float, float]
    n_free: int
    apply: object
    typical: float = 0.0


def _effect_candidates(v: Vehicle) -> list[Cand]:
    out = []
    for e in fx.EFFECTS:
        if v.effect_on(e.name):
            continue
        q = e.params[0]

        def ap(veh, x, _e=e):
            w = veh.copy()
            w.set_effect(_e.name, True, [float(x)] + [p.typical for p in _e.params[1:]])
            return w
        out.append(Cand(e.name, "effect", q.name, q.unit, tuple(q.range), 1, ap, q.typical))
    return out


def all_candidates(v: Vehicle) -> list[Cand]:
    out = _effect_candidates(v)
    for c in cmod.parameter_candidates(v, bounds=True) + cmod.payload_candidates(v):
        out.append(Cand(c.name, c.kind, c.param, c.unit, c.range, c.n_free, c.apply, c.typical))
    return out


@dataclass
class FigureResult:
    figset: FigureSet
    vehicle: Vehicle
    repaired: Vehicle
    fit: list[str]
    heldout: list[str]
    baseline: dict[str, float]
    final: dict[str, float]
    named: list[dict]
    rounds: list[dict]
    gap_words: list[str]
    verdict: str
    unexplained: list[dict]
    not_simulated: list[dict]
    wall_s: float = 0.0
    changes: dict = field(default_factory=dict)   # key path / effect -> value in file unit

    def z(self, name: str, pred: dict) -> float:
        f = self.figset[name]
        return (pred[name] - f.value) / f.uncertainty

    def heldout_improved(self) -> dict:
        """Held-out figures where the repaired model is closer to the measurement than the baseline (by
        more than SAME_TOL of the figure's uncertainty; rounding of re-simulated runs counts as unchanged)."""
        d = {n: abs(self.final[n] - self.figset[n].value) - abs(self.baseline[n] - self.figset[n].value)
             for n in self.heldout}
        tol = {n: SAME_TOL * self.figset[n].uncertainty for n in self.heldout}
        better = [n for n in self.heldout if d[n] < -tol[n]]
        worse = [n for n in self.heldout if d[n] > tol[n]]
        same = [n for n in self.heldout if n not in better and n not in worse]
        return {"improved": len(better), "unchanged": len(same), "worse": len(worse), "total": len(self.heldout),
                "fraction": len(better) / max(len(self.heldout), 1), "improved_names": better,
                "unchanged_names": same, "worse_names": worse}

    def as_json(self) -> dict:
        figs = []
        for n in self.fit + self.heldout:
            f = self.figset[n]
            figs.append({"name": n, "unit": f.unit, "measured": f.value, "uncertainty": f.uncertainty,
                         "baseline": _num(self.baseline[n]), "repaired": _num(self.final[n]),
                         "used_for": "fit" if n in self.fit else "heldout", "provenance": f.provenance,
                         "source": f.source, "weight": weight(f)[0]})
        zb = {n: _num(self.z(n, self.baseline)) for n in self.fit}
        za = {n: _num(self.z(n, self.final)) for n in self.fit}
        hb = {n: _num(self.z(n, self.baseline)) for n in self.heldout}
        ha = {n: _num(self.z(n, self.final)) for n in self.heldout}
        return {"kind": "figures", "figure_set": self.figset.name, "vehicle": self.vehicle.name,
                "named": self.named, "gap_before": zb, "gap_after": za, "heldout_before": hb, "heldout_after": ha,
                "gap_units": "z = (model - measured) / uncertainty", "verdict": self.verdict,
                "gap_words": self.gap_words, "figures": figs, "heldout_improved": self.heldout_improved(),
                "unexplained": self.unexplained, "not_simulated": self.not_simulated,
                "rounds": self.rounds, "wall_s": self.wall_s}


def _num(x: float) -> float | None:
    return float(x) if x is not None and math.isfinite(x) else None


def _chi2(pred: dict[str, np.ndarray], names: list[str], figset: FigureSet, meas: dict | None = None) -> np.ndarray:
    """Weighted chi^2 over names for every vehicle (pred[name] (V,)); NaN predictions cost 1e6."""
    tot = 0.0
    for n in names:
        f = figset[n]
        m = f.value if meas is None else meas[n]
        w = weight(f)[0]
        z = (np.asarray(pred[n], float) - m) / f.uncertainty
        tot = tot + np.where(np.isfinite(z), w * z * z, 1e6)
    return np.asarray(tot, float)


def _fine_fit(c: Cand, xs: list, preds: dict[str, np.ndarray], names, figset, meas=None):
    """Minimum of the chi^2 along the candidate's grid (predictions interpolated linearly).
    preds[name] (G,). Returns (x_best, chi2_best)."""
    if c.n_free == 0:
        return None, float(_chi2({n: preds[n] for n in names}, names, figset, meas)[0])
    xs = np.asarray(xs, float)
    xf = np.linspace(xs[0], xs[-1], FINE)
    P = {n: np.interp(xf, xs, preds[n]) if np.all(np.isfinite(preds[n])) else
         np.where(np.isfinite(np.interp(xf, xs, preds[n])), np.interp(xf, xs, preds[n]), np.nan) for n in names}
    chi = _chi2(P, names, figset, meas)
    k = int(np.argmin(chi))
    return float(xf[k]), float(chi[k])


def _describe(figset, names, pred, fit) -> list[str]:
    rows = []
    for n in names:
        f = figset[n]
        z = (pred[n] - f.value) / f.uncertainty
        rows.append((abs(z) * math.sqrt(weight(f)[0]), f"{n} ({'fit' if n in fit else 'held out'}): model "
                     f"{pred[n]:.4g} {f.unit} vs measured {f.value:g} +- {f.uncertainty:g} {f.unit} "
                     f"({'+' if z >= 0 else ''}{z:.1f} sigma; {f.source})"))
    return [t for _, t in sorted(rows, key=lambda r: -r[0])]


def run(figures: str = "thesis", vehicle: str | Vehicle | None = None, seed: int = 0, progress=None,
        max_rounds: int = MAX_ROUNDS, only: list[str] | None = None) -> FigureResult:
    """The whole figure diagnosis. only: restrict the candidates to these names (tests, quick looks)."""
    say = progress or (lambda m: None)
    t0 = time.perf_counter()
    figset = load_figures(figures) if not isinstance(figures, FigureSet) else figures
    fm.check_units(figset)
    base = vehicle if isinstance(vehicle, Vehicle) else Vehicle.load(vehicle or BENCH_VEHICLE)
    rng = np.random.default_rng(seed)
    sim = [f.name for f in figset if f.name in fm.PREDICTORS and f.scorable and weight(f)[0] > 0]
    fit = [n for n in sim if n in FIT_FIGURES]
    held = [n for n in sim if n not in FIT_FIGURES]
    if not fit:
        raise ValueError(f"{figset.path}: none of the fit figures ({', '.join(FIT_FIGURES)}) is in the set")
    not_sim = [{"name": f.name, "reason": fm.status(f)} for f in figset if f.name not in sim]
    N = len(fit)
    say(f"{len(sim)} simulated figures ({len(fit)} fit, {len(held)} held out); {len(not_sim)} not simulated")
    everything = fit + held

    def predict_all(vs, names):
        return fm.predict(vs, names, progress=say)

    p0 = predict_all([base], everything)
    baseline = {n: float(p0[n][0]) for n in everything}
    words = _describe(figset, everything, baseline, fit)
    cur = base
    cur_pred = dict(baseline)
    named, rounds, changes = [], [], {}
    cands = all_candidates(base)
    if only is not None:
        unknown = set(only) - {c.name for c in cands}
        if unknown:
            raise ValueError(f"unknown candidate(s) {', '.join(sorted(unknown))}; known: {', '.join(c.name for c in cands)}")
        cands = [c for c in cands if c.name in only]
    named_cands: dict[str, tuple[Cand, float | None]] = {}
    verdict = ""
    last_grid = {}
    for rnd in range(max_rounds):
        live = [c for c in cands if c.name not in named_cands
                and not (c.name == "payload.markers_and_tether" and "payload.markers_and_tether" in named_cands)]
        if any(n == "payload.markers_and_tether" for n in named_cands):
            live = [c for c in live if c.name != "payload.markers_and_tether"]
        # ---- screening: fit figures on every candidate's grid, one batch
        vs, owner = [], []
        for c in live:
            for x in cmod.grid(_as_cmod(c), GRID_POINTS):
                try:
                    vs.append(c.apply(cur, x))
                    owner.append((c.name, x))
                except ValueError:
                    continue
        say(f"round {rnd + 1}: screening {len(live)} candidates ({len(vs)} vehicles) on the {len(fit)} fit figures")
        P = predict_all(vs, fit)
        chi_cur = float(_chi2({n: np.array([cur_pred[n]]) for n in fit}, fit, figset)[0])
        scored = []
        grids = {}
        for c in live:
            idx = [i for i, (nm, _) in enumerate(owner) if nm == c.name]
            if not idx:
                continue
            xs = [owner[i][1] for i in idx]
            pr = {n: P[n][idx] for n in fit}
            grids[c.name] = (xs, pr)
            x, chi = _fine_fit(c, xs, pr, fit, figset)
            ev = (chi_cur - chi) / 2 - c.n_free * math.log(N) / 2
            scored.append({"name": c.name, "kind": c.kind, "value": x, "unit": c.unit, "chi2_fit": chi,
                           "evidence": ev})
        last_grid = {"grids": grids, "live": live, "base": cur}
        scored.sort(key=lambda d: -d["evidence"])
        lead = [d for d in scored if d["evidence"] >= EVIDENCE_MARGIN][:TOP]
        rd = {"round": rnd + 1, "chi2_fit_current": chi_cur, "candidates": scored[:12], "checked": []}
        rounds.append(rd)
        if not lead:
            best = scored[0] if scored else None
            verdict += ("; " if verdict else "") + (
                f"round {rnd + 1}: nothing clears the evidence margin {EVIDENCE_MARGIN:g} on the fit figures"
                + (f" (best {best['name']}, evidence {best['evidence']:.1f})" if best else ""))
            break
        # ---- the leading candidates at their fitted values, every figure, one batch
        byname = {c.name: c for c in live}
        cvs = [byname[d["name"]].apply(cur, d["value"]) for d in lead]
        say(f"round {rnd + 1}: simulating {', '.join(d['name'] for d in lead)} at their fitted values, all figures")
        PA = predict_all(cvs, everything)
        chi_ho_cur = float(_chi2({n: np.array([cur_pred[n]]) for n in held}, held, figset)[0])
        pick = None
        for j, d in enumerate(lead):
            c = byname[d["name"]]
            chi_fit = float(_chi2({n: PA[n][j:j + 1] for n in fit}, fit, figset)[0])
            ev = (chi_cur - chi_fit) / 2 - c.n_free * math.log(N) / 2
            chi_ho = float(_chi2({n: PA[n][j:j + 1] for n in held}, held, figset)[0])
            ok = ev >= EVIDENCE_MARGIN and chi_ho < chi_ho_cur
            rd["checked"].append({"name": d["name"], "value": d["value"], "evidence_direct": ev,
                                  "heldout_chi2": chi_ho, "heldout_chi2_current": chi_ho_cur,
                                  "passes": ok})
            if ok and pick is None:
                pick = (j, d, c, ev, chi_ho)
        if pick is None:
            verdict += ("; " if verdict else "") + (
                f"round {rnd + 1}: the candidates that clear the evidence margin "
                f"({', '.join(d['name'] for d in lead)}) do not improve the held-out figures (or lose the margin "
                f"when simulated directly)")
            break
        j, d, c, ev, chi_ho = pick
        x = d["value"]
        # ---- interval: parametric bootstrap of the fit figures, refit on the grid
        ci = None
        if c.n_free:
            xs, pr = grids[c.name]
            boot = []
            for _ in range(N_BOOT):
                meas = {n: figset[n].value + figset[n].uncertainty / math.sqrt(weight(figset[n])[0])
                        * rng.standard_normal() for n in fit}
                boot.append(_fine_fit(c, xs, pr, fit, figset, meas)[0])
            ci = [float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))]
        named_cands[c.name] = (c, x)
        cur = c.apply(cur, x)
        cur_pred = {n: float(PA[n][j]) for n in everything}
        entry = {"effect": c.name, "kind": c.kind,
                 "params": {c.param: (None if x is None else float(x))} if c.n_free else {c.param: True},
                 "unit": c.unit, "ci": {c.param: ci} if ci else {},
                 "evidence": {"delta_bic_half": ev, "chi2_fit_before": chi_cur,
                              "chi2_fit_after": float(_chi2({n: PA[n][j:j + 1] for n in fit}, fit, figset)[0]),
                              "heldout_chi2_before": chi_ho_cur, "heldout_chi2_after": chi_ho}}
        named.append(entry)
        rd["named"] = c.name
        say(f"round {rnd + 1}: named {c.name}" + (f" = {x:.4g} {c.unit}" if x is not None else ""))
        # ---- refit the ones named before (one pass along their grids, the others at their values)
        for prev in named[:-1]:
            pc, px = named_cands[prev["effect"]]
            if not pc.n_free:
                continue
            rest = base
            for nm, (cc, xx) in named_cands.items():
                if nm != pc.name:
                    rest = cc.apply(rest, xx)
            xs = cmod.grid(_as_cmod(pc), GRID_POINTS)
            say(f"round {rnd + 1}: refitting {pc.name} with {c.name} on")
            pr = predict_all([pc.apply(rest, xx) for xx in xs], fit)
            nx, _ = _fine_fit(pc, xs, pr, fit, figset)
            boot = []
            for _ in range(N_BOOT):
                meas = {n: figset[n].value + figset[n].uncertainty / math.sqrt(weight(figset[n])[0])
                        * rng.standard_normal() for n in fit}
                boot.append(_fine_fit(pc, xs, pr, fit, figset, meas)[0])
            named_cands[pc.name] = (pc, nx)
            prev["params"][pc.param] = nx
            prev["ci"][pc.param] = [float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5))]
            prev["refitted_in_round"] = rnd + 1
        if len(named) > 1 and any(n[1].n_free for n in named_cands.values()):
            cur = base
            for cc, xx in named_cands.values():
                cur = cc.apply(cur, xx)
            pp = predict_all([cur], everything)
            cur_pred = {n: float(pp[n][0]) for n in everything}
    final = cur_pred
    repaired = cur
    repaired.name = base.name + "+" + "+".join(named_cands) if named_cands else base.name
    for nm, (cc, xx) in named_cands.items():
        changes[nm] = {"value": xx, "unit": cc.unit, "kind": cc.kind, "param": cc.param}
    if named:
        verdict = ("named " + ", then ".join(
            f"{n['effect']}" + ("" if n["kind"] == "payload" and n["effect"].endswith("tether")
                                 else f" = {list(n['params'].values())[0]:.4g} {n['unit']}") for n in named)
                   + (f"; {verdict}" if verdict else ""))
    # ---- what stays unexplained, and the closest candidate for it
    unexplained = []
    bad = [n for n in everything if abs((final[n] - figset[n].value) / figset[n].uncertainty) > UNEXPLAINED_Z]
    if bad:
        say(f"closest candidates for {len(bad)} unexplained figures (grid ends of every candidate)")
        unexplained = _closest(bad, final, last_grid, everything, fit, figset, predict_all)
    res = FigureResult(figset=figset, vehicle=base, repaired=repaired, fit=fit, heldout=held, baseline=baseline,
                       final=final, named=named, rounds=rounds, gap_words=words, verdict=verdict,
                       unexplained=unexplained, not_simulated=not_sim, changes=changes)
    res.wall_s = time.perf_counter() - t0
    return res


def _as_cmod(c: Cand):
    return cmod.Candidate(c.name, c.kind, c.param, c.unit, c.typical, c.range, c.n_free, c.apply)


CLOSEST_POINTS = 7         # grid points per candidate range when looking for the closest candidate


def _closest(bad, final, last_grid, everything, fit, figset, predict_all) -> list[dict]:
    """For each unexplained figure: the candidate (anywhere on a CLOSEST_POINTS grid over its range, on top
    of the final model) that brings it closest to the measurement, what it reaches there, and what that
    does to the fit figures. A candidate that moves the figure past the measurement is reported as such
    (it can explain the figure alone); one that barely moves it says the model has nothing for it."""
    live, cur = last_grid.get("live", []), last_grid.get("base")
    if cur is None:
        return [{"name": n, "model": final[n], "closest": None} for n in bad]
    vs, owner = [], []
    for c in live:
        for x in cmod.grid(_as_cmod(c), CLOSEST_POINTS):
            try:
                vs.append(c.apply(cur, x))
                owner.append((c, x))
            except ValueError:
                pass
    P = predict_all(vs, everything)
    chi_fit_cur = float(_chi2({n: np.array([final[n]]) for n in fit}, fit, figset)[0])
    chi_fit = _chi2(P, fit, figset)
    out = []
    for n in bad:
        f = figset[n]
        gap0 = abs(final[n] - f.value)
        gap = np.abs(P[n] - f.value)
        gap = np.where(np.isfinite(gap), gap, np.inf)
        k = int(np.argmin(gap))
        c, x = owner[k]
        z = (P[n][k] - f.value) / f.uncertainty
        # the largest move any candidate makes, in either direction (a move past the measurement counts)
        moves = np.where(np.isfinite(P[n]), np.abs(P[n] - final[n]), 0.0)
        km = int(np.argmax(moves))
        worst = max(fit, key=lambda m: abs((P[m][k] - figset[m].value) / figset[m].uncertainty))
        zw = (P[worst][k] - figset[worst].value) / figset[worst].uncertainty
        at = f" = {x:.4g} {c.unit}" if x is not None else ""
        if moves[km] < 0.1 * max(gap0, 1e-300):
            cm, xm = owner[km]
            why = (f"no candidate moves {n} by more than {100 * moves[km] / max(gap0, 1e-300):.0f} % of its gap "
                   f"(largest: {cm.name}" + (f" = {xm:.4g} {cm.unit}" if xm is not None else "")
                   + f", {P[n][km]:.4g} {f.unit}); the model has no parameter or effect for it")
        else:
            why = (f"{c.name}{at} moves {n} from {final[n]:.4g} to {P[n][k]:.4g} {f.unit} (measured {f.value:g}): "
                   + (f"still {z:+.1f} sigma off" if abs(z) > UNEXPLAINED_Z else "close enough for this figure alone"))
        why += (f"; the fit figures' chi^2 goes from {chi_fit_cur:.1f} to {chi_fit[k]:.1f} "
                f"(worst: {worst} at {zw:+.1f} sigma)")
        out.append({"name": n, "unit": f.unit, "measured": f.value, "model": final[n],
                    "z": (final[n] - f.value) / f.uncertainty, "closest": c.name,
                    "closest_value": x, "closest_unit": c.unit, "closest_prediction": float(P[n][k]),
                    "closest_chi2_fit": float(chi_fit[k]), "why_not_enough": why})
    return out
