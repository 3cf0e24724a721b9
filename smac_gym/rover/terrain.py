"""Courses: ground-surface height profiles along the track, one per side.

A `Terrain` is a ground profile z(x) (metres) under the left wheels and one under
the right wheels, each extruded across its half of the track.  All courses share
one x-range (`COURSE_X`) and one grid (`RESOLUTION`), so the simulator can swap
terrains in place between episodes.  The rover starts with its body at x = 0 on
flat ground at z = 0 (paper assumption 4); every course is flat on
``[COURSE_X[0], FLAT_START_END]``.

Presets (the paper's obstacles, at the research rover's scale):

=============== =============================================================
``flat``        level ground
``step``        a sharp 8 cm step up at x = 1 m
``hill``        a smooth cosine bump, 8 cm high and 0.6 m long
``smooth_step`` an 8 cm rise over a 0.3 m cosine ramp
``rocks``       irregular, asymmetric rocks: steep faces, gentle backs, and a
                different rock under each side
``random``      a procedural course of steps, bumps and ramps drawn from the
                environment's ``np_random``, independently per side half the time
=============== =============================================================

The paper's sand pool (its obstacles, rigid even on a soil ground; on a rigid
ground the same shapes):

=============== =============================================================
``brick_step``  a row of bricks laid flat on the ground, up and down: 6.5 cm
                high (a brick's thickness, the common 215 × 102.5 × 65 mm
                format), three bricks long (0.665 m with 1 cm joints)
``wooden_hill`` the ``hill``'s shape as a rigid (wooden) bump lying on the ground
``stones``      partly buried stones: rounded caps of buried ellipsoids, 3.5 to
                6 cm proud of the ground, steep where they leave the sand,
                different under each side
=============== =============================================================

On a soil ground the indoor presets' ``step`` is a rigid 8 cm ledge and the
``rocks`` are rigid; ``hill`` and ``smooth_step`` are soil.

The true wheel-centre path (the ground dilated by a disc of the wheel radius,
SMAC assumption 2) is `Terrain.wheel_centre_path`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from smac_gym.rover.checks import real
from smac_gym.rover.geometry import SIDES

#: Grid spacing of every course, m.  1 cm keeps an 8 cm step within one cell.
RESOLUTION = 0.01
#: The x-range every course covers, m.
COURSE_X = (-1.5, 8.5)
#: Courses are flat (z = 0) from COURSE_X[0] up to here, m: the start area.
FLAT_START_END = 0.6
#: Height limits of a course, m (the heightfield's fixed vertical range).
HEIGHT_RANGE = (-0.5, 1.0)
#: Where the first obstacle of a preset starts, m.
OBSTACLE_X = 1.0
#: The goal line lies this far past the end of the last obstacle, m (the rear
#: wheel is then clear of it).
GOAL_MARGIN = 0.6
#: A user profile may deviate this much from z = 0 on the start area, m: it is
#: levelled there (measured profiles are never exactly flat); more is an error.
START_TOLERANCE = 0.005
#: Past the start area, the levelling fades out over this distance, m.
START_BLEND = 0.1
#: The last goal line a course can have, m (the rover needs room past it).
LAST_GOAL_X = COURSE_X[1] - 1.0



def course_grid() -> NDArray[np.float64]:
    """The x samples shared by every course, m."""
    n = int(round((COURSE_X[1] - COURSE_X[0]) / RESOLUTION)) + 1
    return COURSE_X[0] + RESOLUTION * np.arange(n)


@dataclass(frozen=True, eq=False)
class Terrain:
    """A course: ground heights under the left and right wheels on `course_grid`.

    Attributes:
        name: preset name, or "custom".
        x: sample positions along the track, m (uniform, `RESOLUTION`).
        z_left, z_right: ground surface height under each side, m.
        goal_x: the goal line, m: an episode succeeds when the body crosses it.
        rigid_left, rigid_right: where the ground under each side is rigid
            even on a soil ground (a board, a rock, a ledge lying on the sand),
            booleans on `x`.  On rigid grounds every sample is rigid anyway.
    """

    name: str
    x: NDArray[np.float64]
    z_left: NDArray[np.float64]
    z_right: NDArray[np.float64]
    goal_x: float
    rigid_left: NDArray[np.bool_] = field(default=None)  # type: ignore[assignment]
    rigid_right: NDArray[np.bool_] = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        for side in ("rigid_left", "rigid_right"):
            if getattr(self, side) is None:
                object.__setattr__(self, side, np.zeros(len(self.x), dtype=bool))

    # ------------------------------------------------------------ constructors
    @classmethod
    def from_profile(
        cls,
        x: ArrayLike,
        z: ArrayLike,
        right: tuple[ArrayLike, ArrayLike] | None = None,
        goal_x: float | None = None,
        name: str = "custom",
        rigid: ArrayLike | None = None,
        right_rigid: ArrayLike | None = None,
    ) -> Terrain:
        """A course from ground-surface height samples (m) along the track.

        The profile is linearly interpolated onto the course grid and held at its
        end values beyond its first and last sample.

        The start area (x ≤ `FLAT_START_END`) is where the rover stands at
        reset: the profile must cover it, and be flat at z = 0 there to within
        `START_TOLERANCE` (5 mm).  Within the tolerance it is levelled: set to
        0 on the start area, the correction fading out over the next
        `START_BLEND` so that no step appears.

        Args:
            x: strictly increasing positions, m.
            z: ground heights at ``x``, m.
            right: optional ``(x, z)`` of a different profile under the right
                wheels; by default both sides get ``(x, z)``.
            goal_x: goal line, m: past the start area and past the last change of
                the profile, at most `LAST_GOAL_X`.  By default `GOAL_MARGIN`
                past the last sample where the profile changes (if that is
                beyond the course, as with measured noise that never stops
                changing: past the last one that departs from the profile's
                final height by more than `START_TOLERANCE`).
            name: a label.
            rigid: optional booleans at ``x``: where the ground is rigid on a
                soil ground (an obstacle lying on the sand); by default none
                is.  Sampled onto the course grid at the nearest sample.
            right_rigid: the same for the right profile's ``x`` (by default,
                the left's mask when the sides share a profile, else none).

        Raises:
            ValueError: NaN or infinite samples, non-increasing x, heights outside
                `HEIGHT_RANGE`; a profile that does not cover the start area,
                changes beyond the course's end (x in millimetres?) or departs
                from z = 0 on the start area by more than the tolerance (the
                message says by how much and where); a goal line that is not past
                the start and the profile's last change, or beyond `LAST_GOAL_X`.
        """
        grid = course_grid()
        z_left = _resample(grid, x, z, "left")
        z_right = z_left if right is None else _resample(grid, right[0], right[1], "right")
        changes = np.nonzero((np.abs(np.diff(z_left)) > 1e-9)
                             | (np.abs(np.diff(z_right)) > 1e-9))[0]
        last_change = float(grid[changes[-1] + 1]) if len(changes) else FLAT_START_END
        if goal_x is None:
            goal_x = max(last_change, OBSTACLE_X) + GOAL_MARGIN
            if goal_x > LAST_GOAL_X:  # noise to the end: where the profile settles instead
                far = np.nonzero((np.abs(z_left - z_left[-1]) > START_TOLERANCE)
                                 | (np.abs(z_right - z_right[-1]) > START_TOLERANCE))[0]
                last_change = float(grid[far[-1] + 1]) if len(far) else FLAT_START_END
                goal_x = max(last_change, OBSTACLE_X) + GOAL_MARGIN
                if goal_x > LAST_GOAL_X:
                    raise ValueError(
                        f"the profile changes up to x = {last_change:.2f} m, so its goal line "
                        f"({GOAL_MARGIN} m past that) would lie beyond the last one the course "
                        f"allows, x = {LAST_GOAL_X} m: pass goal_x, or end the profile earlier")
        goal_x = float(goal_x)
        if not max(FLAT_START_END, last_change) < goal_x <= LAST_GOAL_X:
            raise ValueError(
                f"goal_x = {goal_x} m must lie past the start area (x > {FLAT_START_END} m) and "
                f"past the profile's last change (x = {last_change:.2f} m), at most "
                f"{LAST_GOAL_X} m")
        rigid_left = _resample_mask(grid, x, rigid, "left")
        if right_rigid is None and right is None:
            rigid_right = rigid_left
        else:
            rigid_right = _resample_mask(grid, x if right is None else right[0], right_rigid,
                                         "right")
        return cls(name, grid, z_left, z_right, goal_x, rigid_left, rigid_right)

    @classmethod
    def preset(cls, name: str, np_random: np.random.Generator | None = None) -> Terrain:
        """One of `PRESETS`; ``random`` draws its course from ``np_random``.

        Raises:
            ValueError: an unknown name (the message lists the valid ones).
        """
        if name not in PRESETS:
            raise ValueError(f"unknown terrain {name!r}; valid presets: {', '.join(PRESETS)}")
        if name == "random":
            if np_random is None:
                raise ValueError("the 'random' terrain needs np_random (a numpy Generator)")
            return _random_course(np_random)
        x, z_left, z_right = _PROFILES[name](course_grid())
        right = None if z_right is None else (x, z_right)
        rigid = _RIGID[name](x, z_left, z_right)
        return cls.from_profile(x, z_left, right=right, name=name, rigid=rigid[0],
                                right_rigid=rigid[1])

    # ---------------------------------------------------------------- queries
    def profile(self, side: str) -> NDArray[np.float64]:
        """Ground heights under ``side`` ("left" or "right") on `x`, m."""
        if side not in SIDES:
            raise ValueError(f"side must be one of {SIDES}, got {side!r}")
        return self.z_left if side == "left" else self.z_right

    def height(self, x: ArrayLike, side: str = "left") -> NDArray[np.float64]:
        """Ground height at ``x`` (m) under ``side``, linearly interpolated, m."""
        return np.interp(x, self.x, self.profile(side))

    def wheel_centre_path(
        self, radius: float, side: str = "left", oversample: int = 4
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The path of a wheel centre rolling over ``side``: the ground dilated by a disc.

        z_c(x) = max over |u| ≤ r of z(x + u) + sqrt(r² − u²), on a grid
        ``oversample`` times finer than the course's (the simulated ground is the
        linear interpolation of the samples, so the finer grid resolves the
        tangent points on steep segments).

        Args:
            radius: wheel radius, m.
            side: "left" or "right".
            oversample: grid refinement factor.

        Returns:
            ``(x, z_c)`` in metres.
        """
        step = RESOLUTION / oversample
        x = np.arange(self.x[0], self.x[-1] + step / 2, step)
        z = np.interp(x, self.x, self.profile(side))
        reach = int(np.ceil(radius / step))
        centre = np.full_like(z, -np.inf)
        padded = np.pad(z, reach, mode="edge")
        for shift in range(-reach, reach + 1):
            u = shift * step
            if abs(u) <= radius:
                lift = np.sqrt(radius * radius - u * u)
                centre = np.maximum(centre, padded[reach + shift : reach + shift + len(z)] + lift)
        return x, centre

    @property
    def max_height(self) -> float:
        """Highest ground point of the course, m."""
        return float(max(self.z_left.max(), self.z_right.max()))


def _resample(grid: NDArray[np.float64], x: ArrayLike, z: ArrayLike, side: str) -> NDArray:
    x_arr = np.asarray(x, dtype=np.float64)
    z_arr = np.asarray(z, dtype=np.float64)
    if x_arr.ndim != 1 or x_arr.shape != z_arr.shape or len(x_arr) < 2:
        raise ValueError(f"{side} profile: x and z must be 1-D arrays of equal length ≥ 2")
    if not (np.all(np.isfinite(x_arr)) and np.all(np.isfinite(z_arr))):
        raise ValueError(f"{side} profile contains NaN or infinite values")
    if np.any(np.diff(x_arr) <= 0):
        raise ValueError(f"{side} profile: x must be strictly increasing")
    if z_arr.min() <= HEIGHT_RANGE[0] or z_arr.max() >= HEIGHT_RANGE[1]:
        raise ValueError(f"{side} profile: heights must lie within {HEIGHT_RANGE} m")
    if x_arr[0] > FLAT_START_END:
        raise ValueError(f"{side} profile starts at x = {x_arr[0]:g} m, past the start area "
                         f"(x ≤ {FLAT_START_END} m): a profile must cover the course from the "
                         "start (are its x in metres?)")
    beyond = x_arr > grid[-1]
    if beyond.any() and np.ptp(np.append(z_arr[beyond], np.interp(grid[-1], x_arr, z_arr))) > 0:
        raise ValueError(f"{side} profile changes beyond the course's end (x = {grid[-1]:g} m; "
                         f"its samples reach x = {x_arr[-1]:g} m): are its x in metres?")
    z_grid = np.interp(grid, x_arr, z_arr)
    start = grid <= FLAT_START_END
    worst = int(np.argmax(np.abs(np.where(start, z_grid, 0.0))))
    if abs(z_grid[worst]) > START_TOLERANCE:
        raise ValueError(
            f"{side} profile departs from z = 0 by {1000 * z_grid[worst]:+.1f} mm at "
            f"x = {grid[worst]:.2f} m, on the start area (x ≤ {FLAT_START_END} m) where the "
            f"rover stands at reset; up to {1000 * START_TOLERANCE:g} mm is levelled")
    return _level_start(grid, z_grid)


def _resample_mask(grid: NDArray[np.float64], x: ArrayLike, mask: ArrayLike | None,
                   side: str) -> NDArray[np.bool_]:
    """A boolean mask at ``x`` on the course grid (nearest sample; none beyond the ends)."""
    if mask is None:
        return np.zeros(len(grid), dtype=bool)
    x_arr = np.asarray(x, dtype=np.float64)
    m = np.asarray(mask)
    if m.shape != x_arr.shape or m.dtype.kind not in "bi":
        raise ValueError(f"{side} rigid mask must be booleans, one per profile sample "
                         f"({x_arr.shape}), got {m.dtype} {m.shape}")
    nearest = np.clip(np.searchsorted(x_arr, grid), 1, len(x_arr) - 1)
    nearest -= (grid - x_arr[nearest - 1]) < (x_arr[nearest] - grid)
    inside = (grid >= x_arr[0]) & (grid <= x_arr[-1])
    return (m.astype(bool)[nearest]) & inside


def _level_start(grid: NDArray[np.float64], z: NDArray[np.float64]) -> NDArray[np.float64]:
    """``z`` set to 0 on the start area, the correction fading out over `START_BLEND` after it.

    The correction past the start is the height at the start area's end,
    times a half cosine from 1 to 0: the profile stays continuous and is moved
    by at most `START_TOLERANCE`.  A profile already at 0 there is unchanged.
    """
    start = grid <= FLAT_START_END
    edge = z[start][-1]
    if not np.any(z[start]):
        return z
    levelled = z.copy()
    levelled[start] = 0.0
    fade = ~start & (grid < FLAT_START_END + START_BLEND)
    levelled[fade] -= edge * (1.0 - _cosine_ramp((grid[fade] - FLAT_START_END) / START_BLEND))
    return levelled


# ------------------------------------------------------------------ presets
def _cosine_ramp(s: NDArray[np.float64]) -> NDArray[np.float64]:
    """0 for s ≤ 0, 1 for s ≥ 1, a half cosine in between."""
    return 0.5 * (1.0 - np.cos(np.pi * np.clip(s, 0.0, 1.0)))


def _flat(x: NDArray) -> tuple[NDArray, NDArray, None]:
    return x, np.zeros_like(x), None


def _step(x: NDArray) -> tuple[NDArray, NDArray, None]:
    return x, np.where(x >= OBSTACLE_X, 0.08, 0.0), None


def _hill(x: NDArray) -> tuple[NDArray, NDArray, None]:
    half = 0.3
    s = (x - OBSTACLE_X) / (2 * half)
    return x, np.where((s > 0) & (s < 1), 0.04 * (1 - np.cos(2 * np.pi * s)), 0.0), None


def _smooth_step(x: NDArray) -> tuple[NDArray, NDArray, None]:
    return x, 0.08 * _cosine_ramp((x - OBSTACLE_X) / 0.3), None


def _rock(x: NDArray, corners: list[tuple[float, float]]) -> NDArray:
    """A rock as a polygon of (x, height) corners, relative to OBSTACLE_X."""
    cx, cz = zip(*corners, strict=True)
    return np.interp(x, OBSTACLE_X + np.array(cx), np.array(cz), left=0.0, right=0.0)


def _rocks(x: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    # Steep front faces, long gentle backs; the right side's rock is lower and later.
    left = _rock(x, [(0.0, 0.0), (0.03, 0.055), (0.07, 0.075), (0.14, 0.07), (0.30, 0.035),
                     (0.45, 0.0)])
    left += _rock(x, [(0.75, 0.0), (0.78, 0.035), (0.85, 0.04), (1.0, 0.0)])
    right = _rock(x, [(0.20, 0.0), (0.24, 0.045), (0.30, 0.05), (0.42, 0.02), (0.55, 0.0)])
    right += _rock(x, [(0.62, 0.0), (0.66, 0.06), (0.72, 0.065), (0.80, 0.04), (0.95, 0.0)])
    return x, left, right


#: The brick step: a brick's thickness, and three bricks' length with their joints, m.
BRICK_HEIGHT, BRICK_ROW = 0.065, 3 * 0.215 + 2 * 0.01


def _brick_step(x: NDArray, height: float = BRICK_HEIGHT) -> tuple[NDArray, NDArray, None]:
    on = (x >= OBSTACLE_X) & (x < OBSTACLE_X + BRICK_ROW)
    return x, np.where(on, height, 0.0), None


def brick_step(height: float) -> Terrain:
    """The ``brick_step`` preset with its bricks ``height`` m high (the climb-limit search's
    course, ``baselines/climb_limit.py``): rigid on a soil ground, named ``brick_step <cm>``.

    Raises:
        ValueError: a height that is not positive or beyond `HEIGHT_RANGE`.
    """
    height = real("brick step height (m)", height, 0.0, HEIGHT_RANGE[1])
    x, z, _ = _brick_step(course_grid(), height)
    return Terrain.from_profile(x, z, name=f"brick_step {100 * height:g} cm", rigid=z > 0.0)


def _stone(x: NDArray, start: float, length: float, proud: float, buried: float) -> NDArray:
    """A stone as an ellipsoid buried to ``buried`` m of its height: its cap, ``proud`` m high
    and ``length`` m long at the ground line, from ``start`` (relative to OBSTACLE_X)."""
    height = proud + buried  # the ellipse's semi-axis, through its centre ``buried`` down
    half = 0.5 * length / np.sqrt(1.0 - (buried / height) ** 2)  # its horizontal semi-axis
    u = (x - (OBSTACLE_X + start + 0.5 * length)) / half
    return np.maximum(height * np.sqrt(np.maximum(1.0 - u * u, 0.0)) - buried, 0.0)


def _stones(x: NDArray) -> tuple[NDArray, NDArray, NDArray]:
    # buried to about their cap's height: they leave the sand at 45°–65°
    left = _stone(x, 0.0, 0.16, 0.055, 0.04) + _stone(x, 0.55, 0.12, 0.035, 0.03)
    right = _stone(x, 0.25, 0.20, 0.045, 0.05) + _stone(x, 0.75, 0.14, 0.06, 0.035)
    return x, left, right


_PROFILES: dict[str, Callable[[NDArray], tuple[NDArray, NDArray, NDArray | None]]] = {
    "flat": _flat,
    "step": _step,
    "hill": _hill,
    "smooth_step": _smooth_step,
    "rocks": _rocks,
    "brick_step": _brick_step,
    "wooden_hill": _hill,
    "stones": _stones,
}
def _no_rigid(x: NDArray, left: NDArray, right: NDArray | None) -> tuple[NDArray, NDArray | None]:
    return np.zeros(len(x), dtype=bool), None if right is None else np.zeros(len(x), dtype=bool)


def _raised_rigid(x: NDArray, left: NDArray,
                  right: NDArray | None) -> tuple[NDArray, NDArray | None]:
    """Rigid wherever the ground is above z = 0: a rock or a ledge on the sand."""
    return left > 1e-9, None if right is None else right > 1e-9


#: On a soil ground, which presets are soil and which rigid obstacles on it:
#: the step is a rigid ledge and the rocks are rocks; hills and ramps are sand.
_RIGID: dict[str, Callable[[NDArray, NDArray, NDArray | None],
                           tuple[NDArray, NDArray | None]]] = {
    "flat": _no_rigid, "step": _raised_rigid, "hill": _no_rigid, "smooth_step": _no_rigid,
    "rocks": _raised_rigid, "brick_step": _raised_rigid, "wooden_hill": _raised_rigid,
    "stones": _raised_rigid,
}

#: Valid preset names for `Terrain.preset` and the environment's ``terrain`` option.
PRESETS: tuple[str, ...] = (*_PROFILES, "random")

#: The stretch a random course fills with features, m.
RANDOM_SPAN = (OBSTACLE_X, 5.0)


def _random_features(x: NDArray, rng: np.random.Generator) -> tuple[NDArray, NDArray]:
    """Steps, bumps and ramps one after another along RANDOM_SPAN, and where they are rigid.

    On a soil ground a sharp step and its plateau are a rigid ledge; bumps and
    ramps are soil.
    """
    z = np.zeros_like(x)
    rigid = np.zeros(len(x), dtype=bool)
    base = 0.0
    position = RANDOM_SPAN[0]
    while True:
        length = rng.uniform(0.2, 0.6)
        if position + length > RANDOM_SPAN[1]:
            break
        kind = rng.integers(3)
        height = rng.uniform(0.02, 0.08)
        s = (x - position) / length
        if kind == 0:  # sharp step up or down, then a plateau
            new_base = float(np.clip(base + rng.choice([-1.0, 1.0]) * height, -0.1, 0.2))
            z += np.where(s >= 0, new_base - base, 0.0)
            rigid |= (s >= 0) & (s < 1)
            base = new_base
        elif kind == 1:  # bump on the current level
            z += np.where((s > 0) & (s < 1), 0.5 * height * (1 - np.cos(2 * np.pi * s)), 0.0)
        else:  # smooth ramp up or down
            new_base = float(np.clip(base + rng.choice([-1.0, 1.0]) * height, -0.1, 0.2))
            z += (new_base - base) * _cosine_ramp(s)
            base = new_base
        position += length + rng.uniform(0.1, 0.4)
    return z, rigid


def _random_course(rng: np.random.Generator) -> Terrain:
    x = course_grid()
    left, left_rigid = _random_features(x, rng)
    right, right_rigid = _random_features(x, rng) if rng.random() < 0.5 else (left, left_rigid)
    return Terrain.from_profile(
        x, left, right=(x, right), goal_x=RANDOM_SPAN[1] + GOAL_MARGIN, name="random",
        rigid=left_rigid, right_rigid=right_rigid,
    )
