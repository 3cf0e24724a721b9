"""Saved models: the SB3 algorithm classes and a model folder's configuration.

`smac_gym.policies.learned` reaches these through `smac_gym.policies.learned.rl_models`,
so that the policies need the ``rl`` extra only when a model is loaded.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml
from stable_baselines3 import PPO, SAC
from stable_baselines3.common.base_class import BaseAlgorithm

#: The SB3 class of each algorithm name of `ALGOS`.
ALGORITHMS: dict[str, type[BaseAlgorithm]] = {"ppo": PPO, "sac": SAC}


def algorithm(name: str) -> type[BaseAlgorithm]:
    """The SB3 class of an algorithm named in `ALGOS`."""
    if name not in ALGORITHMS:
        raise ValueError(f"unknown algorithm {name!r}; valid: {', '.join(ALGORITHMS)}")
    return ALGORITHMS[name]


def load_config(folder: str | Path) -> dict[str, Any]:
    """The resolved training configuration saved beside a model (``config.yml``)."""
    path = Path(folder) / "config.yml"
    if not path.is_file():
        raise FileNotFoundError(f"no trained model in {folder}: {path.name} is missing "
                                "(train one with agents/train.py)")
    return yaml.safe_load(path.read_text())


def load_model(folder: str | Path, algo: str, device: str = "cpu") -> BaseAlgorithm:
    """The SB3 model ``model.zip`` of a model folder."""
    return algorithm(algo).load(Path(folder) / "model.zip", device=device)
