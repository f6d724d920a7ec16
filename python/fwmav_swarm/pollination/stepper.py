"""The per-control-period core shared by `fwmav-swarm run` (pollination.run) and the PettingZoo
environment (fwmav_swarm.envs): each vehicle's calibration (cached in the output directory) and the
`PeriodStepper`, which builds the scenario's swarm, task model, controller, sensors and wind and
advances them one control period at a time."""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from .scenario import Scenario, controller_config
from ..files import atomic_path
from ..motor_driver import DRIVER_NEUTRAL_V
from ..vehicle import vehicle_hash  # noqa: F401  (re-exported: the envs' calibration cache key)


# ---------------------------------------------------------------------------------------------------- calibration
def calibrate(scn: Scenario, vehicle, out_dir: Path | None, progress: bool, say) -> object:
    """Each vehicle's own calibration (batched), cached as out_dir/calibration.yaml: reused when the
    cached file is for the same vehicle, variation seed, vehicle count and procedure."""
    from ..control.calibration import FAST_PROCEDURE, Calibration, run_calibration

    proc = FAST_PROCEDURE
    n = scn.swarm.n_vehicles
    cache = out_dir / "calibration.yaml" if out_dir is not None else None
    if cache is not None and cache.exists():
        try:
            c = Calibration.load(cache)
            if (c.n == n and c.variation_seed == scn.variation_seed and c.vehicle == vehicle.name
                    and c.procedure.average_strokes == proc.average_strokes
                    and c.meta.get("scenariovehicle_hash") == vehicle_hash(vehicle)):
                say(f"calibration: reusing {cache}")
                return c
        except (OSError, ValueError, KeyError, TypeError):
            pass
    t0 = time.perf_counter()
    say(f"calibrating {n} vehicle(s) on the virtual load cell (each its own, batched) ...")
    c = run_calibration(vehicle, n_vehicles=n, variation_seed=scn.variation_seed, procedure=proc, progress=progress)
    c.meta = dict(c.meta or {}, scenariovehicle_hash=vehicle_hash(vehicle))
    say(f"calibration done in {time.perf_counter() - t0:.1f} s (V_trim {c.v_trim.mean():.3f} +- {c.v_trim.std():.3f} V)")
    return c




def save_calibration(c, path: Path) -> None:
    with atomic_path(path) as tmp:
        c.save(tmp)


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

    def __init__(self, scn: Scenario, vehicle, calib, flowers=None, duration_s: float | None = None, swarm=None):
        from ..control.pid import Controller
        from ..control.sensing import Sensors
        from .task import TaskModel, build_swarm, generate_flowers, initial_positions, resting_height
        from .wind import WindField

        if calib.n != scn.swarm.n_vehicles:
            raise ValueError(f"calibration holds {calib.n} vehicles, the scenario has {scn.swarm.n_vehicles}")
        gains, mocap, imu = controller_config(scn)
        self.scn = scn
        self.calib = calib
        self.flowers = flowers if flowers is not None else generate_flowers(scn)
        if swarm is None and scn.simulation.fidelity == "averaged":
            from ..averaged import averaged_swarm
            swarm = averaged_swarm(scn, vehicle, calib)
            swarm.reset(positions=initial_positions(scn, resting_height(vehicle)))
        elif swarm is None:
            swarm = build_swarm(scn, vehicle)
        else:   # vehicles of a larger engine (SwarmSlice, the vectorised env): put back at the start spots
            swarm.reset(positions=initial_positions(scn, resting_height(vehicle)))
        self.swarm = swarm
        self.n = swarm.n
        self.home = swarm.pos.copy()
        self.task = TaskModel.from_scenario(scn, self.flowers, vehicle)
        self.ctl = Controller(calib, gains, setpoint=self.home)
        self.sensors = Sensors(self.n, mocap, imu, seed=[int(scn.simulation.seed), 0x53454E53])  # "SENS"
        self.wind = WindField(scn.world.wind, seed=scn.simulation.seed,
                              duration_s=scn.simulation.duration_s if duration_s is None else duration_s,
                              field_size_m=scn.world.field_size_m)
        swarm.set_drive(vpp=0.0, vb=DRIVER_NEUTRAL_V, freq=calib.procedure.freq, current_loop=calib.procedure.current_loop)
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
        at = self.begin(vpp, vb, rec)
        te = time.perf_counter()
        snaps = self.swarm.step_sampled(self.substeps, at)
        self.engine_s += time.perf_counter() - te
        self.engine_calls += 1
        return self.finish(snaps, {k: j for j, k in enumerate(at)})

    def begin(self, vpp, vb, rec=None) -> list[int]:
        """First half of `advance`: sets the drive (vpp, vb None: set already), takes a mocap frame
        due now, and returns the substep offsets (1..substeps, ascending) at which the engine call
        must take snapshots."""
        swarm, dt = self.swarm, self.dt
        if vpp is not None or vb is not None:
            swarm.set_drive(vpp=vpp, vb=vb)
        swarm.reset_accumulators()
        self._p_start = swarm.pos.copy()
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
        self._frames, self._wings, self._rec = frames, wings, rec
        return sorted(k - k0 for k in set(frames) | set(wings))

    def frame_rows(self, row: dict) -> list[int]:
        """The snapshot indices (`row` as in `finish`) of this period's mocap frames, in time order."""
        return [row[kf - self.k_sub] for kf in self._frames]

    def finish(self, snaps, row: dict, frames_taken: bool = False, judge: bool = True):
        """Second half of `advance`, after the engine call: the mocap frames and wing samples from the
        call's snapshots (`row` maps a substep offset to its snapshot index) and the task's judgement
        of the period; returns the task's StepResult. frames_taken: the caller has already fed the
        frames of `frame_rows` to the sensors; judge False: the caller runs the task model (and None
        is returned): the vectorised env, for all its copies at once."""
        swarm, dt = self.swarm, self.dt
        k0 = self.k_sub
        for j in ([] if frames_taken else self.frame_rows(row)):
            self.sensors.sample_snapshot(snaps, j)
        for kw in self._wings:
            j = row[kw - k0]
            self._rec.sample_wing_angles(kw * dt, snaps.theta[j], snaps.phi[j])
        self.k_sub = k0 + self.substeps
        self.k += 1
        # the task judges the stroke-averaged velocity (displacement over the wing beat): the body's
        # periodic wing-beat velocity (0.1-0.3 m/s, docs/control.md) is not movement over the flower
        if not judge:
            return None
        v_mean = (swarm.pos - self._p_start) / self.control_dt
        return self.task.step(swarm.pos, v_mean, swarm.T_case, swarm.events, self.control_dt, swarm.means()["p_elec"])
