"""The sweep's results: one Parquet table (a row per run) and a plot of the chosen metrics against
the varied parameters.

Table columns: `run_id`, `status` (finished | failed), `reason` (a failed run: error | timeout),
`seed`, `attempts`, `error` (the last error of a failed run, else null), `wall_seconds`, then one
column per varied parameter (named by
its dotted key path; list values as JSON text), then every number and string of summary.json
(nested ones flattened: `allocator.sorties`); a failed run has nulls there.
"""
from __future__ import annotations

import json
import math
from collections import defaultdict
from pathlib import Path
from ..files import atomic_path, save_figure_atomic

FIXED_COLUMNS = ("run_id", "status", "reason", "seed", "attempts", "error", "wall_seconds")


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        elif isinstance(v, (list, tuple)):
            out[key] = json.dumps(v)
        else:
            out[key] = v
    return out


def _cell(v):
    return json.dumps(v) if isinstance(v, (list, tuple, dict)) else v


def rows(records: list[dict], varied: list[str]) -> list[dict]:
    out = []
    for r in records:
        row = {k: r.get(k) for k in FIXED_COLUMNS}
        for k in varied:
            row[k] = _cell(r["parameters"].get(k))
        for k, v in _flatten(r.get("summary") or {}).items():
            if k not in row and k != "seed":
                row[k] = v
        out.append(row)
    return out


def write_table(records: list[dict], varied: list[str], path: Path) -> Path:
    """All runs in one Parquet file (written to a temp file, then renamed)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    rs = rows(records, varied)
    cols: dict[str, list] = {}
    for r in rs:
        for k in r:
            cols.setdefault(k, [])
    for k in cols:
        vals = [r.get(k) for r in rs]
        if any(isinstance(v, float) for v in vals):   # ints and floats in one column: all floats
            vals = [float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else v for v in vals]
        cols[k] = vals
    table = pa.table({k: pa.array(v) for k, v in cols.items()}) if rs else \
        pa.table({k: pa.array([], pa.string()) for k in list(FIXED_COLUMNS) + list(varied)})
    path = Path(path)
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return path


def _num(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _metric(summary: dict, name: str):
    v = summary
    for part in name.split("."):
        if not isinstance(v, dict) or part not in v:
            return None
        v = v[part]
    return v if _num(v) else None


def aggregate(records: list[dict], varied: list[str], metrics: list[str]) -> list[dict]:
    """Per parameter point: {parameters, n_finished, n_failed, metric: (mean, std, n)} over the seeds."""
    groups: dict[str, dict] = {}
    for r in records:
        key = json.dumps([r["parameters"].get(k) for k in varied])
        g = groups.setdefault(key, {"parameters": {k: r["parameters"].get(k) for k in varied},
                                    "n_finished": 0, "n_failed": 0, "values": defaultdict(list)})
        if r["status"] == "finished":
            g["n_finished"] += 1
            for m in metrics:
                v = _metric(r["summary"], m)
                if v is not None:
                    g["values"][m].append(v)
        else:
            g["n_failed"] += 1
    out = []
    for g in groups.values():
        stats = {}
        for m in metrics:
            vs = g["values"].get(m, [])
            if vs:
                mean = sum(vs) / len(vs)
                std = math.sqrt(sum((x - mean) ** 2 for x in vs) / (len(vs) - 1)) if len(vs) > 1 else 0.0
                stats[m] = (mean, std, len(vs))
        out.append({"parameters": g["parameters"], "n_finished": g["n_finished"], "n_failed": g["n_failed"], **stats})
    return out


def _label(v) -> str:
    return json.dumps(v) if isinstance(v, (list, dict)) else str(v)


def _numeric_ticks(ax, xs) -> None:
    """Ticks of a numeric x axis: at the swept values themselves when there are at most 12 (no tick at
    2.5 vehicles between 2 and 4), else at whole numbers only when every value is whole."""
    vals = sorted({float(v) for v in xs})
    if len(vals) <= 12:
        ax.set_xticks(vals, [f"{v:g}" for v in vals])
    elif all(v.is_integer() for v in vals):
        from matplotlib.ticker import MaxNLocator
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))


def plot(records: list[dict], varied: list[str], metrics: list[str], x: str | None, path: Path,
         title: str = "") -> Path | None:
    """One panel per metric against parameter x: the mean over seeds (error bar: sample standard
    deviation) of every combination of the other varied parameters; with many combinations (random
    samples) every run is a dot instead. None when nothing finished or nothing was varied."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    done = [r for r in records if r["status"] == "finished"]
    if not done or x is None:
        return None
    others = [k for k in varied if k != x]
    xs_all = [r["parameters"].get(x) for r in done]
    numeric_x = all(_num(v) for v in xs_all)
    cats = sorted({_label(v) for v in xs_all}) if not numeric_x else []

    def xpos(v):
        return v if numeric_x else cats.index(_label(v))

    agg = aggregate(done, [x] + others, metrics)
    series = defaultdict(list)
    for g in agg:
        series[tuple(_label(g["parameters"][k]) for k in others)].append(g)
    scatter = len(series) > 8
    fig, axes = plt.subplots(1, len(metrics), figsize=(4.2 * len(metrics), 3.4), squeeze=False)
    for ax, m in zip(axes[0], metrics):
        if scatter:
            pts = [(xpos(r["parameters"].get(x)), _metric(r["summary"], m)) for r in done]
            pts = [p for p in pts if p[1] is not None]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], "o", ms=4, alpha=0.7)
        else:
            for skey, gs in sorted(series.items()):
                gs = sorted((g for g in gs if m in g), key=lambda g: xpos(g["parameters"][x]))
                if not gs:
                    continue
                lab = ", ".join(f"{k.split('.')[-1]}={v}" for k, v in zip(others, skey)) or None
                ax.errorbar([xpos(g["parameters"][x]) for g in gs], [g[m][0] for g in gs],
                            yerr=[g[m][1] for g in gs], marker="o", capsize=3, label=lab)
            if others:
                ax.legend(fontsize=7)
        if not numeric_x:
            ax.set_xticks(range(len(cats)), cats, fontsize=7)
        else:
            _numeric_ticks(ax, xs_all)
        ax.set_xlabel(x)
        ax.set_ylabel(m)
        ax.grid(alpha=0.3)
    n_seeds = len({r["seed"] for r in done})
    n_failed = sum(r["status"] != "finished" for r in records)
    fig.suptitle(f"{title}  ({len(done)} runs, {n_seeds} seed(s); mean +- std over seeds"
                 + (f"; {n_failed} failed run(s) not shown" if n_failed else "") + ")", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    try:
        save_figure_atomic(fig, path, dpi=90)
    finally:
        plt.close(fig)
    return path


def format_results(records: list[dict], varied: list[str], metrics: list[str]) -> str:
    """Readable table: one line per parameter point, metric means (+- std) over the seeds."""
    agg = aggregate(records, varied, metrics)
    head = [*(k.split(".")[-1] for k in varied), "runs ok/failed", *metrics]
    lines = [head]
    for g in agg:
        cells = [_label(g["parameters"][k]) for k in varied] + [f"{g['n_finished']}/{g['n_failed']}"]
        for m in metrics:
            cells.append(f"{g[m][0]:.4g} +- {g[m][1]:.2g}" if m in g else "-")
        lines.append(cells)
    w = [max(len(str(r[i])) for r in lines) for i in range(len(head))]
    text = ["  ".join(str(c).ljust(w[i]) for i, c in enumerate(r)) for r in lines]
    text.insert(1, "  ".join("-" * x for x in w))
    return "\n".join(text)
