"""Policies by name, as the evaluation script and the figures ask for them."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import gymnasium as gym

from smac_gym.policies.base import Policy
from smac_gym.policies.classical import OracleSpeedPolicy, SMACPolicy, UniformSpeedPolicy
from smac_gym.policies.learned import ALGOS, LearnedPolicy, load_config
from smac_gym.policies.traction import ContactAngleOraclePolicy, ContactAnglePolicy

#: The classical policies by name: uniform speed, SMAC and its oracle, contact-angle
#: traction control and its oracle.
POLICIES = {"uniform": UniformSpeedPolicy, "smac": SMACPolicy, "oracle": OracleSpeedPolicy,
            "contact_angle": ContactAnglePolicy, "contact_angle_oracle": ContactAngleOraclePolicy}
#: Learned policies, a model folder written by ``agents/train.py``:
#: ``ppo`` commands speeds itself (in practice corrections to uniform speed),
#: ``smac+ppo`` corrects SMAC's (see `learned_name`).
LEARNED: tuple[str, ...] = (*ALGOS, *(f"smac+{algo}" for algo in ALGOS))


def learned_name(config: dict[str, Any]) -> str:
    """The `LEARNED` name of a model from its saved config: ``smac+<algo>`` for a
    residual on SMAC's speeds, else ``<algo>``."""
    base = (config.get("residual") or {}).get("base")
    return f"smac+{config['algo']}" if base == "smac" else config["algo"]


def make_policy(name: str, env: gym.Env, model: str | Path | None = None) -> Policy:
    """The policy called ``name`` (`POLICIES` or `LEARNED`) for ``env``.

    A learned policy loads the model folder ``model`` (the ``rl`` extra; without
    it, an ImportError that says how to install it); its config.yml must name
    the policy's algorithm, and a residual on SMAC exactly for ``smac+…`` names.
    """
    if name in POLICIES:
        return POLICIES[name](env)
    if name not in LEARNED:
        raise ValueError(f"unknown policy {name!r}; valid: {', '.join([*POLICIES, *LEARNED])}")
    if model is None:
        raise ValueError(f"policy {name!r} needs a model folder (agents/train.py writes one)")
    held = learned_name(load_config(model))
    if held != name:
        raise ValueError(f"{model} holds a {held} model, not {name}")
    return LearnedPolicy.load(env, model)
