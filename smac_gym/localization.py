"""Markov (grid Bayes) localization of a middle wheel along its profile (SMAC eqs. 5–8).

    Bel'(x_t) = η · p(z_t | x_t) · Σ p(x_t | u, x_{t−1}) · Bel(x_{t−1})

The algorithm is two pure functions on arrays, `predict` (a one-sided discrete
convolution, no wrap-around: the rover does not drive in circles) and `update`
(multiply by a likelihood given in log space, normalise with log-sum-exp).  The
models are separate: `motion_kernel` (the paper's slip mixture) and
`sensor_log_likelihood` (rear and front wheel heights predicted from the
profile).  `MarkovLocalizer` is the thin stateful wrapper: a belief on a window
of cells that follows the estimate.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from smac_gym.profiler import TerrainProfile


def motion_kernel(
    distance: float, cell: float, sigma: float, p_slip: float, edge: float
) -> tuple[int, NDArray[np.float64]]:
    """The displacement distribution of one tick, on the grid (paper eqs. 6–7).

    A mixture over the slip indicator S: with weight 1 − p_slip (no slip) a
    Gaussian N(distance, sigma²); with weight p_slip (slip) a plateau from 0 to
    ``distance`` with sigmoid edges of width ``edge``: every displacement
    between standing still and moving as commanded is equally likely.

    Args:
        distance: the displacement the encoder reports, m (either sign).
        cell: grid spacing, m.
        sigma: standard deviation of the no-slip displacement, m.
        p_slip: probability of slip.
        edge: sigmoid edge width of the plateau, m.

    Returns:
        ``(first, kernel)``: the kernel's first entry is the probability of a
        displacement of ``first`` cells; the kernel sums to 1.
    """
    sign = 1.0 if distance >= 0 else -1.0
    d = abs(distance)
    reach = 4.0 * max(sigma, edge)
    first = int(math.floor(-reach / cell))
    last = int(math.ceil((d + reach) / cell))
    offsets = cell * np.arange(first, last + 1)
    gauss = np.exp(-0.5 * ((offsets - d) / sigma) ** 2)
    kernel = (1.0 - p_slip) * gauss / gauss.sum()
    if p_slip > 0:
        plateau = 1.0 / (1.0 + np.exp(-offsets / edge)) / (1.0 + np.exp((offsets - d) / edge))
        kernel += p_slip * plateau / plateau.sum()
    if sign < 0:  # driving backwards: mirror
        return -last, kernel[::-1].copy()
    return first, kernel


def predict(belief: NDArray[np.float64], first: int, kernel: NDArray[np.float64]) -> NDArray:
    """Motion update: the belief convolved with the displacement kernel, without wrap-around.

    Probability pushed past either end of the window is dropped (and the belief
    renormalised); the window is meant to be wide enough that this is nothing.
    """
    full = np.convolve(belief, kernel)  # full[i] = Σ_j belief[i − j] · kernel[j]
    start = -first  # full index of displacement 0 for cell 0
    moved = np.zeros_like(belief)
    lo, hi = max(0, -start), min(len(belief), len(full) - start)
    moved[lo:hi] = full[lo + start : hi + start]
    total = moved.sum()
    return moved / total if total > 0 else belief.copy()


def update(belief: NDArray[np.float64], log_likelihood: NDArray[np.float64]) -> NDArray:
    """Measurement update: belief × likelihood, normalised in log space (log-sum-exp)."""
    with np.errstate(divide="ignore"):
        log_posterior = np.log(belief) + log_likelihood
    peak = log_posterior.max()
    if not np.isfinite(peak):  # the measurement contradicts every cell: keep the prior
        return belief.copy()
    posterior = np.exp(log_posterior - peak)
    return posterior / posterior.sum()


def sensor_log_likelihood(
    grid: NDArray[np.float64],
    profile: TerrainProfile,
    delta_front: tuple[float, float],
    delta_rear: tuple[float, float],
    sigma_front: float,
    sigma_rear: float,
) -> NDArray[np.float64]:
    """log p(z | x) for a middle wheel at each ``grid`` x (paper eq. 8).

    The middle wheel at (x, T(x)) puts the rear wheel at (x + Δb_x, T(x) + Δb_z)
    and the front wheel at (x + Δf_x, T(x) + Δf_z); both should lie on the
    profile.  The front term applies only where T is known at x + Δf_x.
    """
    z_middle = profile.heights(grid)
    rear = profile.heights(grid + delta_rear[0]) - (z_middle + delta_rear[1])
    log_likelihood = -0.5 * (rear / sigma_rear) ** 2
    front_x = grid + delta_front[0]
    known = front_x <= profile.end
    if known.any():
        front = profile.heights(front_x[known]) - (z_middle[known] + delta_front[1])
        log_likelihood[known] -= 0.5 * (front / sigma_front) ** 2
    return log_likelihood


class MarkovLocalizer:
    """A grid belief over the middle wheel's x, on a window that follows the estimate.

    Args:
        x0: start position, m (the belief starts as a narrow Gaussian there).
        cell: grid spacing, m.
        window: width of the window, m (about 1–2 rover lengths).
        sigma_motion: no-slip displacement noise, m, plus ``sigma_motion_rel``
            times the displacement.
        sigma_motion_rel: relative displacement noise.
        p_slip: prior probability that a tick slips.
        slip_edge: sigmoid edge width of the slip plateau, m.
        sigma_start: spread of the initial belief, m.
        recentre: move the window when the estimate is this far from its centre, m.
    """

    def __init__(
        self,
        x0: float,
        cell: float = 0.004,
        window: float = 1.0,
        sigma_motion: float = 0.001,
        sigma_motion_rel: float = 0.05,
        p_slip: float = 0.1,
        slip_edge: float = 0.002,
        sigma_start: float = 0.005,
        recentre: float = 0.1,
    ) -> None:
        self.cell = cell
        self.n = int(round(window / cell)) | 1
        self.sigma_motion = sigma_motion
        self.sigma_motion_rel = sigma_motion_rel
        self.p_slip = p_slip
        self.slip_edge = slip_edge
        self.recentre_distance = recentre
        self.origin = x0 - cell * (self.n // 2)
        grid = self.grid
        belief = np.exp(-0.5 * ((grid - x0) / sigma_start) ** 2)
        self.belief = belief / belief.sum()

    @property
    def grid(self) -> NDArray[np.float64]:
        """Cell positions, m."""
        return self.origin + self.cell * np.arange(self.n)

    @property
    def mean(self) -> float:
        """Posterior mean of x, m."""
        return float(self.origin + self.cell * (np.arange(self.n) @ self.belief))

    @property
    def std(self) -> float:
        """Posterior standard deviation of x, m."""
        grid = self.grid
        mean = float(grid @ self.belief)
        return float(np.sqrt(max(((grid - mean) ** 2) @ self.belief, 0.0)))

    def predict(self, distance: float) -> None:
        """Motion update for a displacement of ``distance`` m reported by the encoder."""
        sigma = self.sigma_motion + self.sigma_motion_rel * abs(distance)
        first, kernel = motion_kernel(distance, self.cell, sigma, self.p_slip, self.slip_edge)
        self.belief = predict(self.belief, first, kernel)

    def update(self, log_likelihood: NDArray[np.float64]) -> None:
        """Measurement update with a log-likelihood on `grid`, then follow the estimate."""
        self.belief = update(self.belief, log_likelihood)
        shift = int(round((self.mean - (self.origin + self.cell * (self.n // 2))) / self.cell))
        if abs(shift) * self.cell > self.recentre_distance:
            self._shift(shift)

    def _shift(self, cells: int) -> None:
        moved = np.zeros_like(self.belief)
        if cells > 0:
            moved[:-cells] = self.belief[cells:]
        else:
            moved[-cells:] = self.belief[:cells]
        self.belief = moved / moved.sum()
        self.origin += cells * self.cell
