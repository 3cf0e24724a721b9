"""SMAC under bad sensor data: localization error with dropped and corrupted readings.

    python baselines/sensor_faults.py                # hill and step, seeds 0-4
    python baselines/sensor_faults.py --episodes 10 --terrains hill step smooth_step

SMAC drives, and what it reads is corrupted (the env itself is not): every 10th
observation all NaN, or the IMU pitch off by +10 rad (and +1e5 rad) at one tick.
Prints, per course and fault, the localization RMSE of the middle wheels (cm,
as `smac_gym.evaluation.run_episode` measures it), the slowest and median
``predict`` (ms) and the number of non-finite actions.  The estimator's
contract for bad readings: `smac_gym.smac.estimator`.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation.episode import run_episode
from smac_gym.policies import SMACPolicy

#: Fault name -> (tick, observation, pitch index) -> the observation SMAC reads.
FAULTS = {
    "clean": lambda tick, obs, pitch: obs,
    "every 10th NaN": lambda tick, obs, pitch: np.full_like(obs, np.nan) if tick % 10 == 9
    else obs,
    "pitch +10 rad once": lambda tick, obs, pitch: _add(obs, pitch, 10.0) if tick == 100 else obs,
    "pitch +1e5 rad once": lambda tick, obs, pitch: _add(obs, pitch, 1e5) if tick == 100
    else obs,
}


def _add(observation: NDArray, index: int, value: float) -> NDArray:
    corrupted = observation.copy()
    corrupted[index] += value
    return corrupted


class FaultySensorsSMAC(SMACPolicy):
    """SMAC reading corrupted observations (the env is untouched), timing each ``predict``."""

    def __init__(self, env: gym.Env, fault: str) -> None:
        super().__init__(env)
        self.fault = FAULTS[fault]
        self.pitch = env.unwrapped.obs_slices["imu_pitch"].start  # type: ignore[attr-defined]
        self.tick = 0
        self.times: list[float] = []
        self.non_finite = 0

    def predict(self, observation: NDArray, state: Any = None, episode_start: Any = None,
                deterministic: bool = False) -> tuple[NDArray, Any]:
        self.tick = 0 if episode_start else self.tick + 1
        read = self.fault(self.tick, np.asarray(observation), self.pitch)
        started = time.perf_counter()
        action, state = super().predict(read, state, episode_start, deterministic)
        self.times.append(time.perf_counter() - started)
        self.non_finite += int(not np.isfinite(action).all())
        return action, state


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--terrains", nargs="+", default=["hill", "step"])
    parser.add_argument("--episodes", type=int, default=5, help="seeds 0 … episodes-1")
    args = parser.parse_args(argv)
    rows = []
    print("| terrain | fault | localization RMSE (cm) | slowest predict (ms) | median predict (ms) "
          "| non-finite actions |")
    print("|---|---|---|---|---|---|")
    for terrain in args.terrains:
        env = gym.make("smac_gym/RockerBogie-v0", terrain=terrain, friction="high")
        for fault in FAULTS:
            policy = FaultySensorsSMAC(env, fault)
            rmse = [run_episode(env, policy, seed)["localization_rmse_cm"]
                    for seed in range(args.episodes)]
            row = {"terrain": terrain, "fault": fault, "rmse_cm": float(np.mean(rmse)),
                   "slowest_ms": 1e3 * max(policy.times),
                   "median_ms": 1e3 * statistics.median(policy.times),
                   "non_finite_actions": policy.non_finite}
            rows.append(row)
            print(f"| {terrain} | {fault} | {row['rmse_cm']:.2f} | {row['slowest_ms']:.2f} | "
                  f"{row['median_ms']:.3f} | {row['non_finite_actions']} |", flush=True)
        env.close()
    return rows


if __name__ == "__main__":
    main()
