"""`SwarmSlice`: vehicles [start, start + n) of a larger Swarm (or averaged.AveragedSwarm) with the
Swarm interface the PeriodStepper, sensors, task model and observations use, so that several
scenario copies share one engine and one engine call (fwmav_swarm.envs.vector)."""
from __future__ import annotations

import numpy as np

from .swarm import DriveMode, Snapshots, _array, rotation_matrices


class SwarmSlice:
    """Vehicles [start, start + n) of a larger Swarm, with the Swarm interface the PeriodStepper,
    Sensors, task model and observations use: state views (no copies), drive and wind written into
    the parent's command buffers (pushed to the engine by the owner before its step), snapshots
    sliced. Stepping is the owner's (one call for all slices)."""

    def __init__(self, parent, start: int, n: int):
        self.parent = parent
        self.sl = slice(int(start), int(start) + int(n))
        self.n = int(n)
        self.mode = parent.mode
        self.vehicles = parent.vehicles[self.sl]

    dt = property(lambda s: s.parent.dt)

    def __getattr__(self, name):
        # per-vehicle state arrays of the parent (pos, quat, vel, omega, T_case, current, events, ...), sliced
        if name in _STATE:
            return getattr(self.parent, name)[self.sl]
        raise AttributeError(name)

    @property
    def vel_world(self) -> np.ndarray:
        return np.einsum("nij,nj->ni", rotation_matrices(self.quat), self.vel)

    @property
    def diverged(self) -> np.ndarray:
        return self.parent.diverged[self.sl]

    def set_drive(self, vpp=None, vb=None, freq=None, phase=None, current_loop=None) -> None:
        p, sl, n2 = self.parent, self.sl, (self.n, 2)
        if current_loop is not None:
            p._current_loop[sl] = _array("current_loop", current_loop, (self.n,), dtype=bool)
        if vpp is not None:
            p._vpp[sl] = _array("vpp [V]", vpp, n2, 0.0, 10.0)
        if vb is not None:
            p._vb[sl] = _array("vb [V]", vb, n2, 0.0, 5.0)
        if freq is not None:
            p._freq[sl] = _array("freq [Hz]", freq, n2, 0.0, 200.0)
        if phase is not None:
            p._phase[sl] = _array("phase [rad]", phase, n2, -100.0, 100.0)
        p._raw[sl] = np.where(p._current_loop[sl], int(DriveMode.current_loop), int(DriveMode.sine))

    def set_wind(self, wind) -> None:
        self.parent._wind[self.sl] = _array("wind [m/s]", wind, (self.n, 3), -50.0, 50.0)

    def reset(self, positions=None, indices=None) -> None:
        """Puts this slice's vehicles back at rest at `positions` (n, 3) [m] with the command buffers of
        a new Swarm (so that the copy restarts exactly as a freshly built swarm would)."""
        if indices is not None:
            raise ValueError("SwarmSlice.reset: indices are not supported (the whole slice is reset)")
        p, sl = self.parent, self.sl
        p.reset(positions=positions, indices=np.arange(sl.start, sl.stop))
        p._current_loop[sl] = False
        p._raw[sl] = int(DriveMode.sine)
        p._vpp[sl] = 0.0
        p._vb[sl] = 2.5
        p._freq[sl] = 23.0
        p._phase[sl] = 0.0
        p._vraw[sl] = 0.0
        p._wind[sl] = 0.0

    def reset_accumulators(self) -> None:
        """Nothing here: the owner resets every vehicle's accumulators before its engine call."""

    def means(self) -> dict[str, np.ndarray]:
        e, sl = self.parent._e, self.sl
        T = np.maximum(e.acc_time[sl], 1e-300)
        return {"time": e.acc_time[sl].copy(), "p_elec": e.acc_p_elec[sl] / T[:, None],
                "current_rms": np.sqrt(e.acc_current_sq[sl] / T[:, None])}

    def events_of(self, i: int) -> list[str]:
        return self.parent.events_of(self.sl.start + int(i))

    def params(self, i: int):
        return self.parent.params(self.sl.start + int(i))

    def snapshots(self, snaps: Snapshots) -> Snapshots:
        """This slice's rows of the parent's snapshots."""
        return Snapshots(snaps.raw[:, self.sl, :])

    def step_sampled(self, k, at):
        raise RuntimeError("a SwarmSlice is stepped by its owner (VecPollinationEnv.step), not on its own")

    step = step_sampled


_STATE = {"time", "pos", "quat", "vel", "omega", "theta", "phi", "theta_dot", "phi_dot", "T_winding", "T_case",
          "omega_eff", "current", "voltage", "p_elec", "motor_torque", "p_aero", "wing_force", "events", "active",
          "heave", "cl_integral", "cl_voltage", "cl_i_ref", "cl_i_meas"}


