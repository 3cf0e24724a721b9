"""Episode metrics, computed from the ``info`` stream (and, for estimators, their estimates).

Definitions (per episode):

* slip per metre: Σ over wheels of ∫|slip_velocity| dt, divided by the distance
  travelled (m of slip per m driven);
* energy per metre: motor energy (`RoverSim.run`: Σ |τ̄·ω̄| Δt over the wheels and
  control steps, of each step's mean torque and speed) divided by the distance, J/m;
* terrain-profile RMSE: the estimated wheel-centre path against the true one
  (`Terrain.wheel_centre_path`), over the stretch the front wheel profiled
  (from its start position to the end of the profile), both sides pooled, m;
* rut RMSE (soil only): the same estimate against the path the front wheels'
  centres actually took, sunk into the soil: the rut the wheels behind run in;
* localization RMSE: the middle wheels' estimated x against the true one, over
  every step, both sides pooled, m;
* contact-angle RMSE: the contact angles the contact-angle controller used
  against the true ones (``info["contact_angle"]``) at each observation, every
  wheel in contact, pooled, rad;
* time to goal: simulated seconds until the goal line (successful episodes);
* peak wheel torque and peak normal force: the largest |τ| (N·m, mean over a
  control step) and contact normal force (N) of any wheel: damage proxies;
* cost of transport: the motor energy over m·g·distance (-), the rover's mass m
  and gravity g: energy per metre made comparable across rovers and planets;
* deceleration share: where the terrain asks the middle and rear wheels to slow
  down (the oracle's speed at the policy's own state, `DECELERATION_ASKED` below
  nominal or more), the slowing the policy commanded there as a share of the
  slowing asked: Σ (ω_nominal − ω_commanded)⁺ / Σ (ω_nominal − ω_oracle)⁺ (the
  paper's Fig. 10 reading: SMAC's decelerations reached about 30 % of those
  needed on sand; 1 for the oracle, 0 for uniform speed; NaN where none was asked);
* on soil (``info["sinkage"]``, the depth below the soil surface at the end of
  each step): peak sinkage, the deepest any wheel went, m; mean sinkage, over
  the steps and wheels on the soil (a wheel on a rigid obstacle or in the air
  reads 0 and is left out), m; and the dug-in share, the share of the steps at
  which some wheel is deeper than `DIG_IN_DEPTH`.
"""


from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

#: A wheel deeper than this has dug itself in, m: about twice the rover's static sinkage on
#: the slack sand (17 mm), which only a slipping wheel's slip-sinkage reaches.
DIG_IN_DEPTH = 0.03
#: The oracle asks a wheel to decelerate where its speed is this share below nominal or more.
DECELERATION_ASKED = 0.05


def slip_per_meter(infos: Sequence[dict[str, Any]], dt: float) -> float:
    """Σ over wheels of ∫|slip_velocity| dt over the episode, per metre travelled."""
    slip = sum(float(np.abs(info["slip_velocity"]).sum()) for info in infos) * dt
    return slip / max(infos[-1]["distance_travelled"], 1e-9)


def energy_per_meter(infos: Sequence[dict[str, Any]]) -> float:
    """Motor energy over the episode, J per metre travelled."""
    return sum(info["energy"] for info in infos) / max(infos[-1]["distance_travelled"], 1e-9)


def time_to_goal(infos: Sequence[dict[str, Any]], dt: float) -> float:
    """Seconds to the goal line, or NaN if the episode did not reach it."""
    return len(infos) * dt if infos[-1]["is_success"] else float("nan")


def peak_wheel_torque(infos: Sequence[dict[str, Any]]) -> float:
    """Largest |wheel torque| of the episode, N·m."""
    return float(max(np.abs(info["wheel_torque"]).max() for info in infos))


def peak_normal_force(infos: Sequence[dict[str, Any]]) -> float:
    """Largest wheel contact normal force of the episode, N."""
    return float(max(info["contact_normal_force"].max() for info in infos))


def cost_of_transport(infos: Sequence[dict[str, Any]], mass: float, gravity: float) -> float:
    """Motor energy over m·g·distance travelled (-): ``mass`` kg, ``gravity`` m/s²."""
    distance = max(infos[-1]["distance_travelled"], 1e-9)
    return sum(info["energy"] for info in infos) / (mass * gravity * distance)


def deceleration_share(commanded: ArrayLike, ideal: ArrayLike, nominal: float,
                       wheels: Sequence[int]) -> float:
    """The slowing commanded as a share of the slowing asked, where it was asked.

    Args:
        commanded, ideal: (steps, wheels) wheel speeds, the policy's and the oracle's at the
            same states (any unit, e.g. the normalized action).
        nominal: the nominal speed in that unit.
        wheels: the columns that count (the middle and rear wheels).
    """
    commanded = np.asarray(commanded, dtype=np.float64)[:, list(wheels)]
    ideal = np.asarray(ideal, dtype=np.float64)[:, list(wheels)]
    asked = ideal < (1.0 - DECELERATION_ASKED) * nominal
    wanted = float(np.sum((nominal - ideal)[asked]))
    if not wanted > 0.0:
        return float("nan")
    return float(np.sum(np.maximum(nominal - commanded, 0.0)[asked])) / wanted


def _sinkages(infos: Sequence[dict[str, Any]]) -> NDArray[np.float64]:
    return np.array([info["sinkage"] for info in infos], dtype=np.float64)


def peak_sinkage(infos: Sequence[dict[str, Any]]) -> float:
    """The deepest any wheel sank in the episode, m."""
    return float(_sinkages(infos).max())


def mean_sinkage(infos: Sequence[dict[str, Any]]) -> float:
    """Mean sinkage of the wheels on the soil, over steps and wheels, m (NaN if none ever was)."""
    sinkage = _sinkages(infos)
    on_soil = sinkage[sinkage > 0.0]
    return float(on_soil.mean()) if len(on_soil) else float("nan")


def dig_in_share(infos: Sequence[dict[str, Any]], depth: float = DIG_IN_DEPTH) -> float:
    """The share of the steps at which some wheel is deeper than ``depth`` m."""
    return float(np.mean(_sinkages(infos).max(axis=1) > depth))


def profile_rmse(
    estimated: Sequence[tuple[NDArray, NDArray]],
    true: Sequence[tuple[NDArray, NDArray]],
    x_from: Sequence[float],
) -> float:
    """RMSE (m) of estimated paths against true ones, pooled over sides.

    Args:
        estimated: per side, the estimated path ``(x, z)``.
        true: per side, the true path ``(x, z)``, densely sampled.
        x_from: per side, where the comparison starts (the front wheel's start).
    """
    errors = []
    for (x, z), (tx, tz), start in zip(estimated, true, x_from, strict=True):
        keep = x >= start
        errors.append(z[keep] - np.interp(x[keep], tx, tz))
    pooled = np.concatenate(errors)
    return float(np.sqrt(np.mean(pooled**2))) if len(pooled) else float("nan")


def travelled_path(centres: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A wheel centre's path ``(x, z)`` from its positions (steps, 3), m, ordered by x (for
    `profile_rmse`; a wheel that rocked back in place adds samples, not a loop)."""
    centres = np.asarray(centres, dtype=np.float64)
    order = np.argsort(centres[:, 0], kind="stable")
    return centres[order, 0], centres[order, 2]


def rmse(errors: ArrayLike) -> float:
    """Root mean square of a sequence of errors."""
    values = np.asarray(errors, dtype=np.float64)
    return float(np.sqrt(np.mean(values**2))) if len(values) else float("nan")


def finite(values: ArrayLike) -> NDArray[np.float64]:
    """The finite entries of ``values``, flattened (NaN marks a quantity that did not exist)."""
    values = np.asarray(values, dtype=np.float64).ravel()
    return values[np.isfinite(values)]


def ci95(values: Sequence[float]) -> float:
    """Half-width of the 95 % confidence interval of the mean (Student t; 0 for one value)."""
    values = np.asarray(values, dtype=np.float64)
    n = len(values)
    if n < 2:
        return 0.0
    return float(_T95[min(n - 1, len(_T95)) - 1] * values.std(ddof=1) / np.sqrt(n))


# two-sided 95 % Student t quantiles for 1..30 degrees of freedom (then ~normal)
_T95 = (12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179,
        2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064,
        2.060, 2.056, 2.052, 2.048, 2.045, 2.042, 1.960)


def deviation(values: Sequence[float], reference: Sequence[float],
              tolerance: float = 0.05) -> tuple[float, bool]:
    """How far the mean of ``values`` lies from the mean of ``reference``, and whether that
    is within the tolerance.

    Returns the relative deviation (mean − reference mean) / reference mean, and
    whether the absolute difference is at most ``tolerance`` times the reference's
    mean or the 95 % CI of the difference of the two means (their `ci95`
    half-widths added in quadrature), whichever is wider.  The convergence study's
    rule (``baselines/convergence.py``).
    """
    mean, ref = float(np.mean(values)), float(np.mean(reference))
    ci = float(np.hypot(ci95(values), ci95(reference)))
    within = abs(mean - ref) <= max(tolerance * abs(ref), ci)
    return ((mean - ref) / ref if ref else float("nan")), bool(within)


def iqm(values: ArrayLike) -> float:
    """Interquartile mean: the mean of the middle 50 % of ``values`` (all of them pooled),
    Agarwal et al. 2021's summary of a few training runs.  Sorted, a quarter is cut off each
    end; where a quarter is not a whole number of values, the boundary ones count in part."""
    x = np.sort(np.asarray(values, dtype=np.float64).ravel())
    n = len(x)
    if n == 0:
        return float("nan")
    # each value covers [k, k + 1) of [0, n); keep the part of it inside [n/4, 3n/4)
    k = np.arange(n)
    weights = np.clip(np.minimum(k + 1, 0.75 * n) - np.maximum(k, 0.25 * n), 0.0, 1.0)
    return float(np.sum(weights * x) / np.sum(weights))


def stratified_bootstrap_ci(
    scores: ArrayLike, statistic: Any = iqm, repetitions: int = 2000, confidence: float = 0.95,
    rng: np.random.Generator | None = None,
) -> tuple[float, float]:
    """Percentile bootstrap CI of ``statistic`` over runs, stratified by task.

    ``scores``: (runs, tasks), e.g. training seeds × courses.  Each repetition
    resamples the runs with replacement within every task independently (Agarwal et
    al. 2021, "Deep RL at the edge of the statistical precipice") and applies
    ``statistic`` to the resampled (runs, tasks) array.
    """
    scores = np.asarray(scores, dtype=np.float64)
    if scores.ndim == 1:
        scores = scores[:, None]
    rng = np.random.default_rng(0) if rng is None else rng
    runs, tasks = scores.shape
    picks = rng.integers(0, runs, size=(repetitions, runs, tasks))
    samples = scores[picks, np.arange(tasks)]  # (repetitions, runs, tasks)
    values = np.array([statistic(sample) for sample in samples])
    tail = 100 * (1 - confidence) / 2
    return float(np.percentile(values, tail)), float(np.percentile(values, 100 - tail))
