"""Where the baseline model disagrees with the data: per channel, wing-beat phase, time and
temperature, and drive amplitude, said in words."""
from __future__ import annotations

import numpy as np

N_PHASE_BINS = 16
LABELS = {"force_z": "lift", "force_x": "forward force", "force_y": "side force", "current_left": "current",
          "current_right": "right current", "theta_left": "flap angle", "theta_right": "right flap angle",
          "phi_left": "wing pitch", "phi_right": "right wing pitch", "T_case_left": "case temperature",
          "T_case_right": "right case temperature", "voltage_left": "motor voltage", "pos_z": "height"}


def noise_sigma(r: np.ndarray) -> float:
    """White-noise level of a residual from its second differences (smooth model errors cancel)."""
    r = r[np.isfinite(r)]
    if r.size < 5:
        return 0.0
    d2 = r[2:] - 2 * r[1:-1] + r[:-2]
    return float(1.4826 * np.median(np.abs(d2 - np.median(d2))) / np.sqrt(6.0))


def drive_phase(t: np.ndarray, drive: dict[str, np.ndarray]) -> np.ndarray:
    """Phase of the left (or the only driven) motor's drive in [0, 1) wing beats."""
    j = 0 if np.any(drive["vpp"][:, 0] > 0) else 1
    return np.mod(drive["freq"][:, j] * t + drive["phase"][:, j] / (2 * np.pi), 1.0)


def phase_profile(resid: np.ndarray, phase: np.ndarray, n_bins: int = N_PHASE_BINS) -> np.ndarray:
    """Mean residual in each wing-beat phase bin."""
    k = np.minimum((phase * n_bins).astype(int), n_bins - 1)
    ok = np.isfinite(resid)
    s = np.bincount(k[ok], resid[ok], n_bins)
    n = np.bincount(k[ok], None, n_bins)
    return s / np.maximum(n, 1)


def _phase_label(theta_profile: np.ndarray | None, b: int) -> str:
    span = f"beat phase {b / N_PHASE_BINS:.2f}-{(b + 1) / N_PHASE_BINS:.2f}"
    if theta_profile is None:
        return span
    rel = abs(theta_profile[b]) / max(np.max(np.abs(theta_profile)), 1e-12)
    where = "at stroke reversal" if rel > 0.75 else "mid-stroke" if rel < 0.4 else "between mid-stroke and reversal"
    return f"{where} ({span})"


def describe(t: np.ndarray, data: dict[str, np.ndarray], base: dict[str, np.ndarray], drive: dict[str, np.ndarray],
             kind: str) -> tuple[list[str], dict]:
    """Sentences about the gap, and the numbers behind them per channel."""
    phase = drive_phase(t, drive)
    th_key = "theta_left" if "theta_left" in base else None
    th_prof = phase_profile(base[th_key] - np.nanmean(base[th_key]), phase) if th_key else None
    vpp = drive["vpp"].max(1)
    levels = np.unique(vpp[vpp > 0])
    sentences, numbers = [], {}
    for c, y in data.items():
        p = base[c]
        r = y - p
        ok = np.isfinite(r)
        rms = float(np.sqrt(np.mean(r[ok] ** 2)))
        sig = noise_sigma(r)
        spread = float(np.nanstd(y)) or 1.0
        info = {"rms": rms, "noise": sig, "relative_rms": rms / spread}
        numbers[c] = info
        excess = rms ** 2 - sig ** 2
        if excess <= (0.5 * sig) ** 2 + (1e-3 * spread) ** 2:
            continue
        name = LABELS.get(c, c)
        parts = [f"{name} ({c}): residual RMS {rms:.3g} ({100 * rms / spread:.1f} % of its spread, noise about {sig:.2g})"]
        mean_p = float(np.nanmean(p))
        if abs(mean_p) > 0.2 * spread and np.nanmean(r) != 0:
            rel = float(np.nanmean(r)) / abs(mean_p)
            if abs(rel) > 0.01:
                parts.append(f"mean too {'low' if rel > 0 else 'high'} in the model by {100 * abs(rel):.1f} %")
        if kind != "thermal":
            prof = phase_profile(r, phase)
            b = int(np.argmax(np.abs(prof)))
            if abs(prof[b]) > 2 * sig / np.sqrt(max(ok.sum() / N_PHASE_BINS, 1)):
                parts.append(f"largest {'missing positive' if prof[b] > 0 else 'missing negative'} residual "
                             f"{_phase_label(th_prof, b)}, {prof[b]:+.3g}")
            info["phase_profile"] = prof.tolist()
        third = max(t.size // 3, 1)
        early = float(np.sqrt(np.nanmean(r[:third] ** 2)))
        late = float(np.sqrt(np.nanmean(r[-third:] ** 2)))
        info["early_rms"], info["late_rms"] = early, late
        if late > 1.5 * early:
            tc = data.get("T_case_left")
            grows = "grows over time" + (f" as the case warms to {np.nanmax(tc):.0f} degC" if tc is not None else "")
            parts.append(f"{grows} (RMS {early:.3g} in the first third, {late:.3g} in the last)")
        elif early > 1.5 * late:
            parts.append(f"fades over time (RMS {early:.3g} early, {late:.3g} late)")
        if levels.size > 1:
            by = [float(np.sqrt(np.nanmean(r[vpp == v] ** 2))) for v in levels]
            info["by_drive_vpp"] = dict(zip([f"{v:.3g}" for v in levels], by))
            if by[int(np.argmax(levels))] > 1.5 * by[int(np.argmin(levels))]:
                parts.append(f"grows with drive amplitude (RMS {by[int(np.argmin(levels))]:.3g} at {levels.min():.2g} V "
                             f"to {by[int(np.argmax(levels))]:.3g} at {levels.max():.2g} V pk-pk)")
        sentences.append("; ".join(parts))
    if not sentences:
        sentences.append("no channel differs from the baseline model beyond the measurement noise")
    return sentences, numbers
