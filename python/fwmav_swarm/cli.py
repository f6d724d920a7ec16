"""Command line: `fwmav-swarm COMMAND ...` (run `fwmav-swarm --help`)."""
from __future__ import annotations

import argparse
import json
import sys
import time

DESCRIPTION = """\
fwmav-swarm simulates swarms of resonant, motor-driven flapping-wing micro air vehicles
(the 3.2 g, 23 Hz vehicle of the thesis in ../shared/seed): each wing's DC gearmotor with
its parallel spring, passive wing pitch on a flexure with stoppers, quasi-steady blade-element
aerodynamics, a two-node thermal model per motor and the 6-DOF body, batched in C++.

commands:
  validate   reproduce the thesis's own numbers (lift, resonance, Table 3.2, thermal, pitch
             oscillation) and print simulated vs thesis values; exit 1 if any check fails
  effects    list the library of physical effects beyond the baseline model
  vehicle    show a vehicle parameter file in SI, with the source of every value

examples:
  fwmav-swarm validate
  fwmav-swarm validate --json --check thermal_case_80C
  fwmav-swarm effects --json
  fwmav-swarm vehicle thesis_3g2
"""


def _cmd_validate(args) -> int:
    from . import validation

    names = args.check or None
    known = [n for n, _ in validation.CHECKS]
    for n in names or []:
        if n not in known:
            print(f"error: unknown check {n!r}; known checks: {', '.join(known)}", file=sys.stderr)
            return 2
    t0 = time.perf_counter()
    progress = None if args.json else (lambda name: print(f"  running {name} ...", file=sys.stderr, flush=True))
    results = validation.run_checks(names, progress=progress)
    if args.json:
        print(json.dumps([{"name": r.name, "value": r.value, "target": r.target, "tolerance": r.tolerance,
                           "unit": r.unit, "passed": bool(r.passed)} for r in results], indent=2))
    else:
        rows = [("check", "simulated", "thesis", "tolerance", "unit", "pass")]
        for r in results:
            rows.append((r.name, f"{r.value:.4g}", f"{r.target:.4g}", r.tolerance, r.unit, "yes" if r.passed else "NO"))
        w = [max(len(row[i]) for row in rows) for i in range(len(rows[0]))]
        for j, row in enumerate(rows):
            print("  ".join(c.ljust(w[i]) for i, c in enumerate(row)))
            if j == 0:
                print("  ".join("-" * x for x in w))
        n_fail = sum(not r.passed for r in results)
        print(f"\n{len(results) - n_fail} passed, {n_fail} failed ({time.perf_counter() - t0:.1f} s)")
        for r in results:
            if r.detail and (args.verbose or not r.passed):
                print(f"- {r.name}: {r.detail}")
    return 0 if all(r.passed for r in results) else 1


def _cmd_effects(args) -> int:
    from . import effects

    if args.json:
        print(json.dumps([e.as_dict() for e in effects.EFFECTS], indent=2))
        return 0
    for e in effects.EFFECTS:
        ps = ", ".join(f"{p.name}={p.typical:g} {p.unit} [{p.range[0]:g}..{p.range[1]:g}]" for p in e.params)
        print(f"{e.name}\n    {e.description}\n    params: {ps}\n    revealed by: {', '.join(e.experiments)}")
    return 0


def _cmd_vehicle(args) -> int:
    from .vehicle import Vehicle, VehicleFileError

    try:
        v = Vehicle.load(args.file)
    except VehicleFileError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{v.name}: {v.description}\n  file: {v.path}\n  flight mass {v.flight_mass() * 1e3:.3f} g, "
          f"resonance (eq. 2.6) {v.resonance_frequency():.2f} Hz")
    for sec, entries in v.p.items():
        print(f"[{sec}]")
        for k, val in entries.items():
            print(f"  {k:28s} {val!s:>24}   {v.sources[sec][k]}")
    print("[effects]")
    for name, st in v.effects.items():
        print(f"  {name:28s} {'on' if st['on'] else 'off'} {st['params']}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="fwmav-swarm", description=DESCRIPTION,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    v = sub.add_parser("validate", help="reproduce the thesis's numbers; exit 1 if any check fails",
                       description="Runs the thesis reproduction checks with the batched engine and prints a "
                                   "table (check, simulated value, thesis value, tolerance, pass).")
    v.add_argument("--json", action="store_true",
                   help="print a JSON list of {name, value, target, tolerance, unit, passed}")
    v.add_argument("--check", action="append", metavar="NAME", help="run only this check (repeatable)")
    v.add_argument("-v", "--verbose", action="store_true", help="print the detail of every check")
    v.set_defaults(func=_cmd_validate)
    e = sub.add_parser("effects", help="list the effect library",
                       description="Lists the physical effects beyond the baseline model that can be switched on "
                                   "per vehicle (YAML: effects: {NAME: {enabled: true, params: [...]}}).")
    e.add_argument("--json", action="store_true",
                   help='print [{"name", "description", "experiments", "params": [{"name", "unit", "typical", "range"}]}]')
    e.set_defaults(func=_cmd_effects)
    ve = sub.add_parser("vehicle", help="show a vehicle file in SI with sources",
                        description="Loads a vehicle YAML file (a path, or a shipped name such as thesis_3g2), "
                                    "validates it and prints every parameter in SI with its source.")
    ve.add_argument("file", nargs="?", default="thesis_3g2", help="vehicle YAML path or shipped name")
    ve.set_defaults(func=_cmd_vehicle)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
