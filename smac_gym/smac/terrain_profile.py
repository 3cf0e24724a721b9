"""Terrain profiling (SMAC paper eqs. 1–4): the wheel-centre path z = T(x), built point by point.

`TerrainProfile` holds a path on a uniform grid.  SMAC's profiler starts it flat
under and behind the rover (paper assumption 4) and extends it with the front
wheel centre every control tick; the oracle wraps the true path in the same
class.  Beyond the last known point the path is extrapolated linearly with the
last measured slope (the controller's look-ahead); before the first it is flat.

The buffer behind the known path always holds that extrapolation, so that the
localization filter, whose cells lie on the same grid, reads T at every cell
with two array slices (`heights_on_grid`).  Scalar queries (`height`, `slope`)
are plain Python for the controller's inner loop.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: Over how much of the path's end the extrapolation slope is measured, m.
SLOPE_BASE = 0.02
#: How far past the known end the buffer holds the extrapolation, m (more than the
#: localization window reaches past the front wheel).
LOOK_AHEAD = 1.0


class TerrainProfile:
    """A wheel-centre path on a uniform grid, known from ``x0`` to `end`.

    Args:
        x0: first grid point, m.
        z: path heights on the grid, m (at least two).
        step: grid spacing, m.
    """

    def __init__(self, x0: float, z: ArrayLike, step: float) -> None:
        heights = np.asarray(z, dtype=np.float64)
        if heights.ndim != 1 or len(heights) < 2:
            raise ValueError("a profile needs at least two heights")
        self.x0 = float(x0)
        self.step = float(step)
        self._tail = int(math.ceil(LOOK_AHEAD / step))
        self._ramp = self.step * np.arange(1, self._tail + 3)
        self._z = np.empty(max(4 * len(heights), 1024) + self._tail + 2)
        self._z[: len(heights)] = heights
        self._n = len(heights)
        self._last_x = self.end
        self._refresh_tail()

    @classmethod
    def flat(cls, x_start: float, x_end: float, z: float, step: float = 0.005) -> TerrainProfile:
        """A flat path at height ``z`` from ``x_start`` to ``x_end`` (the start assumption)."""
        n = int(math.floor((x_end - x_start) / step)) + 1
        return cls(x_start, np.full(max(n, 2), z), step)

    @classmethod
    def from_samples(cls, x: ArrayLike, z: ArrayLike, step: float = 0.005) -> TerrainProfile:
        """Resample a known path (for example a terrain's true wheel-centre path)."""
        x_arr = np.asarray(x, dtype=np.float64)
        grid = np.arange(x_arr[0], x_arr[-1] + step / 2, step)
        return cls(grid[0], np.interp(grid, x_arr, np.asarray(z, dtype=np.float64)), step)

    # ---------------------------------------------------------------- building
    @property
    def end(self) -> float:
        """The last known x, m."""
        return self.x0 + (self._n - 1) * self.step

    def add(self, x: float, z: float) -> None:
        """Extend the path to the point (x, z), interpolating from the last point added.

        Points at or behind the last one added do not rewrite the path, except
        that a point within the last grid cell updates the last height (the
        front wheel climbing in place, against a step face).
        """
        if x <= self._last_x:
            if x > self.end - self.step:
                self._z[self._n - 1] = z
                self._refresh_tail()
            return
        last_z = self._z[self._n - 1]
        last_x = self.end
        n_new = int(math.floor((x - self.x0) / self.step)) + 1
        if n_new + self._tail + 2 > len(self._z):
            self._z = np.concatenate([self._z, np.empty(len(self._z))])
        if n_new > self._n:
            rate = (z - last_z) / (x - last_x)
            for i in range(self._n, n_new):  # usually one or two cells a tick
                self._z[i] = last_z + rate * (self.x0 + self.step * i - last_x)
            self._n = n_new
        self._last_x = x
        self._refresh_tail()

    def _refresh_tail(self) -> None:
        """Re-measure the end slope and write the extrapolation behind the known path."""
        n = self._n
        k = max(1, min(n - 1, int(round(SLOPE_BASE / self.step))))
        self._end_slope = float((self._z[n - 1] - self._z[n - 1 - k]) / (k * self.step))
        np.multiply(self._ramp, self._end_slope, out=self._z[n : n + self._tail + 2])
        self._z[n : n + self._tail + 2] += self._z[n - 1]

    # ---------------------------------------------------------------- queries
    @property
    def x(self) -> NDArray[np.float64]:
        """Grid positions of the known path, m."""
        return self.x0 + self.step * np.arange(self._n)

    @property
    def z(self) -> NDArray[np.float64]:
        """Known path heights, m (a copy)."""
        return self._z[: self._n].copy()

    def end_slope(self) -> float:
        """dz/dx over the last `SLOPE_BASE` of the known path."""
        return self._end_slope

    def height(self, x: float) -> float:
        """T(x), m: interpolated, extrapolated with `end_slope` past the end, flat before x0."""
        u = (x - self.x0) / self.step
        if u <= 0.0:
            return float(self._z[0])
        i = int(u)
        if i >= self._n - 1:
            return float(self._z[self._n - 1] + (x - self.end) * self._end_slope)
        z0 = self._z[i]
        return float(z0 + (self._z[i + 1] - z0) * (u - i))

    def slope(self, x: float) -> float:
        """dT/dx at ``x``, over one grid cell (the end slope past the end)."""
        u = (x - self.x0) / self.step
        i = int(u)
        if u < 0.0:
            return 0.0
        if i >= self._n - 1:
            return self._end_slope
        return float((self._z[i + 1] - self._z[i]) / self.step)

    def height_slope(self, x: float) -> tuple[float, float]:
        """`height` and `slope` at ``x`` in one look-up."""
        u = (x - self.x0) / self.step
        if u <= 0.0:
            return float(self._z[0]), 0.0
        i = int(u)
        if i >= self._n - 1:
            return float(self._z[self._n - 1] + (x - self.end) * self._end_slope), self._end_slope
        z0 = self._z[i]
        dz = self._z[i + 1] - z0
        return float(z0 + dz * (u - i)), float(dz / self.step)

    def heights_on_grid(self, first: int, count: int, offset: float) -> NDArray[np.float64]:
        """T at x = x0 + (first + j)·step + ``offset`` for j < ``count``, m.

        Two slices of the grid and one interpolation weight: the fast path for
        the localization filter, whose cells lie on this grid.  The cells must
        lie at or after x0 and at most `LOOK_AHEAD` past the known end.
        """
        shift = offset / self.step
        k = math.floor(shift)
        weight = shift - k
        lo = first + k
        if lo < 0 or lo + count + 1 > self._n + self._tail + 2:
            return self._heights_outside(lo, count, weight)
        z = self._z
        if weight == 0.0:  # on the grid: the heights themselves (a read-only view)
            view = z[lo : lo + count]
            view.flags.writeable = False
            return view
        return z[lo : lo + count] * (1.0 - weight) + z[lo + 1 : lo + count + 1] * weight

    def _heights_outside(self, lo: int, count: int, weight: float) -> NDArray[np.float64]:
        """`heights_on_grid` for cells reaching past the buffer: as `height` defines T there,
        flat before x0 and extrapolated with `end_slope` past the end (the rover reversing
        behind where its map starts, or the estimate jumping far ahead)."""
        index = lo + np.arange(count + 1)
        inside = np.clip(index, 0, self._n - 1)
        z = self._z[inside] + np.maximum(index - (self._n - 1), 0) * self.step * self._end_slope
        return z[:-1] * (1.0 - weight) + z[1:] * weight

