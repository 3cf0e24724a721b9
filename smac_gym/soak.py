"""Soak test: random and extreme actions on random courses and grounds, counting what breaks.

    python -m smac_gym.soak --minutes 15            # all cores
    python -m smac_gym.soak --minutes 0.5 --json    # one JSON line last

Each episode draws, from its seed: a rover (rocker-bogie or CRAB), a course
(every preset, ``random`` included), a ground (every preset or a random μ) and
an action mode: uniform random, bang-bang (every wheel ±1 at random), sticky
random (a new draw every 10 steps), all wheels reversing, or turning on the
spot.  SMAC (`smac_gym.policies.SMACPolicy`) reads every observation beside
it.  Counted, per step:

- ``exceptions``: anything the env raised (the episode ends there);
- ``non_finite``: NaN or infinite values in the observation, the reward, its terms or
  the ground truth of ``info`` (the soil's readings and energy included), after reset
  and at every step;
- ``explosions``: a body speed above 5 m/s or a jump of more than 0.5 m in one step;
- ``deep_wheels``: a wheel centre more than 2 cm below the lowest place it can
  be on rigid ground (the ground dilated by the wheel, `Terrain.wheel_centre_path`);
- ``smac_failures``: SMAC raising, or returning a non-finite action.

Every count but episodes and steps should be 0.  The exit status is 1 when
one is not.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import multiprocessing
import os
import time
from collections import Counter
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray
from tqdm import tqdm

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.policies import SMACPolicy
from smac_gym.rover.ground import GROUND_PRESETS
from smac_gym.rover.state import SOIL_READINGS
from smac_gym.rover.terrain import COURSE_X, PRESETS

ENV_IDS = ("smac_gym/RockerBogie-v0", "smac_gym/Crab-v0")
MODES = ("uniform", "bang_bang", "sticky", "reverse", "spin")
#: Failure thresholds: body speed, m/s; jump in one control step, m; depth below the
#: lowest possible wheel-centre height on rigid ground, m.
MAX_SPEED, MAX_JUMP, MAX_DEPTH = 5.0, 0.5, 0.02
#: The counts that must stay 0.
FAILURES = ("exceptions", "non_finite", "explosions", "deep_wheels", "smac_failures")
#: Steps per soak episode at most (random actions rarely reach a goal).
EPISODE_STEPS = 400
#: Ground-truth entries of ``info`` checked for non-finite values.
INFO_ARRAYS = ("slip_velocity", "slip_ratio", "wheel_speed", "wheel_torque", "wheel_power",
               "contact_normal_force", "wheel_centres", "base_position", "base_orientation",
               *SOIL_READINGS, "energy", "progress", "distance_travelled")
#: ... and of the ``info`` after reset.
RESET_ARRAYS = ("base_position", "wheel_centres", "sinkage")


def _actions(mode: str, rng: np.random.Generator) -> Any:
    """An endless supply of actions for ``mode``."""
    sticky = rng.uniform(-1, 1, 6)
    for step in itertools.count():
        if mode == "uniform":
            yield rng.uniform(-1, 1, 6)
        elif mode == "bang_bang":
            yield rng.choice([-1.0, 1.0], 6)
        elif mode == "sticky":
            if step % 10 == 0:
                sticky = rng.uniform(-1, 1, 6)
            yield sticky
        elif mode == "reverse":
            yield np.full(6, -1.0)
        else:  # spin: left forward, right back
            yield np.array([1.0, 1.0, 1.0, -1.0, -1.0, -1.0])


def _lowest_centres(env: gym.Env) -> dict[str, tuple[NDArray, NDArray]]:
    rover = env.unwrapped
    return {side: rover.terrain.wheel_centre_path(rover.geometry.wheel_radius, side)
            for side in ("left", "right")}


def soak_episode(seed: int) -> Counter:
    """One episode drawn from ``seed``; its counts."""
    rng = np.random.default_rng(seed)
    counts: Counter = Counter(episodes=1)
    env_id = ENV_IDS[int(rng.integers(len(ENV_IDS)))]
    terrain = str(rng.choice(list(PRESETS)))
    ground: Any = str(rng.choice(list(GROUND_PRESETS)))
    if rng.random() < 0.2:
        ground = float(rng.uniform(0.1, 1.5))
    mode = MODES[int(rng.integers(len(MODES)))]
    env = gym.make(env_id, terrain=terrain, friction=ground, max_episode_steps=EPISODE_STEPS)
    try:
        obs, info = env.reset(seed=seed)
        counts["non_finite"] += int(not (np.isfinite(obs).all() and all(
            np.isfinite(info[key]).all() for key in RESET_ARRAYS)))
        smac = SMACPolicy(env)
        rigid = env.unwrapped.ground.soil is None
        lowest = _lowest_centres(env)
        before = info["base_position"]
        dt = env.unwrapped.dt
        for step, action in enumerate(_actions(mode, rng)):
            try:
                smac_action, _ = smac.predict(obs, episode_start=step == 0)
                counts["smac_failures"] += int(not np.isfinite(smac_action).all())
            except Exception:  # noqa: BLE001  (counted, the soak goes on)
                counts["smac_failures"] += 1
            try:
                obs, reward, terminated, truncated, info = env.step(action.astype(np.float32))
            except Exception:  # noqa: BLE001
                counts["exceptions"] += 1
                break
            counts["steps"] += 1
            finite = np.isfinite(obs).all() and math.isfinite(reward) and all(
                np.isfinite(info[key]).all() for key in INFO_ARRAYS) and all(
                math.isfinite(term) for term in info["reward_terms"].values())
            counts["non_finite"] += int(not finite)
            jump = float(np.linalg.norm(info["base_position"] - before))
            counts["explosions"] += int(jump > MAX_JUMP or jump / dt > MAX_SPEED)
            before = info["base_position"]
            if rigid and finite:
                counts["deep_wheels"] += _deep_wheels(info["wheel_centres"], lowest)
            if terminated or truncated:
                break
    except Exception:  # noqa: BLE001  (reset or set-up)
        counts["exceptions"] += 1
    finally:
        env.close()
    return counts


def _deep_wheels(centres: NDArray, lowest: dict[str, tuple[NDArray, NDArray]]) -> int:
    """Wheels whose centre is more than `MAX_DEPTH` below the lowest it can be."""
    deep = 0
    for x, y, z in centres:
        if not COURSE_X[0] < x < COURSE_X[1]:
            continue
        path_x, path_z = lowest["left" if y > 0 else "right"]
        deep += int(z < np.interp(x, path_x, path_z) - MAX_DEPTH)
    return deep


def _chunk(task: tuple[int, float]) -> Counter:
    """A worker's share: episodes from ``seed`` on, until ``deadline`` (time.time())."""
    seed, deadline = task
    counts: Counter = Counter()
    while time.time() < deadline:
        counts += soak_episode(seed)
        seed += 1
    return counts


def run(minutes: float, workers: int, seed: int = 0, progress: bool = False) -> dict[str, int]:
    """Soak for ``minutes`` over ``workers`` processes; the summed counts.

    With ``progress``, a bar of the elapsed time on stderr.
    """
    started = time.time()
    deadline = started + 60.0 * minutes
    # each worker's chunks start at its own seeds: 10**6 episodes apart
    tasks = [(seed + k * 10**6, deadline) for k in range(workers)]
    if workers == 1:  # in this process (no bar: it would not advance)
        counts = _chunk(tasks[0])
        return {key: int(counts.get(key, 0)) for key in ("episodes", "steps", *FAILURES)}
    with multiprocessing.Pool(workers) as pool, tqdm(
            total=round(60.0 * minutes), unit="s", desc="soak", disable=not progress,
            bar_format="{l_bar}{bar}| {n:.0f}/{total} s") as bar:
        pending = pool.map_async(_chunk, tasks)
        while not pending.ready():
            pending.wait(1.0)
            bar.update(min(time.time() - started, bar.total) - bar.n)
        counts = sum(pending.get(), Counter())
    return {key: int(counts.get(key, 0)) for key in ("episodes", "steps", *FAILURES)}


def main(argv: list[str] | None = None) -> int:
    """Run the soak and print its counts; exit status 1 if a failure was counted."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--minutes", type=float, default=1.0, help="wall time")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="processes (the default is this machine's cores)")
    parser.add_argument("--seed", type=int, default=0, help="first episode seed")
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    args = parser.parse_args(argv)
    if not args.minutes > 0 or args.workers < 1:
        parser.error("--minutes must be positive and --workers at least 1")
    started = time.perf_counter()
    counts = run(args.minutes, args.workers, args.seed, progress=True)
    counts_wall = round(time.perf_counter() - started, 1)
    for key, value in counts.items():
        print(f"{key:<14}{value:>10}")
    print(f"({counts_wall} s, {args.workers} workers)")
    if args.json:
        print(json.dumps({**counts, "wall_s": counts_wall, "workers": args.workers}))
    return 1 if any(counts[key] for key in FAILURES) else 0


if __name__ == "__main__":
    raise SystemExit(main())
