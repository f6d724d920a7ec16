"""Output of `fwmav-swarm diagnose thesis`: readable summary and the repaired vehicle file."""
from __future__ import annotations

import yaml

from .. import effects as fx
from .figure_diagnosis import EVIDENCE_MARGIN, FigureResult


def summary(res: FigureResult) -> str:
    L = [f"summary figures: {res.figset.name} ({res.figset.path}); baseline vehicle: {res.vehicle.name}",
         f"split (fixed rule, figure_diagnosis.FIT_FIGURES): fit = {', '.join(res.fit)}; "
         f"{len(res.heldout)} figures held out",
         "where the baseline disagrees with the measurements (largest weighted gap first):"]
    L += [f"  - {w}" for w in res.gap_words[:12]]
    for rd in res.rounds:
        L.append(f"round {rd['round']}: fit chi^2 of the current model {rd['chi2_fit_current']:.1f}; candidates by "
                 f"evidence (margin {EVIDENCE_MARGIN:g})")
        for c in rd["candidates"][:6]:
            v = "fixed" if c["value"] is None else f"{c['value']:.4g} {c['unit']}"
            L.append(f"    {c['name']:34s} {v:>20s}  evidence {c['evidence']:9.1f}")
        for c in rd["checked"]:
            L.append(f"    checked {c['name']}: direct evidence {c['evidence_direct']:.1f}, held-out chi^2 "
                     f"{c['heldout_chi2']:.1f} vs {c['heldout_chi2_current']:.1f} -> "
                     f"{'passes' if c['passes'] else 'rejected'}")
    L.append(f"verdict: {res.verdict}")
    for n in res.named:
        for k, v in n["params"].items():
            ci = n["ci"].get(k)
            L.append(f"  {n['effect']}: {k} = {v}" + (f" {n['unit']} [{ci[0]:.4g}, {ci[1]:.4g}] (95 % parametric "
                                                      f"bootstrap)" if ci else ""))
    L.append(f"    {'figure':38s} {'measured':>12s} {'baseline':>10s} {'repaired':>10s}  used")
    for n in res.fit + res.heldout:
        f = res.figset[n]
        L.append(f"    {n:38s} {f.value:9.4g} {f.unit:>3s}"[:56].ljust(56) +
                 f" {res.baseline[n]:10.4g} {res.final[n]:10.4g}  {'fit' if n in res.fit else 'held out'}")
    h = res.heldout_improved()
    L.append(f"held out: repaired closer to the measurement than the baseline for {h['improved']} of {h['total']} "
             f"({100 * h['fraction']:.0f} %); unchanged {h['unchanged']}, worse {h['worse']}")
    for u in res.unexplained:
        L.append(f"  unexplained: {u['name']} (model {u['model']:.4g} vs {u['measured']:g} {u['unit']}, "
                 f"{u['z']:+.1f} sigma): {u['why_not_enough']}")
    L.append(f"not simulated: {len(res.not_simulated)} figures (--json lists each with the reason)")
    return "\n".join(L)


def repaired_yaml(res: FigureResult, base: str = "thesis_3g2", name: str | None = None) -> str:
    """Vehicle file: `base` with every named change, each value's source citing the diagnosis."""
    fit = ", ".join(res.fit)
    doc: dict = {"base": base, "name": name or res.repaired.name,
                 "description": f"{res.vehicle.name} with what fwmav-swarm diagnose {res.figset.name} named from the "
                                f"thesis's summary figures (docs/real-vehicle.md)"}
    comments = []
    for n in res.named:
        k, v = next(iter(n["params"].items()))
        ci = n["ci"].get(k)
        cite = (f"fwmav-swarm diagnose {res.figset.name}, round {res.named.index(n) + 1}: fitted to {fit}"
                + (f" = {v:.4g} {n['unit']} [{ci[0]:.4g}, {ci[1]:.4g}] (95 % parametric bootstrap)" if ci else "")
                + f"; evidence {n['evidence']['delta_bic_half']:.1f}, held-out chi^2 "
                  f"{n['evidence']['heldout_chi2_before']:.1f} -> {n['evidence']['heldout_chi2_after']:.1f}")
        if n["kind"] == "effect":
            e = fx.get(n["effect"])
            doc.setdefault("effects", {})[n["effect"]] = {
                "enabled": True, "params": [float(v)] + [q.typical for q in e.params[1:]]}
            comments.append(f"# effects.{n['effect']}: {e.params[0].name} {cite}; other parameters typical")
        elif n["effect"] == "payload.markers_and_tether":
            src = f"sec. 6.3 (the flights carried them); named by {cite}"
            doc.setdefault("payload", {})["marker_count"] = {"value": 5, "unit": "-", "source": src}
            doc["payload"]["tether_attached"] = {"value": True, "unit": "-", "source": src}
        else:
            sec, key = n["effect"].split(".", 1)
            doc.setdefault(sec, {})[key] = {"value": float(f"{v:.4g}"), "unit": n["unit"], "source": cite}
    head = ("# Written by fwmav-swarm diagnose " + res.figset.name + " (issue 13); method: docs/real-vehicle.md.\n"
            + "\n".join(comments) + ("\n" if comments else ""))
    return head + yaml.safe_dump(doc, sort_keys=False, width=200)
