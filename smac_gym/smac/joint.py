"""Joint terrain–position estimation: a Rao-Blackwellised particle filter per side.

The paper's third hypothesis (Strupler et al. 2012, section VII): SMAC builds its
profile from the belief's maximum alone, so a localization error is written into
the map for good, and the map then misleads the localization.  Here each particle
is one hypothesis of the middle wheel's whole path, and carries the profile that
path implies (the front wheel's points laid from its own positions): given the
path, the profile is known, which is what makes the filter Rao-Blackwellised
(as FastSLAM's particles carry their maps).  A wrong path is weighed out by the
rear wheel's heights on its own profile, and its profile goes with it.

Each control tick, per side:

1. predict: every particle moves by the tick's displacement (the encoder's or
   the ground-speed sensor's, chosen as by `SMACEstimator`), drawn from the
   same slip mixture as the grid filter's motion kernel (no slip plateau for a
   measured displacement);
2. weigh: the rear wheel's height mismatch on the particle's own profile (the
   grid filter's sensor model, paper eq. 8), in log space;
3. resample (systematic) when the effective sample size falls below half;
4. extend each particle's profile with the front wheel centre seen from its
   own position, smoothed by the same local line fit.

The estimate the controller reads is the posterior mean: the weighted mean
position and the weighted mean profile.  Pure numpy on (particles × cells)
arrays, the same cost with or without numba.  Its random draws come from a
generator seeded at each reset from ``seed`` and the episode's first reading, so
an episode is reproducible.  Of `SMACParams`, the slip plateau's sigmoid edge
(``slip_edge``: the draws are uniform on the plateau) and ``front_term`` are not
used.
"""

from __future__ import annotations

import math
import zlib
from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.geometry import SIDES
from smac_gym.rover.kinematics import SuspensionKinematics, Vec2
from smac_gym.smac.estimator import SMACEstimator, SMACParams
from smac_gym.smac.terrain_profile import SLOPE_BASE, TerrainProfile

#: Particles per side.
PARTICLES = 64


class ParticleProfiles:
    """One side's particles: middle-wheel positions, weights and a profile each.

    The profiles share one grid (``x0``, ``step``) and are rows of one array;
    particle ``i`` knows its first ``n[i]`` cells.

    Args:
        profile: the start profile every particle begins with (flat under the rover).
        x: the middle wheel's start position, m.
        count: how many particles.
        smoothing: front-wheel points in the local line fit (1: none).
        rng: the generator of the motion draws and the resampling.
    """

    def __init__(self, profile: TerrainProfile, x: float, count: int, smoothing: int,
                 rng: np.random.Generator) -> None:
        self.x0, self.step = profile.x0, profile.step
        self.rng = rng
        known = profile.z
        self.z = np.empty((count, max(4 * len(known), 1024)))
        self.z[:, : len(known)] = known
        self.n = np.full(count, len(known))
        self.last_x = np.full(count, profile.end)
        self.x = np.full(count, float(x))
        self.log_w = np.zeros(count)
        self._weights: NDArray[np.float64] | None = None
        self._rows = np.arange(count)
        self._k = max(1, int(round(SLOPE_BASE / self.step)))
        self._ring_x = np.zeros((count, max(1, smoothing)))
        self._ring_z = np.zeros((count, max(1, smoothing)))
        self._sums = np.zeros((4, count))  # Σu, Σz, Σu², Σuz of the ring, u = x − x0
        self._fitted = 0

    @property
    def weights(self) -> NDArray[np.float64]:
        """Normalised weights (computed once per change of the log-weights)."""
        if self._weights is None:
            w = np.exp(self.log_w - self.log_w.max())
            self._weights = w / w.sum()
        return self._weights

    # -------------------------------------------------------------- the profiles
    def heights(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Each particle's profile height at its own ``x[i]``, m, interpolated on its known
        cells (x lies behind the front wheel, where the profile is known; a read past a
        particle's end holds its last height)."""
        u = (x - self.x0) / self.step
        i = np.minimum(np.maximum(u.astype(np.int64), 0), self.n - 2)
        flat, at = self.z.reshape(-1), self._rows * self.z.shape[1] + i
        lo = flat[at]
        return lo + (flat[at + 1] - lo) * np.minimum(np.maximum(u - i, 0.0), 1.0)

    def _smooth(self, x: NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
        """`LocalLineFit` on every particle's last points at once: each new point's height
        replaced by the least-squares line through the last ``smoothing`` points (running
        sums over a ring of them)."""
        size = self._ring_x.shape[1]
        slot = self._fitted % size
        u = x - self.x0
        if self._fitted >= size:  # the oldest point leaves the fit
            old_u, old_z = self._ring_x[:, slot], self._ring_z[:, slot]
            self._sums -= (old_u, old_z, old_u * old_u, old_u * old_z)
        self._ring_x[:, slot], self._ring_z[:, slot] = u, z
        self._sums += (u, z, u * u, u * z)
        self._fitted += 1
        count = min(self._fitted, size)
        if count < 3:
            return z
        su, sz, suu, suz = self._sums / count
        sxx = suu - su * su
        sxz = suz - su * sz
        still = sxx < 1e-12  # the front wheel standing still: the mean
        return sz + np.where(still, 0.0, sxz / np.where(still, 1.0, sxx)) * (u - su)

    def add(self, x: NDArray[np.float64], z: NDArray[np.float64]) -> None:
        """Extend each particle's profile to its point (x[i], z[i]), as `TerrainProfile.add`.

        Whole rows at a time: a cell written past a particle's new end is not known, and
        is written again when the profile reaches it."""
        z = self._smooth(x, z)
        rows, n = self._rows, self.n
        last = n - 1
        end_x = self.x0 + last * self.step
        end_z = self.z[rows, last]
        back = x <= self.last_x
        # climbing in place (a point within the last cell): the last height
        self.z[rows, last] = np.where(back & (x > end_x - self.step), z, end_z)
        new_n = np.where(back, n, ((x - self.x0) / self.step).astype(np.int64) + 1)
        grown = int((new_n - n).max())
        while int(n.max()) + grown + 2 > self.z.shape[1]:  # every row is written to n + grown
            self.z = np.concatenate([self.z, np.empty_like(self.z)], axis=1)
        if grown > 0:
            run = np.where(back, 1.0, x - end_x)
            rate = np.where(back, 0.0, (z - end_z) / np.where(run > 0.0, run, 1.0))
            for j in range(grown):  # usually one or two cells
                column = n + j
                self.z[rows, column] = end_z + rate * (self.x0 + self.step * column - end_x)
            self.n = new_n
        self.last_x = np.where(back, self.last_x, x)

    # -------------------------------------------------------------- the filter
    def predict(self, distance: float, sigma: float, p_slip: float) -> None:
        """Move every particle by a draw of the displacement: N(d, σ²), or with probability
        ``p_slip`` uniform between 0 and d (the slip plateau)."""
        count = len(self.x)
        moved = distance + sigma * self.rng.standard_normal(count)
        if p_slip > 0.0:
            slips = self.rng.random(count) < p_slip
            if slips.any():
                moved[slips] = distance * self.rng.random(int(slips.sum()))
        self.x += moved

    def correct(self, front: Vec2, rear: Vec2, sigma: float) -> None:
        """Weigh each particle by the rear wheel's height mismatch on its own profile,
        resample if the weights have degenerated, then extend each profile with the front
        wheel centre seen from the particle's position."""
        middle = self.heights(self.x)
        residual = (self.heights(self.x + rear[0]) - middle - rear[1]) / sigma
        self.log_w -= 0.5 * residual * residual
        self.log_w -= self.log_w.max()
        self._weights = None
        index = self._resample_index()
        if index is not None:
            self.x, self.n, self.last_x = self.x[index], self.n[index], self.last_x[index]
            self.z = self.z[index]
            self._ring_x, self._ring_z = self._ring_x[index], self._ring_z[index]
            self._sums = self._sums[:, index]
            self.log_w = np.zeros(len(index))
            self._weights = None
            middle = middle[index]
        self.add(self.x + front[0], middle + front[1])

    def _resample_index(self) -> NDArray[np.int64] | None:
        """Systematic resampling's draw when the effective sample size is below half."""
        w = self.weights
        count = len(w)
        if 1.0 / float(w @ w) >= 0.5 * count:
            return None
        positions = (self.rng.random() + np.arange(count)) / count
        return np.minimum(np.searchsorted(np.cumsum(w), positions), count - 1)

    def mean_profile(self, weights: NDArray[np.float64]) -> TerrainProfile:
        """The ``weights``' mean of the particles' profiles, up to the furthest known end:
        past a particle's own end, its profile is extrapolated with its last
        `SLOPE_BASE`'s slope, as `TerrainProfile` extrapolates."""
        start, end = int(self.n.min()), int(self.n.max())
        mean = np.empty(end)
        mean[:start] = weights @ self.z[:, :start]
        if end > start:  # the frontier, where the particles' ends differ
            flat, width = self.z.reshape(-1), self.z.shape[1]
            last = self.n - 1
            back = np.maximum(last - self._k, 0)
            end_z = flat[self._rows * width + last]
            slope = (end_z - flat[self._rows * width + back]) / (np.maximum(last - back, 1)
                                                                 * self.step)
            columns = np.arange(start, end)
            ahead = columns[None, :] - last[:, None]
            known = np.minimum(columns[None, :], last[:, None])
            frontier = np.where(ahead > 0, end_z[:, None] + slope[:, None] * self.step * ahead,
                                flat[(self._rows * width)[:, None] + known])
            mean[start:] = weights @ frontier
        return TerrainProfile(self.x0, mean, self.step)


class JointEstimator(SMACEstimator):
    """`SMACEstimator`'s readings and interface, with a particle filter per side over the
    middle wheel's path and the profile together (`ParticleProfiles`).

    ``profiles`` holds each side's posterior-mean profile and `position` the
    posterior-mean position, refreshed every tick; ``localizers`` is not used.
    Args as `SMACEstimator` (repeated, typed, rather than passed through), plus
    ``particles`` (per side) and ``seed`` (with the episode's first reading, it seeds
    the draws at each reset).
    """

    def __init__(
        self,
        kinematics: SuspensionKinematics,
        wheel_radius: float,
        obs_slices: dict[str, slice],
        suspension_names: list[str],
        params: SMACParams | None = None,
        max_roll: float | None = None,
        sensors: Sequence[str] = (),
        dt: float | None = None,
        particles: int = PARTICLES,
        seed: int = 0,
    ) -> None:
        super().__init__(kinematics, wheel_radius, obs_slices, suspension_names, params,
                         max_roll, tuple(sensors), dt)
        if particles < 1:
            raise ValueError(f"particles must be at least 1, not {particles}")
        self.particle_count = int(particles)
        self.seed = seed
        self.particles: dict[str, ParticleProfiles] = {}
        self._positions: dict[str, float] = {}

    def reset(self, observation: NDArray, body_x: float, body_z: float) -> None:
        """As `SMACEstimator.reset`; every particle starts on the flat start profile."""
        self._positions = {}
        super().reset(observation, body_x, body_z)
        # the draws differ from episode to episode, and repeat for the same first reading
        rng = np.random.default_rng([self.seed, zlib.crc32(np.asarray(observation).tobytes())])
        for side in SIDES:
            self.particles[side] = ParticleProfiles(
                self.profiles[side], self.localizers[side].map, self.particle_count,
                self.params.smoothing, rng)
            self._refresh(side)

    def _refresh(self, side: str) -> None:
        cloud = self.particles[side]
        weights = cloud.weights
        self._positions[side] = float(weights @ cloud.x)
        self.profiles[side] = cloud.mean_profile(weights)

    def _predict(self, side: str, distance: float, measured: bool) -> None:
        p = self.params
        sigma = p.sigma_motion + p.sigma_motion_rel * abs(distance)
        cloud = self.particles[side]
        cloud.predict(distance, sigma, 0.0 if measured else p.p_slip)
        self._positions[side] = float(cloud.weights @ cloud.x)

    def _correct(self, side: str, front: Vec2, rear: Vec2) -> None:
        self.particles[side].correct(front, rear, self.params.sigma_rear)
        self._refresh(side)

    def position(self, side: str) -> float:
        """The middle wheel's estimated x (the particles' weighted mean), m."""
        if side not in self._positions:  # during the grid filter's reset
            return super().position(side)
        return self._positions[side]

    def belief(self, side: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The particles' weights binned on the profile's grid: (cell x, probability)."""
        cloud = self.particles[side]
        lo = math.floor((cloud.x.min() - cloud.x0) / cloud.step) - 2
        hi = math.ceil((cloud.x.max() - cloud.x0) / cloud.step) + 3
        edges = cloud.x0 + cloud.step * (np.arange(lo, hi + 1) - 0.5)
        probability, _ = np.histogram(cloud.x, bins=edges, weights=cloud.weights)
        return edges[:-1] + 0.5 * cloud.step, probability
