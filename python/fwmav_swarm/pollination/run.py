"""`fwmav-swarm run SCENARIO.yaml`: the pollination job (docs/cli.md, "run").

    from fwmav_swarm.runner import prepare, run
    job = prepare("pollination", {"seed": 2, "duration": 60}, out_dir="runs/x")   # validates, no output yet
    summary = run(job)                                                              # writes into out_dir

Per control period (one wing beat, `Scenario.control_dt`): the wind at every vehicle
(`wind.WindField`), the latest measurement (`sensing.Sensors`, mocap frames taken between the
control updates), the allocator (`allocator.BaselineAllocator`) moves the set points, the
controller (`control.Controller`, each vehicle its own calibration) gives V_pp and V_b, the engine
advances all vehicles, then the task model (`task.TaskModel`) judges the period from the true state
and the recorder (`recording.Recorder`) writes every `Scenario.record_every` periods.

Output files are written atomically (temp file + rename) into the output directory, which is only
created once the scenario and every option have been validated. Checkpoints (`checkpoint`): every
`simulation.checkpoint_s` and when a signal ends the run, the recording so far goes into a segment
and the whole state into DIR/checkpoint.pkl; `prepare_resume(DIR)` + `run` continue the run
bit-identically (`fwmav-swarm run --resume DIR`).
"""
from __future__ import annotations

import datetime as _dt
import sys
import time
import signal
import threading
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .scenario import Scenario, ScenarioError, controller_config, load_scenario
from .stepper import PeriodStepper, calibrate, save_calibration

POLICIES = ("baseline", "hover", "none")


@dataclass
class Job:
    scenario: Scenario
    out_dir: Path
    progress: bool = True
    calibration: object | None = None      # a Calibration to use instead of calibrating (tests)
    log: object = field(default=None)
    resume: object | None = None           # checkpoint.Resume: continue from a checkpoint (open_resume)


def default_out_dir(scn: Scenario) -> Path:
    stamp = _dt.datetime.now(_dt.timezone.utc).strftime("%Y%m%d-%H%M%S")
    return Path("runs") / f"{scn.name}-{stamp}"


def prepare(scenario: str | Path | Scenario, overrides: dict | None = None, out_dir: str | Path | None = None,
            progress: bool | None = None) -> Job:
    """Loads and validates everything a run needs; raises ScenarioError (nothing written)."""
    scn = scenario if isinstance(scenario, Scenario) else load_scenario(scenario, overrides or {})
    errors = []
    if scn.control.policy not in POLICIES:
        errors.append(("control.policy", f"{scn.control.policy!r} is not supported by `run`; allowed: {', '.join(POLICIES)}"))
    a = scn.control.allocator
    if scn.control.policy == "baseline" and a.resume_case_c <= scn.world.ambient_temperature_c:
        errors.append(("control.allocator.resume_case_c",
                       f"must be above world.ambient_temperature_c ({scn.world.ambient_temperature_c:g} °C), "
                       "otherwise a landed vehicle never cools enough to take off again"))
    try:
        controller_config(scn)
    except ScenarioError as e:
        errors.extend(e.errors)
    if errors:
        raise ScenarioError(scn.source_path, errors)
    out = Path(out_dir) if out_dir is not None else (Path(scn.output.out_dir) if scn.output.out_dir else default_out_dir(scn))
    if out.exists() and not out.is_dir():
        raise ScenarioError(scn.source_path, [("output.out_dir", f"{out} exists and is not a directory")])
    from .checkpoint import CHECKPOINT_FILE
    if (out / CHECKPOINT_FILE).exists():
        raise ScenarioError(scn.source_path, [("output.out_dir", (
            f"{out} holds an unfinished run ({CHECKPOINT_FILE}): continue it with `fwmav-swarm run --resume "
            f"{out}`, or write this run into another directory (--out) or delete that one"))])
    return Job(scn, out, scn.output.progress if progress is None else bool(progress))


def prepare_resume(run_dir: str | Path, progress: bool | None = None) -> Job:
    """The Job that continues the run in run_dir from its last checkpoint (`fwmav-swarm run --resume`);
    raises checkpoint.ResumeError saying what is missing or wrong (nothing written)."""
    from .checkpoint import open_resume

    r = open_resume(run_dir)
    scn = r.scenario
    job = Job(scn, Path(run_dir), scn.output.progress if progress is None else bool(progress), calibration=r.calibration)
    job.resume = r
    return job


# ---------------------------------------------------------------------------------------------------- the run
def _drop_stale_temp_files(out: Path, rec_path: Path) -> None:
    """Removes the temp recording files that processes killed hard left in out (the segments hold
    what they had up to the checkpoint)."""
    import os

    for p in out.glob(f".{rec_path.name}.tmp-*"):
        pid = p.name.rsplit("-", 1)[-1]
        if pid.isdigit() and int(pid) != os.getpid():
            try:
                os.kill(int(pid), 0)
                continue                # still running: not ours to remove
            except ProcessLookupError:
                pass
            except PermissionError:
                continue
        p.unlink(missing_ok=True)


@contextmanager
def _stop_on_signals(flag: dict):
    """While the run loop runs in the main thread, SIGINT (Ctrl-C) and SIGTERM (a scheduler, `timeout`,
    a container stop) set flag["signal"] instead of killing the process: the loop finishes its control
    period and ends the run with end_reason "interrupted", writing the recording and summary as usual.
    A second signal of the same kind is not caught again (the default action: exit at once)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {}

    def handler(signum, frame):
        flag["signal"] = signum
        signal.signal(signum, old[signum])   # a second one ends the process the usual way

    for s in (signal.SIGINT, signal.SIGTERM):
        old[s] = signal.signal(s, handler)
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _flight_loop(scn, st, alloc, ctl, rec, view, bar, flowers, task, swarm, stop: dict, t_loop0: float,
                 k0: int = 0, save=None):
    """The control periods of `run` from period k0 on: returns (end_reason, control periods done).
    Ends early when every flower is pollinated (task.end_when_done), no vehicle is left, or a signal
    set stop["signal"]. save(k_done) (a checkpoint) is called every scn.checkpoint_every periods and
    when a signal ends the run (before the last, off-grid frame, so a resume goes on exactly there)."""
    from ..control.pid import Controller

    cdt, n_ctrl = st.control_dt, scn.n_control_steps
    ck_every = scn.checkpoint_every
    if rec is not None and k0 == 0:
        rec.record(0.0, swarm, task)
        rec.sample_wings(0.0, swarm)
    end_reason, k_done = "duration", n_ctrl
    for k in range(k0, n_ctrl):
        t = st.t
        m = st.measure()
        alloc.update(m, t, cdt)
        vpp, vb = ctl.update(m)
        if not m.valid:  # no measurement yet: motors of the agents on the pad stay off
            off = ctl.phase == Controller.OFF
            vpp = np.where(off[:, None], 0.0, vpp)
        res = st.advance(vpp, vb, rec)
        alloc.notify(res.visits)
        if rec is not None and (k + 1) % scn.record_every == 0:
            rec.record((k + 1) * cdt, swarm, task)
        if view is not None:
            view.update((k + 1) * cdt, swarm, task)
        if stop.get("signal") is not None:
            end_reason = "interrupted"
        elif not task.alive.any():
            end_reason = "no_vehicle_left"
        elif scn.task.end_when_done and flowers.n and task.n_pollinated == flowers.n:
            end_reason = "all_flowers_pollinated"
        done = end_reason != "duration"
        if done:
            k_done = k + 1
            if end_reason == "interrupted" and save is not None:
                save(k_done)
            if rec is not None and (k + 1) % scn.record_every:
                rec.record((k + 1) * cdt, swarm, task)      # the last state, off the recording grid
        elif save is not None and (k + 1) % ck_every == 0 and k + 1 < n_ctrl:
            save(k + 1)
        if bar is not None and ((k + 1) % 23 == 0 or k + 1 == n_ctrl or done):
            wall = time.perf_counter() - t_loop0
            bar.n = round((k + 1) * cdt, 3)
            bar.set_postfix_str(f"RTF {(k + 1 - k0) * cdt / max(wall, 1e-9):.2f}x, pollinated "
                                f"{task.n_pollinated}/{flowers.n}, visits {int(task.visits.sum())}, "
                                f"max case {swarm.T_case.max():.0f} °C (peak {float(task.peak_case_c.max()):.0f})",
                                refresh=False)
            bar.refresh()
        if done:
            break
    return end_reason, k_done


def run(job: Job, view=None) -> dict:
    """Runs the job and writes its outputs; returns the summary (also in out_dir/summary.json).
    view: optional live view (fwmav_swarm.viz.LiveView or anything with update(t, swarm, task)),
    updated after every control period."""
    from .allocator import AllocatorParams, BaselineAllocator
    from .checkpoint import CHECKPOINT_FILE, restore, save_scenario, write_checkpoint
    from .recording import (Recorder, format_summary, load_recording, make_summary, plot_temperatures,
                            plot_trajectories, write_summary)
    from .stepper import vehicle_hash
    from .task import generate_flowers

    scn = job.scenario
    resume = job.resume
    say = job.log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    t_wall0 = time.perf_counter()
    vehicle = scn.load_vehicle()
    flowers = generate_flowers(scn)
    out = job.out_dir
    calib = job.calibration
    if calib is None:
        calib = calibrate(scn, vehicle, out, job.progress, say)
    st = PeriodStepper(scn, vehicle, calib, flowers)
    alloc = BaselineAllocator(st.ctl, st.task, st.home, AllocatorParams.from_scenario(scn, flowers))
    k0, wall_before = 0, 0.0
    if resume is not None:    # every state and random stream as at the checkpoint
        alloc = restore(st, resume.checkpoint)
        k0, wall_before = resume.k_done, float(resume.checkpoint["wall_seconds"])
        say(f"resuming {out} from its checkpoint at {k0 * st.control_dt:.1f} s simulated")
    swarm, task, ctl, flowers = st.swarm, st.task, st.ctl, st.flowers
    n = st.n
    cdt = st.control_dt
    n_ctrl = scn.n_control_steps
    out.mkdir(parents=True, exist_ok=True)
    if job.calibration is None:
        save_calibration(calib, out / "calibration.yaml")
    scn_yaml = resume.scenario_yaml if resume is not None else save_scenario(scn, out)
    vhash = vehicle_hash(vehicle)
    rec_path = out / "recording.h5"
    if resume is not None:
        _drop_stale_temp_files(out, rec_path)
    rec = (Recorder(rec_path, scn, flowers, n_vehicles=n,
                    resume=resume.checkpoint["recorder"] if resume is not None else None)
           if scn.output.record else None)
    bar = None
    if job.progress:
        from ..progress import progress_bar
        bar = progress_bar(round(n_ctrl * cdt, 3), unit="sim s", desc=scn.name, leave=True, file=sys.stderr,
                           initial=round(k0 * cdt, 3),
                           bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}{postfix}]")
    t_loop0 = time.perf_counter()
    stop: dict = {}

    def save(k_done: int) -> None:
        """A checkpoint after k_done periods: the recording's segment first, then the state."""
        if rec is not None:
            rec.segment()
        write_checkpoint(out, k_done=k_done, stepper=st, alloc=alloc,
                         recorder_state=rec.state() if rec is not None else None, scenario_yaml=scn_yaml,
                         vehicle_hash=vhash, wall_seconds=wall_before + time.perf_counter() - t_wall0)

    try:
        with _stop_on_signals(stop):
            end_reason, k_done = _flight_loop(scn, st, alloc, ctl, rec, view, bar, flowers, task, swarm, stop,
                                              t_loop0, k0=k0, save=save)
        if rec is not None:
            rec.close()
    except BaseException:
        if rec is not None:
            rec.abort()
        raise
    finally:
        if bar is not None:
            bar.close()
    engine_s, dt = st.engine_s, st.dt
    sim_s = k_done * cdt
    sim_now = (k_done - k0) * cdt               # simulated in this process (all of it unless resumed)
    loop_wall = time.perf_counter() - t_loop0
    wall = wall_before + time.perf_counter() - t_wall0
    extra = {
        "policy": scn.control.policy,
        "loop_wall_seconds": loop_wall,
        "loop_realtime_factor": sim_now / loop_wall if loop_wall > 0 else None,
        "engine_seconds": engine_s,
        "vehicle_substeps_per_s": n * (k_done - k0) * st.substeps / loop_wall if loop_wall > 0 else None,
        "dt_s": dt,
        "control_dt_s": cdt,
        "end_reason": end_reason,
        "interrupted": end_reason == "interrupted",
        **({"signal": signal.Signals(stop["signal"]).name} if stop.get("signal") is not None else {}),
        "allocator": alloc.counts(),
        "time_on_hive_s": float(task.time_on_hive_s.sum()),
        "out_dir": str(out),
        **({"resumed_from_s": k0 * cdt} if resume is not None else {}),
    }
    summary = make_summary(scn, task, sim_s, wall, extra)
    if scn.output.plots and rec is not None:
        r = load_recording(rec_path)
        plot_trajectories(r, out / "trajectories.png")
        plot_temperatures(r, out / "temperatures.png", limit_c=task.burnout_case_c)
    if scn.output.summary:
        summary["wall_seconds"] = wall_before + time.perf_counter() - t_wall0
        summary["realtime_factor"] = sim_s / summary["wall_seconds"]
        write_summary(out / "summary.json", summary)
    if end_reason != "interrupted":             # finished: nothing left to resume
        (out / CHECKPOINT_FILE).unlink(missing_ok=True)
    print(format_summary(summary))
    print(f"loop real-time factor  {extra['loop_realtime_factor']:.3g} (engine {engine_s:.1f} s of "
          f"{loop_wall:.1f} s), sorties {extra['allocator']['sorties']}, hot returns "
          f"{extra['allocator']['hot_returns']}, landings {extra['allocator']['landings']}")
    print(f"output: {out}")
    if rec is not None:
        print(f"play it back: fwmav-swarm view {rec_path}   (or one HTML file: fwmav-swarm export-html {rec_path} "
              f"-o {out / 'run.html'})")
    return summary
