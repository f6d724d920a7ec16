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
created once the scenario and every option have been validated.
"""
from __future__ import annotations

import datetime as _dt
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .scenario import Scenario, ScenarioError, controller_config, load_scenario

POLICIES = ("baseline", "hover", "none")


@dataclass
class Job:
    scenario: Scenario
    out_dir: Path
    progress: bool = True
    calibration: object | None = None      # a Calibration to use instead of calibrating (tests)
    log: object = field(default=None)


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
    return Job(scn, out, scn.output.progress if progress is None else bool(progress))


# ---------------------------------------------------------------------------------------------------- calibration
def calibrate(scn: Scenario, vehicle, out_dir: Path | None, progress: bool, say) -> object:
    """Each vehicle's own calibration (batched), cached as out_dir/calibration.yaml: reused when the
    cached file is for the same vehicle, variation seed, vehicle count and procedure."""
    from .calibration import Calibration, run_calibration
    from .missions import FAST_PROCEDURE

    proc = FAST_PROCEDURE
    n = scn.swarm.n_vehicles
    cache = out_dir / "calibration.yaml" if out_dir is not None else None
    if cache is not None and cache.exists():
        try:
            c = Calibration.load(cache)
            if (c.n == n and c.variation_seed == scn.variation_seed and c.vehicle == vehicle.name
                    and c.procedure.average_strokes == proc.average_strokes
                    and c.meta.get("scenario_vehicle_hash") == _vehicle_hash(vehicle)):
                say(f"calibration: reusing {cache}")
                return c
        except (OSError, ValueError, KeyError, TypeError):
            pass
    t0 = time.perf_counter()
    say(f"calibrating {n} vehicle(s) on the virtual load cell (each its own, batched) ...")
    c = run_calibration(vehicle, n_vehicles=n, variation_seed=scn.variation_seed, procedure=proc, progress=progress)
    c.meta = dict(c.meta or {}, scenario_vehicle_hash=_vehicle_hash(vehicle))
    say(f"calibration done in {time.perf_counter() - t0:.1f} s (V_trim {c.v_trim.mean():.3f} +- {c.v_trim.std():.3f} V)")
    return c


def _vehicle_hash(vehicle) -> str:
    import hashlib
    import json
    return hashlib.sha1(json.dumps(vehicle.p, sort_keys=True, default=str).encode()).hexdigest()[:16]


def _save_calibration(c, path: Path) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        c.save(tmp)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


# ---------------------------------------------------------------------------------------------------- stepping core
class PeriodStepper:
    """The per-control-period loop shared by `run` and the PettingZoo environment
    (`fwmav_swarm.envs.pollination_v0`): builds the scenario's swarm, task model, controller, sensors
    and wind, then advances one control period at a time.

        st = PeriodStepper(scn, vehicle, calib)
        m = st.measure()               # wind at every vehicle now, the latest Measurement (sensed state)
        vpp, vb = st.ctl.update(m)     # ... or any other drive (V_pp, V_b per wing, (N, 2) [V])
        res = st.advance(vpp, vb)      # one period for ALL vehicles; returns the task's StepResult

    `advance` runs the engine over the period's substeps in a few batched calls (one per stretch
    between motion-capture frames, every vehicle in each call), takes the mocap frames in between,
    and judges the period with the task model on the stroke-averaged velocity. `engine_s` sums the
    wall time spent inside `Swarm.step`."""

    def __init__(self, scn: Scenario, vehicle, calib, flowers=None, duration_s: float | None = None):
        from .control import Controller
        from .sensing import Sensors
        from .task import TaskModel, build_swarm, generate_flowers
        from .wind import WindField

        if calib.n != scn.swarm.n_vehicles:
            raise ValueError(f"calibration holds {calib.n} vehicles, the scenario has {scn.swarm.n_vehicles}")
        gains, mocap, imu = controller_config(scn)
        self.scn = scn
        self.calib = calib
        self.flowers = flowers if flowers is not None else generate_flowers(scn)
        self.swarm = swarm = build_swarm(scn, vehicle)
        self.n = swarm.n
        self.home = swarm.pos.copy()
        self.task = TaskModel.from_scenario(scn, self.flowers, vehicle)
        self.ctl = Controller(calib, gains, setpoint=self.home)
        self.sensors = Sensors(self.n, mocap, imu, seed=[int(scn.simulation.seed), 0x53454E53])  # "SENS"
        self.wind = WindField(scn.world.wind, seed=scn.simulation.seed,
                              duration_s=scn.simulation.duration_s if duration_s is None else duration_s,
                              field_size_m=scn.world.field_size_m)
        swarm.set_drive(vpp=0.0, vb=2.5, freq=calib.procedure.freq, current_loop=calib.procedure.current_loop)
        self.dt, self.substeps, self.control_dt = swarm.dt, scn.substeps, scn.control_dt
        self.frame_dt = 1.0 / mocap.rate
        self.next_frame = 0.0
        self.k_sub = 0          # substeps done
        self.k = 0              # control periods done
        self.engine_s = 0.0     # [s] wall time inside Swarm.step
        self.engine_calls = 0

    def prime(self) -> None:
        """Takes the mocap frame at t = 0 now (instead of at the start of the first `advance`), so that
        a reading right after set-up holds the electronics' values; `advance` then does not take it again."""
        if self.k_sub == 0 and self.next_frame == 0.0:
            self.sensors.sample(self.swarm)
            self.next_frame = self.frame_dt

    @property
    def t(self) -> float:
        """Simulated time [s] at the start of the next period."""
        return self.k_sub * self.dt

    def measure(self):
        """Sets the wind at every vehicle for the coming period and returns the latest measurement."""
        t = self.t
        self.swarm.set_wind(self.wind.at(self.swarm.pos, t))
        return self.sensors.read(t)

    def advance(self, vpp, vb, rec=None):
        """Drives every vehicle with (V_pp, V_b) for one control period in ONE engine call
        (Swarm.step_sampled); returns the task's StepResult. The motion-capture frames that fall inside
        the period, and the wing samples of `rec` (an optional recording.Recorder, at its
        `next_wing_s` times, for slowed playback), are taken from the call's snapshots at the substeps
        where splitting the call would have taken them."""
        swarm, dt = self.swarm, self.dt
        swarm.set_drive(vpp=vpp, vb=vb)
        swarm.reset_accumulators()
        p_start = swarm.pos.copy()
        k0, end = self.k_sub, self.k_sub + self.substeps
        # mocap frames: at the first substep boundary at or after each frame time
        if k0 * dt >= self.next_frame - 1e-12:          # due now: the state before the call
            self.sensors.sample(swarm)
            self.next_frame += self.frame_dt
        frames = []
        while True:
            kf = max(k0 + 1, int(np.ceil(self.next_frame / dt - 1e-9)))
            if kf >= end:                                # due at the period's end: taken at the next start
                break
            frames.append(kf)
            self.next_frame += self.frame_dt
        wings = []
        if rec is not None and rec.next_wing_s < np.inf:
            tw = rec.next_wing_s
            while True:
                kw = max(k0 + 1, int(np.ceil(tw / dt - 1e-9)))
                if kw > end:
                    break
                wings.append(kw)
                tw = rec.next_wing_time(kw * dt)
        at = sorted(set(frames) | set(wings))
        te = time.perf_counter()
        snaps = swarm.step_sampled(self.substeps, [k - k0 for k in at])
        self.engine_s += time.perf_counter() - te
        self.engine_calls += 1
        row = {k: j for j, k in enumerate(at)}
        for kf in frames:
            self.sensors.sample_snapshot(snaps, row[kf])
        for kw in wings:
            j = row[kw]
            rec.sample_wing_angles(kw * dt, snaps.theta[j], snaps.phi[j])
        k_sub = end
        self.k_sub = k_sub
        self.k += 1
        # the task judges the stroke-averaged velocity (displacement over the wing beat): the body's
        # periodic wing-beat velocity (0.1-0.3 m/s, docs/control.md) is not movement over the flower
        v_mean = (swarm.pos - p_start) / self.control_dt
        return self.task.step(swarm.pos, v_mean, swarm.T_case, swarm.events, self.control_dt, swarm.means()["p_elec"])


# ---------------------------------------------------------------------------------------------------- the run
def run(job: Job, view=None) -> dict:
    """Runs the job and writes its outputs; returns the summary (also in out_dir/summary.json).
    view: optional live view (fwmav_swarm.viz.LiveView or anything with update(t, swarm, task)),
    updated after every control period."""
    from .allocator import AllocatorParams, BaselineAllocator
    from .control import Controller
    from .recording import (Recorder, format_summary, load_recording, make_summary, plot_temperatures,
                            plot_trajectories, write_summary)
    from .task import generate_flowers

    scn = job.scenario
    say = job.log or (lambda msg: print(msg, file=sys.stderr, flush=True))
    t_wall0 = time.perf_counter()
    vehicle = scn.load_vehicle()
    flowers = generate_flowers(scn)
    out = job.out_dir
    calib = job.calibration
    if calib is None:
        calib = calibrate(scn, vehicle, out, job.progress, say)
    st = PeriodStepper(scn, vehicle, calib, flowers)
    swarm, task, ctl = st.swarm, st.task, st.ctl
    n = st.n
    alloc = BaselineAllocator(ctl, task, st.home, AllocatorParams.from_scenario(scn, flowers))
    cdt = st.control_dt
    n_ctrl = scn.n_control_steps
    out.mkdir(parents=True, exist_ok=True)
    if job.calibration is None:
        _save_calibration(calib, out / "calibration.yaml")
    rec_path = out / "recording.h5"
    rec = Recorder(rec_path, scn, flowers, n_vehicles=n) if scn.output.record else None
    bar = None
    if job.progress:
        from tqdm import tqdm
        bar = tqdm(total=round(n_ctrl * cdt, 3), unit="sim s", desc=scn.name, leave=True, file=sys.stderr,
                   bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}{postfix}]")
    t_loop0 = time.perf_counter()
    try:
        if rec is not None:
            rec.record(0.0, swarm, task)
            rec.sample_wings(0.0, swarm)
        for k in range(n_ctrl):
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
            if bar is not None and ((k + 1) % 23 == 0 or k + 1 == n_ctrl):
                wall = time.perf_counter() - t_loop0
                bar.n = round((k + 1) * cdt, 3)
                bar.set_postfix_str(f"RTF {(k + 1) * cdt / max(wall, 1e-9):.2f}x, pollinated "
                                    f"{task.n_pollinated}/{flowers.n}, visits {int(task.visits.sum())}, "
                                    f"max case {swarm.T_case.max():.0f} °C", refresh=False)
                bar.refresh()
        if rec is not None:
            rec.close()
    except BaseException:
        if rec is not None:
            rec.abort()
        raise
    finally:
        if bar is not None:
            bar.close()
    engine_s, k_sub, dt = st.engine_s, st.k_sub, st.dt
    sim_s = n_ctrl * cdt
    loop_wall = time.perf_counter() - t_loop0
    wall = time.perf_counter() - t_wall0
    extra = {
        "policy": scn.control.policy,
        "loop_wall_seconds": loop_wall,
        "loop_realtime_factor": sim_s / loop_wall if loop_wall > 0 else None,
        "engine_seconds": engine_s,
        "vehicle_substeps_per_s": n * k_sub / loop_wall if loop_wall > 0 else None,
        "dt_s": dt,
        "control_dt_s": cdt,
        "allocator": alloc.counts(),
        "time_on_hive_s": float(task.time_on_hive_s.sum()),
        "out_dir": str(out),
    }
    summary = make_summary(scn, task, sim_s, wall, extra)
    if scn.output.plots and rec is not None:
        r = load_recording(rec_path)
        plot_trajectories(r, out / "trajectories.png")
        plot_temperatures(r, out / "temperatures.png", limit_c=task.burnout_case_c)
    if scn.output.summary:
        summary["wall_seconds"] = time.perf_counter() - t_wall0
        summary["realtime_factor"] = sim_s / summary["wall_seconds"]
        write_summary(out / "summary.json", summary)
    print(format_summary(summary))
    print(f"loop real-time factor  {extra['loop_realtime_factor']:.3g} (engine {engine_s:.1f} s of "
          f"{loop_wall:.1f} s), sorties {extra['allocator']['sorties']}, hot returns "
          f"{extra['allocator']['hot_returns']}, landings {extra['allocator']['landings']}")
    print(f"output: {out}")
    return summary
