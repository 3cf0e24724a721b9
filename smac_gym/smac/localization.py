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

_TINY = 1e-300
#: Motion kernels are cached per displacement rounded to this, m.
KERNEL_QUANTUM = 1e-4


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
    d = abs(distance)
    reach = 4.0 * max(sigma, edge)
    first = int(math.floor(-reach / cell))
    last = int(math.ceil((d + reach) / cell))
    offsets = [cell * k for k in range(first, last + 1)]
    exp = math.exp
    # No slip: a zero-mean Gaussian on the cells, moved by d with linear interpolation
    # between the two cells around it, so the kernel's mean is exactly d at any cell size.
    shift = d / cell
    whole = int(math.floor(shift))
    frac = shift - whole
    gauss = [exp(-0.5 * ((o - whole * cell) / sigma) ** 2) for o in offsets]
    g_total = sum(gauss)
    gauss_kernel = np.array(gauss) / g_total
    kernel = (1.0 - p_slip) * (1.0 - frac) * gauss_kernel
    kernel[1:] += (1.0 - p_slip) * frac * gauss_kernel[:-1]
    if p_slip > 0:
        plateau = [1.0 / ((1.0 + exp(max(-o / edge, -700.0))) * (1.0 + exp(min((o - d) / edge,
                                                                              700.0))))
                   for o in offsets]
        kernel += np.array(plateau) * (p_slip / sum(plateau))
    if distance < 0:  # driving backwards: mirror
        return -last, kernel[::-1].copy()
    return first, kernel


def predict(belief: NDArray[np.float64], first: int, kernel: NDArray[np.float64]) -> NDArray:
    """Motion update: the belief convolved with the displacement kernel, without wrap-around.

    ``kernel[j]`` is the probability of moving ``first + j`` cells (``first`` ≤ 0
    and ``first + len(kernel) − 1`` ≥ 0, as `motion_kernel` makes them).
    Probability pushed past either end of the window is dropped, so the result
    sums to at most 1; `update` normalises.
    """
    full = np.convolve(belief, kernel)  # full[i] = Σ_j belief[i − j] · kernel[j]
    return full[-first : -first + len(belief)]


def update(belief: NDArray[np.float64], log_likelihood: NDArray[np.float64]) -> NDArray:
    """Measurement update: belief × likelihood, normalised, with the likelihood in log space.

    The likelihood is exponentiated relative to its maximum (log-sum-exp), so
    it cannot overflow; if the product then underflows everywhere, the update
    is redone fully in log space, and a measurement that contradicts every
    occupied cell leaves the prior unchanged.
    """
    peak = log_likelihood.max()
    if not np.isfinite(peak):
        return belief / belief.sum()
    posterior = belief * np.exp(log_likelihood - peak)
    total = posterior.sum()
    if total > 1e-250:
        return posterior / total
    log_posterior = np.log(np.maximum(belief, _TINY)) + log_likelihood
    posterior = np.exp(log_posterior - log_posterior.max())
    posterior[belief <= 0.0] = 0.0
    total = posterior.sum()
    return posterior / total if total > 0.0 else belief / belief.sum()


def sensor_log_likelihood(
    z_middle: NDArray[np.float64],
    z_rear: NDArray[np.float64],
    delta_rear: tuple[float, float],
    sigma_rear: float,
    front: tuple[NDArray[np.float64], tuple[float, float], float, int] | None = None,
) -> NDArray[np.float64]:
    """log p(z | x) for a middle wheel at each candidate cell (paper eq. 8).

    The middle wheel at (x, T(x)) puts the rear wheel at (x + Δb_x, T(x) + Δb_z),
    which should lie on the profile up to a Gaussian mismatch of σ_b; likewise
    the front wheel at (x + Δf_x, T(x) + Δf_z), where T is known there.

    Args:
        z_middle: T(x) at the candidate cells, m.
        z_rear: T(x + Δb_x), m.
        delta_rear: the measured Δb, m.
        sigma_rear: σ_b, m.
        front: ``(z_front, delta_front, sigma_front, known)``: T(x + Δf_x), the
            measured Δf, σ_f, and how many leading cells have T known at
            x + Δf_x (the factor is 1 for the others); None leaves the front
            factor out.
    """
    rear = (z_rear - z_middle - delta_rear[1]) / sigma_rear
    log_likelihood = -0.5 * rear * rear
    if front is not None:
        z_front, delta_front, sigma_front, known = front
        known = max(0, min(known, len(z_middle)))
        residual = (z_front[:known] - z_middle[:known] - delta_front[1]) / sigma_front
        log_likelihood[:known] -= 0.5 * residual * residual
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
        grid_origin: align the cells with a grid through this x (a profile's), m.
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
        grid_origin: float | None = None,
    ) -> None:
        self.cell = cell
        self.n = int(round(window / cell)) | 1
        self.sigma_motion = sigma_motion
        self.sigma_motion_rel = sigma_motion_rel
        self.p_slip = p_slip
        self.slip_edge = slip_edge
        self.recentre_distance = recentre
        self.origin = x0 - cell * (self.n // 2)
        if grid_origin is not None:
            self.origin = grid_origin + cell * round((self.origin - grid_origin) / cell)
        self._offsets = cell * np.arange(self.n)
        self._kernels: dict[int, tuple[int, NDArray[np.float64]]] = {}
        self._measured_kernels: dict[int, tuple[int, NDArray[np.float64]]] = {}
        self._map: float | None = None
        belief = np.exp(-0.5 * ((self.grid - x0) / sigma_start) ** 2)
        self.belief = belief / belief.sum()

    @property
    def belief(self) -> NDArray[np.float64]:
        """Probability of each cell (sums to 1)."""
        return self._belief

    @belief.setter
    def belief(self, value: NDArray[np.float64]) -> None:
        self._belief = value
        self._map = None

    @property
    def grid(self) -> NDArray[np.float64]:
        """Cell positions, m."""
        return self.origin + self._offsets

    @property
    def mean(self) -> float:
        """Posterior mean of x, m."""
        return float(self.origin + self._offsets @ self._belief)

    @property
    def std(self) -> float:
        """Posterior standard deviation of x, m."""
        grid = self.grid
        mean = float(grid @ self._belief)
        return float(np.sqrt(max(((grid - mean) ** 2) @ self._belief, 0.0)))

    @property
    def map(self) -> float:
        """The most probable x, refined between cells by a parabola through the peak, m."""
        if self._map is None:
            belief = self._belief
            i = int(belief.argmax())
            offset = 0.0
            if 0 < i < self.n - 1:
                left, peak, right = belief[i - 1], belief[i], belief[i + 1]
                curvature = left - 2.0 * peak + right
                if curvature < 0.0:
                    offset = 0.5 * (left - right) / curvature
            self._map = float(self.origin + self.cell * (i + offset))
        return self._map

    def predict(self, distance: float, measured: bool = False) -> None:
        """Motion update for a displacement of ``distance`` m reported by the encoder.

        ``measured``: the displacement was measured over the ground (a ground-speed
        sensor) rather than rolled by a wheel, so a slipping wheel does not overstate
        it: the kernel is the no-slip Gaussian alone, without the slip plateau.
        Kernels are cached by the distance rounded to `KERNEL_QUANTUM` (the
        rover repeats the same displacement tick after tick).
        """
        key = round(distance / KERNEL_QUANTUM)
        kernels = self._measured_kernels if measured else self._kernels
        cached = kernels.get(key)
        if cached is None:
            d = key * KERNEL_QUANTUM
            sigma = self.sigma_motion + self.sigma_motion_rel * abs(d)
            cached = motion_kernel(d, self.cell, sigma, 0.0 if measured else self.p_slip,
                                   self.slip_edge)
            if len(kernels) < 4096:
                kernels[key] = cached
        self.belief = predict(self._belief, *cached)

    def update(self, log_likelihood: NDArray[np.float64]) -> None:
        """Measurement update with a log-likelihood on `grid`, then follow the estimate."""
        self.belief = update(self._belief, log_likelihood)
        shift = int(self._belief.argmax()) - self.n // 2
        if abs(shift) * self.cell > self.recentre_distance:
            self._shift(shift)

    def _shift(self, cells: int) -> None:
        moved = np.zeros_like(self.belief)
        if cells > 0:
            moved[:-cells] = self.belief[cells:]
        else:
            moved[-cells:] = self.belief[:cells]
        self.origin += cells * self.cell
        self.belief = moved / moved.sum()
