"""Command line: `fwmav-swarm COMMAND ...` (run `fwmav-swarm --help`)."""
from __future__ import annotations

import argparse
import json
import sys
import textwrap
import time

DESCRIPTION = """\
fwmav-swarm simulates swarms of resonant, motor-driven flapping-wing micro air vehicles
(the 3.2 g, 23 Hz vehicle of the thesis in ../shared/seed): each wing's DC gearmotor with
its parallel spring, passive wing pitch on a flexure with stoppers, quasi-steady blade-element
aerodynamics, a two-node thermal model per motor and the 6-DOF body, batched in C++.

commands:
  validate   score the model against the thesis: its model's numbers (lift, resonance, Table 3.2,
             thermal) and its measurements (hover current, 80 degC time, flights); exit 1 if any fails
  effects    list the library of physical effects beyond the baseline model
  vehicle    show a vehicle parameter file in SI, with the source of every value
  calibrate  load-cell calibration of the wing drive (sec. 6.2) for N vehicles -> YAML + plot
  synth      synthetic measured data from the full model with hidden effects (+ truth.json)
  diagnose   find what the model is missing from measured data (time series, or the thesis's
             figures: diagnose thesis) among the effects and estimate: parameters, add it, show the
             gap shrink (report, repaired vehicle file)
  run        the pollination job: a scenario file with the baseline allocator on the PID stack ->
             summary.json, recording.h5, plots (--view: live meshcat view in the browser);
             checkpoints, --resume DIR continues an interrupted or killed run
  view       play a recording back in meshcat (browser): play/pause, time slider, slow motion
  export-html  a recording as one self-contained HTML file (meshcat animation, opens offline)
  sweep      parameter sweep of a scenario on Ray (local cores or a cluster): one task per run,
             retries, per-run timeout, resume -> results.parquet + sweep.png (needs pip install
             '.[distributed]')

examples:
  fwmav-swarm validate
  fwmav-swarm validate --json --check thermal_case_80C
  fwmav-swarm effects --json
  fwmav-swarm vehicle thesis_3g2_flight      # the default (flight) vehicle; thesis_3g2: the bench model
  fwmav-swarm calibrate thesis_3g2_flight -o calib.yaml --n-vehicles 20 --seed 1
  fwmav-swarm run quick                      # a first picture in about 20 s
  fwmav-swarm run scenarios/pollination.yaml --out runs/p1 --seed 2 --duration 120
  fwmav-swarm run --resume runs/p1           # continue it after Ctrl-C, SIGTERM or a kill
  fwmav-swarm diagnose thesis --json         # the thesis's measurements against the model
  fwmav-swarm view runs/p1/recording.h5 --speed 0.05 --from 30 --to 32
  fwmav-swarm export-html runs/p1/recording.h5 -o run.html
  fwmav-swarm sweep scenarios/sweeps/heatsink_vs_swarm_size.yaml --out sweeps/hs --max-parallel 2
  fwmav-swarm synth --experiment bench --hidden stroke_plane_compliance --noise 0.02 --seed 1 -o data/dip
  fwmav-swarm diagnose data/dip --report data/dip/report
"""


def _cmd_validate(args) -> int:
    from . import checks as validation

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


def _load_vehicle(path):
    """The vehicle file, or None after printing the loader's error (which names file and key)."""
    from .vehicle import Vehicle, VehicleFileError

    try:
        return Vehicle.load(path)
    except VehicleFileError as e:
        print(f"error: {e}", file=sys.stderr)
        return None


def _cmd_vehicle(args) -> int:
    v = _load_vehicle(args.file)
    if v is None:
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


def _floats(text: str) -> tuple[float, ...]:
    try:
        vals = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}") from None
    if not vals:
        raise argparse.ArgumentTypeError("expected at least one number")
    return vals


def _cmd_calibrate(args) -> int:
    from pathlib import Path

    import numpy as np

    from .control import calibration as cal

    v = _load_vehicle(args.file)
    if v is None:
        return 2
    if args.n_vehicles < 1:
        print("error: --n-vehicles must be >= 1", file=sys.stderr)
        return 2
    proc = cal.Procedure(current_loop=not args.no_current_loop)
    if args.dense:
        proc.vpp_offsets = tuple(np.round(np.linspace(0.0, 0.45, 7), 4))
        proc.vb_values = tuple(np.round(np.linspace(2.35, 2.65, 7), 4))
    if args.vpp_offsets:
        proc.vpp_offsets = args.vpp_offsets
    if args.vb:
        proc.vb_values = args.vb
    if len(proc.vpp_offsets) < 2 or len(proc.vb_values) < 2 or len(proc.vpp_offsets) * len(proc.vb_values) < 6:
        print("error: the grid needs at least 2 amplitudes, 2 offsets and 6 points", file=sys.stderr)
        return 2
    if not all(0.0 < x < 5.0 for x in proc.vb_values):
        print("error: --vb values must lie inside the driver input range (0, 5) V", file=sys.stderr)
        return 2
    t0 = time.perf_counter()
    log = (lambda m: print(m, file=sys.stderr, flush=True)) if not args.quiet else None
    c = cal.run_calibration(v, n_vehicles=args.n_vehicles, variation_seed=args.seed, procedure=proc,
                            threads=args.threads, progress=not args.quiet, log=log)
    out = Path(args.output)
    c.save(out)
    print(f"calibrated {c.n} vehicle(s) of {v.name} in {time.perf_counter() - t0:.1f} s -> {out}")
    print(f"  grid: V_pp = V_trim + {list(proc.vpp_offsets)} x V_b = {list(proc.vb_values)}; "
          f"current loop {'on' if proc.current_loop else 'off'}")
    print(f"  V_trim left  {c.v_trim[:, 0].mean():.4f} +- {c.v_trim[:, 0].std():.4f} V, "
          f"right {c.v_trim[:, 1].mean():.4f} +- {c.v_trim[:, 1].std():.4f} V (weight {c.weight * 1e3:.2f} mN)")
    print(f"  fit rms (max over vehicles and wings): F_z {c.rms[:, :, 0].max() * 1e3:.3g} mN, "
          f"tau_x {c.rms[:, :, 1].max() * 1e6:.3g} uN m, tau_y {c.rms[:, :, 2].max() * 1e6:.3g} uN m")
    if not args.no_plot:
        png = out.with_suffix(".png")
        cal.plot_calibration(c, png)
        print(f"  plot of the fitted surfaces vs measured points (vehicle 0): {png}")
    if args.verify:
        r = cal.verify_inversion(v, c, threads=args.threads)
        e = np.abs(r["rel_error_fz"])
        print(f"  inversion re-measured on the load cell: |F_z error| max {e.max() * 100:.2f} %, "
              f"mean {e.mean() * 100:.2f} % over {e.size} requests")
    return 0


def _override(text: str) -> tuple[str, str]:
    from .pollination.scenario import parse_override
    try:
        return parse_override(text)
    except ValueError as e:
        raise argparse.ArgumentTypeError(str(e)) from None


def _cmd_run(args) -> int:
    from pathlib import Path

    from .pollination.run import prepare, run
    from .pollination.scenario import ScenarioError

    overrides = dict(args.set or [])
    if args.seed is not None:
        overrides["seed"] = args.seed          # strings: validated (and parsed) by the scenario schema
    if args.duration is not None:
        overrides["duration"] = args.duration
    if args.threads is not None:
        overrides["simulation.threads"] = args.threads
    if args.resume is not None:
        from .pollination.checkpoint import ResumeError
        from .pollination.run import prepare_resume
        given = [f for f, on in (("SCENARIO", args.scenario is not None), ("--out", args.out is not None),
                                 ("--set", bool(args.set)), ("--seed", args.seed is not None),
                                 ("--duration", args.duration is not None), ("--threads", args.threads is not None))
                 if on]
        if given:
            print(f"error: --resume DIR continues the run with the scenario saved in DIR; {', '.join(given)} "
                  f"cannot be given with it", file=sys.stderr)
            return 2
        try:
            job = prepare_resume(args.resume, progress=False if args.no_progress else None)
        except (ResumeError, ScenarioError) as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    elif args.scenario is None:
        print("error: give a SCENARIO (a YAML path or a shipped name), or --resume DIR", file=sys.stderr)
        return 2
    else:
        try:
            job = prepare(args.scenario, overrides, out_dir=args.out, progress=False if args.no_progress else None)
        except ScenarioError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
    if args.out is not None and Path(args.out).exists() and not Path(args.out).is_dir():
        print(f"error: --out {args.out}: exists and is not a directory", file=sys.stderr)
        return 2
    view = None
    needs_view = [f for f, on in (("--open", args.open), ("--trails", args.trails),
                                  ("--temperature-colours", args.temperature_colours),
                                  ("--zmq-url", args.zmq_url is not None), ("--view-fps", args.view_fps != 20.0),
                                  ("--close-view", args.close_view)) if on]
    if needs_view and not args.view:
        print(f"error: {', '.join(needs_view)}: only with --view (the live meshcat view)", file=sys.stderr)
        return 2
    if args.view:
        from .pollination.task import generate_flowers
        from .viz import LiveView
        from .viz.server import MeshcatServerError
        try:
            view = LiveView(job.scenario, generate_flowers(job.scenario), job.scenario.swarm.n_vehicles,
                            zmq_url=args.zmq_url, open_browser=args.open, trails=args.trails,
                            temperature_colours=args.temperature_colours, max_fps=args.view_fps)
        except (MeshcatServerError, OSError, ValueError) as e:
            print(f"error: --view: could not start the meshcat live view: {e}", file=sys.stderr)
            return 2
        print(f"live view: open {view.url}", file=sys.stderr, flush=True)
    summary = None
    try:
        summary = run(job, view=view) if view is not None else run(job)
    except KeyboardInterrupt:   # during the calibration, before the flight loop takes the signals over
        print("interrupted before the flight: no summary or recording written", file=sys.stderr)
        return 130
    finally:
        if view is not None:
            if summary is not None and not summary.get("interrupted"):
                _keep_view_open(view, summary, args.close_view)
            view.close()
            s = view.stats
            print(f"live view: {s['sent_frames']} of {s['frames']} frames sent ({s['dropped_frames']} dropped while the "
                  f"server was busy; {s['messages']} messages, {s['bytes'] / 1e6:.1f} MB); {s['seconds']:.2f} s in the "
                  f"simulation's thread, {s['sender_seconds']:.1f} s in the sender thread", file=sys.stderr)
    if summary.get("interrupted"):
        import signal
        sig = signal.Signals[summary["signal"]]
        print(f"interrupted by {sig.name} at {summary['sim_seconds']:.1f} s simulated: the recording and "
              f"summary.json up to then are in {job.out_dir}; continue with: fwmav-swarm run --resume "
              f"{job.out_dir}", file=sys.stderr)
        return 128 + int(sig)
    return 0


def keep_view_reason(close_view: bool, stdin_tty: bool | None = None, env=None) -> str | None:
    """Why the live view is NOT kept open after its run (None: it is kept until Ctrl-C): --close-view,
    standard input not a terminal (scripts, pipes) or CI=true in the environment (nothing would
    ever press Ctrl-C there)."""
    import os
    env = os.environ if env is None else env
    if close_view:
        return "--close-view"
    if str(env.get("CI", "")).strip().lower() in ("1", "true", "yes"):
        return "CI is set"
    if not (sys.stdin.isatty() if stdin_tty is None else stdin_tty):
        return "standard input is not a terminal"
    return None


def _keep_view_open(view, summary: dict, close_view: bool) -> None:
    from .pollination.recording import END_REASONS
    if view.closed:             # it stopped during the run (its warning said why): nothing to keep
        return
    why = END_REASONS.get(summary.get("end_reason"), summary.get("end_reason") or "")
    try:
        view.mark_ended(f"run ended at {summary.get('sim_seconds', 0):.1f} s simulated" + (f": {why}" if why else ""))
    except Exception as e:  # noqa: BLE001  (the view may have died with its server; the run is done)
        print(f"live view: could not show the end of the run ({e})", file=sys.stderr)
        return
    reason = keep_view_reason(close_view)
    if reason is not None:
        print(f"live view: closed with the run ({reason})", file=sys.stderr)
        return
    print(f"live view: the run has ended; still serving {view.url} (the last frame) - press Ctrl-C to close it "
          "(--close-view: close with the run)", file=sys.stderr, flush=True)
    view.wait_until_interrupted(say=lambda m: print(m, file=sys.stderr))


def _playback_kwargs(args) -> dict:
    return dict(speed=args.speed, t_from=args.t_from, t_to=args.t_to, trails=args.trails,
                temperature_colours=args.temperature_colours)


def _cmd_view(args) -> int:
    from .viz.playback import view_recording
    from .viz.server import MeshcatServerError

    try:
        view_recording(args.recording, zmq_url=args.zmq_url, open_browser=args.open,
                       say=lambda m: print(m, flush=True), **_playback_kwargs(args))
    except (OSError, ValueError, KeyError) as e:
        print(f"error: {args.recording}: {e}", file=sys.stderr)
        return 2
    except MeshcatServerError as e:
        print(f"error: meshcat: {e}", file=sys.stderr)
        return 2
    return 0


def _cmd_export_html(args) -> int:
    from .viz.playback import export_html

    t0 = time.perf_counter()
    try:
        path, info = export_html(args.recording, args.output, **_playback_kwargs(args))
    except (OSError, ValueError, KeyError) as e:
        print(f"error: {args.recording}: {e}", file=sys.stderr)
        return 2
    print(f"wrote {path} ({path.stat().st_size / 1e6:.1f} MB) in {time.perf_counter() - t0:.1f} s: {info.describe()}")
    return 0


def _add_playback_args(p) -> None:
    p.add_argument("recording", help="recording.h5 written by `fwmav-swarm run`, or the run directory (of a run "
                                     "killed hard or still running: its recording segments, up to the last checkpoint)")
    p.add_argument("--speed", type=float, default=1.0, metavar="X",
                   help="playback speed factor: 1 = real time, 0.05 = 20x slowed (the 23 Hz wing beats become "
                        "visible below ~0.1); the viewer's timeScale slider changes it further")
    p.add_argument("--from", dest="t_from", type=float, default=None, metavar="T", help="start of the window [s]")
    p.add_argument("--to", dest="t_to", type=float, default=None, metavar="T", help="end of the window [s]")
    p.add_argument("--trails", action="store_true", help="draw every vehicle's path over the window")
    p.add_argument("--temperature-colours", action="store_true",
                   help="colour each vehicle by its hotter motor case (blue = ambient .. red = burn-out limit)")
def _cmd_sweep(args) -> int:
    from .sweep import MissingDependency, RayConnectionError, SweepFileError, load_sweep, run_sweep, summary_text

    if args.max_parallel is not None and args.max_parallel < 1:
        print("error: --max-parallel must be an integer >= 1", file=sys.stderr)
        return 2
    try:
        sweep = load_sweep(args.sweep, dict(args.set or []))
        result = run_sweep(sweep, out_dir=args.out, address=args.address, max_parallel=args.max_parallel,
                           progress=not args.no_progress)
    except (SweepFileError, RayConnectionError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except MissingDependency as e:
        print(f"error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    print(summary_text(sweep, result))
    return 1 if result.failed else 0


def _synth_kinds() -> dict:
    from .diagnose.synth import DESCRIPTIONS
    return DESCRIPTIONS


def _cmd_synth(args) -> int:
    from .diagnose import synth
    from .vehicle import VehicleFileError

    try:
        hidden = synth.parse_hidden(args.hidden or [])
        data, truth = synth.synthesize(args.experiment, hidden, args.noise, args.seed, args.vehicle)
        path = synth.write_synthetic(data, truth, args.output, fmt=args.format)
    except (ValueError, VehicleFileError, RuntimeError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {path} ({data.time.size} samples x {len(data.channels)} channels), "
          f"{path.with_suffix('.yaml')} and {path.parent / 'truth.json'}")
    return 0


def _is_figure_set(data: str) -> bool:
    """A summary-figures set (docs/measured-data.md): a shipped set's name, a figures YAML file, or a
    directory holding figures.yaml; anything else is a time-series record."""
    from pathlib import Path

    from .diagnose.figures import FIGURES_FILE, MEASURED_DIR
    p = Path(data)
    if p.is_dir():
        return (p / FIGURES_FILE).is_file() and not any(p.glob("*.csv")) and not any(p.glob("*.parquet"))
    if p.is_file():
        return p.name == FIGURES_FILE
    return (MEASURED_DIR / data / FIGURES_FILE).is_file()


def _cmd_diagnose_figures(args) -> int:
    """`diagnose SET` on summary figures (diagnose/figure_diagnosis.py)."""
    from pathlib import Path

    from .diagnose import figure_diagnosis, figure_report
    from .diagnose.figures import FiguresFileError
    from .files import write_atomic
    from .vehicle import VehicleFileError

    progress = None if (args.json or args.quiet) else (lambda m: print(f"  {m} ...", file=sys.stderr, flush=True))
    try:
        res = figure_diagnosis.run(args.data, args.vehicle, seed=args.seed, progress=progress)
    except (ValueError, VehicleFileError, FiguresFileError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    if args.repaired and res.named:
        write_atomic(Path(args.repaired), figure_report.repaired_yaml(res))
    if args.json:
        print(json.dumps(res.as_json(), indent=2))
    else:
        print(figure_report.summary(res))
        if args.repaired and res.named:
            print(f"repaired vehicle file: {args.repaired}")
    return 0


def _cmd_diagnose(args) -> int:
    from pathlib import Path

    from .diagnose import measured
    from .diagnose import report, workflow
    from .vehicle import VehicleFileError

    if _is_figure_set(args.data):
        return _cmd_diagnose_figures(args)
    try:
        data = measured.read(args.data)
        progress = None if (args.json or args.quiet) else (lambda m: print(f"  {m} ...", file=sys.stderr, flush=True))
        res = workflow.run(data, args.vehicle, seed=args.seed, progress=progress)
    except (ValueError, VehicleFileError) as e:
        msg = str(e)
        if not Path(args.data).exists():
            from .diagnose.figures import shipped_sets
            msg += f"; or the name of a shipped summary-figures set: {', '.join(shipped_sets()) or '(none)'}"
        print(f"error: {msg}", file=sys.stderr)
        return 2
    out_vehicle = Path(args.repaired) if args.repaired else (
        Path(args.report) if args.report else Path(data.path).parent) / "repaired_vehicle.yaml"
    if res.named:
        report.write_repaired(res, out_vehicle, data.path)
    if args.report:
        try:
            report.write_report(res, Path(args.report), data.path)
        except ImportError:
            print("error: --report needs matplotlib: pip install 'fwmav-swarm[plots]' (the diagnosis itself "
                  "is complete; run again without --report for the summary)", file=sys.stderr)
            return 2
    if args.json:
        print(json.dumps(res.as_json(), indent=2))
    else:
        print(report.summary(res))
        if res.named:
            print(f"repaired vehicle file: {out_vehicle}")
        if args.report:
            print(f"report: {Path(args.report) / 'index.html'}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .vehicle import DEFAULT_VEHICLE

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
    ve.add_argument("file", nargs="?", default=DEFAULT_VEHICLE, help=f"vehicle YAML path or shipped name (default {DEFAULT_VEHICLE})")
    ve.set_defaults(func=_cmd_vehicle)
    c = sub.add_parser("calibrate", help="load-cell calibration of the wing drive (sec. 6.2)",
                       description="Runs the thesis's calibration on the virtual load cell for N vehicles at once "
                                   "(each its own, with vehicle-to-vehicle variation from --seed): V_trim per wing, "
                                   "the 4 x 3 grid V_pp = V_trim + {0, .15, .3, .45} x V_b = {2.4, 2.5, 2.6} with the "
                                   "other wing at trim and subtracted, start-up and transient strokes discarded, "
                                   "whole strokes averaged, quadratic surfaces fitted by SVD least squares. Writes "
                                   "the YAML file (format: docs/control.md) and a plot next to it.")
    c.add_argument("file", help="vehicle YAML path or shipped name (e.g. thesis_3g2)")
    c.add_argument("-o", "--output", required=True, help="calibration file to write (YAML)")
    c.add_argument("--n-vehicles", type=int, default=1, help="vehicles to calibrate (default 1)")
    c.add_argument("--seed", type=int, default=None,
                   help="variation seed (as Swarm(..., variation_seed=S)); default: nominal vehicles")
    c.add_argument("--dense", action="store_true", help="denser grid: 7 amplitudes x 7 offsets (2.35-2.65 V)")
    c.add_argument("--vpp-offsets", type=_floats, metavar="LIST", help="user grid: V_pp offsets from V_trim, e.g. 0,0.1,0.2")
    c.add_argument("--vb", type=_floats, metavar="LIST", help="user grid: V_b values, e.g. 2.4,2.45,2.5,2.55,2.6")
    c.add_argument("--no-current-loop", action="store_true", help="open-loop voltage drive instead of the current loop")
    c.add_argument("--no-plot", action="store_true", help="do not write the plot")
    c.add_argument("--verify", action="store_true", help="invert and re-measure on the load cell, print the F_z error")
    c.add_argument("--threads", type=int, default=0, help="engine threads (0 = all cores)")
    c.add_argument("-q", "--quiet", action="store_true", help="no progress bar or log")
    c.set_defaults(func=_cmd_calibrate)
    sy = sub.add_parser("synth", help="synthetic measured data with hidden effects",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description="Simulates one experiment with the full model, the named library effects switched "
                                    "on (and the named vehicle parameters changed) relative to the vehicle file, adds Gaussian noise of FRACTION x each channel's "
                                    "RMS, and writes DIR/data.csv (or data.parquet) + DIR/data.yaml "
                                    "(docs/measured-data.md) and "
                                    "DIR/truth.json (hidden effects and parameters; diagnose never reads it).\n\n"
                                    "experiments:\n" + "\n".join(f"  {k:11s} {v}" for k, v in _synth_kinds().items()))
    sy.add_argument("--experiment", required=True, metavar="KIND", choices=list(_synth_kinds()),
                    help="bench | proof_mass | thermal | hover")
    sy.add_argument("--hidden", action="append", metavar="NAME[=VALUE]|KEY.PATH=VALUE",
                    help="effect to switch on (repeatable); VALUE sets its first parameter (default: its typical "
                         "magnitude), V1,V2 its first two (fwmav-swarm effects lists names, parameters and ranges); "
                         "or a vehicle parameter to change, by its key path in the vehicle file, VALUE in the "
                         "file's unit (e.g. wing.plate_mass=0.11 for 0.11 g)")
    sy.add_argument("--noise", type=float, default=0.0, metavar="FRACTION",
                    help="measurement noise as a fraction of each channel's RMS (default 0)")
    sy.add_argument("--seed", type=int, default=0, help="noise seed (default 0)")
    sy.add_argument("--vehicle", default="baseline", help="vehicle file the effects are switched on in (default baseline)")
    sy.add_argument("-o", "--output", required=True, metavar="DIR", help="output directory")
    sy.add_argument("--format", choices=("csv", "parquet"), default="csv",
                    help="table format of DIR/data.* (default csv; units in the column names either way)")
    sy.set_defaults(func=_cmd_synth)
    dg = sub.add_parser("diagnose", help="name the effect the model is missing from measured data",
                        description="Simulates the experiment in DATA with the vehicle file (default: the one its "
                                    "metadata names) on the recorded inputs, says where the model and the data "
                                    "disagree, fits every library effect and every estimate: parameter of the vehicle "
                                    "file (a grid of its first parameter for every candidate in batched engine calls), scores each by its blocked 5-fold held-out "
                                    "gain, -dBIC/2 and block-bootstrap inclusion probability, names it only past "
                                    "preset margins, adds it, refits and repeats once for a second effect. Prints "
                                    "residual RMS per channel before and after (fit and held-out) and writes the "
                                    "repaired vehicle file. Method and margins: docs/diagnose.md.")
    dg.add_argument("data", metavar="DATA",
                    help="data set: a directory with data.csv (or data.parquet) + data.yaml, or a .csv/.parquet path; "
                         "or summary figures: a shipped set's name (thesis), a figures.yaml or a directory holding one "
                         "(figure diagnosis, docs/real-vehicle.md; --json adds 'figures': [{name, unit, measured, "
                         "uncertainty, baseline, repaired, used_for}])")
    dg.add_argument("--vehicle", metavar="FILE", help="baseline vehicle file (default: the data's metadata, else baseline)")
    dg.add_argument("--json", action="store_true",
                    help='print {"named": [{"effect", "params", "ci", "evidence"}], "gap_before", "gap_after", '
                         '"heldout_before", "heldout_after"} (residual RMS per channel, SI); a named vehicle '
                         'parameter has effect = its key path, params in the file\'s unit and "unit"')
    dg.add_argument("--report", metavar="DIR", help="write DIR/index.html with overlay and residual-by-phase plots")
    dg.add_argument("--repaired", metavar="FILE",
                    help="repaired vehicle file to write (default DIR/repaired_vehicle.yaml, else beside DATA)")
    dg.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    dg.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    dg.set_defaults(func=_cmd_diagnose)
    r = sub.add_parser("run", help="run a pollination scenario with the baseline policy",
                       description="Runs a scenario file (a path, or a shipped name: pollination, hover, orchard_wind, "
                                   "large_field) with the baseline policy: a thermal-aware flower allocator on the "
                                   "per-vehicle PID stack, each vehicle with its own load-cell calibration (cached "
                                   "in DIR). Writes DIR/summary.json, DIR/recording.h5, DIR/trajectories.png, "
                                   "DIR/temperatures.png and DIR/calibration.yaml. The run ends at the scenario's duration, "
                                   "or earlier when every flower is pollinated (task.end_when_done) or no vehicle is "
                                   "left. Ctrl-C (SIGINT) or SIGTERM during the flight finishes the control period and "
                                   "writes the recording and summary.json up to then (\"interrupted\": true) and a "
                                   "checkpoint, exit status 130 / 143. Every simulation.checkpoint_s (default 30 s "
                                   "simulated) DIR/checkpoint.pkl and a recording segment (DIR/recording.h5.segments/) "
                                   "are written, so a hard kill loses at most that much; --resume DIR continues the "
                                   "run from its last checkpoint to the scenario's end, bit-identical to an "
                                   "uninterrupted run. Exit status 2 for a bad scenario or option (nothing written).")
    r.add_argument("scenario", nargs="?", help="scenario YAML path or shipped name (not with --resume)")
    r.add_argument("--resume", metavar="DIR",
                   help="continue the interrupted or killed run in DIR from its last checkpoint (DIR/checkpoint.pkl, "
                        "with DIR/scenario.yaml and DIR/calibration.yaml) to the scenario's end")
    r.add_argument("--out", metavar="DIR", help="output directory (default: output.out_dir, else runs/<scenario>-<UTC timestamp>)")
    r.add_argument("--seed", metavar="S", help="simulation.seed (integer >= 0)")
    r.add_argument("--duration", metavar="T", help="simulation.duration_s [s]")
    r.add_argument("--threads", metavar="N", help="simulation.threads: engine threads (0 = all cores)")
    r.add_argument("--set", action="append", type=_override, metavar="KEY=VALUE",
                   help="override any scenario key, e.g. --set swarm.n_vehicles=4 (repeatable; values parsed as YAML)")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--view", action="store_true",
                   help="live meshcat view: starts a meshcat server on localhost and prints its URL (docs/viz.md)")
    r.add_argument("--open", action="store_true", help="with --view: open the URL in the default browser")
    r.add_argument("--view-fps", type=float, default=20.0, metavar="F",
                   help="with --view: at most F scene updates per wall-clock second (default 20)")
    r.add_argument("--trails", action="store_true", help="with --view: draw the vehicles' recent paths")
    r.add_argument("--temperature-colours", action="store_true",
                   help="with --view: colour each vehicle by its hotter motor case")
    r.add_argument("--zmq-url", metavar="URL", help="with --view: use a running meshcat server (e.g. tcp://127.0.0.1:6000)")
    r.add_argument("--close-view", action="store_true",
                   help="with --view: close the live view when the run ends (default: keep it open until Ctrl-C; "
                        "never kept when standard input is not a terminal or CI=true)")
    r.set_defaults(func=_cmd_run)
    w = sub.add_parser("view", help="play a recording back in meshcat (browser)",
                       description="Plays a recording back in meshcat: starts a meshcat server on localhost, prints "
                                   "its URL and serves until Ctrl-C. The run is one meshcat animation: the viewer's "
                                   "Animations panel has play, pause, reset, a time slider and timeScale. Wing flap "
                                   "and pitch come from the recording's 230 Hz wing samples, so --speed 0.05 shows "
                                   "the 23 Hz wing beats. Flowers: colour = species, pale = unvisited, medium = "
                                   "pollen received, full = pollinated; hive pads yellow; vehicles orange = airborne, pale "
                                   "orange = resting, grey = out (the legend and the simulated time are drawn over "
                                   "the view).")
    _add_playback_args(w)
    w.add_argument("--open", action="store_true", help="open the URL in the default browser")
    w.add_argument("--zmq-url", metavar="URL", help="use a running meshcat server instead of starting one")
    w.set_defaults(func=_cmd_view)
    x = sub.add_parser("export-html", help="a recording as one self-contained HTML file",
                       description="Writes the playback of `view` as one HTML file: the meshcat viewer (three.js "
                                   "included) and the animation inlined, nothing fetched from the network; opens "
                                   "offline in any browser with WebGL. Long runs are decimated to stay below ~24 MB "
                                   "of keyframes (the summary line says how); use --from/--to for full detail.")
    _add_playback_args(x)
    x.add_argument("-o", "--output", required=True, metavar="FILE", help="HTML file to write (e.g. run.html)")
    x.set_defaults(func=_cmd_export_html)
    sw = sub.add_parser("sweep", help="parameter sweep of a scenario on Ray (local or a cluster)",
                        formatter_class=argparse.RawDescriptionHelpFormatter,
                        description=textwrap.fill(
                                    "Runs every combination of a sweep file (docs/sweeps.md) as Ray tasks: a base "
                                    "scenario, parameters varied by dotted key path (grid: every combination; list: "
                                    "explicit points; random: samples from distributions) and the seeds. Each run is "
                                    "one task that runs the scenario and returns its summary.json. A failed or "
                                    "crashed run is retried `retries` times (default 2), then recorded as failed "
                                    "with its error. Re-running into the same DIR skips the runs that finished "
                                    "(same parameters and seed), so an interrupted sweep resumes. Writes "
                                    "DIR/results.parquet (a row per run, the varied parameters as columns), "
                                    "DIR/sweep.png (the sweep's metrics against the varied parameters) and "
                                    "DIR/runs/<run id>.json. Exit status 0 when every run finished, 1 when some "
                                    "failed (or Ray is missing), 2 for a bad sweep file or option, 130 when interrupted.", 100),
                        epilog="examples:\n"
                               "  fwmav-swarm sweep scenarios/sweeps/heatsink_vs_swarm_size.yaml\n"
                               "  fwmav-swarm sweep heatsink_quick                  # 4 runs, a few minutes\n"
                               "  fwmav-swarm sweep heatsink_vs_swarm_size --set simulation.duration_s=60\n"
                               "  fwmav-swarm sweep my_sweep.yaml --out sweeps/s1 --max-parallel 2\n"
                               "  fwmav-swarm sweep my_sweep.yaml --address head-node:6379   # an existing cluster\n"
                               "Needs Ray and pyarrow: pip install '.[distributed]'.")
    sw.add_argument("sweep", help="sweep YAML file (format: docs/sweeps.md)")
    sw.add_argument("--address", metavar="ADDR",
                    help="join this Ray cluster (as ray.init(address=ADDR), e.g. HEAD:6379 or ray://HEAD:10001); "
                         "default: start a local Ray instance on this machine's cores")
    sw.add_argument("--out", metavar="DIR", help="output directory (default: sweeps/<sweep name>); re-run with "
                                                 "the same DIR to resume")
    sw.add_argument("--max-parallel", type=int, metavar="K",
                    help="at most K runs at a time (default: as many as the cluster's CPUs hold)")
    sw.add_argument("--set", action="append", type=_override, metavar="KEY=VALUE",
                    help="add to the sweep file's `set:` for every run, e.g. --set simulation.duration_s=60 "
                         "(repeatable; values parsed as YAML; a key the file varies is an error)")
    sw.add_argument("--no-progress", action="store_true", help="no progress bar")
    sw.set_defaults(func=_cmd_sweep)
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
