"""Output of `fwmav-swarm diagnose`: readable summary, repaired vehicle file, HTML report with PNG plots."""
from __future__ import annotations

import html
from pathlib import Path

import numpy as np
import yaml

from .. import effects as fx
from . import candidates as pc
from ..files import save_figure_atomic, write_atomic
from .localize import N_PHASE_BINS, N_WINDOWS as N_TIME_WINDOWS, phase_profile
from .workflow import EVIDENCE_MARGIN, INCLUSION_MARGIN, MIN_EFFECT, Result


def repaired_yaml(res: Result, data_path: str) -> str:
    """The baseline vehicle file with every named change: library effects switched on at their fitted
    parameters, `estimate:` parameters (key paths) at their fitted value in the file's unit with a
    `source:` citing this diagnosis."""
    effects, sections = {}, {}
    for i, n in enumerate(res.named):
        if pc.is_key_path(n["effect"]):
            sec, key = n["effect"].split(".", 1)
            v = float(n["params"][key])
            ci = n["ci"].get(key)
            ev = n["evidence"]
            src = (f"fwmav-swarm diagnose {data_path}, round {i + 1}: fitted to the {res.kind} record = {v:.4g} "
                   f"{n['unit']}" + (f" [{ci[0]:.4g}, {ci[1]:.4g}] (95 % block bootstrap)" if ci else "")
                   + f"; evidence {ev['delta_bic_half']:.1f}, inclusion {ev['inclusion_probability']:.2f}; "
                   f"was {res.vehicle.sources[sec][key]}")
            sections.setdefault(sec, {})[key] = {"value": float(f"{v:.6g}"), "unit": n["unit"], "source": src}
            continue
        e = fx.get(n["effect"])
        effects[n["effect"]] = {"enabled": True, "params": [float(n["params"][q.name]) for q in e.params]}
    doc = {"base": str(Path(res.vehicle.path).resolve()), "name": res.repaired.name,
           "description": f"{res.vehicle.name} with the effects and parameters named by fwmav-swarm diagnose "
                          f"from {data_path}", **sections}
    if effects:
        doc["effects"] = effects
    return ("# Written by fwmav-swarm diagnose; effect params in the order of `fwmav-swarm effects`; vehicle\n"
            "# parameters (SECTION: KEY) in the file's unit.\n"
            + yaml.safe_dump(doc, sort_keys=False, width=200))


def write_repaired(res: Result, path: Path, data_path: str) -> Path:
    write_atomic(path, repaired_yaml(res, data_path))
    return path


def summary(res: Result) -> str:
    lines = [f"experiment: {res.kind}; baseline vehicle: {res.vehicle.name} ({res.vehicle.path})",
             "where the baseline disagrees with the data:"]
    lines += [f"  - {w}" for w in res.gap_words]
    for rd in res.rounds:
        lines.append(f"round {rd['round']}: candidates by held-out gain (evidence = -dBIC/2, margin {EVIDENCE_MARGIN:g}; "
                     f"inclusion margin {INCLUSION_MARGIN:g}; effect size margin {100 * MIN_EFFECT:g} % of spread)")
        lines.append(f"    {'effect':28s} {'value':>10s} {'evidence':>10s} {'held-out':>10s} {'size %':>7s} {'incl.':>6s}")
        for c in rd["candidates"][:6]:
            lines.append(f"    {c['name']:28s} {c['value']:10.4g} {c['evidence']:10.1f} {c['heldout_gain']:10.1f} "
                         f"{100 * c['effect_size']:7.2f} {c['inclusion']:6.2f}")
        for s in rd["similar"]:
            lines.append(f"    similar fingerprints, hard to separate with these data: {s['effects'][0]} and "
                         f"{s['effects'][1]} (cosine {s['cosine']:+.2f})")
        for p in rd["pairs"]:
            lines.append(f"    pair fit {p['effects'][0]} + {p['effects'][1]}: evidence {p['evidence']:.1f}")
    lines.append(f"verdict: {res.verdict}")
    if res.parameters is not None:
        lines.append(f"estimate: parameters of the vehicle file fitted beside the library effects: "
                     f"{', '.join(res.parameters) or 'none'}")
        if res.inert:
            lines.append(f"  no influence on this experiment at either end of their ranges (not fitted): {', '.join(res.inert)}")
    for n in res.named:
        units = [n["unit"]] if "unit" in n else [q.unit for q in fx.get(n["effect"]).params]
        ps = ", ".join(f"{k} = {v:.4g}" + (f" [{n['ci'][k][0]:.4g}, {n['ci'][k][1]:.4g}] (95 % bootstrap)" if k in n["ci"]
                                             else " (held at typical)") for k, v in n["params"].items())
        lines.append(f"  {n['effect']}: {ps}; units {', '.join(units)}")
    lines.append(f"    {'channel':14s} {'fit before':>11s} {'fit after':>11s} {'held-out before':>16s} {'held-out after':>15s}")
    for c in res.channels:
        lines.append(f"    {c:14s} {res.gap_before[c]:11.4g} {res.gap_after[c]:11.4g} {res.heldout_before[c]:16.4g} "
                     f"{res.heldout_after[c]:15.4g}")
    lines.append("  (residual RMS per channel in SI units; held-out: 5-fold blocked cross-validation)")
    return "\n".join(lines)


def _worst_channels(res: Result, k: int = 4) -> list[str]:
    """Channels the repair changes most (held-out RMS before / after); the largest gaps if nothing was named."""
    if res.named:
        rel = {c: res.heldout_before[c] / max(res.heldout_after[c], 1e-300) for c in res.channels}
    else:
        rel = {c: res.gap_numbers[c]["rms"] / max(res.gap_numbers[c]["noise"], 1e-300) for c in res.channels}
    ranked = sorted(rel, key=lambda c: -rel[c])
    return [c for c in ranked if rel[c] > 1.05][:k] or ranked[:1]


def write_report(res: Result, directory: Path, data_path: str) -> Path:
    """DIR/index.html with overlays and residual-by-phase plots (PNG) before and after."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    chans = _worst_channels(res)
    figs = []
    # overlays: a window of 4 wing beats where the gap is largest
    fig, axes = plt.subplots(len(chans), 1, figsize=(9, 2.3 * len(chans)), sharex=True, squeeze=False)
    c0 = chans[0]
    r0 = np.abs(res.data[c0] - res.base_pred[c0])
    span = 0.2 if res.kind != "thermal" else res.t[-1] - res.t[0]
    w = np.ones(max(int(span / max(res.t[1] - res.t[0], 1e-9)), 1))
    centre = int(np.nanargmax(np.convolve(np.nan_to_num(r0), w, "same")))
    sel = np.abs(res.t - res.t[centre]) <= span / 2
    for ax, c in zip(axes[:, 0], chans):
        ax.plot(res.t[sel], res.data[c][sel], ".", ms=2, color="k", label="measured")
        ax.plot(res.t[sel], res.base_pred[c][sel], color="tab:red", label="baseline")
        ax.plot(res.t[sel], res.final_pred[c][sel], color="tab:blue", label="repaired")
        ax.set_ylabel(c, fontsize=8)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    figs.append(("overlay.png", "Measured data, baseline and repaired model where the gap is largest", fig))
    if res.kind != "thermal":
        fig, axes = plt.subplots(len(chans), 1, figsize=(7, 2.1 * len(chans)), sharex=True, squeeze=False)
        x = (np.arange(N_PHASE_BINS) + 0.5) / N_PHASE_BINS
        for ax, c in zip(axes[:, 0], chans):
            ax.axhline(0, color="0.7", lw=0.8)
            ax.plot(x, phase_profile(res.data[c] - res.base_pred[c], res.phase), "o-", color="tab:red", label="before")
            ax.plot(x, phase_profile(res.data[c] - res.final_pred[c], res.phase), "o-", color="tab:blue", label="after")
            ax.set_ylabel(f"{c} resid.", fontsize=8)
        axes[0, 0].legend(fontsize=7)
        axes[-1, 0].set_xlabel("wing-beat phase (0 = forward stroke reversal, 0.5 = backward)")
        fig.tight_layout()
        figs.append(("residual_phase.png", "Mean residual by wing-beat phase, before and after", fig))
    else:
        # window means: a slow gap far below the per-sample noise shows as a trend; the grey band is
        # +-2 standard errors of a window mean of the repaired model's residual
        fig, axes = plt.subplots(len(chans), 1, figsize=(9, 2.1 * len(chans)), sharex=True, squeeze=False)
        windows = np.array_split(np.arange(res.t.size), min(N_TIME_WINDOWS, res.t.size))
        tw = np.array([res.t[w].mean() for w in windows])
        for ax, c in zip(axes[:, 0], chans):
            before, after = res.data[c] - res.base_pred[c], res.data[c] - res.final_pred[c]
            mean = lambda r: np.array([np.nanmean(r[w]) for w in windows])
            se = np.nanstd(after) / np.sqrt(np.mean([w.size for w in windows]))
            ax.axhspan(-2 * se, 2 * se, color="0.9", label="+-2 s.e. of noise")
            ax.axhline(0, color="0.6", lw=0.8)
            ax.plot(tw, mean(before), "o-", ms=3, color="tab:red", label="before")
            ax.plot(tw, mean(after), "o-", ms=3, color="tab:blue", label="after")
            ax.set_ylabel(f"{c} resid.\n(window mean)", fontsize=8)
        axes[0, 0].legend(fontsize=7, ncol=3)
        axes[-1, 0].set_xlabel("time [s]")
        fig.tight_layout()
        figs.append(("residual_time.png", f"Mean residual over the thermal run in {len(windows)} windows, "
                                          "before and after", fig))
    for name, _, fig in figs:
        save_figure_atomic(fig, d / name, dpi=110)
        plt.close(fig)
    body = [f"<h1>fwmav-swarm diagnose: {html.escape(data_path)}</h1>",
            f"<pre>{html.escape(summary(res))}</pre>"]
    for name, caption, _ in figs:
        body.append(f"<h2>{html.escape(caption)}</h2><img src='{name}' style='max-width:100%'>")
    write_atomic(d / "index.html", "<!doctype html><html><head><meta charset='utf-8'><title>diagnose</title></head><body>"
            + "\n".join(body) + "</body></html>\n")
    return d / "index.html"
