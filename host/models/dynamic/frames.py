"""The simulated traces read at the tracked frames, for every trial in one go.

The kernel writes each run's extension on a uniform time grid; each contraction
trial is compared frame by frame at its own time stamps. ``np.interp`` per
trial did that, but a fit makes ~500 predictions of ~70 trials each, and the
per-call overhead was a tenth of a fit's time. The frames' places on the grid
never change, so they are located once (:class:`FrameSampler`) and every
prediction is a few whole-array operations, with ``np.interp``'s own
arithmetic (``slope * (t - t_j) + x_j``, the grid value itself on a grid point
or past either end), so the curves are the same to the last bit (tested).
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import pairwise

import numpy as np


@dataclass(frozen=True)
class FrameSampler:
    """Where every tracked frame of every trial sits on one output grid."""

    grid_size: int
    bounds: np.ndarray  # trial i's frames are [bounds[i], bounds[i + 1]) of the flat arrays
    left: np.ndarray  # grid index j of each frame (t_j <= t < t_{j+1}), clipped
    offset: np.ndarray  # t - t_j
    span: np.ndarray  # t_{j+1} - t_j (1 where the frame takes a grid value as it is)
    on_grid: np.ndarray  # bool: the frame takes x_j itself (on a grid point, or past an end)
    right: np.ndarray  # grid index j + 1 of each frame, clipped to the grid
    counts: np.ndarray  # frames per trial

    @staticmethod
    def of(times: list[np.ndarray], grid_s: np.ndarray) -> FrameSampler:
        """Locate the frames ``times`` (one array per trial) on ``grid_s`` (increasing)."""
        t = np.concatenate(times) if times else np.zeros(0)
        n = grid_s.size
        j = np.searchsorted(grid_s, t, side="right") - 1  # last grid point <= t
        below, above = j < 0, j >= n - 1
        j = np.clip(j, 0, n - 1)
        exact = grid_s[j] == t
        last = np.where(above, n - 1, j)  # past the end: the last grid value
        j = np.where(below, 0, last)  # before the start: the first grid value
        on_grid = below | above | exact
        nxt = np.minimum(j + 1, n - 1)
        span = np.where(on_grid, 1.0, grid_s[nxt] - grid_s[j])
        offset = np.where(on_grid, 0.0, t - grid_s[j])
        counts = np.array([a.size for a in times], int)
        bounds = np.concatenate([[0], np.cumsum(counts)]).astype(int)
        return FrameSampler(n, bounds, j, offset, span, on_grid, nxt, counts)

    def values(self, x: np.ndarray, column: np.ndarray) -> np.ndarray:
        """Every trial's frames read off ``x`` (grid x runs), trial i from column
        ``column[i]``, concatenated in trial order (:meth:`split` cuts them apart)."""
        if self.bounds.size < 2:
            return np.zeros(0)
        # flat indices into the C-ordered (grid x runs) array: one take per end
        n_cols = x.shape[1]
        col = np.repeat(np.asarray(column, int), self.counts)
        flat = np.ascontiguousarray(x).ravel()
        x0 = flat.take(self.left * n_cols + col)
        x1 = flat.take(self.right * n_cols + col)
        slope = (x1 - x0) / self.span
        return np.where(self.on_grid, x0, slope * self.offset + x0)

    def split(self, flat: np.ndarray) -> list[np.ndarray]:
        """``flat`` (frames of every trial, concatenated) as one view per trial."""
        b = self.bounds.tolist()
        return [flat[lo:hi] for lo, hi in pairwise(b)]

    def curves(self, x: np.ndarray, column: np.ndarray) -> list[np.ndarray]:
        """Each trial's frames read off ``x`` (grid x runs), trial i from column ``column[i]``."""
        return self.split(self.values(x, column)) if self.bounds.size >= 2 else []
