"""Policies by name, as the evaluation script and the figures ask for them."""

from __future__ import annotations

import functools
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym

from smac_gym.policies.base import Policy
from smac_gym.policies.classical import OracleSpeedPolicy, SMACPolicy, UniformSpeedPolicy
from smac_gym.policies.learned import ALGOS, LearnedPolicy, load_config
from smac_gym.policies.traction import ContactAngleOraclePolicy, ContactAnglePolicy

#: The classical policies by name: uniform speed, SMAC and its oracle, contact-angle
#: traction control and its oracle.
POLICIES: dict[str, Callable[[gym.Env], Policy]] = {
    "uniform": UniformSpeedPolicy, "smac": SMACPolicy, "oracle": OracleSpeedPolicy,
    "contact_angle": ContactAnglePolicy, "contact_angle_oracle": ContactAngleOraclePolicy}
#: SMAC's variants of the paper's outlook, by name: with the ground-speed sensor, with the
#: sinkage sensors, with both, the joint estimator, and the joint estimator with both sensors
#: (`SMACPolicy`'s ``sensors`` and ``estimator``).
VARIANTS: dict[str, functools.partial[SMACPolicy]] = {
    "smac_ground_speed": functools.partial(SMACPolicy, sensors=("ground_speed",)),
    "smac_sinkage": functools.partial(SMACPolicy, sensors=("sinkage",)),
    "smac_sensors": functools.partial(SMACPolicy, sensors=("ground_speed", "sinkage")),
    "smac_joint": functools.partial(SMACPolicy, estimator="joint"),
    "smac_joint_sensors": functools.partial(SMACPolicy, sensors=("ground_speed", "sinkage"),
                                            estimator="joint"),
}
#: The optional sensors (`smac_gym.rover.ground_sensors`) a variant reads: its env must be
#: made with them (``gym.make(..., extra_sensors=POLICY_SENSORS[name])``).
POLICY_SENSORS: dict[str, tuple[str, ...]] = {
    name: tuple(make.keywords.get("sensors", ())) for name, make in VARIANTS.items()}
#: Learned policies, a model folder written by ``agents/train.py``:
#: ``ppo`` commands speeds itself (in practice corrections to uniform speed),
#: ``smac+ppo`` corrects SMAC's (see `learned_name`).
LEARNED: tuple[str, ...] = (*ALGOS, *(f"smac+{algo}" for algo in ALGOS))


def learned_name(config: dict[str, Any]) -> str:
    """The `LEARNED` name of a model from its saved config: ``smac+<algo>`` for a
    residual on SMAC's speeds, else ``<algo>``."""
    base = (config.get("residual") or {}).get("base")
    return f"smac+{config['algo']}" if base == "smac" else config["algo"]


def policy_sensors(name: str) -> tuple[str, ...]:
    """The optional sensors the policy ``name`` needs on its env (none for most)."""
    return POLICY_SENSORS.get(name, ())


def make_policy(name: str, env: gym.Env, model: str | Path | None = None) -> Policy:
    """The policy called ``name`` (`POLICIES`, `VARIANTS` or `LEARNED`) for ``env``.

    A learned policy loads the model folder ``model`` (the ``rl`` extra; without
    it, an ImportError that says how to install it); its config.yml must name
    the policy's algorithm, and a residual on SMAC exactly for ``smac+…`` names.
    """
    if name in POLICIES:
        return POLICIES[name](env)
    if name in VARIANTS:
        return VARIANTS[name](env)
    if name not in LEARNED:
        raise ValueError(f"unknown policy {name!r}; valid: "
                         f"{', '.join([*POLICIES, *VARIANTS, *LEARNED])}")
    if model is None:
        raise ValueError(f"policy {name!r} needs a model folder (agents/train.py writes one)")
    held = learned_name(load_config(model))
    if held != name:
        raise ValueError(f"{model} holds a {held} model, not {name}")
    return LearnedPolicy.load(env, model)
