"""The contact angles the controller uses: each wheel's estimate through an alpha-beta filter.

The estimator's angles carry the noise of the suspension rates, differenced from
quantized angle sensors between ticks, and unfiltered that noise made the wheels
fight.  A plain low-pass holds it back but lags: where a slope changes steadily,
as it does along a hill, the filtered angle trails the true one, and the wheels'
speeds with it.  An alpha-beta filter (a level and a trend per wheel, of the form
a constant-velocity Kalman filter takes in its steady state, its two gains chosen
by the closed loop's slip rather than by noise figures) follows a steady change
without that lag, and its one-tick-ahead value (level + trend) is the angle over
the tick that the commands act on.  An edge is not a steady change: where the
innovation jumps past ``gate`` the trend restarts from zero, so that a step's face
does not send it overshooting.  A non-finite value is not a measurement: that
channel is predicted (level + trend) instead.

numpy only; one instance per policy, `reset` at each episode.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


class AlphaBetaFilter:
    """Level and trend per channel; `update` returns the level a tick ahead.

    Args:
        size: the number of channels (one per wheel).
        smoothing: share of each tick's innovation the level takes (alpha, in (0, 1]).
        trend_gain: share of it the trend takes, per tick (beta, in [0, 1]; 0: a plain
            low-pass).
        gate: an innovation beyond this (the channel's unit) restarts that channel's trend
            from zero.

    Raises:
        ValueError: a gain out of its range, or a gate that is not positive.
    """

    def __init__(self, size: int, smoothing: float, trend_gain: float, gate: float) -> None:
        if not 0.0 < smoothing <= 1.0 or not 0.0 <= trend_gain <= 1.0 or not gate > 0.0:
            raise ValueError(f"need 0 < smoothing <= 1, 0 <= trend_gain <= 1 and gate > 0, got "
                             f"{smoothing!r}, {trend_gain!r} and {gate!r}")
        self.smoothing, self.trend_gain, self.gate = smoothing, trend_gain, gate
        self.level = np.zeros(size)
        """(size,): the filtered value now."""
        self.trend = np.zeros(size)
        """(size,): its change per tick."""

    def reset(self) -> None:
        """Start again from zero, with no trend."""
        self.level[:] = 0.0
        self.trend[:] = 0.0

    def update(self, measured: NDArray[np.float64]) -> NDArray[np.float64]:
        """One tick's ``measured`` values in; returns the level a tick ahead (level + trend).
        A non-finite value leaves its channel on its prediction."""
        predicted = self.level + self.trend
        innovation = np.where(np.isfinite(measured), measured - predicted, 0.0)
        self.level = predicted + self.smoothing * innovation
        self.trend = np.where(np.abs(innovation) > self.gate, 0.0,
                              self.trend + self.trend_gain * innovation)
        return self.level + self.trend
