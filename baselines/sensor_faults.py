"""SMAC under bad sensor data: localization error with dropped and corrupted readings.

    python baselines/sensor_faults.py                # hill and step, seeds 0-4
    python baselines/sensor_faults.py --episodes 10 --terrains hill step smooth_step
    python baselines/sensor_faults.py --variants smac smac_joint smac_sensors --out DIR

SMAC drives, and what it reads is corrupted (the env itself is not): every 10th
observation all NaN, the IMU pitch off by +10 rad (and +1e5 rad) at one tick,
or the left middle wheel's encoder frozen from the 100th tick on (it keeps
reading the angle it had then).  Prints, per variant (``--variants``: SMAC and
its variants of the paper's outlook, `smac_gym.policies.registry.VARIANTS`),
course and fault, the localization RMSE of the middle wheels (cm, as
`smac_gym.evaluation.run_episode` measures it), the slowest and median
``predict`` (ms) and the number of non-finite actions; ``--out`` also writes
the table (``summary.md``) and ``run.json`` there.  The estimator's contract
for bad readings: `smac_gym.smac.estimator`.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation.docs import run_record
from smac_gym.evaluation.episode import run_episode
from smac_gym.evaluation.run_folder import RunFolder
from smac_gym.policies import POLICY_SENSORS, VARIANTS, SMACPolicy
from smac_gym.rover.geometry import WHEEL_ORDER

#: The tick from which the frozen encoder reads the same angle.
FREEZE_TICK = 100
#: Fault name -> (tick, observation, policy) -> the observation SMAC reads.
FAULTS = {
    "clean": lambda tick, obs, policy: obs,
    "every 10th NaN": lambda tick, obs, policy: np.full_like(obs, np.nan) if tick % 10 == 9
    else obs,
    "pitch +10 rad once": lambda tick, obs, policy: _add(obs, policy.pitch, 10.0)
    if tick == 100 else obs,
    "pitch +1e5 rad once": lambda tick, obs, policy: _add(obs, policy.pitch, 1e5)
    if tick == 100 else obs,
    "frozen encoder": lambda tick, obs, policy: policy.frozen(tick, obs),
}


def _add(observation: NDArray, index: int, value: float) -> NDArray:
    corrupted = observation.copy()
    corrupted[index] += value
    return corrupted


class FaultySensorsSMAC(SMACPolicy):
    """SMAC reading corrupted observations (the env is untouched), timing each ``predict``;
    ``options`` are `SMACPolicy`'s (a variant's sensors and estimator)."""

    def __init__(self, env: gym.Env, fault: str, **options: Any) -> None:
        super().__init__(env, **options)
        self.fault = FAULTS[fault]
        slices = env.unwrapped.obs_slices  # type: ignore[attr-defined]
        self.pitch = slices["imu_pitch"].start
        self.encoder = slices["wheel_angle"].start + WHEEL_ORDER.index("middle_left")
        self.held = 0.0
        self.tick = 0
        self.times: list[float] = []
        self.non_finite = 0

    def frozen(self, tick: int, observation: NDArray) -> NDArray:
        """``observation`` with the left middle encoder stuck from `FREEZE_TICK` on."""
        if tick < FREEZE_TICK:
            return observation
        if tick == FREEZE_TICK:
            self.held = float(observation[self.encoder])
        stuck = observation.copy()
        stuck[self.encoder] = self.held
        return stuck

    def predict(self, observation: NDArray, state: Any = None, episode_start: Any = None,
                deterministic: bool = False) -> tuple[NDArray, Any]:
        self.tick = 0 if episode_start else self.tick + 1
        read = self.fault(self.tick, np.asarray(observation), self)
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
    parser.add_argument("--variants", nargs="+", default=["smac"], choices=["smac", *VARIANTS],
                        help="SMAC and its variants")
    parser.add_argument("--faults", nargs="+", default=list(FAULTS), choices=list(FAULTS),
                        metavar="FAULT", help=f"from: {', '.join(FAULTS)}")
    parser.add_argument("--out", type=Path, help="also write summary.md and run.json here")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    rows = []
    lines = ["| variant | terrain | fault | localization RMSE (cm) | slowest predict (ms) "
             "| median predict (ms) | non-finite actions |", "|---|---|---|---|---|---|---|"]
    print(*lines, sep="\n")
    for variant in args.variants:
        options = dict(VARIANTS[variant].keywords) if variant in VARIANTS else {}
        for terrain in args.terrains:
            env = gym.make("smac_gym/RockerBogie-v0", terrain=terrain, friction="high",
                           extra_sensors=POLICY_SENSORS.get(variant, ()))
            for fault in args.faults:
                policy = FaultySensorsSMAC(env, fault, **options)
                rmse = [run_episode(env, policy, seed)["localization_rmse_cm"]
                        for seed in range(args.episodes)]
                row = {"variant": variant, "terrain": terrain, "fault": fault,
                       "rmse_cm": float(np.mean(rmse)), "slowest_ms": 1e3 * max(policy.times),
                       "median_ms": 1e3 * statistics.median(policy.times),
                       "non_finite_actions": policy.non_finite}
                rows.append(row)
                lines.append(f"| {variant} | {terrain} | {fault} | {row['rmse_cm']:.2f} | "
                             f"{row['slowest_ms']:.2f} | {row['median_ms']:.3f} | "
                             f"{row['non_finite_actions']} |")
                print(lines[-1], flush=True)
            env.close()
    if args.out is not None:
        record = run_record(["python", "baselines/sensor_faults.py", *(argv or sys.argv[1:])],
                            started)
        with RunFolder(args.out) as folder:
            (folder / "summary.md").write_text("\n".join(lines) + "\n")
            (folder / "run.json").write_text(json.dumps(record, indent=1) + "\n")
    return rows


if __name__ == "__main__":
    main()
