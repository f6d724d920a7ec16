"""Load-cell calibration of the wing drive (thesis sec. 6.2) and its inversion, for many vehicles at once.

The procedure, run on the virtual six-axis load cell (`mode="bench"`) of the batched engine, with the
motors on the closed current loop as in the thesis:

1. **Trim.** Per wing, drive that wing alone and find `V_trim`, the `V_pp` (at `V_b = 2.5`) whose mean
   lift is half the vehicle's weight (a coarse pass of trial amplitudes, a quadratic through them,
   then a fine pass bracketing the estimate and linear interpolation).
2. **Reference.** Run the *other* wing alone at its trim (`V_b = 2.5`) and record its mean wrench.
3. **Sweep.** With the other wing still at trim, step the swept wing through the grid
   `V_pp ∈ V_trim + {0, 0.15, 0.30, 0.45}` × `V_b ∈ {2.4, 2.5, 2.6}` (the thesis's sparse 12-point
   grid; any other grid in the dense mode), four amplitudes per offset as in Fig. 6.5. The first
   `startup_strokes` (13) after the wing starts and `transient_strokes` (8) after every change are
   discarded; the wrench is averaged over `average_strokes` (38) whole strokes; the reference of
   step 2 is subtracted.
4. **Fit.** `F_z`, `tau_x`, `tau_y` of each wing are fitted to quadratic surfaces in
   `(V_pp, V_b)` by SVD least squares (`numpy.linalg.lstsq`).

Every vehicle of the swarm is calibrated separately (vehicle-to-vehicle variation with
`variation_seed`, drawn exactly as `Swarm(vehicle, n, variation_seed=seed)` draws it, so the same seed
gives the same vehicles in flight). All vehicles and both wings run in one `Swarm`.

`Calibration.invert()` maps a desired `(F_z, tau_x, tau_y)` per agent to `(V_pp_L, V_pp_R, V_b)` (one
bias for both wings: a differential bias would only make yaw torque), vectorised over agents, with
saturation and a report of requests outside the calibrated range. The file format is documented
in docs/control.md.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable

import numpy as np
import yaml

from ..engine_params import to_engine_params
from ..files import read_yaml
from ..swarm import DEFAULT_DT, Swarm
from ..vehicle import DEFAULT_VEHICLE, Vehicle
from ..motor_driver import DRIVER_NEUTRAL_V

FORMAT = "fwmav-swarm calibration 1"
QUANTITIES = ("F_z", "tau_x", "tau_y")
BASIS = ["1", "vpp", "vb - 2.5", "vpp^2", "vpp*(vb - 2.5)", "(vb - 2.5)^2"]
THESIS_VPP_OFFSETS = (0.0, 0.15, 0.30, 0.45)  # sec. 6.2
THESIS_VB = (2.4, 2.5, 2.6)                    # sec. 6.2
WINGS = ("left", "right")


def basis(vpp, vb) -> np.ndarray:
    """Quadratic basis [1, a, b, a^2, a b, b^2] with a = V_pp, b = V_b - 2.5; shape (..., 6)."""
    a = np.asarray(vpp, dtype=float)
    b = np.asarray(vb, dtype=float) - DRIVER_NEUTRAL_V
    a, b = np.broadcast_arrays(a, b)
    out = np.empty(a.shape + (6,))      # filled column by column (np.stack of six arrays is slower)
    out[..., 0] = 1.0
    out[..., 1] = a
    out[..., 2] = b
    np.multiply(a, a, out=out[..., 3])
    np.multiply(a, b, out=out[..., 4])
    np.multiply(b, b, out=out[..., 5])
    return out


def basis_grad(vpp, vb) -> tuple[np.ndarray, np.ndarray]:
    """d basis / d V_pp and d basis / d V_b, each (..., 6)."""
    a = np.asarray(vpp, dtype=float)
    b = np.asarray(vb, dtype=float) - DRIVER_NEUTRAL_V
    a, b = np.broadcast_arrays(a, b)
    ga = np.zeros(a.shape + (6,))
    gb = np.zeros(a.shape + (6,))
    ga[..., 1] = 1.0
    np.multiply(a, 2.0, out=ga[..., 3])
    ga[..., 4] = b
    gb[..., 2] = 1.0
    gb[..., 4] = a
    np.multiply(b, 2.0, out=gb[..., 5])
    return ga, gb


def _solve3(j0: np.ndarray, j1: np.ndarray, j2: np.ndarray, r: np.ndarray) -> np.ndarray:
    """Solves J dx = r per row for the 3 x 3 matrices J with columns j0, j1, j2 (each (N, 3)), by
    Cramer's rule written out per component (a few dozen array operations in all: for the handful of
    agents of one swarm, numpy's per-call overhead is the cost); rows whose J is (near) singular get
    the pseudo-inverse solution."""
    a0, a1, a2 = j0.T
    b0, b1, b2 = j1.T
    c0, c1, c2 = j2.T
    r0, r1, r2 = r.T
    m0 = b1 * c2 - b2 * c1          # (j1 x j2)
    m1 = b2 * c0 - b0 * c2
    m2 = b0 * c1 - b1 * c0
    det = a0 * m0 + a1 * m1 + a2 * m2
    scale = np.sqrt((a0 * a0 + a1 * a1 + a2 * a2) * (b0 * b0 + b1 * b1 + b2 * b2) * (c0 * c0 + c1 * c1 + c2 * c2))
    ok = np.abs(det) > 1e-12 * np.maximum(scale, 1e-300)
    inv = 1.0 / np.where(ok, det, 1.0)
    dx = np.empty_like(r)
    dx[:, 0] = (r0 * m0 + r1 * m1 + r2 * m2) * inv
    dx[:, 1] = (a0 * (r1 * c2 - r2 * c1) + a1 * (r2 * c0 - r0 * c2) + a2 * (r0 * c1 - r1 * c0)) * inv
    dx[:, 2] = (a0 * (b1 * r2 - b2 * r1) + a1 * (b2 * r0 - b0 * r2) + a2 * (b0 * r1 - b1 * r0)) * inv
    if not ok.all():
        bad = ~ok
        J = np.stack([j0[bad], j1[bad], j2[bad]], 2)
        dx[bad] = np.einsum("nij,nj->ni", np.linalg.pinv(J), r[bad])
    return dx


def fit_surface(vpp: np.ndarray, vb: np.ndarray, y: np.ndarray) -> tuple[np.ndarray, float]:
    """SVD least-squares fit of y (P,) to the quadratic basis; returns (coef (6,), rms residual)."""
    A = basis(vpp, vb)
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)  # LAPACK gelsd: SVD-based
    res = y - A @ coef
    return coef, float(np.sqrt(np.mean(res ** 2)))


@dataclass
class Procedure:
    """Timing and grid of the calibration (thesis values by default, sec. 6.2)."""
    freq: float = 23.0                   # [Hz] flapping frequency (Table 6.1)
    vpp_offsets: tuple = THESIS_VPP_OFFSETS  # [V] added to V_trim
    vb_values: tuple = THESIS_VB         # [V]
    startup_strokes: int = 13            # discarded after a wing starts from rest
    transient_strokes: int = 8           # discarded after each change of command
    average_strokes: int = 38            # averaged (whole strokes)
    trim_trials: tuple = (0.6, 0.9, 1.2, 1.5)  # [V] coarse pass of the trim search
    trim_fine: float = 0.03              # [V] half-width of the fine trim pass
    current_loop: bool = True            # motors on the current loop (sec. 6.2)
    dt: float = DEFAULT_DT

    def strokes_to_steps(self, strokes: int) -> int:
        return int(round(strokes / self.freq / self.dt))


# a faster calibration for the scenarios and flight checks (fewer averaged strokes; same grid and discards)
FAST_PROCEDURE = Procedure(average_strokes=19)


@dataclass
class InversionResult:
    vpp: np.ndarray          # (N, 2) [V]
    vb: np.ndarray           # (N, 2) [V] (equal on both wings)
    achieved: np.ndarray     # (N, 3) wrench the fit predicts for the commands
    outside: np.ndarray      # (N,) bool: the command lies outside the calibrated box (extrapolated or clipped)
    saturated: np.ndarray    # (N,) bool: clipped at the command limits; the request is not met
    residual: np.ndarray     # (N, 3) requested - achieved

    def report(self, agents=None) -> str:
        idx = np.flatnonzero(self.outside | self.saturated) if agents is None else np.asarray(agents)
        lines = []
        for i in idx:
            what = "saturated" if self.saturated[i] else "outside the calibrated range (extrapolated)"
            lines.append(f"agent {i}: {what}: vpp = {self.vpp[i, 0]:.3f}/{self.vpp[i, 1]:.3f} V, vb = {self.vb[i, 0]:.3f} V, "
                         f"residual F_z {self.residual[i, 0] * 1e3:+.2f} mN, tau_x {self.residual[i, 1] * 1e6:+.1f} uN m, "
                         f"tau_y {self.residual[i, 2] * 1e6:+.1f} uN m")
        return "\n".join(lines)


@dataclass
class Calibration:
    """Fitted surfaces of N vehicles. coef[i, w, q] are the 6 basis coefficients of quantity q
    (F_z [N], tau_x [N m], tau_y [N m]) of wing w (0 left, 1 right) of vehicle i."""
    vehicle: str
    vehicle_path: str
    variation_seed: int | None
    weight: float                 # [N]
    procedure: Procedure
    v_trim: np.ndarray            # (N, 2) [V]
    coef: np.ndarray              # (N, 2, 3, 6)
    rms: np.ndarray               # (N, 2, 3) rms fit residual
    points_vpp: np.ndarray        # (N, 2, P) [V]
    points_vb: np.ndarray         # (N, 2, P) [V]
    points: np.ndarray            # (N, 2, P, 3) measured wrench of the swept wing, reference subtracted
    reference: np.ndarray         # (N, 2, 3) wrench of the other wing alone at trim (subtracted from wing w's points)
    extrapolate_vpp: float = 0.35  # [V] commands may extrapolate this far beyond the calibrated V_pp range
    extrapolate_vb: float = 0.3    # [V] ... and V_b range (tau_y is about linear in V_b, sec. 6.2)
    meta: dict = field(default_factory=dict)

    @property
    def n(self) -> int:
        return self.coef.shape[0]

    @property
    def vpp_range(self) -> np.ndarray:
        """(N, 2, 2) calibrated [min, max] V_pp per vehicle and wing."""
        return np.stack([self.points_vpp.min(-1), self.points_vpp.max(-1)], -1)

    @property
    def vb_range(self) -> np.ndarray:
        return np.stack([self.points_vb.min(-1), self.points_vb.max(-1)], -1)

    def subset(self, idx) -> "Calibration":
        idx = np.asarray(idx, dtype=int)
        c = Calibration(**{**self.__dict__})
        for k in ("v_trim", "coef", "rms", "points_vpp", "points_vb", "points", "reference"):
            setattr(c, k, getattr(self, k)[idx])
        return c

    # ------------------------------------------------------------------ model
    def wing_wrench(self, vpp, vb) -> np.ndarray:
        """(N, 2, 3) predicted wrench of each wing for commands vpp, vb (N, 2)."""
        B = basis(vpp, vb)  # (N, 2, 6)
        return np.einsum("nwqk,nwk->nwq", self.coef, B)

    def wrench(self, vpp, vb) -> np.ndarray:
        """(N, 3) predicted total (F_z, tau_x, tau_y)."""
        return self.wing_wrench(vpp, vb).sum(1)

    def trim_wrench(self) -> np.ndarray:
        return self.wrench(self.v_trim, np.full_like(self.v_trim, DRIVER_NEUTRAL_V))

    def invert(self, F_z, tau_x, tau_y, iterations: int = 12, group_size: int | None = None,
               reference: bool = False) -> InversionResult:
        """Commands (V_pp per wing, common V_b) that produce the requested wrench per agent.

        Newton's method on the fitted surfaces, vectorised over agents, projected onto the command
        box after every step: the calibrated range widened by `extrapolate_vpp` / `extrapolate_vb`,
        and the driver's 0-5 V input range. `outside` flags commands beyond the calibrated range,
        `saturated` those that hit the box (the request is then met only in the least-squares sense
        of the Newton step).

        The iteration stops once no agent's step exceeds 1e-13 V. group_size G: the agents are
        consecutive groups of G (the copies of a vectorised env, envs.vector), and that early exit
        applies per group: a group's commands stop changing after the step at which its own agents
        converged, so each group gets exactly what inverting it alone would give.

        It runs in C++ (cpp/include/fwmav/inversion.hpp); reference True runs its NumPy twin."""
        N = self.n
        target = np.empty((N, 3))
        for j, a in enumerate((F_z, tau_x, tau_y)):
            target[:, j] = a
        if group_size is not None and (group_size < 1 or N % group_size):
            raise ValueError(f"group_size: expected a divisor of the {N} agents, got {group_size!r}")
        if not np.isfinite(target).all():
            bad = ~np.isfinite(target).all(1)
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(f"invert: the requested wrench (F_z, tau_x, tau_y) of agent {i} is not finite: "
                             f"{target[i].tolist()} ({int(bad.sum())} agent(s)); a NaN upstream (a diverged "
                             "vehicle's measurement?) must be caught before the controller")
        if not reference:
            from .. import _engine
            x, ach, outside, sat = _engine.invert_wrench(self.coef, target, self.points_vpp, self.points_vb,
                                                         float(self.extrapolate_vpp), float(self.extrapolate_vb),
                                                         self.v_trim, int(iterations), int(group_size or 0))
            return InversionResult(x[:, :2].copy(), np.repeat(x[:, 2:], 2, 1), ach, outside, sat, target - ach)
        vr, br = self.vpp_range, self.vb_range
        lo = np.concatenate([np.maximum(vr[:, :, 0] - self.extrapolate_vpp, 0.0),
                             (br[:, :, 0].max(1) - self.extrapolate_vb)[:, None]], 1)  # (N, 3)
        hi = np.concatenate([vr[:, :, 1] + self.extrapolate_vpp,
                             (br[:, :, 1].min(1) + self.extrapolate_vb)[:, None]], 1)
        x = np.concatenate([self.v_trim, np.full((N, 1), DRIVER_NEUTRAL_V)], 1)  # [vpp_L, vpp_R, vb]
        x = self._newton_numpy(x, target, lo, hi, iterations, group_size)
        vpp, vb = x[:, :2].copy(), np.repeat(x[:, 2:], 2, 1)
        ach = self.wrench(vpp, vb)
        tol = 1e-9
        sat = np.any((x <= lo + tol) | (x >= hi - tol), 1)
        outside = sat | np.any(vpp < vr[:, :, 0] - 1e-9, 1) | np.any(vpp > vr[:, :, 1] + 1e-9, 1) \
            | (vb[:, 0] < br[:, :, 0].max(1) - 1e-9) | (vb[:, 0] > br[:, :, 1].min(1) + 1e-9)
        res = target - ach
        # saturation only matters when the request is then not met
        scale = np.array([1e-4, 1e-7, 1e-7])
        sat = sat & np.any(np.abs(res) > scale, 1)
        return InversionResult(vpp, vb, ach, outside, sat, res)

    def _newton_numpy(self, x, target, lo, hi, iterations: int, group_size: int | None) -> np.ndarray:
        """invert's Newton iteration in NumPy (the twin of the C++ one)."""
        N = self.n
        # the surfaces' coefficients per basis term, each (N, 2 wings, 3 quantities): the residual and
        # the Jacobian written out (einsum and a batched LAPACK solve on 3 x 3 systems cost ~10x more)
        c0, c1, c2, c3, c4, c5 = (self.coef[..., k] for k in range(6))
        live = None                                              # per group: still iterating
        for _ in range(iterations):
            a = x[:, :2, None]                                   # (N, 2, 1) V_pp per wing
            b = (x[:, 2] - DRIVER_NEUTRAL_V)[:, None, None]      # (N, 1, 1) common bias - 2.5
            f = (c0 + a * (c1 + c3 * a + c4 * b) + b * (c2 + c5 * b)).sum(1) - target   # (N, 3)
            ja = c1 + 2.0 * c3 * a + c4 * b                      # (N, 2, 3) d/d V_pp of each wing
            jb = (c2 + c4 * a + 2.0 * c5 * b).sum(1)             # (N, 3) d/d V_b
            dx = _solve3(ja[:, 0], ja[:, 1], jb, -f)
            x_new = np.clip(x + dx, lo, hi)
            # driver input range 0-5 V: vb +- vpp/2 must stay inside it
            half = np.maximum(x_new[:, :2].max(1), 0.0) / 2
            x_new[:, 2] = np.clip(x_new[:, 2], half, 5.0 - half)
            if group_size is None or group_size >= N:
                moved = np.max(np.abs(x_new - x)) if N else 0.0
                x = x_new
                if moved <= 1e-13:                               # converged (or pinned at the box) for every agent
                    break
                continue
            if live is None:
                live = np.ones(N // group_size, bool)
            moved = np.abs(x_new - x).reshape(-1, 3 * group_size).max(1)
            rows = np.repeat(live, group_size)
            x = np.where(rows[:, None], x_new, x)                # groups that converged earlier keep theirs
            live &= moved > 1e-13
            if not live.any():
                break
        return x

    # ------------------------------------------------------------------ file
    def to_dict(self) -> dict:
        p = self.procedure
        d = {
            "format": FORMAT,
            "vehicle": self.vehicle,
            "vehicle_path": self.vehicle_path,
            "variation_seed": self.variation_seed,
            "n_vehicles": int(self.n),
            "weight_N": float(self.weight),
            "units": {"F_z": "N", "tau_x": "N*m", "tau_y": "N*m", "vpp": "V (driver input, peak to peak)",
                      "vb": "V (driver input bias, 2.5 = zero output)"},
            "basis": BASIS,
            "procedure": {"freq_hz": p.freq, "vpp_offsets": [float(x) for x in p.vpp_offsets],
                          "vb_values": [float(x) for x in p.vb_values], "startup_strokes": p.startup_strokes,
                          "transient_strokes": p.transient_strokes, "average_strokes": p.average_strokes,
                          "trim_trials": [float(x) for x in p.trim_trials], "trim_fine": p.trim_fine,
                          "current_loop": bool(p.current_loop), "dt": p.dt},
            "extrapolate": {"vpp": self.extrapolate_vpp, "vb": self.extrapolate_vb},
            "meta": self.meta,
            "vehicles": [],
        }
        for i in range(self.n):
            wings = {}
            for w, wn in enumerate(WINGS):
                wings[wn] = {
                    "v_trim": float(self.v_trim[i, w]),
                    "coef": {q: [float(c) for c in self.coef[i, w, k]] for k, q in enumerate(QUANTITIES)},
                    "rms_residual": {q: float(self.rms[i, w, k]) for k, q in enumerate(QUANTITIES)},
                    "reference_other_wing": {q: float(self.reference[i, w, k]) for k, q in enumerate(QUANTITIES)},
                    "points": {"vpp": [float(x) for x in self.points_vpp[i, w]],
                               "vb": [float(x) for x in self.points_vb[i, w]],
                               **{q: [float(x) for x in self.points[i, w, :, k]] for k, q in enumerate(QUANTITIES)}},
                }
            d["vehicles"].append({"index": i, "wings": wings})
        return d

    def save(self, path: str | Path) -> None:
        with open(path, "w") as f:
            f.write("# fwmav-swarm load-cell calibration (thesis sec. 6.2); format: docs/control.md\n")
            yaml.safe_dump(self.to_dict(), f, sort_keys=False, default_flow_style=None, width=120)

    @classmethod
    def load(cls, path: str | Path) -> "Calibration":
        _, d = read_yaml(path, lambda m: ValueError(f"{path}: {m}"))
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise ValueError(f"{path}: not a calibration file (expected format: {FORMAT!r})")
        if d.get("basis") != BASIS:
            raise ValueError(f"{path}: unknown basis {d.get('basis')!r}; expected {BASIS}")
        pr = d["procedure"]
        proc = Procedure(freq=pr["freq_hz"], vpp_offsets=tuple(pr["vpp_offsets"]), vb_values=tuple(pr["vb_values"]),
                         startup_strokes=pr["startup_strokes"], transient_strokes=pr["transient_strokes"],
                         average_strokes=pr["average_strokes"], trim_trials=tuple(pr["trim_trials"]),
                         trim_fine=pr["trim_fine"], current_loop=pr["current_loop"], dt=pr["dt"])
        V = d["vehicles"]
        N = len(V)
        P = len(V[0]["wings"]["left"]["points"]["vpp"])
        v_trim = np.zeros((N, 2)); coef = np.zeros((N, 2, 3, 6)); rms = np.zeros((N, 2, 3))
        pv = np.zeros((N, 2, P)); pb = np.zeros((N, 2, P)); pts = np.zeros((N, 2, P, 3)); ref = np.zeros((N, 2, 3))
        for i, veh in enumerate(V):
            for w, wn in enumerate(WINGS):
                e = veh["wings"][wn]
                v_trim[i, w] = e["v_trim"]
                for k, q in enumerate(QUANTITIES):
                    c = e["coef"][q]
                    if len(c) != 6:
                        raise ValueError(f"{path}: vehicle {i} {wn} {q}: expected 6 coefficients")
                    coef[i, w, k] = c
                    rms[i, w, k] = e["rms_residual"][q]
                    ref[i, w, k] = e["reference_other_wing"][q]
                    pts[i, w, :, k] = e["points"][q]
                pv[i, w] = e["points"]["vpp"]
                pb[i, w] = e["points"]["vb"]
        ex = d.get("extrapolate", {})
        return cls(vehicle=d["vehicle"], vehicle_path=d.get("vehicle_path", ""), variation_seed=d.get("variation_seed"),
                   weight=d["weight_N"], procedure=proc, v_trim=v_trim, coef=coef, rms=rms, points_vpp=pv,
                   points_vb=pb, points=pts, reference=ref, extrapolate_vpp=ex.get("vpp", 0.35),
                   extrapolate_vb=ex.get("vb", 0.3), meta=d.get("meta", {}))


# ---------------------------------------------------------------------------- running it
def vehicle_params(vehicle: Vehicle, n: int, variation_seed: int | None, mode: str) -> list:
    """Engine parameters of n vehicles, drawn as Swarm(vehicle, n, mode, variation_seed=...) draws them."""
    rng = np.random.default_rng(variation_seed) if variation_seed is not None else None
    return [to_engine_params(vehicle, mode, "plate", 0.0, rng) for _ in range(n)]


class _Runner:
    """Steps a bench Swarm through segments, all slots in lock-step, with a progress bar."""

    def __init__(self, swarm: Swarm, total_steps: int, progress: bool, desc: str):
        self.s = swarm
        self.bar = None
        if progress:
            from ..progress import progress_bar
            self.bar = progress_bar(total_steps, desc=desc, unit="substep", unit_scale=True, leave=False)

    def run(self, steps: int) -> None:
        chunk = 2000
        while steps > 0:
            k = min(chunk, steps)
            self.s.step(k)
            steps -= k
            if self.bar is not None:
                self.bar.update(k)

    def average(self, discard: int, average: int) -> dict:
        self.run(discard)
        self.s.reset_accumulators()
        self.run(average)
        return self.s.means()

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _wrench(m: dict) -> np.ndarray:
    """(N, 3) mean (F_z, tau_x, tau_y) on the load cell (torques about the CoM, so the thesis's
    fixture offset correction tau = tau_m +- delta_z F is not needed)."""
    return np.stack([m["lc_force"][:, 2], m["lc_torque"][:, 0], m["lc_torque"][:, 1]], -1)


def find_trim(vehicle: Vehicle, params: list, proc: Procedure, weight: float, threads: int = 0,
              progress: bool = False) -> np.ndarray:
    """V_trim (N, 2): the V_pp (V_b = 2.5) at which each wing alone lifts half the weight."""
    N = len(params)
    trials = np.asarray(proc.trim_trials, float)
    K = len(trials)
    st, av = proc.strokes_to_steps(proc.startup_strokes), proc.strokes_to_steps(proc.average_strokes)

    def measure(vpp_wing: np.ndarray) -> np.ndarray:
        """vpp_wing (N, 2, K): each slot drives one wing alone; returns its mean lift (N, 2, K)."""
        K = vpp_wing.shape[2]
        slots = [params[i] for i in range(N) for _ in range(2) for _ in range(K)]
        s = Swarm([vehicle] * len(slots), mode="bench", dt=proc.dt, threads=threads, params=slots)
        vpp = np.zeros((len(slots), 2))
        w = np.tile(np.repeat([0, 1], K), N)
        vpp[np.arange(len(slots)), w] = vpp_wing.reshape(-1)
        s.set_drive(vpp=vpp, vb=DRIVER_NEUTRAL_V, freq=proc.freq, current_loop=proc.current_loop)
        r = _Runner(s, st + av, progress, "trim")
        m = r.average(st, av)
        r.close()
        return m["lc_force"][:, 2].reshape(N, 2, K)

    half = weight / 2
    lift = measure(np.broadcast_to(trials, (N, 2, K)).copy())
    est = np.zeros((N, 2))
    for i in range(N):
        for w in range(2):
            c = np.polyfit(trials, lift[i, w] - half, 2)
            roots = np.roots(c)
            roots = roots[np.isreal(roots)].real
            roots = roots[(roots > 0) & (roots < 5)]
            est[i, w] = roots[np.argmin(np.abs(roots - np.interp(half, lift[i, w], trials)))] if roots.size else \
                np.interp(half, lift[i, w], trials)
    fine = np.stack([est - proc.trim_fine, est + proc.trim_fine], -1)
    lf = measure(fine)
    slope = (lf[..., 1] - lf[..., 0]) / (fine[..., 1] - fine[..., 0])
    return fine[..., 0] + (half - lf[..., 0]) / slope


def run_calibration(vehicle: Vehicle | str = DEFAULT_VEHICLE, n_vehicles: int = 1, variation_seed: int | None = None,
                    procedure: Procedure | None = None, threads: int = 0, progress: bool = False,
                    log: Callable[[str], None] | None = None) -> Calibration:
    """Calibrates n_vehicles vehicles on the virtual load cell (see the module docstring)."""
    v = vehicle if isinstance(vehicle, Vehicle) else Vehicle.load(vehicle)
    proc = procedure or Procedure()
    if not isinstance(n_vehicles, (int, np.integer)) or n_vehicles < 1:
        raise ValueError(f"n_vehicles: expected a positive integer, got {n_vehicles!r}")
    if len(proc.vpp_offsets) < 2 or len(proc.vb_values) < 2 or len(proc.vpp_offsets) * len(proc.vb_values) < 6:
        raise ValueError("the grid needs at least 2 amplitudes x 2 offsets and 6 points for a quadratic fit")
    N = int(n_vehicles)
    params = vehicle_params(v, N, variation_seed, "bench")
    weight = v.flight_mass() * v.p["environment"]["gravity"]
    say = log or (lambda msg: None)
    say(f"trim search for {N} vehicle(s) x 2 wings")
    v_trim = find_trim(v, params, proc, weight, threads, progress)

    # sweep: slot 2i + w sweeps wing w of vehicle i, the other wing at trim
    S = 2 * N
    slots = [params[i] for i in range(N) for _ in range(2)]
    s = Swarm([v] * S, mode="bench", dt=proc.dt, threads=threads, params=slots)
    sw = np.tile([0, 1], N)                     # swept wing of each slot
    other = 1 - sw
    rows = np.arange(S)
    trim_slot = np.repeat(v_trim, 2, 0)         # (S, 2) trims of the slot's vehicle
    st, tr, av = (proc.strokes_to_steps(x) for x in (proc.startup_strokes, proc.transient_strokes, proc.average_strokes))
    grid = [(vb, dv) for vb in proc.vb_values for dv in proc.vpp_offsets]
    total = (st + av) + st + av + (len(grid) - 1) * (tr + av)
    r = _Runner(s, total, progress, "calibrate")
    say(f"sweep: {len(grid)} points per wing, {S} wings in one swarm")
    # reference: the other wing alone at trim
    vpp = np.zeros((S, 2))
    vpp[rows, other] = trim_slot[rows, other]
    s.set_drive(vpp=vpp, vb=DRIVER_NEUTRAL_V, freq=proc.freq, current_loop=proc.current_loop)
    ref = _wrench(r.average(st, av))
    P = len(grid)
    pts = np.zeros((S, P, 3)); pv = np.zeros((S, P)); pb = np.zeros((S, P))
    for j, (vbv, dv) in enumerate(grid):
        vpp = np.zeros((S, 2)); vb = np.full((S, 2), DRIVER_NEUTRAL_V)
        vpp[rows, other] = trim_slot[rows, other]
        vpp[rows, sw] = trim_slot[rows, sw] + dv
        vb[rows, sw] = vbv
        s.set_drive(vpp=vpp, vb=vb)
        pts[:, j] = _wrench(r.average(st if j == 0 else tr, av)) - ref
        pv[:, j] = vpp[rows, sw]
        pb[:, j] = vbv
    r.close()
    coef = np.zeros((N, 2, 3, 6)); rms = np.zeros((N, 2, 3))
    for si in range(S):
        i, w = divmod(si, 2)
        for k in range(3):
            coef[i, w, k], rms[i, w, k] = fit_surface(pv[si], pb[si], pts[si, :, k])
    return Calibration(vehicle=v.name, vehicle_path=v.path, variation_seed=variation_seed, weight=float(weight),
                       procedure=proc, v_trim=v_trim, coef=coef, rms=rms, points_vpp=pv.reshape(N, 2, P),
                       points_vb=pb.reshape(N, 2, P), points=pts.reshape(N, 2, P, 3),
                       reference=ref.reshape(N, 2, 3))


def measure_commands(vehicle: Vehicle | str, calib: Calibration, vpp: np.ndarray, vb: np.ndarray,
                     threads: int = 0, strokes: int | None = None, indices=None) -> np.ndarray:
    """Re-measures on the load cell: (M, 3) mean wrench of vehicles `indices` (default all) under
    commands vpp, vb (M, 2), both wings together, startup discarded."""
    v = vehicle if isinstance(vehicle, Vehicle) else Vehicle.load(vehicle)
    proc = calib.procedure
    params = vehicle_params(v, calib.n, calib.variation_seed, "bench")
    idx = np.arange(calib.n) if indices is None else np.asarray(indices, int)
    s = Swarm([v] * len(idx), mode="bench", dt=proc.dt, threads=threads, params=[params[i] for i in idx])
    s.set_drive(vpp=vpp, vb=vb, freq=proc.freq, current_loop=proc.current_loop)
    r = _Runner(s, 0, False, "")
    m = r.average(proc.strokes_to_steps(proc.startup_strokes), proc.strokes_to_steps(strokes or proc.average_strokes))
    return _wrench(m)


def verify_inversion(vehicle: Vehicle | str, calib: Calibration, fz_fractions=(0.0, 0.5, 1.0),
                     threads: int = 0) -> dict:
    """Inverts requests spanning the calibrated range (F_z from the trim wrench to the top of the
    grid, tau = trim torques) and re-measures them on the load cell, all in one swarm.
    Returns requested and measured wrenches (M, 3) and the relative F_z errors."""
    N = calib.n
    trim = calib.trim_wrench()
    top = calib.wrench(calib.vpp_range[:, :, 1], np.full((N, 2), DRIVER_NEUTRAL_V))
    reqs, owners = [], []
    for f in fz_fractions:
        w = trim.copy()
        w[:, 0] = trim[:, 0] + f * (top[:, 0] - trim[:, 0])
        reqs.append(w)
        owners.append(np.arange(N))
    req = np.concatenate(reqs)
    own = np.concatenate(owners)
    sub = calib.subset(own)
    inv = sub.invert(req[:, 0], req[:, 1], req[:, 2])
    meas = measure_commands(vehicle, calib, inv.vpp, inv.vb, threads=threads, indices=own)
    rel = meas[:, 0] / req[:, 0] - 1
    return {"requested": req, "measured": meas, "vpp": inv.vpp, "vb": inv.vb, "rel_error_fz": rel,
            "outside": inv.outside, "vehicle": own}


def plot_calibration(calib: Calibration, path: str | Path, vehicle_index: int = 0) -> None:
    """Fitted surfaces vs measured points of one vehicle (rows: wings; columns: F_z, tau_x, tau_y)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    i = vehicle_index
    fig = plt.figure(figsize=(13, 8))
    scale = {"F_z": (1e3, "mN"), "tau_x": (1e6, "uN m"), "tau_y": (1e6, "uN m")}
    for w, wn in enumerate(WINGS):
        vr, br = calib.vpp_range[i, w], calib.vb_range[i, w]
        A, B = np.meshgrid(np.linspace(vr[0], vr[1], 20), np.linspace(br[0], br[1], 20))
        for k, q in enumerate(QUANTITIES):
            ax = fig.add_subplot(2, 3, 3 * w + k + 1, projection="3d")
            f, u = scale[q]
            Z = basis(A, B) @ calib.coef[i, w, k]
            ax.plot_surface(A, B, Z * f, alpha=0.45, cmap="viridis", linewidth=0)
            ax.scatter(calib.points_vpp[i, w], calib.points_vb[i, w], calib.points[i, w, :, k] * f, c="r", s=18)
            ax.set_xlabel("V_pp [V]")
            ax.set_ylabel("V_b [V]")
            ax.set_title(f"{wn} wing: {q} [{u}] (rms {calib.rms[i, w, k] * f:.2g})", fontsize=9)
    fig.suptitle(f"{calib.vehicle}, vehicle {i}: quadratic fits (surfaces) vs load-cell points (red)")
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
