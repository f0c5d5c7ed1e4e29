"""Bounded numeric buffers of the twin hub: a ring of rows (time- or depth-indexed) and the
depth binner that turns time frames into a depth-based log. NaN in a row means "absent"."""

from __future__ import annotations

import math

import numpy as np


class Ring:
    """The last `capacity` rows (index, values[n_columns]) in arrival order; the index (time [s]
    or depth [m]) must not decrease from one row to the next."""

    def __init__(self, capacity: int, n_columns: int):
        if capacity < 1:
            raise ValueError(f"ring capacity = {capacity!r}: must be >= 1")
        self._index = np.empty(capacity)
        self._values = np.full((capacity, n_columns), np.nan)
        self._next = 0
        self.size = 0

    @property
    def capacity(self) -> int:
        return self._index.size

    @property
    def last_index(self) -> float | None:
        return float(self._index[self._next - 1]) if self.size else None

    def append(self, index: float, row: np.ndarray) -> None:
        i = self._next
        self._index[i], self._values[i] = index, row
        self._next = (i + 1) % self.capacity
        self.size = min(self.size + 1, self.capacity)

    def append_keeping(self, index: float, row: np.ndarray, low: float) -> None:
        """append, doubling the capacity first if the row it would overwrite (the oldest) has an
        index >= low: every row from low on is kept, however fast they come."""
        if self.size == self.capacity and self._index[self._next] >= low:
            order = np.arange(self._next, self._next + self.size) % self.capacity
            self._index = np.concatenate([self._index[order], np.empty(self.capacity)])
            self._values = np.concatenate([self._values[order], np.full(self._values[order].shape, np.nan)])
            self._next = self.size
        self.append(index, row)

    def since(self, low: float) -> tuple[np.ndarray, np.ndarray]:
        """(index, values) of the rows with index >= low, oldest first (copies)."""
        order = np.arange(self._next - self.size, self._next) % self.capacity
        start = int(np.searchsorted(self._index[order], low, side="left"))
        chosen = order[start:]
        return self._index[chosen], self._values[chosen]


class DepthBinner:
    """A mud log's depth index from time frames: the mean of each column over the frames in
    which the hole deepened, one row per depth step [m], stamped at the last step edge the
    hole passed. Frames without progress (off bottom, connections, reaming) are left out."""

    def __init__(self, step_m: float, n_columns: int):
        self.step_m = step_m
        self._sum = np.zeros(n_columns)
        self._count = np.zeros(n_columns)
        self._last_depth: float | None = None
        self._next_edge = math.inf

    def _edge_below(self, depth_m: float) -> float:
        return round(math.floor(depth_m / self.step_m + 1e-9) * self.step_m, 9)

    def add(self, hole_depth_m: float, row: np.ndarray) -> tuple[float, np.ndarray] | None:
        """Take one frame; (depth [m], mean row) when the hole passed a step edge, else None."""
        if self._last_depth is None:
            self._last_depth = hole_depth_m
            self._next_edge = self._edge_below(hole_depth_m) + self.step_m
            return None
        if hole_depth_m <= self._last_depth:
            return None
        self._last_depth = hole_depth_m
        present = ~np.isnan(row)
        self._sum[present] += row[present]
        self._count[present] += 1
        if hole_depth_m < self._next_edge - 1e-9 * self.step_m:
            return None
        with np.errstate(invalid="ignore", divide="ignore"):
            mean = np.where(self._count > 0, self._sum / self._count, np.nan)
        edge = self._edge_below(hole_depth_m)
        self._sum[:] = 0.0
        self._count[:] = 0.0
        self._next_edge = edge + self.step_m
        return edge, mean
