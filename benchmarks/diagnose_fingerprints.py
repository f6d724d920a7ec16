"""Which library effects leave similar fingerprints in each experiment (docs/diagnose.md table).

    python benchmarks/diagnose_fingerprints.py              # all four experiment kinds
    python benchmarks/diagnose_fingerprints.py --kinds thermal --threshold 0.7

For each experiment kind, the baseline and every library effect at its typical magnitude are
simulated noise-free in one batch on the experiment's synthetic inputs (synth.design). The
fingerprint of an effect is its change to every measured channel, each channel divided by its
spread in the baseline record; the table lists the pairs whose fingerprints have the largest
|cosine| (at or above --threshold, default 0.7). `diagnose` flags fitted pairs at |cos| >= 0.9 as
hard to separate with the data at hand.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from fwmav_swarm import effects as fx
from fwmav_swarm.diagnose import synth
from fwmav_swarm.diagnose.simulate import simulate
from fwmav_swarm.diagnose.measured import EXPERIMENT_KINDS
from fwmav_swarm.vehicle import Vehicle


def fingerprints(kind: str, vehicle: str = "baseline") -> dict[str, np.ndarray]:
    base = Vehicle.load(vehicle)
    names = [e.name for e in fx.EFFECTS if not base.effect_on(e.name)]
    vs = [base] + [synth.hidden_vehicle(base, {n: None}) for n in names]
    out = simulate(synth.design(kind, base), vs, synth.CHANNELS[kind])
    rows = []
    for c in synth.CHANNELS[kind]:
        y = out[c]
        spread = np.std(y[0]) or 1.0
        rows.append((y[1:] - y[0]) / spread)
    d = np.concatenate(rows, axis=1)        # (effects, channels x samples)
    return {n: d[i] for i, n in enumerate(names)}


def similar_pairs(fp: dict[str, np.ndarray], threshold: float) -> list[tuple[str, str, float]]:
    names = [n for n in fp if np.linalg.norm(fp[n]) > 0 and np.all(np.isfinite(fp[n]))]
    pairs = []
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            cos = float(fp[a] @ fp[b] / (np.linalg.norm(fp[a]) * np.linalg.norm(fp[b])))
            if abs(cos) >= threshold:
                pairs.append((a, b, cos))
    return sorted(pairs, key=lambda p: -abs(p[2]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--kinds", type=lambda s: s.split(","), default=list(EXPERIMENT_KINDS),
                    help="comma-separated experiment kinds (default: all)")
    ap.add_argument("--threshold", type=float, default=0.7, help="smallest |cosine| listed (default 0.7)")
    args = ap.parse_args(argv)
    for k in args.kinds:
        if k not in EXPERIMENT_KINDS:
            ap.error(f"--kinds: {k!r} is not one of {', '.join(EXPERIMENT_KINDS)}")
    print("| experiment | most similar pairs |")
    print("|---|---|")
    for k in args.kinds:
        pairs = similar_pairs(fingerprints(k), args.threshold)
        print(f"| {k} | " + (", ".join(f"{a} / {b} {c:.2f}" for a, b, c in pairs) or "none") + " |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
