"""Wheel-speed policies behind one interface, SB3's ``predict`` (`smac_gym.policies.base`).

- `UniformSpeedPolicy`: every wheel at the target speed, blind to the terrain;
- `SMACPolicy`: the SMAC estimator and controller, from the observation alone;
- `OracleSpeedPolicy`: SMAC's controller fed the true terrain and wheel positions;
- `ContactAnglePolicy`: contact-angle traction control (Iagnemma & Dubowsky),
  from the observation alone; `ContactAngleOraclePolicy`: its controller fed
  the simulator's true contact angles;
- `LearnedPolicy`: a model trained by ``agents/train.py`` (loading one needs the
  ``rl`` extra);
- `make_policy`: any of them by name (`POLICIES`; `VARIANTS`: SMAC with the optional
  ground sensors, whose env needs them (`POLICY_SENSORS`), and the joint estimator);
- `Estimates` / `Estimating`: the optional ``estimates()`` a policy offers for the
  evaluation to score (SMAC and the contact-angle policy do).
"""

from smac_gym.policies.base import Estimates, Estimating, Policy
from smac_gym.policies.classical import OracleSpeedPolicy, SMACPolicy, UniformSpeedPolicy
from smac_gym.policies.learned import LearnedPolicy
from smac_gym.policies.registry import LEARNED, POLICIES, POLICY_SENSORS, VARIANTS, make_policy
from smac_gym.policies.traction import ContactAngleOraclePolicy, ContactAnglePolicy

__all__ = [
    "LEARNED",
    "ContactAngleOraclePolicy",
    "ContactAnglePolicy",
    "Estimates",
    "Estimating",
    "POLICIES",
    "POLICY_SENSORS",
    "VARIANTS",
    "LearnedPolicy",
    "OracleSpeedPolicy",
    "Policy",
    "SMACPolicy",
    "UniformSpeedPolicy",
    "make_policy",
]
