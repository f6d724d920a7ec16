"""Benchmark of `fwmav-swarm diagnose` on synthetic data: effects x noise x seeds, plus no-effect cases.

    python benchmarks/bench_diagnose.py                      # full grid: 10 effects x {0,1,2,5 %} x 10 seeds
    python benchmarks/bench_diagnose.py --seeds 2 --noise 0.02 --effects gearbox_wear   # a quick look
    python benchmarks/bench_diagnose.py --sensor-grid          # sensor nuisances (issue 16), below

--sensor-grid: every trial's record also passes through an imperfect acquisition (synth.Sensor):
the measured channels lag the drive by 0-3 sample intervals (--delays); each channel has the
nuisances its sensor has (diagnose/nuisance.py TERMS: the voltage, current and bench case
temperature a gain error 1 + U(-5, 5) %, every channel an offset U(-5, 5) % of its RMS, all but
the video angles a drift U(-2, 2) % of its RMS per second), drawn from the trial's seed, and the
noise is white or AR(1)-coloured (--noise-corr).
Reported as well: the delay estimate (exact, and inside its 95 % interval) and the share of
gain / offset / drift intervals that hold the truth.

Each trial hides one library effect at its typical magnitude in the experiment the library lists
first for it (`fwmav-swarm effects`), adds noise (a fraction of each channel's RMS) with its own
seed, and runs the whole workflow on the data alone; no-effect trials do the same with nothing
hidden, in every experiment kind the effects use. Reports the correct-identification rate (named
exactly the hidden effect, or nothing when nothing is hidden) with 95 % Wilson intervals, the
false-discovery rate (named effects that were not hidden / all named effects), a confusion matrix,
the median parameter error and the wall time. Writes a JSON file of every trial and prints the
Markdown tables used in docs/diagnose.md. One process: the candidate grids of each experiment are
simulated once and shared (diagnose/simulate.py cache).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import sys
import tempfile
import time
from collections import Counter, defaultdict
from pathlib import Path

import numpy as np
from scipy.stats import norm
from tqdm import tqdm

from fwmav_swarm import effects as fx
from fwmav_swarm.diagnose import nuisance, synth
from fwmav_swarm.diagnose.trial import _clean, revealing_experiment, run_trial


def wilson(k: int, n: int, conf: float = 0.95) -> tuple[float, float]:
    """Wilson score interval for a binomial proportion k/n."""
    if n == 0:
        return (math.nan, math.nan)
    z = norm.ppf(0.5 + conf / 2)
    p = k / n
    den = 1 + z * z / n
    c = (p + z * z / (2 * n)) / den
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / den
    return (max(0.0, c - h), min(1.0, c + h))


def _floats(text: str) -> list[float]:
    try:
        return [float(x) for x in text.split(",") if x.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated fractions, got {text!r}") from None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seeds", type=int, default=10, help="noise seeds per (effect, noise) cell (default 10)")
    ap.add_argument("--noise", type=_floats, default=[0.0, 0.01, 0.02, 0.05],
                    help="noise fractions, comma-separated (default 0,0.01,0.02,0.05)")
    ap.add_argument("--effects", type=lambda s: s.split(","), default=[e.name for e in fx.EFFECTS],
                    help="comma-separated effect names (default: the whole library)")
    ap.add_argument("--no-effect-kinds", type=lambda s: s.split(","), default=None,
                    help="experiment kinds for the no-effect trials (default: the kinds the effects are tested in)")
    ap.add_argument("-o", "--output", default="benchmarks/results/diagnose.json", help="JSON file of all trials (benchmarks/results/ is not committed; docs/diagnose.md holds the summary tables)")
    ap.add_argument("--report-only", metavar="JSON", help="--sensor-grid: print the tables of a results file and exit")
    ap.add_argument("--sensor-grid", action="store_true",
                    help="add sensor nuisances to every trial: delays x noise colours (see the module docstring)")
    ap.add_argument("--delays", type=lambda s: [int(x) for x in s.split(",")], default=[0, 1, 2, 3],
                    help="--sensor-grid: delays in sample intervals, comma-separated (default 0,1,2,3)")
    ap.add_argument("--noise-corr", type=_floats, default=[0.0, 0.5],
                    help="--sensor-grid: AR(1) noise correlations, comma-separated (default 0,0.5)")
    args = ap.parse_args(argv)
    for e in args.effects:
        fx.get(e)
    if args.report_only:
        d = json.loads(Path(args.report_only).read_text())
        print(sensor_report(d["trials"], d["wall_s"]))
        return 0
    if args.sensor_grid:
        return sensor_grid(args)
    if args.seeds < 1 or any(not 0 <= x <= 1 for x in args.noise):
        ap.error("--seeds must be >= 1 and --noise fractions in [0, 1]")
    kinds = args.no_effect_kinds or sorted({revealing_experiment(e) for e in args.effects})
    jobs = [(e, None, nz, s) for e in args.effects for nz in args.noise for s in range(args.seeds)]
    jobs += [(None, k, nz, s) for k in kinds for nz in args.noise for s in range(args.seeds)]
    jobs.sort(key=lambda j: (j[1] or revealing_experiment(j[0])))  # one experiment's grid at a time
    rows = []
    t0 = time.perf_counter()
    for eff, kind, nz, seed in tqdm(jobs, desc="diagnose trials", unit="trial"):
        tr = run_trial(eff, nz, 1000 + seed, kind=kind)
        rows.append({"hidden": eff, "kind": tr.kind, "noise": nz, "seed": 1000 + seed, "named": tr.named,
                     "correct": tr.correct, "param_error": tr.param_error, "affected": tr.affected,
                     "heldout_fall": tr.heldout_fall, "error_fall": tr.error_fall,
                     "signal_to_noise": tr.signal_to_noise, "wall_s": tr.wall_s,
                     "closes_gap": all(n["evidence"]["closes_gap"] for n in tr.result.named) if tr.named else None})
    wall = time.perf_counter() - t0
    out = Path(args.output)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.")
    with os.fdopen(fd, "w") as f:
        json.dump({"wall_s": wall, "machine": f"{platform.machine()}, {os.cpu_count()} cores (shared)",
                   "trials": rows}, f, indent=1)
    os.chmod(tmp, 0o644)  # mkstemp makes it private
    os.replace(tmp, out)
    print(report(rows, wall))
    return 0


def random_sensor(kind: str, delay_samples: int, rho: float, seed: int) -> synth.Sensor:
    """The acquisition of one trial: delay in sample intervals and, for each channel, the nuisances
    its sensor has (diagnose.nuisance.terms: no gain for the factory-calibrated load cell and the video
    angles, no drift for the angles): gain 1 +- 5 %, offset +-5 % of the channel's RMS, drift +-2 % of
    its RMS per second (uniform, from the seed; every channel's draws are made, so a channel's values
    do not depend on which others have which nuisance)."""
    clean, _ = _clean(kind, None, None)
    rng = np.random.default_rng(10_000 + seed)
    rms = {c: float(np.sqrt(np.mean(clean.columns[c] ** 2))) for c in synth.CHANNELS[kind]}
    draws = {c: (1 + rng.uniform(-0.05, 0.05), rng.uniform(-0.05, 0.05) * r, rng.uniform(-0.02, 0.02) * r)
             for c, r in rms.items()}
    has = lambda c, q: q in nuisance.terms(c, kind)
    return synth.Sensor(delay=delay_samples / synth.SAMPLE_RATE[kind],
                        gain={c: float(d[0]) for c, d in draws.items() if has(c, "gain")},
                        offset={c: float(d[1]) for c, d in draws.items() if has(c, "offset")},
                        drift={c: float(d[2]) for c, d in draws.items() if has(c, "drift")},
                        noise_corr=float(rho))


def sensor_grid(args) -> int:
    kinds = args.no_effect_kinds or sorted({revealing_experiment(e) for e in args.effects})
    jobs = [(e, None, nz, d, rho, s) for e in args.effects for nz in args.noise for d in args.delays
            for rho in args.noise_corr for s in range(args.seeds)]
    jobs += [(None, k, nz, d, rho, s) for k in kinds for nz in args.noise for d in args.delays
             for rho in args.noise_corr for s in range(args.seeds)]
    # one experiment's grid at a time; within it a Latin-square order (each effect at each delay with
    # one noise colour first, the other colour after), so a grid stopped early (the JSON is written
    # after every trial) still covers every effect, every delay, both colours and the no-effect case
    names = list(args.effects) + [None]
    rhos = list(args.noise_corr)
    half = lambda j: (names.index(j[0]) + j[3] + rhos.index(j[4])) % max(len(rhos), 1)
    jobs.sort(key=lambda j: (j[1] or revealing_experiment(j[0]), half(j), j[5], j[3], names.index(j[0])))
    rows = []
    out = Path(args.output).with_name(Path(args.output).stem + "_sensor.json")
    t0 = time.perf_counter()
    for eff, kind, nz, d, rho, seed in tqdm(jobs, desc="diagnose trials with sensor nuisances", unit="trial"):
        k = kind or revealing_experiment(eff)
        sen = random_sensor(k, d, rho, 1000 + seed + 97 * d)
        tr = run_trial(eff, nz, 1000 + seed + 97 * d, kind=k, sensor=sen)
        s = tr.result.sensor
        ch = s["channels"]
        inside = {q: [ch[c][q]["ci"][0] <= getattr(sen, q)[c] <= ch[c][q]["ci"][1] for c in ch if c in getattr(sen, q)]
                  for q in ("gain", "offset", "drift")}
        rows.append({"hidden": eff, "kind": tr.kind, "noise": nz, "delay_samples": d, "noise_corr": rho,
                     "seed": 1000 + seed + 97 * d, "named": tr.named, "correct": tr.correct,
                     "param_error": tr.param_error, "wall_s": tr.wall_s,
                     "delay_true": sen.delay, "delay_fit": s["delay_s"]["value"], "delay_ci": s["delay_s"]["ci"],
                     "delay_exact": abs(s["delay_s"]["value"] - sen.delay) < 1e-9,
                     "delay_inside": s["delay_s"]["ci"][0] - 1e-12 <= sen.delay <= s["delay_s"]["ci"][1] + 1e-12,
                     "inside": {q: [int(sum(v)), len(v)] for q, v in inside.items()},
                     "closes_gap": all(n["evidence"]["closes_gap"] for n in tr.result.named) if tr.named else None})
        _dump(out, rows, time.perf_counter() - t0)   # after every trial: an interrupted grid keeps what it did
    wall = time.perf_counter() - t0
    _dump(out, rows, wall)
    print(sensor_report(rows, wall))
    return 0


def _dump(out: Path, rows: list[dict], wall: float) -> None:
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=out.parent, prefix=f".{out.name}.")
    with os.fdopen(fd, "w") as f:
        json.dump({"wall_s": wall, "machine": f"{platform.machine()}, {os.cpu_count()} cores (shared)",
                   "trials": rows}, f, indent=1)
    os.chmod(tmp, 0o644)
    os.replace(tmp, out)


def sensor_report(rows: list[dict], wall: float) -> str:
    def cell(sel):
        k, n = sum(r["correct"] for r in sel), len(sel)
        if not n:
            return "-"
        lo, hi = wilson(k, n)
        return f"{k}/{n} ({100 * lo:.0f}-{100 * hi:.0f} %)"

    delays = sorted({r["delay_samples"] for r in rows})
    rhos = sorted({r["noise_corr"] for r in rows})
    hidden = sorted({r["hidden"] for r in rows if r["hidden"]}, key=lambda n: fx.get(n).index)
    L = ["| hidden effect | experiment | " + " | ".join(f"delay {d}" for d in delays) + " | "
         + " | ".join(f"AR(1) {rho:g}" for rho in rhos) + " | all |",
         "|---|---|" + "---|" * (len(delays) + len(rhos) + 1)]
    for h in hidden + [None]:
        sel = [r for r in rows if r["hidden"] == h]
        if not sel:
            continue
        L.append(f"| {h or '(none)'} | {', '.join(sorted({r['kind'] for r in sel}))} | "
                 + " | ".join(cell([r for r in sel if r["delay_samples"] == d]) for d in delays) + " | "
                 + " | ".join(cell([r for r in sel if r["noise_corr"] == rho]) for rho in rhos) + f" | {cell(sel)} |")
    L.append("")
    noises = sorted({r["noise"] for r in rows})
    L.append("| | " + " | ".join(f"noise {100 * n:g} %" for n in noises) + " | all |")
    L.append("|---|" + "---|" * (len(noises) + 1))
    groups = [[r for r in rows if r["noise"] == n] for n in noises] + [rows]
    for label, pred in (("correct identification, hidden effect", lambda r: r["hidden"] is not None),
                        ("correct (nothing named), no effect", lambda r: r["hidden"] is None),
                        ("correct, all trials", lambda r: True)):
        L.append(f"| {label} | " + " | ".join(cell([r for r in g if pred(r)]) for g in groups) + " |")
    fd = []
    for g in groups:
        named = sum(len(r["named"]) for r in g)
        false = sum(sum(1 for x in r["named"] if x != r["hidden"]) for r in g)
        lo, hi = wilson(false, named)
        fd.append(f"{false}/{named} ({100 * lo:.0f}-{100 * hi:.0f} %)" if named else "0/0")
    L.append("| false discoveries / named | " + " | ".join(fd) + " |")
    for label, key in (("delay estimate exact (substep lattice)", "delay_exact"),
                       ("true delay inside its 95 % interval", "delay_inside")):
        L.append(f"| {label} | " + " | ".join(f"{sum(r[key] for r in g)}/{len(g)}" for g in groups) + " |")
    for q in ("gain", "offset", "drift"):
        L.append(f"| true {q} inside its 95 % interval (channels) | " + " | ".join(
            f"{sum(r['inside'][q][0] for r in g)}/{sum(r['inside'][q][1] for r in g)}" for g in groups) + " |")
    cg = []
    for g in groups:
        named = [r for r in g if r.get("closes_gap") is not None]
        cg.append(f"{sum(r['closes_gap'] for r in named)}/{len(named)}")
    L.append("| repaired model closes the gap / named | " + " | ".join(cg) + " |")
    L.append("")
    conf = defaultdict(Counter)
    for r in rows:
        got = "nothing" if not r["named"] else ", ".join(r["named"])
        conf[r["hidden"] or "(none)"][got] += 1
    L.append("Named, by hidden effect (all trials): " + "; ".join(
        f"{h}: " + ", ".join(f"{k} {v}" for k, v in c.most_common()) for h, c in conf.items()))
    walls = [r["wall_s"] for r in rows]
    L.append("")
    L.append(f"{len(rows)} trials in {wall / 60:.1f} min; diagnose wall time per trial: median {np.median(walls):.1f} s, "
             f"max {max(walls):.1f} s.")
    return "\n".join(L)


def report(rows: list[dict], wall: float) -> str:
    lines = []
    noises = sorted({r["noise"] for r in rows})
    hidden = sorted({r["hidden"] for r in rows if r["hidden"]}, key=lambda n: fx.get(n).index)
    lines.append("| hidden effect | experiment | " + " | ".join(f"noise {100 * n:g} %" for n in noises)
                 + " | median param. error | median held-out fall, data | median held-out fall, model error "
                   "| effect / noise at 2 % |")
    lines.append("|---|---|" + "---|" * len(noises) + "---|---|---|---|")

    def cell(sel):
        k, n = sum(r["correct"] for r in sel), len(sel)
        lo, hi = wilson(k, n)
        return f"{k}/{n} ({100 * lo:.0f}-{100 * hi:.0f} %)"

    for h in hidden + [None]:
        sel_h = [r for r in rows if r["hidden"] == h]
        if not sel_h:
            continue
        kinds = ", ".join(sorted({r["kind"] for r in sel_h}))
        cells = [cell([r for r in sel_h if r["noise"] == n]) for n in noises]
        pe = [r["param_error"] for r in sel_h if r["param_error"] is not None and r["correct"]]
        fa = [r["heldout_fall"] for r in sel_h if r["heldout_fall"] is not None and r["correct"]]
        fe = [r["error_fall"] for r in sel_h if r.get("error_fall") is not None and r["correct"]]
        snr = [r["signal_to_noise"] for r in sel_h if r.get("signal_to_noise") is not None
               and abs(r["noise"] - 0.02) < 1e-12]
        med_pe = f"{100 * np.median(pe):.2f} %" if pe else "-"
        med_fa = f"{100 * np.median(fa):.0f} %" if fa else "-"
        med_fe = f"{100 * np.median(fe):.0f} %" if fe else "-"
        med_snr = f"{np.median(snr):.2f}" if snr else "-"
        lines.append(f"| {h or '(none)'} | {kinds} | " + " | ".join(cells)
                     + f" | {med_pe} | {med_fa} | {med_fe} | {med_snr} |")
    lines.append("")
    lines.append("| | " + " | ".join(f"noise {100 * n:g} %" for n in noises) + " | noise <= 2 % |")
    lines.append("|---|" + "---|" * (len(noises) + 1))
    for label, pred in (("correct identification, hidden effect", lambda r: r["hidden"] is not None),
                        ("correct (nothing named), no effect", lambda r: r["hidden"] is None),
                        ("correct, all trials", lambda r: True)):
        cells = [cell([r for r in rows if pred(r) and r["noise"] == n]) for n in noises]
        cells.append(cell([r for r in rows if pred(r) and r["noise"] <= 0.02 + 1e-12]))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    fd_cells = []
    for sel in [[r for r in rows if r["noise"] == n] for n in noises] + [[r for r in rows if r["noise"] <= 0.02 + 1e-12]]:
        named = sum(len(r["named"]) for r in sel)
        false = sum(sum(1 for x in r["named"] if x != r["hidden"]) for r in sel)
        lo, hi = wilson(false, named)
        fd_cells.append(f"{false}/{named} ({100 * lo:.0f}-{100 * hi:.0f} %)" if named else "0/0")
    lines.append("| false discoveries / named | " + " | ".join(fd_cells) + " |")
    cg = []
    for sel in [[r for r in rows if r["noise"] == n] for n in noises] + [[r for r in rows if r["noise"] <= 0.02 + 1e-12]]:
        named = [r for r in sel if r.get("closes_gap") is not None]
        cg.append(f"{sum(r['closes_gap'] for r in named)}/{len(named)}")
    lines.append("| repaired model closes the gap / named | " + " | ".join(cg) + " |")
    lines.append("")
    cols = hidden + ["nothing", "two effects"]
    conf = defaultdict(Counter)
    for r in rows:
        got = "nothing" if not r["named"] else r["named"][0] if len(r["named"]) == 1 else "two effects"
        conf[r["hidden"] or "(none)"][got] += 1
    short = {c: "".join(w[0] for w in c.split("_")) if c not in ("nothing", "two effects") else c for c in cols}
    lines.append("Confusion matrix (rows: hidden; columns: named; all noise levels; "
                 + ", ".join(f"{short[c]} = {c}" for c in hidden) + ")")
    lines.append("")
    lines.append("| hidden \\ named | " + " | ".join(short[c] for c in cols) + " |")
    lines.append("|---|" + "---|" * len(cols))
    for h in hidden + ["(none)"]:
        if h in conf:
            lines.append(f"| {h} | " + " | ".join(str(conf[h][c]) if conf[h][c] else "." for c in cols) + " |")
    walls = [r["wall_s"] for r in rows]
    lines.append("")
    lines.append(f"{len(rows)} trials in {wall / 60:.1f} min; diagnose wall time per trial: median {np.median(walls):.1f} s, "
                 f"max {max(walls):.1f} s (first trial of each experiment simulates its candidate grid).")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
