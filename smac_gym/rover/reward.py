"""The reward: named terms, each a weight times a measured quantity.

=============  =====================================  ==============  ==========
term           quantity (per control step)            default weight  sign
=============  =====================================  ==============  ==========
``progress``   forward displacement of the body, m    10 per m        +
``slip``       Σ over wheels of |slip velocity|·dt, m 20 per m        −
``energy``     motor energy Σ ∫|τ·ω| dt, J            0.01 per J      −
``success``    1 on the step the goal line is crossed 10              +
``failure``    1 on tipping over or leaving the track 10              −
=============  =====================================  ==============  ==========

Standing still scores 0 per step; driving at the target speed on flat ground
scores about +0.07 per step at 20 Hz, so idling is never better than driving.
The reward is exactly the sum of the terms in ``info["reward_terms"]``.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from smac_gym.rover.checks import real

#: The largest weight, in magnitude: a step's terms stay finite (a weight of 10³⁰⁸ times a
#: joule overflowed the reward to inf).
MAX_WEIGHT = 1e6


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward terms (see the module table for units)."""

    progress_weight: float = 10.0
    slip_weight: float = 20.0
    energy_weight: float = 0.01
    success_reward: float = 10.0
    failure_penalty: float = 10.0

    def __post_init__(self) -> None:
        for f in fields(self):  # finite numbers (numpy's too) up to MAX_WEIGHT, stored as floats
            object.__setattr__(self, f.name, real(f.name, getattr(self, f.name),
                                                  -MAX_WEIGHT, MAX_WEIGHT, low_open=False))

    def terms(
        self, progress: float, slip: float, energy: float, success: bool, failure: bool
    ) -> dict[str, float]:
        """The weighted terms of one step; the reward is their sum.

        Args:
            progress: forward displacement of the body, m.
            slip: summed slip distance of the six wheels, m.
            energy: motor energy, J.
            success: the goal line was crossed.
            failure: the rover tipped over or left the track.
        """
        return {
            "progress": self.progress_weight * progress,
            "slip": -self.slip_weight * slip,
            "energy": -self.energy_weight * energy,
            "success": self.success_reward * float(success),
            "failure": -self.failure_penalty * float(failure),
        }
