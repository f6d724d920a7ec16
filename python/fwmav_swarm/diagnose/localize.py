"""Where the baseline model disagrees with the data: per channel, wing-beat phase, time and
temperature, and drive amplitude, said in words."""
from __future__ import annotations

import numpy as np
from scipy.signal import hilbert
from scipy.stats import chi2

from .measured import COLUMNS

UNITS = {c: u.replace("*", " ") for c, (u, _) in COLUMNS.items()}   # channel -> SI unit as printed ("N m")
N_PHASE_BINS = 16
NOISE_MARGIN = 5.5        # residual RMS beyond the noise estimate by 5.5/sqrt(n) (4.5 of its scatter)
RHO_MARGIN = 4.0          # x 1/sqrt(n): an AR(1) noise correlation below this is taken as white
N_WINDOWS = 40            # windows over the record for gaps below the per-sample noise
SYSTEMATIC_P = 1e-3       # chi-square p-value of the window means below which such a gap is reported
LABELS = {"force_z": "lift", "force_x": "forward force", "force_y": "side force", "current_left": "current",
          "current_right": "right current", "theta_left": "flap angle", "theta_right": "right flap angle",
          "phi_left": "wing pitch", "phi_right": "right wing pitch", "T_case_left": "case temperature",
          "T_case_right": "right case temperature", "voltage_left": "motor voltage", "pos_z": "height"}


def noise_sigma(r: np.ndarray, coloured: bool = False) -> float:
    """Noise level of a residual from its differences (smooth model errors cancel): white noise from
    the second differences; with `coloured`, AR(1) noise (correlation rho between samples) when the ratio of the
    second to the first differences' variance shows it (var(d2)/var(d1) = 3 - rho, noise_corr):
    then sigma^2 = var(d2) / (2 (1 - rho)(3 - rho)), var(d2) from the median absolute deviation."""
    r = r[np.isfinite(r)]
    if r.size < 5:
        return 0.0
    d2 = r[2:] - 2 * r[1:-1] + r[:-2]
    mad = lambda x: 1.4826 * np.median(np.abs(x - np.median(x)))
    s2 = float(mad(d2))
    rho = noise_corr(r) if coloured else 0.0
    if rho > 0:
        return s2 / float(np.sqrt(2 * (1 - rho) * (3 - rho)))
    return s2 / float(np.sqrt(6.0))


def noise_corr(r: np.ndarray) -> float:
    """AR(1) correlation of a residual's noise between samples from its first and second differences
    (0 unless it exceeds RHO_MARGIN/sqrt(n), 4 x its scatter for white noise; at most 0.9)."""
    r = r[np.isfinite(r)]
    if r.size < 5:
        return 0.0
    v1, v2 = float(np.var(np.diff(r))), float(np.var(r[2:] - 2 * r[1:-1] + r[:-2]))
    if v1 <= 0:
        return 0.0
    rho = 3.0 - v2 / v1
    return float(min(rho, 0.9)) if rho > RHO_MARGIN / np.sqrt(r.size) else 0.0


def beyond_noise(r: np.ndarray, spread: float, floor: float = 1e-3, coloured: bool = False) -> tuple[bool, float, float]:
    """(differs, RMS, noise level) of a residual: it differs when its RMS exceeds the white-noise
    level by NOISE_MARGIN/sqrt(n) (the second-difference estimate scatters by about 1.2/sqrt(n), a
    median estimator: 4.5 times that) and its excess over the noise exceeds `floor` of the spread.
    coloured: allow AR(1) noise (noise_sigma); a model error also raises that estimate (by about 1.5
    for a wing-beat-frequency error of 3 x the noise), so it is used only on the repaired model's residual."""
    ok = np.isfinite(r)
    rms = float(np.sqrt(np.mean(r[ok] ** 2))) if ok.any() else 0.0
    sig = noise_sigma(r, coloured)
    n = max(ok.sum(), 1)
    if coloured:   # AR(1) noise: the estimate scatters like one from n (1 - rho) / (1 + rho) samples
        rho = noise_corr(r)
        n = max(n * (1 - rho) / (1 + rho), 1)
    differs = rms > sig * (1 + NOISE_MARGIN / np.sqrt(n)) and rms ** 2 - sig ** 2 > (floor * spread) ** 2
    return differs, rms, sig


def systematic_gap(r: np.ndarray, sig: float) -> tuple[float, np.ndarray]:
    """(p-value, window means) of the hypothesis that a residual is white noise of level sig (or its
    own standard deviation, if larger), from
    the means of N_WINDOWS consecutive windows (a slow model error shows as windows far from zero
    even when it is far below the per-sample noise)."""
    r = r[np.isfinite(r)]
    if r.size < 4 * N_WINDOWS or sig <= 0:
        return 1.0, np.zeros(0)
    sig = max(sig, float(np.std(r)))  # the residual's own spread: exact for white noise, larger with a gap
    w = np.array_split(r, N_WINDOWS)
    m = np.array([x.mean() for x in w])
    z = m / (sig / np.sqrt(np.array([x.size for x in w])))
    return float(chi2.sf(np.sum(z * z), N_WINDOWS)), m


def drive_phase(t: np.ndarray, drive: dict[str, np.ndarray]) -> np.ndarray:
    """Phase of the left (or the only driven) motor's drive in [0, 1) wing beats."""
    j = 0 if np.any(drive["vpp"][:, 0] > 0) else 1
    return np.mod(drive["freq"][:, j] * t + drive["phase"][:, j] / (2 * np.pi), 1.0)


def stroke_phase(theta: np.ndarray) -> np.ndarray:
    """Wing-beat phase in [0, 1) from a flap angle series (analytic signal): 0 = forward stroke
    reversal (flap angle maximal), 0.5 = backward reversal, 0.25 and 0.75 = mid-stroke."""
    return np.mod(np.angle(hilbert(theta - np.mean(theta))) / (2 * np.pi), 1.0)


def beat_phase(t: np.ndarray, drive: dict[str, np.ndarray], base: dict[str, np.ndarray]) -> tuple[np.ndarray, bool]:
    """(phase, from_flap): the flap-angle phase of the baseline model if it has a flap angle, else the drive's."""
    for c in ("theta_left", "theta_right"):
        if c in base and np.std(base[c]) > 0:
            return stroke_phase(base[c]), True
    return drive_phase(t, drive), False


def phase_profile(resid: np.ndarray, phase: np.ndarray, n_bins: int = N_PHASE_BINS) -> np.ndarray:
    """Mean residual in each wing-beat phase bin."""
    k = np.minimum((phase * n_bins).astype(int), n_bins - 1)
    ok = np.isfinite(resid)
    s = np.bincount(k[ok], resid[ok], n_bins)
    n = np.bincount(k[ok], None, n_bins)
    return s / np.maximum(n, 1)


def _phase_label(from_flap: bool, b: int) -> str:
    c = (b + 0.5) / N_PHASE_BINS
    span = f"beat phase {b / N_PHASE_BINS:.2f}-{(b + 1) / N_PHASE_BINS:.2f}"
    if not from_flap:
        return f"at drive {span}"
    d_rev = min(abs(c - 0.0), abs(c - 0.5), abs(c - 1.0))
    d_mid = min(abs(c - 0.25), abs(c - 0.75))
    where = "at stroke reversal" if d_rev <= 0.07 else "mid-stroke" if d_mid <= 0.07 else \
        ("just after stroke reversal" if (c % 0.5) < 0.25 else "just before stroke reversal")
    return f"{where} ({span}, 0 = forward reversal)"


def describe(t: np.ndarray, data: dict[str, np.ndarray], base: dict[str, np.ndarray], drive: dict[str, np.ndarray],
             kind: str) -> tuple[list[str], dict]:
    """Sentences about the gap, and the numbers behind them per channel."""
    phase, from_flap = beat_phase(t, drive, base)
    vpp = drive["vpp"].max(1)
    levels = np.unique(vpp[vpp > 0])
    sentences, numbers = [], {}
    for c, y in data.items():
        p = base[c]
        r = y - p
        ok = np.isfinite(r)
        spread = float(np.nanstd(y)) or 1.0
        differs, rms, sig = beyond_noise(r, spread)
        info = {"rms": rms, "noise": sig, "relative_rms": rms / spread}
        numbers[c] = info
        name = LABELS.get(c, c)
        u = " " + UNITS.get(c, "-")   # every number in the sentence in the channel's SI unit
        if not differs:
            pval, m = systematic_gap(r, sig)
            info["systematic_p"] = pval
            if pval < SYSTEMATIC_P:
                third = max(m.size // 3, 1)
                e, l = float(np.mean(m[:third])), float(np.mean(m[-third:]))
                big = l if abs(l) >= abs(e) else e
                sentences.append(
                    f"{name} ({c}): below the per-sample noise ({sig:.3g}{u}) but systematic (window means "
                    f"over the record, chi-square p = {pval:.1e}): measured {'above' if big > 0 else 'below'} the "
                    f"model by {abs(big):.3g}{u} on average in the {'last' if big == l else 'first'} third of the "
                    f"record ({e:+.3g}{u} in the first, {l:+.3g}{u} in the last)")
            continue
        parts = [f"{name} ({c}): residual RMS {rms:.3g}{u} ({100 * rms / spread:.1f} % of its spread)"]
        mean_p = float(np.nanmean(p))
        if abs(mean_p) > 0.2 * spread and np.nanmean(r) != 0:
            rel = float(np.nanmean(r)) / abs(mean_p)
            if abs(rel) > 0.01:
                parts.append(f"mean too {'low' if rel > 0 else 'high'} in the model by {100 * abs(rel):.1f} %")
        if kind != "thermal":
            prof = phase_profile(r, phase)
            thresh = 2 * sig / np.sqrt(max(ok.sum() / N_PHASE_BINS, 1))
            lo, hi = int(np.argmin(prof)), int(np.argmax(prof))
            for b in sorted({lo, hi}, key=lambda b: -abs(prof[b])):
                if abs(prof[b]) > max(thresh, 0.02 * spread):
                    what = ("measured below the model (a negative dip the model misses)" if prof[b] < 0
                            else "measured above the model")
                    parts.append(f"{what} {_phase_label(from_flap, b)} by {abs(prof[b]):.3g}{u} on average")
            info["phase_profile"] = prof.tolist()
        third = max(t.size // 3, 1)
        early = float(np.sqrt(np.nanmean(r[:third] ** 2)))
        late = float(np.sqrt(np.nanmean(r[-third:] ** 2)))
        info["early_rms"], info["late_rms"] = early, late
        if late > 1.5 * early:
            tc = data.get("T_case_left")
            grows = "grows over time" + (f" as the case warms to {np.nanmax(tc):.0f} degC" if tc is not None else "")
            parts.append(f"{grows} (RMS {early:.3g}{u} in the first third, {late:.3g}{u} in the last)")
        elif early > 1.5 * late:
            parts.append(f"fades over time (RMS {early:.3g}{u} early, {late:.3g}{u} late)")
        if levels.size > 1:
            by = [float(np.sqrt(np.nanmean(r[vpp == v] ** 2))) for v in levels]
            info["by_drive_vpp"] = dict(zip([f"{v:.3g}" for v in levels], by))
            if by[int(np.argmax(levels))] > 1.5 * by[int(np.argmin(levels))]:
                parts.append(f"grows with drive amplitude (RMS {by[int(np.argmin(levels))]:.3g}{u} at {levels.min():.2g} V "
                             f"to {by[int(np.argmax(levels))]:.3g}{u} at {levels.max():.2g} V pk-pk)")
        sentences.append("; ".join(parts))
    if not sentences:
        sentences.append("no channel differs from the baseline model beyond the measurement noise")
    return sentences, numbers
