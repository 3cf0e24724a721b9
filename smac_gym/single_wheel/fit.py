"""Soil parameters from single-wheel measurements: bounded least squares, cross-validated.

Terramechanics practice: the pressure–sinkage and shear parameters published for
a soil (bevameter and shear-box tests) predict a wheel's pull, sinkage and
torque only roughly; the uncertain ones are identified from the wheel's own
measurements and the model then predicts other conditions.  `fit_soil` does that
for the model of `smac_gym.rover.soil`, through `steady_state`:

* the parameters of `PARAMETERS` (the shear modulus K, the slip-sinkage weight,
  the two angle-of-maximum-stress coefficients, the pressure–sinkage moduli
  k_c, k_φ as one scale, and the rim's friction angle δ) within their bounds;
  the rest (n, c, the soil's internal φ, ...) stay the starting soil's;
* the residuals of pull, sinkage and torque together, each divided by its
  measurement uncertainty (`Measurements.std`);
* a Levenberg–Marquardt search on the parameters mapped onto [0, 1] by their
  bounds (logarithmically for the scales), each step clipped to the box, from
  the starting soil and from `STARTS` − 1 more points of a fixed sequence; the
  best is kept;
* identifiability from the Jacobian at the optimum: each parameter's standard
  deviation (the inverse of JᵀJ, the residuals being in units of their
  uncertainty, scaled by the reduced χ² where it exceeds 1), and the
  correlations; a parameter whose standard deviation exceeds `UNDETERMINED` of
  its bound range, or that a correlation of more than `CORRELATED` ties to
  another, is one the data cannot determine;
* leave-one-slip-out cross-validation: fitted without one slip's rows, the
  model predicts them; the RMS of those predictions.

numpy only: for five parameters and a few dozen residuals a dense
Levenberg–Marquardt is a screen of code.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.soil import Soil
from smac_gym.single_wheel.data import FIGURES, Measurements
from smac_gym.single_wheel.model import steady_state

#: Starting points of the search: the starting soil and this many − 1 more.
STARTS = 4
#: A parameter whose standard deviation exceeds this share of its bound range is undetermined.
UNDETERMINED = 0.25
#: Two parameters correlated beyond this are not separated by the data.
CORRELATED = 0.95
#: Levenberg–Marquardt: most iterations, and the relative cost decrease that ends it
#: (with a step below 1e-6 of the box).
MAX_ITERATIONS, TOLERANCE = 100, 1e-10


@dataclass(frozen=True)
class Parameter:
    """A fitted soil parameter: its bounds, scale and how it is read from and set in a soil.

    Attributes:
        name: the name in tables and ``fit.json``.
        low, high: the bounds.
        log: searched on a logarithmic scale (a modulus, a scale factor).
        unit: for tables.
        meaning: one line for tables.
        get: its value in a soil.
        set: a soil with it set.
    """

    name: str
    low: float
    high: float
    log: bool
    unit: str
    meaning: str
    get: Callable[[Soil, Soil], float]
    set: Callable[[Soil, Soil, float], Soil]

    def to_unit(self, value: float) -> float:
        """``value`` on [0, 1] by the bounds."""
        if self.log:
            return math.log(value / self.low) / math.log(self.high / self.low)
        return (value - self.low) / (self.high - self.low)

    def from_unit(self, u: float) -> float:
        """The value at ``u`` of [0, 1]."""
        if self.log:
            return self.low * (self.high / self.low) ** u
        return self.low + u * (self.high - self.low)

    def slope(self, value: float) -> float:
        """d value / d u at ``value``."""
        return value * math.log(self.high / self.low) if self.log else self.high - self.low


def _scaled(base: Soil, soil: Soil, scale: float) -> Soil:
    return dataclasses.replace(soil, k_c=base.k_c * scale, k_phi=base.k_phi * scale)


#: The parameters `fit_soil` identifies by default.  Bounds: K over the range the
#: literature reports for sands and simulants (0.2 mm – 6 cm, Wong 2008, Ding et al.
#: 2011: 9.7–13.1 mm); the slip-sinkage weight up to Lyasko's own 1 (more would dig out
#: more soil than his argument carries away, and on the rover, where the law acts at every
#: instant, it makes the wheels hop: measured on flat ground with the simulant fitted at
#: 1.5 and 1.9, wheels lose contact and the mean slip turns negative); c₁ and c₂
#: beyond the ranges Ishigami et al. 2007 and Ding et al. 2011
#: report (0.18–0.43 and 0.10–0.41); the moduli within a factor 20 of the starting soil's;
#: the rim's friction angle δ from 10° to 45° (the shear at a smooth rim is soil on metal,
#: below the soil's internal φ of a shear-box test).
PARAMETERS = (
    Parameter("shear_modulus", 2e-4, 0.06, True, "m", "Janosi–Hanamoto shear modulus K",
              lambda base, s: s.shear_modulus,
              lambda base, s, v: dataclasses.replace(s, shear_modulus=v)),
    Parameter("slip_sinkage", 0.0, 1.0, False, "-", "slip-sinkage weight a (Lyasko: 1)",
              lambda base, s: s.slip_sinkage,
              lambda base, s, v: dataclasses.replace(s, slip_sinkage=v)),
    Parameter("max_stress_c1", 0.05, 0.6, False, "-", "θ_m = (c₁ + c₂·|s|)·θ₁: c₁",
              lambda base, s: s.max_stress_angle[0],
              lambda base, s, v: dataclasses.replace(
                  s, max_stress_angle=(v, s.max_stress_angle[1]))),
    Parameter("max_stress_c2", 0.0, 0.4, False, "-", "θ_m = (c₁ + c₂·|s|)·θ₁: c₂",
              lambda base, s: s.max_stress_angle[1],
              lambda base, s, v: dataclasses.replace(
                  s, max_stress_angle=(s.max_stress_angle[0], v))),
    Parameter("modulus_scale", 0.05, 20.0, True, "×", "k_c and k_φ × this, of the starting soil",
              lambda base, s: s.k_phi / base.k_phi, _scaled),
    Parameter("rim_friction_angle", 10.0, 45.0, False, "°", "δ, the rim–soil friction angle",
              lambda base, s: (s.friction_angle if s.rim_friction_angle is None
                               else s.rim_friction_angle),
              lambda base, s, v: dataclasses.replace(s, rim_friction_angle=v)),
)


@dataclass
class SoilFit:
    """What `fit_soil` found.

    Attributes:
        soil: the fitted soil.
        start: the soil it started from.
        parameters: the names fitted, in order.
        values: each parameter's fitted value.
        bounds: each parameter's (low, high).
        std: each parameter's standard deviation (``inf`` where the data says nothing).
        correlation: the parameters' correlation matrix, rows and columns in order.
        undetermined: the parameters the data cannot determine, each with its reason.
        at_bound: the parameters that ended on a bound.
        rms_before, rms_after: per figure of `FIGURES`, the RMS error of the
            starting and the fitted soil on all the measurements (N, m, N·m).
        predicted_before, predicted_after: per figure, the model's value at each row.
        cross_validation: per figure, the RMS error of leave-one-slip-out predictions
            (empty with fewer than three slips); ``cross_validated`` each row's prediction.
        cost: the weighted sum of squared residuals at the optimum.
    """

    soil: Soil
    start: Soil
    parameters: list[str]
    values: dict[str, float]
    bounds: dict[str, tuple[float, float]]
    std: dict[str, float]
    correlation: list[list[float]]
    undetermined: dict[str, str]
    at_bound: list[str]
    rms_before: dict[str, float]
    rms_after: dict[str, float]
    predicted_before: dict[str, NDArray[np.float64]]
    predicted_after: dict[str, NDArray[np.float64]]
    cost: float
    cross_validation: dict[str, float] = field(default_factory=dict)
    cross_validated: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    def to_dict(self) -> dict[str, object]:
        """Everything as JSON-ready values."""
        return {
            "soil": self.soil.to_dict(), "start": self.start.to_dict(),
            "parameters": self.parameters, "values": self.values,
            "bounds": {k: list(v) for k, v in self.bounds.items()},
            "std": {k: (v if math.isfinite(v) else None) for k, v in self.std.items()},
            "correlation": self.correlation, "undetermined": self.undetermined,
            "at_bound": self.at_bound, "rms_before": self.rms_before,
            "rms_after": self.rms_after, "cost": self.cost,
            "cross_validation": self.cross_validation,
            "predicted_before": {k: v.tolist() for k, v in self.predicted_before.items()},
            "predicted_after": {k: v.tolist() for k, v in self.predicted_after.items()},
            "cross_validated": {k: v.tolist() for k, v in self.cross_validated.items()},
        }


def predict(soil: Soil, measurements: Measurements) -> dict[str, NDArray[np.float64]]:
    """The model's pull (N), sinkage (m) and torque (N·m) at every measured row."""
    out = {key: np.empty(len(measurements)) for key in FIGURES}
    for rows in measurements.groups():
        state = steady_state(measurements.wheels[rows[0]], soil,
                             float(measurements.load[rows[0]]), measurements.slip[rows])
        out["drawbar_pull"][rows] = state.drawbar_pull
        out["sinkage"][rows] = state.sinkage
        out["torque"][rows] = state.torque
    return out


def _rms(predicted: dict[str, NDArray], measurements: Measurements) -> dict[str, float]:
    return {key: float(np.sqrt(np.mean((predicted[key] - measurements.values[key]) ** 2)))
            for key in FIGURES}


class _Problem:
    """The residual function on the unit box, for one set of measurements."""

    def __init__(self, measurements: Measurements, start: Soil,
                 parameters: Sequence[Parameter]) -> None:
        self.measurements, self.start, self.parameters = measurements, start, parameters

    def soil(self, u: NDArray) -> Soil:
        soil = self.start
        for p, value in zip(self.parameters, u, strict=True):
            soil = p.set(self.start, soil, p.from_unit(float(value)))
        return dataclasses.replace(
            soil, name=f"{self.start.name}_fit",
            source=f"fitted by smac_gym.single_wheel.fit to {self.measurements.source}, from "
                   f"{self.start.name} ({self.start.source})")

    def residuals(self, u: NDArray) -> NDArray[np.float64]:
        predicted = predict(self.soil(u), self.measurements)
        return np.concatenate([(predicted[key] - self.measurements.values[key])
                               / self.measurements.std[key] for key in FIGURES])

    def jacobian(self, u: NDArray, r: NDArray, step: float = 1e-2) -> NDArray[np.float64]:
        columns = []
        for i in range(len(u)):
            h = step if u[i] + step <= 1.0 else -step  # forward, inwards at the upper bound
            shifted = u.copy()
            shifted[i] += h
            columns.append((self.residuals(shifted) - r) / h)
        return np.stack(columns, axis=1)

    def solve(self, u0: NDArray) -> tuple[NDArray, NDArray, float]:
        """Levenberg–Marquardt from ``u0`` in the box: (u, residuals, cost).

        A parameter on a bound whose gradient points out of the box is held there
        for the step (the active set); the others take the damped Gauss–Newton
        step, clipped to the box.
        """
        u = np.clip(u0, 0.0, 1.0)
        r = self.residuals(u)
        cost, damping = float(r @ r), 1e-2
        for _ in range(MAX_ITERATIONS):
            jac = self.jacobian(u, r)
            gradient = jac.T @ r
            free = ~(((u <= 0.0) & (gradient > 0.0)) | ((u >= 1.0) & (gradient < 0.0)))
            if not free.any():
                break
            normal = jac[:, free].T @ jac[:, free]
            while True:
                lhs = normal + damping * np.diag(np.diag(normal) + 1e-9)
                trial = u.copy()
                trial[free] -= np.linalg.solve(lhs, gradient[free])
                trial = np.clip(trial, 0.0, 1.0)
                r_trial = self.residuals(trial)
                trial_cost = float(r_trial @ r_trial)
                if trial_cost < cost:
                    break
                damping *= 4.0
                if damping > 1e10:
                    return u, r, cost
            small = (cost - trial_cost <= TOLERANCE * cost
                     and float(np.abs(trial - u).max()) < 1e-6)
            u, r, cost, damping = trial, r_trial, trial_cost, max(damping / 3.0, 1e-9)
            if small:
                break
        return u, r, cost


def _starts(problem: _Problem, count: int) -> list[NDArray]:
    """The starting soil's point, then ``count`` − 1 points of a golden-ratio recurrence from
    it within the box's middle 70 % (the k-th also shifted by k / 2·count, so the points
    depend on ``count``: a fixed set for each number of starts)."""
    first = np.array([min(max(p.to_unit(max(p.get(problem.start, problem.start), 1e-300)),
                              0.0), 1.0) for p in problem.parameters])
    points = [first]
    golden = np.array([(math.sqrt(5.0) - 1.0) / 2.0 * (k + 1) % 1.0
                       for k in range(len(first))])
    for k in range(1, count):
        points.append(0.15 + 0.7 * ((first + k * golden + 0.5 * k / count) % 1.0))
    return points


def _best(problem: _Problem, starts: list[NDArray]) -> tuple[NDArray, NDArray, float]:
    best = None
    for u0 in starts:
        solution = problem.solve(u0)
        if best is None or solution[2] < best[2]:
            best = solution
    assert best is not None
    return best


def fit_soil(measurements: Measurements, start: Soil,
             parameters: Sequence[Parameter] = PARAMETERS, starts: int = STARTS,
             cross_validate: bool = True) -> SoilFit:
    """Identify ``parameters`` of ``start`` from ``measurements`` (see the module's text).

    Args:
        measurements: the single-wheel data (`read_measurements`, `ding2011`).
        start: the soil whose other parameters are kept and whose values start the search.
        parameters: what to fit (default `PARAMETERS`).
        starts: starting points of the search (≥ 1).
        cross_validate: also fit leaving out each slip in turn.

    Returns:
        `SoilFit`.

    Raises:
        ValueError: no parameters, or fewer measurements than parameters.
    """
    if not parameters:
        raise ValueError("fit_soil needs at least one parameter")
    rows = len(measurements) * len(FIGURES)
    if rows <= len(parameters):
        raise ValueError(f"{len(measurements)} measurements ({rows} residuals) cannot "
                         f"determine {len(parameters)} parameters")
    problem = _Problem(measurements, start, parameters)
    u, r, cost = _best(problem, _starts(problem, max(int(starts), 1)))
    soil = problem.soil(u)
    names = [p.name for p in parameters]
    values = {p.name: p.get(start, soil) for p in parameters}
    # identifiability: covariance in unit coordinates, then in the parameters' own
    jac = problem.jacobian(u, r)
    eigenvalues, vectors = np.linalg.eigh(jac.T @ jac)
    observed = eigenvalues > 1e-12 * max(float(eigenvalues.max()), 1e-300)
    # a direction the data does not see leaves every parameter along it unbounded
    blind = (vectors[:, ~observed] ** 2).sum(axis=1) > 1e-6
    # the residuals are in units of their stated uncertainty; where the fit leaves more
    # than that (a reduced χ² above 1) the uncertainty was understated: scale by it
    chi2 = max(cost / max(rows - len(parameters), 1), 1.0)
    cov_u = chi2 * (vectors[:, observed] / eigenvalues[observed]) @ vectors[:, observed].T
    std_u = np.where(blind, np.inf, np.sqrt(np.diag(cov_u)))
    std = {p.name: float(s * abs(p.slope(values[p.name]))) if math.isfinite(s) else math.inf
           for p, s in zip(parameters, std_u, strict=True)}
    d = np.sqrt(np.maximum(np.diag(cov_u), 1e-300))
    correlation = (cov_u / np.outer(d, d)).round(4).tolist()  # of the directions it sees
    undetermined: dict[str, str] = {}
    for i, name in enumerate(names):
        if not math.isfinite(std_u[i]) or std_u[i] > UNDETERMINED:
            undetermined[name] = (f"standard deviation {std_u[i]:.2g} of its bound range "
                                  f"(> {UNDETERMINED:g})")
        partners = [names[j] for j in range(len(names))
                    if j != i and math.isfinite(correlation[i][j])
                    and abs(correlation[i][j]) > CORRELATED]
        if partners:
            undetermined.setdefault(name, f"correlated beyond {CORRELATED:g} with "
                                          f"{', '.join(partners)}")
    at_bound = [p.name for p, x in zip(parameters, u, strict=True) if x <= 1e-6 or x >= 1 - 1e-6]
    before, after = predict(start, measurements), predict(soil, measurements)
    result = SoilFit(soil, start, names, values, {p.name: (p.low, p.high) for p in parameters},
                     std, correlation, undetermined, at_bound, _rms(before, measurements),
                     _rms(after, measurements), before, after, cost)
    slips = sorted(set(measurements.slip.tolist()))
    if cross_validate and len(slips) >= 3:
        held = {key: np.empty(len(measurements)) for key in FIGURES}
        for slip in slips:
            out = measurements.slip == slip
            train = _Problem(measurements.subset(~out), start, parameters)
            u_out, _, _ = _best(train, [u, _starts(train, 1)[0]])
            predicted = predict(train.soil(u_out), measurements.subset(out))
            for key in FIGURES:
                held[key][out] = predicted[key]
        result.cross_validated = held
        result.cross_validation = _rms(held, measurements)
    return result
