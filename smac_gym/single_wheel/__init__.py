"""One wheel on soil: the model's steady state, a PyBullet rig, and soil parameters fitted
to measurements.

* `steady_state(wheel, soil, load, slip)`: drawbar pull, sinkage and torque of a
  `Wheel` on flat soil, from the soil model alone (no simulator);
* `fit_soil` (and ``python -m smac_gym.single_wheel --fit data.csv``): the soil
  model's uncertain parameters from single-wheel measurements
  (`read_measurements`), with leave-one-slip-out cross-validation;
* ``python -m smac_gym.single_wheel [--compare]``: the PyBullet rig
  (`smac_gym.rover.rig`) beside the model and Ding et al. 2011's measurements
  (`smac_gym.single_wheel.cli`).
"""

from smac_gym.rover.wheel import Wheel
from smac_gym.single_wheel.cli import main
from smac_gym.single_wheel.data import (
    DING2011,
    DING2011_WHEEL,
    Measurements,
    ding2011,
    read_measurements,
)
from smac_gym.single_wheel.fit import PARAMETERS, SoilFit, fit_soil, predict
from smac_gym.single_wheel.model import SteadyState, steady_state

__all__ = ["DING2011", "DING2011_WHEEL", "PARAMETERS", "Measurements", "SoilFit",
           "SteadyState", "Wheel", "ding2011", "fit_soil", "main", "predict",
           "read_measurements", "steady_state"]
