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
from .localize import UNITS
from .workflow import EVIDENCE_MARGIN, INCLUSION_MARGIN, MIN_EFFECT, Result, spec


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
    if res.missing:
        lines.append("channels not compared: " + ", ".join(f"{m['channel']} ({m['reason']})" for m in res.missing))
    if res.sensor:
        d = res.sensor["delay_s"]
        lines.append(f"sensor nuisances (fitted with every model): delay {1e3 * d['value']:.2f} ms "
                     f"[{1e3 * d['ci'][0]:.2f}, {1e3 * d['ci'][1]:.2f}] (95 % bootstrap; {d['value'] / d['sample_interval']:.2f} "
                     f"samples); per channel gain, offset, drift:")
        for c, v in res.sensor["channels"].items():
            u = UNITS.get(c, "-")
            lines.append(f"    {c:14s} gain {v['gain']['value']:.4g} [{v['gain']['ci'][0]:.4g}, {v['gain']['ci'][1]:.4g}]; "
                         f"offset {v['offset']['value']:.4g} {u} [{v['offset']['ci'][0]:.4g}, {v['offset']['ci'][1]:.4g}]; "
                         f"drift {v['drift']['value']:.4g} {u}/s [{v['drift']['ci'][0]:.4g}, {v['drift']['ci'][1]:.4g}]")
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
    lines.append(f"    {'channel':14s} {'unit':5s} {'fit before':>11s} {'fit after':>11s} {'held-out before':>16s} {'held-out after':>15s}")
    for c in res.channels:
        lines.append(f"    {c:14s} {UNITS.get(c, '-'):5s} {res.gap_before[c]:11.4g} {res.gap_after[c]:11.4g} "
                     f"{res.heldout_before[c]:16.4g} {res.heldout_after[c]:15.4g}")
    lines.append("  (residual RMS per channel, sensor nuisances fitted; held-out: 5-fold blocked cross-validation)")
    return "\n".join(lines)


def _worst_channels(res: Result, k: int = 4) -> list[str]:
    """Channels the repair changes most (held-out RMS before / after); the largest gaps if nothing was named."""
    if res.named:
        rel = {c: res.heldout_before[c] / max(res.heldout_after[c], 1e-300) for c in res.channels}
    else:
        rel = {c: res.gap_numbers[c]["rms"] / max(res.gap_numbers[c]["noise"], 1e-300) for c in res.channels}
    ranked = sorted(rel, key=lambda c: -rel[c])
    return [c for c in ranked if rel[c] > 1.05][:k] or ranked[:1]


def _unit(c: str) -> str:
    return UNITS.get(c, "-")


def _param_units(name: str) -> list[str]:
    """Units of a candidate's parameters (a library effect's, or an estimate: parameter's file unit)."""
    try:
        return [q.unit for q in spec(name).params]
    except ValueError:
        return ["-"]


def _edge_note(v: float, ci, lattice: str = "the interpolation lattice of the parameter, 1/160 of a coarse grid step") -> str:
    """A comment on a bootstrap interval whose point estimate lies on its edge ('' if it does not)."""
    if not _on_edge(v, ci):
        return ""
    if abs(ci[1] - ci[0]) <= 1e-9 * max(abs(v), 1e-300):
        return (f"every block resample gives the same value as the full fit: the fit is made on a lattice ({lattice}) "
                f"and the data pin it to one lattice point, so the statistical uncertainty is below the lattice step "
                f"and the interval collapses to that point")
    return (f"the point estimate lies on an edge of its 95 % interval: the fit is made on a lattice ({lattice}); "
            f"most block resamples land on the same lattice point as the full fit and the rest on one side, so the "
            f"interval is lopsided and about a lattice step wide: it says the uncertainty is of the order of the "
            f"lattice step, not that the estimate is biased")


def _on_edge(v: float, ci) -> bool:
    if not ci:
        return False
    tol = 1e-9 * max(abs(v), abs(ci[0]), abs(ci[1]), 1e-300)
    return abs(v - ci[0]) <= tol or abs(v - ci[1]) <= tol


def _fmt(x: float, unit: str = "") -> str:
    s = f"{x:.4g}"
    return f"{s} {unit}".strip() if unit and unit != "-" else s


def _esc(x) -> str:
    return html.escape(str(x))


CSS = """
body{font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif;max-width:1100px;margin:1.5em auto;padding:0 1em;
color:#222;line-height:1.45}
h1{font-size:1.5em;margin-bottom:.2em} h2{font-size:1.2em;margin-top:1.6em;border-bottom:1px solid #ddd}
.sub{color:#555;margin-top:0}
.verdict{border-left:6px solid #2a7;background:#eefaf3;padding:.7em 1em;margin:1em 0}
.verdict.none{border-color:#c80;background:#fff7e6} .verdict.standin{border-color:#c33;background:#fdeeee}
.verdict .head{font-size:1.15em;font-weight:600}
table{border-collapse:collapse;margin:.5em 0;font-size:.92em} th,td{padding:.25em .6em;border-bottom:1px solid #e4e4e4;
text-align:right;vertical-align:top} th{background:#f4f4f4} td.l,th.l{text-align:left}
tr.named td{background:#eefaf3;font-weight:600}
.note{color:#555;font-size:.9em} .warn{color:#a40}
img{max-width:100%;border:1px solid #eee} pre{white-space:pre-wrap;font-size:.8em;background:#f8f8f8;padding:.6em}
"""


def _verdict_html(res: Result) -> str:
    stand_in = any(not n["evidence"].get("closes_gap", True) for n in res.named)
    if res.named:
        items = []
        for n in res.named:
            units = [n["unit"]] if "unit" in n else _param_units(n["effect"])
            ps = []
            for (k, v), u in zip(n["params"].items(), units):
                ci = n["ci"].get(k)
                ps.append(f"{_esc(k)} = {_esc(_fmt(v, u))}" + (f" [{_fmt(ci[0])}, {_fmt(ci[1])}]" if ci else
                                                                " (held at its typical value)"))
            items.append(f"<b>{_esc(n['effect'])}</b>: " + "; ".join(ps))
        head = "Named: " + " &nbsp;+&nbsp; ".join(items)
        gap = ("<p class='warn'>The repaired model does <b>not</b> close the gap: treat the named effect as a stand-in "
               "(details below).</p>" if stand_in else
               "<p>The repaired model closes the gap: no channel's residual is beyond the noise level.</p>")
    else:
        head = "Nothing named: no candidate clears every margin"
        gap = ""
    cls = "verdict" + (" standin" if stand_in else "" if res.named else " none")
    return (f"<div class='{cls}'><div class='head'>{head}</div>{gap}<p class='note'>{_esc(res.verdict)}</p>"
            f"<p class='note'>Intervals: 95 % block bootstrap. Margins: evidence (-&Delta;BIC/2) &ge; {EVIDENCE_MARGIN:g}, "
            f"held-out gain &gt; 0, effect size &ge; {100 * MIN_EFFECT:g} % of a channel's spread, bootstrap inclusion "
            f"&ge; {INCLUSION_MARGIN:g}.</p></div>")


def _candidates_html(res: Result) -> str:
    named = {n["effect"]: n for n in res.named}
    out = []
    for rd in res.rounds:
        out.append(f"<h3>Round {rd['round']}: candidates by held-out gain</h3>")
        out.append("<table><tr><th class='l'>candidate</th><th>fitted value</th><th>95 % interval</th>"
                   "<th>evidence<br>(-&Delta;BIC/2)</th><th>held-out gain<br>(&Delta;J)</th><th>effect size<br>"
                   "(% of spread)</th><th>inclusion</th><th class='l'>decision</th></tr>")
        for i, c in enumerate(rd["candidates"][:8]):
            unit = _param_units(c["name"])[0]
            n = named.get(c["name"])
            is_named = n is not None and i == 0
            ci = ""
            if is_named:
                k0 = next(iter(n["params"]))
                val = n["params"][k0]
                lo_hi = n["ci"].get(k0)
                ci = f"[{_fmt(lo_hi[0])}, {_fmt(lo_hi[1])}]" if lo_hi else ""
            else:
                val = c["value"]
            if i == 0:
                failed = [k for k, ok in rd["checks"].items() if not ok]
                dec = "named" if not failed else "fails " + ", ".join(failed)
            else:
                dec = ""
            out.append(f"<tr class='{'named' if is_named else ''}'><td class='l'>{_esc(c['name'])}</td>"
                       f"<td>{_esc(_fmt(val, unit))}</td><td>{_esc(ci)}</td><td>{c['evidence']:.1f}</td>"
                       f"<td>{c['heldout_gain']:.1f}</td><td>{100 * c['effect_size']:.2f}</td>"
                       f"<td>{c['inclusion']:.2f}</td><td class='l'>{_esc(dec)}</td></tr>")
        out.append("</table>")
        for sm in rd["similar"]:
            out.append(f"<p class='note'>Similar fingerprints, hard to separate with these data: {_esc(sm['effects'][0])} "
                       f"and {_esc(sm['effects'][1])} (cosine {sm['cosine']:+.2f}).</p>")
    out.append("<p class='note'>Fitted value: the candidate's first parameter at its best fit (a named effect: after "
               "refinement); evidence and held-out gain in natural-log likelihood units; held-out gain: 5-fold blocked "
               "cross-validation, each fold's fit scored on the blocks it did not see.</p>")
    for n in res.named:
        for k, v in n["params"].items():
            note = _edge_note(v, n["ci"].get(k))
            if note:
                out.append(f"<p class='note'>{_esc(n['effect'])}, {_esc(k)} = {_fmt(v)} "
                           f"[{_fmt(n['ci'][k][0])}, {_fmt(n['ci'][k][1])}]: {_esc(note)}.</p>")
    return "\n".join(out)


def _sensor_html(res: Result) -> str:
    if not res.sensor:
        return "<p>Sensor nuisances were not fitted (the model is compared with the data as recorded).</p>"
    d = res.sensor["delay_s"]
    edge = []
    rows = [f"<p>Delay of the measured channels behind the commanded drive: <b>{1e3 * d['value']:.2f} ms</b> "
            f"[{1e3 * d['ci'][0]:.2f}, {1e3 * d['ci'][1]:.2f}] ms ({d['value'] / d['sample_interval']:.2f} sample intervals "
            f"of {1e3 * d['sample_interval']:.3g} ms; searched 0 to {1e3 * d['max_searched']:.0f} ms on the "
            f"{1e3 * d['step']:.2g} ms engine substep lattice)."]
    note = _edge_note(d["value"], d["ci"], f"the {1e3 * d['step']:.2g} ms engine substep")
    if note:
        rows.append(f" <span class='note'>Delay: {_esc(note)}.</span>")
    if d["value"] >= d["max_searched"] - 1e-12:
        rows.append(" <span class='warn'>The delay is at the end of the searched range: the true delay may be longer.</span>")
    rows.append("</p><table><tr><th class='l'>channel</th><th>gain [-]</th><th>95 % interval</th><th>offset</th>"
                "<th>95 % interval</th><th>drift</th><th>95 % interval</th></tr>")
    for c, v in res.sensor["channels"].items():
        u = _unit(c)
        cells = []
        for key, unit in (("gain", "-"), ("offset", u), ("drift", f"{u}/s")):
            e = v[key]
            if not e.get("fitted", True):
                cells.append(f"<td>{_esc(_fmt(e['value'], unit))}</td><td class='note'>not fitted</td>")
                continue
            cells.append(f"<td>{_esc(_fmt(e['value'], unit))}</td><td>[{_fmt(e['ci'][0])}, {_fmt(e['ci'][1])}]</td>")
        rows.append(f"<tr><td class='l'>{_esc(c)}</td>{''.join(cells)}</tr>")
    rows.append("</table><p class='note'>measured = gain &times; model(t &minus; delay) + offset + drift &times; t, "
                "fitted per channel with the final model (exact least squares); every candidate above was scored with "
                "these nuisances fitted (offset and drift exactly, the gain linearised about the reference model); "
                "in a thermal run the case temperature gets none (a case-sensor offset, gain or drift would absorb "
                "the slow heat terms the run measures), in free flight positions and attitudes an offset only. "
                f"Rounds of the delay and reference refit: {res.sensor['rounds']}.</p>")
    return "".join(rows)


def _residual_html(res: Result) -> str:
    rows = ["<table><tr><th class='l'>channel</th><th class='l'>unit</th><th>noise level</th><th>baseline</th>"
            "<th>repaired, fit</th><th>repaired, held-out</th><th>fall</th></tr>"]
    for c in res.channels:
        b, a, h = res.gap_before[c], res.gap_after[c], res.heldout_after[c]
        nz = res.gap_numbers[c]["noise"]
        rows.append(f"<tr><td class='l'>{_esc(c)}</td><td class='l'>{_esc(_unit(c))}</td><td>{nz:.4g}</td><td>{b:.4g}</td>"
                    f"<td>{a:.4g}</td><td>{h:.4g}</td><td>{100 * (1 - h / b) if b else 0:.0f} %</td></tr>")
    rows.append("</table><p class='note'>Residual RMS per channel (measured minus model with the sensor nuisances "
                "fitted). Held-out: each block predicted by the fold fit that did not see it (5 folds); it equals the "
                "fit when every fold fit lands on the same lattice point as the full fit (a well-determined "
                "parameter). Noise level: from the baseline residual's second differences. The baseline has no "
                "fitted physics parameter: its held-out residual is its residual.</p>")
    for n in res.named:
        folds = n.get("fold_params") or []
        if not folds:
            continue
        k0, v0 = next(iter(n["params"].items()))
        vals = [f[0] for f in folds]
        same = all(abs(x - v0) <= 1e-12 * max(abs(v0), 1e-300) for x in vals)
        rows.append(f"<p class='note'>Fold fits of {_esc(n['effect'])} ({_esc(k0)}): {', '.join(_fmt(x) for x in vals)}"
                    + (" &mdash; all five equal the full fit, so its held-out residual equals the fit residual in every "
                       "channel (the parameter is pinned to one lattice point by any four fifths of the record)."
                       if same else ".") + "</p>")
    worse = [c for c in res.channels if res.named and res.heldout_after[c] > 1.5 * res.gap_after[c]]
    if worse:
        rows.append(f"<p class='note'>Held-out well above the fit in {_esc(', '.join(worse))}: the prediction of these "
                    f"channels changes abruptly with the fitted parameter (load-cell spikes at the stopper impacts move "
                    f"by an engine substep), so fold fits a fraction of a per cent apart predict them differently.</p>")
    return "".join(rows)


def _missing_html(res: Result) -> str:
    if not res.missing:
        return ""
    items = "".join(f"<li><b>{_esc(m['channel'])}</b> [{_esc(_unit(m['channel']))}]: {_esc(m['reason'])}</li>"
                    for m in res.missing)
    return (f"<p class='warn'>Channels not compared ({len(res.missing)}): the diagnosis uses only the other "
            f"channels; an effect that shows mainly in these cannot be found from this record.</p><ul>{items}</ul>")


def write_report(res: Result, directory: Path, data_path: str) -> Path:
    """DIR/index.html (verdict, candidates, sensor nuisances, residuals, figures, details) with PNG plots."""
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
        ax.set_ylabel(f"{c} [{_unit(c)}]", fontsize=8)
    axes[0, 0].legend(fontsize=7, loc="upper right")
    axes[-1, 0].set_xlabel("time [s]")
    fig.tight_layout()
    figs.append(("overlay.png", "Measured data, baseline and repaired model where the gap is largest (models with the "
                                "fitted sensor delay, offsets, gains and drifts)", fig))
    if res.kind != "thermal":
        fig, axes = plt.subplots(len(chans), 1, figsize=(7, 2.1 * len(chans)), sharex=True, squeeze=False)
        x = (np.arange(N_PHASE_BINS) + 0.5) / N_PHASE_BINS
        for ax, c in zip(axes[:, 0], chans):
            ax.axhline(0, color="0.7", lw=0.8)
            ax.plot(x, phase_profile(res.data[c] - res.base_pred[c], res.phase), "o-", color="tab:red", label="before")
            ax.plot(x, phase_profile(res.data[c] - res.final_pred[c], res.phase), "o-", color="tab:blue", label="after")
            ax.set_ylabel(f"{c} resid. [{_unit(c)}]", fontsize=8)
        axes[0, 0].legend(fontsize=7)
        axes[-1, 0].set_xlabel("wing-beat phase [-] (0 = forward stroke reversal, 0.5 = backward)")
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
            ax.set_ylabel(f"{c} resid. [{_unit(c)}]\n(window mean)", fontsize=8)
        axes[0, 0].legend(fontsize=7, ncol=3)
        axes[-1, 0].set_xlabel("time [s]")
        fig.tight_layout()
        figs.append(("residual_time.png", f"Mean residual over the thermal run in {len(windows)} windows, "
                                          "before and after", fig))
    for name, _, fig in figs:
        save_figure_atomic(fig, d / name, dpi=110)
        plt.close(fig)
    dur = res.t[-1] - res.t[0] if res.t is not None and res.t.size else 0.0
    body = [f"<h1>Diagnosis of {_esc(data_path)}</h1>",
            f"<p class='sub'>{_esc(res.kind)} experiment, {res.t.size} samples over {dur:.3g} s, {len(res.channels)} "
            f"channels compared; baseline vehicle {_esc(res.vehicle.name)} ({_esc(res.vehicle.path)})</p>",
            _verdict_html(res), _missing_html(res),
            "<h2>Candidates</h2>", _candidates_html(res),
            "<h2>Sensor nuisances (fitted before any physics is named)</h2>", _sensor_html(res),
            "<h2>Residual per channel</h2>", _residual_html(res),
            "<h2>Figures</h2>"]
    for name, caption, _ in figs:
        body.append(f"<figure><img src='{name}' alt='{_esc(caption)}'><figcaption class='note'>{_esc(caption)}"
                    f"</figcaption></figure>")
    body.append("<h2>Details</h2><h3>Where the baseline disagrees with the data (before the fit)</h3><ul>"
                + "".join(f"<li>{_esc(w)}</li>" for w in res.gap_words) + "</ul>")
    if res.parameters is not None:
        body.append(f"<p>Vehicle-file <code>estimate:</code> parameters fitted beside the library effects: "
                    f"{_esc(', '.join(res.parameters) or 'none')}.</p>")
        if res.inert:
            body.append(f"<p class='note'>No influence on this experiment at either end of their ranges (not fitted): "
                        f"{_esc(', '.join(res.inert))}.</p>")
    body.append(f"<details><summary>The command-line summary</summary><pre>{_esc(summary(res))}</pre></details>")
    write_atomic(d / "index.html", "<!doctype html><html lang='en'><head><meta charset='utf-8'><meta name='viewport' "
                 "content='width=device-width, initial-scale=1'><title>diagnose: " + _esc(data_path) + "</title><style>"
                 + CSS + "</style></head><body>\n" + "\n".join(body) + "\n</body></html>\n")
    return d / "index.html"
