"""Action modes of the pollination environment: normalised actions in [-1, 1] -> drive commands, for
all agents at once (docs/env.md, "Actions").

    waypoint  (3,)  target position: x, y onto the field [0, X] x [0, Y], z onto env.waypoint_z_m;
                    the PID set point moves towards it at env.waypoint_speed_mps (control.Controller
                    and the vehicle's inverse calibration turn it into V_pp, V_b). A target below the
                    touchdown height (resting CoM height + TOUCHDOWN_MARGIN_M) lands the vehicle: the
                    motors stop once its sensed height is below that height; a higher target takes it
                    off again.
    velocity  (3,)  set-point velocity (a_x, a_y, a_z) x env.velocity_max_mps for the same PID stack: zero
                    actions hold the vehicle where it is; the set point stays inside the field and
                    env.waypoint_z_m. A landed vehicle takes off for a_z > TAKEOFF_ACTION (0); a vehicle whose
                    set point sinks below the touchdown height while it descends (a_z < 0) lands there.
    wrench    (3,)  F_z = weight (1 + a0 env.wrench_fz_fraction), tau_x, tau_y = a1, a2 env.wrench_torque_nm,
                    through the inverse calibration (calibration.Calibration.invert).
    drive     (4,)  V_pp left, right = the vehicle's trim + a0, a1 env.drive_vpp_span_v (clipped to [0, 10] V);
                    V_b left, right = 2.5 V + a2, a3 env.drive_vb_span_v (clipped to [0, 5] V).

In waypoint and velocity modes env.thermal_guard_c (off by default) puts a scripted thermal cut-out
under the policy: hot airborne vehicles are landed where they are and stay down until cooled.
"""
from __future__ import annotations

import numpy as np

from ..control.pid import Controller
from ..motor_driver import DRIVER_NEUTRAL_V

ACTION_DIMS = {"waypoint": 3, "velocity": 3, "wrench": 3, "drive": 4}
ACTION_NAMES = {"waypoint": ("x", "y", "z"), "velocity": ("v_x", "v_y", "v_z"), "wrench": ("F_z", "tau_x", "tau_y"),
                "drive": ("vpp_left", "vpp_right", "vb_left", "vb_right")}
TOUCHDOWN_MARGIN_M = 0.02    # [m] above the resting CoM height: a landing vehicle's motors stop below this
TAKEOFF_MARGIN_M = 0.05      # [m] a landed vehicle takes off again for targets this far above touchdown
TAKEOFF_ACTION = 0.0         # velocity mode: a landed vehicle takes off for a_z above this (any climb command)


class ActionMapper:
    """Turns the (N, d) normalised actions of all agents into (V_pp, V_b) (N, 2) each."""

    def __init__(self, mode: str, scn, calib, rest_height_m: float):
        if mode not in ACTION_DIMS:
            raise ValueError(f"control.action_mode: {mode!r}; allowed: {', '.join(ACTION_DIMS)}")
        self.mode = mode
        self.cfg = scn.env
        self.calib = calib
        X, Y = scn.world.field_size_m
        zlo, zhi = scn.env.waypoint_z_m
        self.lo = np.array([0.0, 0.0, zlo])
        self.hi = np.array([X, Y, zhi])
        self.touchdown_z = rest_height_m + TOUCHDOWN_MARGIN_M
        self.target = None

    @property
    def dim(self) -> int:
        return ACTION_DIMS[self.mode]

    def waypoint_target(self, a: np.ndarray) -> np.ndarray:
        """(N, 3) target positions [m] of normalised waypoint actions."""
        return self.lo + (np.clip(a, -1.0, 1.0) + 1.0) * 0.5 * (self.hi - self.lo)

    def commands(self, a: np.ndarray, m, ctl: Controller, alive: np.ndarray, dt: float):
        """(V_pp, V_b) for one control period from actions a (N, d) (rows of dead agents are ignored)
        and the latest measurement m."""
        a = np.clip(a, -1.0, 1.0)
        n = len(a)
        if self.mode in ("waypoint", "velocity"):
            if self.cfg.thermal_guard_c is not None:
                a = self._thermal_guard(a, m, ctl)
            self.target = self.waypoint_target(a) if self.mode == "waypoint" else None
            # m.valid may be per agent (a vectorised env's copies): agents without a measurement yet
            # keep their controller state, motors off
            invalid = ~np.broadcast_to(np.asarray(m.valid, bool), (n,))
            if invalid.all():
                ctl.phase[:] = Controller.OFF
                return np.zeros((n, 2)), np.full((n, 2), DRIVER_NEUTRAL_V)
            saved = {k: getattr(ctl, k)[invalid].copy() for k in ctl.STATE} if invalid.any() else None
            vpp, vb = (self._waypoint if self.mode == "waypoint" else self._velocity)(a, m, ctl, alive, dt)
            if saved is not None:
                for k, v in saved.items():
                    getattr(ctl, k)[invalid] = v
                ctl.phase[invalid] = Controller.OFF
                vpp[invalid], vb[invalid] = 0.0, DRIVER_NEUTRAL_V
            return vpp, vb
        if self.mode == "wrench":
            c = self.cfg
            inv = self.calib.invert(self.calib.weight * (1.0 + a[:, 0] * c.wrench_fz_fraction),
                                    a[:, 1] * c.wrench_torque_nm, a[:, 2] * c.wrench_torque_nm,
                                    group_size=ctl.group_size)
            vpp, vb = inv.vpp, inv.vb
        else:
            c = self.cfg
            vpp = np.clip(self.calib.v_trim + a[:, :2] * c.drive_vpp_span_v, 0.0, 10.0)
            vb = np.clip(DRIVER_NEUTRAL_V + a[:, 2:4] * c.drive_vb_span_v, 0.0, 5.0)
        off = ~alive
        return np.where(off[:, None], 0.0, vpp), np.where(off[:, None], DRIVER_NEUTRAL_V, np.broadcast_to(vb, (n, 2)))

    def _thermal_guard(self, a: np.ndarray, m, ctl: Controller) -> np.ndarray:
        """env.thermal_guard_c: actions of hot vehicles replaced (no state beyond the controller's
        phase). Airborne with the sensed hotter case >= thermal_guard_c: straight down where it is
        (velocity (0, 0, -1); waypoint: its sensed x, y at the bottom of the height range), so it
        lands; landed (motors off) with a case >= thermal_resume_c: no climb (a_z <= 0; waypoint:
        target height 0), so it stays down until it has cooled."""
        c = self.cfg
        T = np.max(m.T_case, axis=1)
        off = ctl.phase == Controller.OFF
        hot_air = ~off & (T >= c.thermal_guard_c)
        held = off & (T >= c.thermal_resume_c)
        if not (hot_air.any() or held.any()):
            return a
        a = a.copy()
        if self.mode == "velocity":
            a[hot_air] = [0.0, 0.0, -1.0]
            a[held, 2] = np.minimum(a[held, 2], 0.0)
        else:
            xy = 2.0 * (m.pos[:, :2] - self.lo[:2]) / (self.hi[:2] - self.lo[:2]) - 1.0
            a[hot_air, :2] = xy[hot_air]
            a[hot_air | held, 2] = -1.0
        return a

    def _waypoint(self, a, m, ctl: Controller, alive, dt):
        tgt = self.target
        td = self.touchdown_z
        pos = m.pos
        off = ctl.phase == Controller.OFF
        # take off (or restart after the first measurement): hold the sensed position, integrators reset
        start = off & alive & (tgt[:, 2] >= td + TAKEOFF_MARGIN_M)
        ctl.phase[start] = Controller.HOVER
        ctl.setpoint[start] = pos[start]
        # the set point moves towards the target (no lower than just below touchdown)
        goal = tgt.copy()
        goal[:, 2] = np.maximum(goal[:, 2], td - 0.05)
        d = goal - ctl.setpoint
        dist = np.linalg.norm(d, axis=1)
        v = self.cfg.waypoint_speed_mps
        u = d / np.maximum(dist, 1e-12)[:, None]
        ctl.setpoint += u * np.minimum(dist, v * dt)[:, None]
        ctl.sp_vel[:] = np.where((dist > v * dt)[:, None], u * v, 0.0)
        # landing: motors off once below touchdown with a target below it
        down = (ctl.phase != Controller.OFF) & (tgt[:, 2] < td) & (pos[:, 2] <= td)
        return self._land_and_update(down, m, ctl, alive)

    def _velocity(self, a, m, ctl: Controller, alive, dt):
        td = self.touchdown_z
        v = a * self.cfg.velocity_max_mps
        pos = m.pos
        off = ctl.phase == Controller.OFF
        start = off & alive & (a[:, 2] > TAKEOFF_ACTION)
        ctl.phase[start] = Controller.HOVER
        ctl.setpoint[start] = pos[start]
        lo = np.array([self.lo[0], self.lo[1], max(self.lo[2], td - 0.05)])
        sp = np.clip(ctl.setpoint + v * dt, lo, self.hi)
        ctl.sp_vel[:] = (sp - ctl.setpoint) / dt
        ctl.setpoint[:] = sp
        down = (ctl.phase != Controller.OFF) & (a[:, 2] < 0.0) & (sp[:, 2] < td) & (pos[:, 2] <= td)
        return self._land_and_update(down, m, ctl, alive)

    def _land_and_update(self, down, m, ctl: Controller, alive):
        """Motors off for the landing (down) and the ended vehicles, set points and integrators of
        every vehicle that is off reset to where it is; then the PID stack's commands."""
        pos = m.pos
        ctl.phase[down | ~alive] = Controller.OFF
        off = ctl.phase == Controller.OFF
        ctl.setpoint[off] = pos[off]
        ctl.sp_vel[off] = 0.0
        ctl.int_att[off] = 0.0
        ctl.int_z[off] = 0.0
        ctl.int_xy[off] = 0.0
        return ctl.update(m)
