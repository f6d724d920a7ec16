"""Prints the markdown table of docs/real-vehicle-evidence.md: every figure of the shipped thesis set
with its provenance and the weight this analysis gives it (0 = not to be scored; 1 = strongest), and
why. The weights are judgements written down here, one rule per group of figures, not fitted.
Run: python benchmarks/real_vehicle/evidence_table.py"""
from __future__ import annotations

from fwmav_swarm.diagnose.figures import load_figures

from fwmav_swarm.diagnose.figure_weights import RULES, weight  # noqa: E402,F401  (one source)


def main() -> None:
    figs = load_figures("thesis")
    print("| figure | value | provenance | weight | why |")
    print("|---|---|---|---|---|")
    for f in figs:
        w, why = weight(f)
        val = f"{f.value:g} ± {f.uncertainty:g} {f.unit}" + ("" if f.uncertainty_source == "printed" else " (± est.)")
        print(f"| `{f.name}` | {val} | {f.provenance} | {w:.1f} | {why} |")


if __name__ == "__main__":
    main()
