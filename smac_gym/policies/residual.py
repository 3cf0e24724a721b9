"""Residual actions: a base policy's wheel speeds corrected by another's output.

`residual_command` is the correction itself; `smac_gym.wrappers.ResidualSpeedAction`
applies it inside an env (the agent's action is the correction), and
`smac_gym.policies.learned.LearnedPolicy` replays it at run time.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from smac_gym.policies.classical import SMACPolicy, UniformSpeedPolicy
from smac_gym.rover.geometry import SIDES, WHEEL_ORDER

#: Base policies a residual action can correct.
RESIDUAL_BASES = {"uniform": UniformSpeedPolicy, "smac": SMACPolicy}
#: Wheel positions along one side; a symmetric correction has one value per position.
POSITIONS: tuple[str, ...] = tuple(w.removesuffix("_left") for w in WHEEL_ORDER
                                   if w.endswith("_left"))
#: For each wheel in `WHEEL_ORDER`, the index of its position in `POSITIONS`.
_POSITION_OF_WHEEL = [POSITIONS.index(w.rsplit("_", 1)[0]) for w in WHEEL_ORDER]
#: The wheels of each side, as indices into `WHEEL_ORDER`.
_WHEELS_OF_SIDE = [[k for k, w in enumerate(WHEEL_ORDER) if w.endswith(f"_{side}")]
                   for side in SIDES]


def residual_command(base: NDArray, residual: NDArray, scale: float,
                     deadband: float = 0.0, symmetric: bool = False,
                     zero_mean: bool = False) -> NDArray[np.float32]:
    """``clip(base + scale · c, −1, 1)``: a base policy's action corrected.

    Both in the env's action units (fractions of ω_max); ``residual`` in [−1, 1],
    one value per wheel in `WHEEL_ORDER`, or with ``symmetric`` one per position
    in `POSITIONS` (front, middle, rear), applied to the left and the right wheel
    alike.  ``c`` is the residual through a dead-band, rescaled to keep the
    range: ``sign(r) · max(|r| − deadband, 0) / (1 − deadband)``.  The wheel
    servos are stiff: corrections of a few hundredths of a rad/s, as an
    untrained network outputs, make the wheels fight (measured: +25 % energy on
    the step for a freshly initialised policy), and the dead-band keeps them at
    the base speed.

    ``zero_mean``: each side's corrections have their mean subtracted, so the
    mean wheel speed of a side stays the base policy's (up to the clip): the
    correction shares speed out among a side's wheels, as SMAC's terrain ratios
    do, and can neither slow a side down nor steer the rover.  Tried against
    the step's stalled climbs (one front wheel 5 control steps behind the
    other), it does not prevent them (``docs/training.md``, "Why imitation first").
    """
    residual = np.asarray(residual, dtype=np.float32)
    size = len(POSITIONS) if symmetric else len(WHEEL_ORDER)
    if residual.shape != (size,):
        raise ValueError(f"residual action must have shape ({size},), got {residual.shape}")
    if not np.isfinite(residual).all():
        raise ValueError(f"residual action contains NaN or infinite values: {residual}")
    residual = np.clip(residual, -1.0, 1.0)
    if deadband > 0:
        residual = np.sign(residual) * np.maximum(np.abs(residual) - deadband, 0) / (1 - deadband)
    if symmetric:
        residual = residual[_POSITION_OF_WHEEL]
    if zero_mean:
        residual = residual.copy()
        for wheels in _WHEELS_OF_SIDE:
            residual[wheels] -= residual[wheels].mean()
    return np.clip(base + scale * residual, -1.0, 1.0).astype(np.float32)
