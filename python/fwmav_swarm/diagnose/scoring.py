"""Fitting and scoring candidate effects on grids of batched simulations.

All candidates are compared through one objective, the Gaussian log-likelihood with each channel's
noise variance profiled out:

    J = sum_c n_c log(SSE_c / n_c)        (SSE_c: squared residual of channel c, n_c: its samples)

so channels in different units need no noise estimate (J is invariant to each channel's scale);
a residual below `RESOLUTION` of a channel's spread counts as zero. The evidence of a model with k
fitted parameters over the baseline is -dBIC/2 = (J_base - J - k log N) / 2 (natural log units).

A candidate's prediction between two grid points is interpolated linearly, so every sum needed is
quadratic in the interpolation weight w and is kept per block of the record: blocked held-out
scores and block bootstraps are then sums over blocks (matrix products), not new simulations.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RESOLUTION = 1e-3           # residuals below 0.1 % of a channel's spread count as zero
N_W = 11                    # interpolation weights tried between neighbouring grid points


@dataclass
class Problem:
    """Measured channels cut into blocks: y (C, n) normalised by each channel's spread, NaN-masked.

    With sensor nuisances (nuisance.py) every channel's data and predictions are projected off the
    span of {1, t, reference prediction} (U: an orthonormal basis per channel): a residual is then
    the one left after the channel's best offset, drift and (linearised) gain."""

    channels: list[str]
    y: np.ndarray         # (C, n) normalised data, NaN replaced by 0 where mask is 0 (projected)
    mask: np.ndarray      # (C, n) 1 where measured
    scale: np.ndarray     # (C,) channel spreads [SI]
    block: np.ndarray     # (n,) block index of each sample
    n_blocks: int
    U: np.ndarray | None = None      # (C, n, k) nuisance basis (orthonormal columns, zero where masked)
    y_raw: np.ndarray | None = None  # (C, n) normalised data before the projection

    @classmethod
    def build(cls, data: dict[str, np.ndarray], channels: list[str], block: np.ndarray,
              t: np.ndarray | None = None, reference: dict[str, np.ndarray] | None = None,
              terms=None) -> "Problem":
        """t: project off each channel's offset and drift; reference (channel -> (n,) SI prediction):
        also its gain, linearised about this prediction; terms(channel) -> the nuisances fitted for it
        (default all of gain, offset, drift)."""
        y = np.stack([data[c] for c in channels])
        mask = np.isfinite(y).astype(float)
        scale = np.array([np.nanstd(r) if np.nanstd(r) > 0 else 1.0 for r in y])
        y = np.where(mask > 0, y, 0.0) / scale[:, None]
        U = None
        if t is not None:
            ts = (t - t[0]) / max(t[-1] - t[0], 1e-300)
            have = [terms(c) if terms else ("gain", "offset", "drift") for c in channels]
            dm = np.array([1.0 if "drift" in h else 0.0 for h in have])[:, None]
            om = np.array([1.0 if "offset" in h else 0.0 for h in have])[:, None]
            cols = [np.ones_like(y) * om, np.broadcast_to(ts, y.shape) * dm]
            if reference is not None:
                gm = np.array([1.0 if "gain" in h else 0.0 for h in have])[:, None]
                cols.append(np.stack([np.nan_to_num(reference[c], nan=0.0) for c in channels]) / scale[:, None] * gm)
            X = np.stack(cols, -1) * mask[..., None]             # (C, n, k)
            U = np.zeros_like(X)
            for i in range(len(channels)):
                u, sv, _ = np.linalg.svd(X[i], full_matrices=False)
                keep = sv > 1e-9 * sv.max() if sv.size and sv.max() > 0 else np.zeros(sv.size, bool)
                U[i, :, :keep.sum()] = u[:, keep]
        prob = cls(list(channels), y, mask, scale, block, int(block.max()) + 1, U, y.copy())
        prob.y = prob.project(y)
        return prob

    def project(self, x: np.ndarray) -> np.ndarray:
        """(..., C, n) minus its component in each channel's nuisance span."""
        if self.U is None:
            return x
        return x - np.einsum("...ck,cnk->...cn", np.einsum("...cn,cnk->...ck", x, self.U), self.U)

    def normalise(self, pred: dict[str, np.ndarray]) -> np.ndarray:
        """channel -> (..., n) predictions -> (..., C, n) normalised, masked like the data, projected."""
        p = np.stack([pred[c] for c in self.channels], axis=-2) / self.scale[:, None]
        return self.project(np.where(self.mask > 0, p, 0.0))

    def fitted(self, pred: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """channel -> (..., n) SI predictions with each channel's nuisances fitted (offset, drift and
        gain as in the projection): what the model plus the acquisition say the sensor reads."""
        p = np.stack([np.nan_to_num(pred[c], nan=0.0) for c in self.channels], axis=-2) / self.scale[:, None]
        r = np.where(self.mask > 0, self.y_raw - p, 0.0)
        f = (p + (r - self.project(r))) * self.scale[:, None]
        return {c: f[..., i, :] for i, c in enumerate(self.channels)}

    def block_sum(self, x: np.ndarray) -> np.ndarray:
        """(..., n) -> (..., n_blocks) sums per block."""
        H = np.zeros((self.block.size, self.n_blocks))
        H[np.arange(self.block.size), self.block] = 1.0
        return x @ H

    @property
    def counts(self) -> np.ndarray:
        """(C, B) samples per channel and block."""
        return self.block_sum(self.mask)


def objective(sse: np.ndarray, n: np.ndarray) -> np.ndarray:
    """J = sum_c n_c log(SSE_c / n_c) over the channel axis (-1); sse, n (..., C)."""
    n = np.maximum(n, 1e-300)
    return np.sum(n * np.log(np.maximum(sse / n, RESOLUTION ** 2)), axis=-1)


@dataclass
class GridFit:
    """One candidate's grid of predictions against V variants of the target (V = 1 unless an effect
    named before is refitted alongside), reduced to per-block quadratic sums."""

    name: str
    values: np.ndarray    # (G,) parameter values of the grid
    log_axis: bool        # interpolate the parameter in log space
    A: np.ndarray         # (V, G-1, C, B) sum r^2 at the left grid point
    Bm: np.ndarray        # (V, G-1, C, B) sum r d
    Cm: np.ndarray        # (V, G-1, C, B) sum d^2

    @classmethod
    def build(cls, name: str, values: np.ndarray, preds: np.ndarray, y: np.ndarray, prob: Problem,
              log_axis: bool = False) -> "GridFit":
        """preds (G, C, n) normalised; y (C, n) or (V, C, n) normalised targets."""
        yv = y[None] if y.ndim == 2 else y
        r = (yv[:, None] - preds[None, :-1]) * prob.mask
        d = np.broadcast_to((preds[1:] - preds[:-1]) * prob.mask, r.shape)
        return cls(name, np.asarray(values, float), log_axis, prob.block_sum(r * r), prob.block_sum(r * d),
                   prob.block_sum(d * d))

    def sse(self, weights: np.ndarray) -> np.ndarray:
        """weights (M, B) over blocks -> SSE (M, V, G-1, N_W, C)."""
        w = np.linspace(0.0, 1.0, N_W)[None, None, None, :, None]
        A = np.einsum("vgcb,mb->mvgc", self.A, weights)[:, :, :, None]
        B = np.einsum("vgcb,mb->mvgc", self.Bm, weights)[:, :, :, None]
        C = np.einsum("vgcb,mb->mvgc", self.Cm, weights)[:, :, :, None]
        return A - 2 * w * B + w * w * C

    def value(self, g: np.ndarray, wi: np.ndarray) -> np.ndarray:
        w = np.linspace(0.0, 1.0, N_W)[wi]
        a, b = self.values[g], self.values[g + 1]
        if self.log_axis:
            return np.exp(np.log(a) + w * (np.log(b) - np.log(a)))
        return a + w * (b - a)

    def best(self, weights: np.ndarray, n: np.ndarray, test: np.ndarray | None = None):
        """For each weight row: (J_min (M,), parameter (M,), SSE per channel (M, C), variant (M,)) at
        the best point. n (M, C): weighted sample counts. With `test` (M, B) weights, the SSE
        returned is that of the test blocks at the point fitted on `weights`."""
        s = self.sse(weights)
        J = objective(s, n[:, None, None, None, :])
        M = J.shape[0]
        k = J.reshape(M, -1).argmin(1)
        v, g, wi = np.unravel_index(k, J.shape[1:])
        s_out = (self.sse(test) if test is not None else s)[np.arange(M), v, g, wi]
        return J.reshape(M, -1)[np.arange(M), k], self.value(g, wi), s_out, v


def base_sse(y: np.ndarray, base: np.ndarray, prob: Problem) -> np.ndarray:
    """(C, B) squared residual of the baseline per channel and block."""
    r = (y - base) * prob.mask
    return prob.block_sum(r * r)


def fold_weights(n_blocks: int, k: int) -> tuple[np.ndarray, np.ndarray]:
    """Blocked k-fold cross-validation: (train (k, B), test (k, B)) 0/1 weights; block b in fold b % k."""
    fold = np.arange(n_blocks) % k
    test = (fold[None, :] == np.arange(k)[:, None]).astype(float)
    return 1.0 - test, test


def bootstrap_weights(n_blocks: int, n_boot: int, rng: np.random.Generator) -> np.ndarray:
    """(n_boot, B) counts of each block in a resample of blocks with replacement."""
    idx = rng.integers(0, n_blocks, size=(n_boot, n_blocks))
    w = np.zeros((n_boot, n_blocks))
    np.add.at(w, (np.arange(n_boot)[:, None], idx), 1.0)
    return w
