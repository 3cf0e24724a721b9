"""Single-wheel measurements: the CSV a soil is fitted to, and Ding et al. 2011's series."""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from smac_gym.rover.wheel import Wheel

#: Ding, Gao, Deng, Nagatani & Yoshida 2011, J. Terramechanics 48(1):27–45: the
#: smooth wheel (r = 157.35 mm, b = 165 mm) under 80 N in their simulant,
#: read off the paper's plots (about ±1 N, ±1 mm): slip, drawbar pull (N),
#: sinkage (m), driving torque (N·m).
DING2011 = (
    (0.0, -6.5, 0.0050, 0.0),
    (0.1, 11.0, 0.0055, 3.0),
    (0.2, 14.5, 0.0075, 4.2),
    (0.3, 15.0, 0.0100, 4.8),
    (0.4, 15.0, 0.0125, 5.0),
    (0.6, 15.0, 0.0175, 5.3),
)
DING2011_WHEEL = {"radius": 0.15735, "width": 0.165, "load": 80.0}

#: The columns a measurement CSV must have (the form of
#: ``shared/data/terramechanics/single_wheel_ding2011.csv``), SI units.
REQUIRED_COLUMNS = ("wheel_radius_m", "wheel_width_m", "vertical_load_N", "slip",
                    "drawbar_pull_N", "sinkage_m", "driving_torque_Nm")
#: Optional columns: the wheel's grousers, and each figure's measurement uncertainty
#: (one standard deviation; without them, `DEFAULT_STD`).
OPTIONAL_COLUMNS = ("grouser_height_m", "grousers", "drawbar_pull_std_N", "sinkage_std_m",
                    "driving_torque_std_Nm")
#: The measurement uncertainty assumed where the CSV gives none: drawbar pull ±1 N and
#: sinkage ±1 mm (the reading accuracy of Ding et al.'s plots); torque ±0.2 N·m (the same
#: share of its plot's range, about 3 %).
DEFAULT_STD = {"drawbar_pull": 1.0, "sinkage": 0.001, "torque": 0.2}
#: The figures fitted, in the order of their residuals: the CSV column of each.
FIGURES = {"drawbar_pull": "drawbar_pull_N", "sinkage": "sinkage_m",
           "torque": "driving_torque_Nm"}


@dataclass(frozen=True)
class Measurements:
    """Single-wheel measurements, one entry per row (arrays; SI units).

    Attributes:
        wheels: the wheel of each row.
        load: vertical load, N.
        slip: slip ratio.
        values: per figure of `FIGURES`, the measured values.
        std: per figure, the measurement uncertainty (one standard deviation).
        source: where they were read from.
    """

    wheels: tuple[Wheel, ...]
    load: NDArray[np.float64]
    slip: NDArray[np.float64]
    values: dict[str, NDArray[np.float64]]
    std: dict[str, NDArray[np.float64]]
    source: str = ""

    def __len__(self) -> int:
        return len(self.slip)

    def groups(self) -> list[NDArray[np.intp]]:
        """The rows by (wheel, load): the test series, each evaluated in one call."""
        keys: dict[tuple[Wheel, float], list[int]] = {}
        for k, (wheel, load) in enumerate(zip(self.wheels, self.load.tolist(), strict=True)):
            keys.setdefault((wheel, load), []).append(k)
        return [np.asarray(rows) for rows in keys.values()]

    def subset(self, rows: NDArray[np.intp] | NDArray[np.bool_]) -> Measurements:
        """The measurements of ``rows`` only."""
        index = np.arange(len(self))[rows]
        return Measurements(tuple(self.wheels[k] for k in index), self.load[index],
                            self.slip[index], {k: v[index] for k, v in self.values.items()},
                            {k: v[index] for k, v in self.std.items()}, self.source)


def ding2011() -> Measurements:
    """`DING2011` as `Measurements` (the uncertainties of `DEFAULT_STD`)."""
    rows = np.asarray(DING2011)
    n = len(rows)
    wheel = Wheel(DING2011_WHEEL["radius"], DING2011_WHEEL["width"])
    return Measurements((wheel,) * n, np.full(n, DING2011_WHEEL["load"]), rows[:, 0],
                        {"drawbar_pull": rows[:, 1], "sinkage": rows[:, 2],
                         "torque": rows[:, 3]},
                        {key: np.full(n, std) for key, std in DEFAULT_STD.items()},
                        "Ding et al. 2011 (smac_gym.single_wheel.data.DING2011)")


def read_measurements(path: str | os.PathLike[str]) -> Measurements:
    """Measurements from a CSV with the `REQUIRED_COLUMNS` (and any `OPTIONAL_COLUMNS`).

    Raises:
        ValueError: naming the file, and the row where it applies: a missing
            column, an empty file, a value that is not a finite number, a
            radius, width or uncertainty that is not positive, a negative load,
            a slip outside [−1, 1), grousers a `Wheel` refuses, or a test
            series (wheel and load) with fewer than two slips.
    """
    path = Path(path)
    with path.open(newline="") as handle:
        reader = csv.DictReader(handle)
        columns = reader.fieldnames or []
        missing = [c for c in REQUIRED_COLUMNS if c not in columns]
        if missing:
            raise ValueError(f"{path}: missing columns {missing}; a measurement CSV has "
                             f"{', '.join(REQUIRED_COLUMNS)} (optional: "
                             f"{', '.join(OPTIONAL_COLUMNS)})")
        rows = list(reader)
    if not rows:
        raise ValueError(f"{path}: no measurements (only a header)")
    wheels: list[Wheel] = []
    table: dict[str, list[float]] = {c: [] for c in REQUIRED_COLUMNS + OPTIONAL_COLUMNS}
    for line, row in enumerate(rows, start=2):
        for column in REQUIRED_COLUMNS + OPTIONAL_COLUMNS:
            text = (row.get(column) or "").strip()
            if column in OPTIONAL_COLUMNS and not text:
                table[column].append(math.nan)
                continue
            try:
                value = float(text)
            except ValueError:
                raise ValueError(f"{path}, line {line}: {column} is not a number: "
                                 f"{text!r}") from None
            if not math.isfinite(value):
                raise ValueError(f"{path}, line {line}: {column} is not finite: {text!r}")
            table[column].append(value)
        load, slip = table["vertical_load_N"][-1], table["slip"][-1]
        if load < 0.0:
            raise ValueError(f"{path}, line {line}: a negative vertical load ({load} N)")
        if not -1.0 <= slip < 1.0:
            raise ValueError(f"{path}, line {line}: slip must lie in [-1, 1), got {slip}")
        for column in OPTIONAL_COLUMNS[2:]:
            if table[column][-1] <= 0.0:
                raise ValueError(f"{path}, line {line}: {column} must be positive")
        height, count = table["grouser_height_m"][-1], table["grousers"][-1]
        try:
            wheels.append(Wheel(table["wheel_radius_m"][-1], table["wheel_width_m"][-1],
                                0.0 if math.isnan(height) else height,
                                0 if math.isnan(count) else int(count)))
        except (TypeError, ValueError) as error:
            raise ValueError(f"{path}, line {line}: {error}") from None
    data = {c: np.asarray(v) for c, v in table.items()}
    std_columns = dict(zip(FIGURES, OPTIONAL_COLUMNS[2:], strict=True))
    measurements = Measurements(
        tuple(wheels), data["vertical_load_N"], data["slip"],
        {key: data[column] for key, column in FIGURES.items()},
        {key: np.where(np.isnan(data[std_columns[key]]), DEFAULT_STD[key],
                       data[std_columns[key]]) for key in FIGURES},
        str(path))
    for rows_of in measurements.groups():
        if len(set(measurements.slip[rows_of].tolist())) < 2:
            wheel = measurements.wheels[rows_of[0]]
            raise ValueError(
                f"{path}: the series of wheel r = {wheel.radius} m, b = {wheel.width} m under "
                f"{measurements.load[rows_of[0]]} N has one slip only; a fit needs each "
                "series at two slips or more (slip-sinkage and shear are told apart by slip)")
    return measurements
