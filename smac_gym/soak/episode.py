"""One soak episode: an env drawn from a seed, driven, and every step checked.

Three kinds, drawn from the seed: a fresh env driven for one episode (a fifth of
them 1 200 steps long), one env reused over three episodes whose resets switch the
course and ground, or a replay that drives one seed four times (the same env again,
after a switch to another ground and back, and a fresh env) and compares the runs
bit for bit.  `soak_episode` counts what it finds (`smac_gym.soak` lists the counts).
"""

from __future__ import annotations

import hashlib
import math
from collections import Counter
from dataclasses import replace
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.policies import SMACPolicy
from smac_gym.rover.soil import MAX_SINKAGE
from smac_gym.rover.state import SOIL_READINGS
from smac_gym.rover.terrain import COURSE_X, Terrain
from smac_gym.rover.world import TRACK_COLUMN_SPACING, rigid_profiles
from smac_gym.soak import draws

#: Failure thresholds: body speed, m/s; jump in one control step, m; depth below the
#: lowest wheel-centre height the rigid surface allows, m.
MAX_SPEED, MAX_JUMP, MAX_DEPTH = 5.0, 0.5, 0.02
#: Steps of an episode, of a long one, and of each of a reused env's episodes.
EPISODE_STEPS, LONG_STEPS, LEG_STEPS = 400, 1200, 150
#: Steps of each run of a replay.
REPLAY_STEPS = 100
#: Ground-truth entries of ``info`` checked for non-finite values at every step ...
INFO_ARRAYS = ("slip_velocity", "slip_ratio", "wheel_speed", "wheel_torque", "wheel_power",
               "contact_normal_force", "wheel_centres", "base_position", "base_orientation",
               *SOIL_READINGS, "energy", "progress", "distance_travelled")
#: ... and after reset.
RESET_ARRAYS = ("base_position", "wheel_centres", "sinkage")
#: What a world the rover cannot rest on, or a soil too stiff for the contact's rate, raises
#: (`RoverSim`): a refusal, not a failure.
REFUSALS = ("does not come to rest", "too stiff for the explicit soil contact")


class EpisodeCounts(Counter):
    """An episode's counts, and a line on its failures (``notes``: the first of each kind)."""

    def __init__(self, seed: int) -> None:
        super().__init__(episodes=1)
        self.seed = seed
        self.notes: list[str] = []

    def fail(self, key: str, error: BaseException | str, count: int = 1) -> None:
        """Count ``count`` failures of kind ``key``, noting the first with ``error``."""
        if count <= 0:
            return
        if not self[key]:
            what = error if isinstance(error, str) else f"{type(error).__name__}: {error}"
            self.notes.append(f"seed {self.seed}: {key}: {what}"[:300])
        self[key] += count


def soak_episode(seed: int) -> EpisodeCounts:
    """One soak episode drawn from ``seed``; its counts."""
    counts = EpisodeCounts(seed)
    try:
        _episode(seed, counts)
    except Exception as error:  # noqa: BLE001  (counted; the soak goes on)
        counts.fail("exceptions", error)
    return counts


def _episode(seed: int, counts: EpisodeCounts) -> None:
    rng = np.random.default_rng(seed)
    env_id = draws.draw_env_id(rng)
    kind = str(rng.choice(["fresh", "reuse", "replay"], p=[0.7, 0.2, 0.1]))
    counts[kind] += 1
    course, ground = _course(rng, counts), _ground(rng, counts)
    steps = LONG_STEPS if kind == "fresh" and rng.random() < 0.2 else EPISODE_STEPS
    counts["long_episodes"] += steps == LONG_STEPS
    settings_kind, settings = draws.draw_settings(rng)
    counts[f"settings_{settings_kind}"] += 1
    env = _make(env_id, course, ground, steps, counts, settings)
    if env is None:
        return
    try:
        if kind == "fresh":
            _drive(env, seed, steps, counts)
        elif kind == "reuse":
            for leg in range(3):
                options = {"terrain": _course(rng, counts), "friction": _ground(rng, counts)}
                counts["ground_switches"] += 1
                _drive(env, seed + leg, LEG_STEPS, counts, options)
        else:
            _replay(env, env_id, course, ground, settings, seed, rng, counts)
    finally:
        env.close()


def _course(rng: np.random.Generator, counts: EpisodeCounts) -> str | Terrain:
    kind, course = draws.draw_course(rng)
    counts[f"course_{kind}"] += 1
    return course


def _ground(rng: np.random.Generator, counts: EpisodeCounts) -> Any:
    kind, ground = draws.draw_ground(rng)
    counts[f"ground_{kind}"] += 1
    return ground


def _refused(error: Exception, counts: EpisodeCounts) -> None:
    """A world the rover cannot rest on is refused (counted); anything else is a failure."""
    if isinstance(error, ValueError) and any(text in str(error) for text in REFUSALS):
        counts["refused"] += 1
    else:
        counts.fail("exceptions", error)


def _make(env_id: str, course: Any, ground: Any, steps: int, counts: EpisodeCounts,
          settings: dict[str, Any]) -> gym.Env | None:
    try:
        return gym.make(env_id, terrain=course, friction=ground, max_episode_steps=steps,
                        **settings)
    except Exception as error:  # noqa: BLE001
        _refused(error, counts)
        return None


def _drive(env: gym.Env, seed: int, steps: int, counts: EpisodeCounts,
           options: dict[str, Any] | None = None, mode: str | None = None) -> str | None:
    """Reset (with ``options``) and drive up to ``steps`` steps, checking each; a digest of
    the observations and rewards, or None where the reset with ``options`` was refused
    (counted; the env is then reset without them and driven all the same).

    The actions, and a bad action now and then, are drawn from ``seed``.
    """
    rng = np.random.default_rng([seed, 1])
    refused = False
    try:
        obs, info = env.reset(seed=seed, options=options)
    except Exception as error:  # noqa: BLE001
        _refused(error, counts)
        refused = True
        obs, info = env.reset(seed=seed)  # the env keeps its world: it must still work
    digest = hashlib.sha256(obs.tobytes())
    counts.fail("non_finite", "after reset", int(not (np.isfinite(obs).all() and all(
        np.isfinite(info[key]).all() for key in RESET_ARRAYS))))
    smac = SMACPolicy(env)
    rover = env.unwrapped
    lowest = _lowest_centres(rover.terrain, rover.ground.soil is not None,
                             rover.geometry.wheel_radius)
    bad_at = int(rng.integers(steps)) if rng.random() < 0.3 else -1
    before = info["base_position"]
    mode = mode or draws.draw_mode(rng)
    soil = rover.ground.soil
    on = "steps_on_rigid" if soil is None else (
        "steps_on_fuzzed_soil" if soil.name == draws.FUZZED else "steps_on_soil_preset")
    embedded = MAX_SINKAGE * rover.geometry.wheel_radius
    for step, action in enumerate(draws.actions(mode, rng)):
        if step == bad_at:
            action = _bad_actions(env, rng, counts)
        try:
            smac_action, _ = smac.predict(obs, episode_start=step == 0)
            counts.fail("smac_failures", f"step {step}: a non-finite action",
                        int(not np.isfinite(smac_action).all()))
        except Exception as error:  # noqa: BLE001
            counts.fail("smac_failures", error)
        obs, reward, terminated, truncated, info = env.step(action.astype(np.float32))
        counts["steps"] += 1
        counts[on] += 1
        digest.update(obs.tobytes())
        digest.update(np.float64(reward).tobytes())
        finite = np.isfinite(obs).all() and math.isfinite(reward) and all(
            np.isfinite(info[key]).all() for key in INFO_ARRAYS) and all(
            math.isfinite(term) for term in info["reward_terms"].values())
        at = f"step {step}"
        counts.fail("non_finite", at, int(not finite))
        jump = float(np.linalg.norm(info["base_position"] - before))
        counts.fail("explosions", f"{at}: {jump:.3g} m", int(jump > MAX_JUMP
                                                             or jump / rover.dt > MAX_SPEED))
        before = info["base_position"]
        if finite:
            counts.fail("deep_wheels", at, deep_wheels(info["wheel_centres"], lowest))
            # a wheel past the soil model's depth (it stalls): the presets never should
            counts[f"embedded_{on}"] += int(info["sinkage"].max() > embedded)
        if terminated or truncated or step + 1 >= steps:
            break
    return None if refused else digest.hexdigest()


def _bad_actions(env: gym.Env, rng: np.random.Generator, counts: EpisodeCounts) -> NDArray:
    """Try one or two invalid actions (each must be refused with its error), then return a
    finite out-of-range one (clipped, not refused) for the step."""
    for name in rng.choice(list(draws.BAD_ACTIONS), size=int(rng.integers(1, 3)), replace=False):
        action, error = draws.BAD_ACTIONS[name]
        try:
            env.step(action)
        except error:
            counts["bad_actions_refused"] += 1
        except Exception as wrong:  # noqa: BLE001  (refused, but with the wrong error)
            counts.fail("bad_actions_accepted", wrong)
        else:
            counts.fail("bad_actions_accepted", ValueError(f"{name} action accepted"))
    counts["huge_actions"] += 1
    return draws.HUGE_ACTION


def _replay(env: gym.Env, env_id: str, course: Any, ground: Any, settings: dict[str, Any],
            seed: int, rng: np.random.Generator, counts: EpisodeCounts) -> None:
    """Drive ``seed`` four ways (this env, again, after another ground, a fresh env) and
    count runs that differ from the first."""
    mode = draws.draw_mode(rng)
    first = _drive(env, seed, REPLAY_STEPS, counts, mode=mode)
    runs = [_drive(env, seed, REPLAY_STEPS, counts, mode=mode)]
    _, other = draws.draw_ground(rng)
    counts["ground_switches"] += 2
    _drive(env, seed + 1, 20, counts, {"friction": other})
    runs.append(_drive(env, seed, REPLAY_STEPS, counts, {"terrain": course, "friction": ground},
                       mode=mode))
    fresh = _make(env_id, course, ground, EPISODE_STEPS, counts, settings)
    if fresh is not None:
        try:
            runs.append(_drive(fresh, seed, REPLAY_STEPS, counts, mode=mode))
        finally:
            fresh.close()
    runs = [run for run in runs if run is not None]  # a refused reset drove another world
    counts["determinism_checks"] += len(runs)
    counts.fail("nondeterministic", f"{len(runs)} replays of {mode} actions",
                sum(run != first for run in runs))


def _lowest_centres(terrain: Terrain, on_soil: bool, radius: float
                    ) -> dict[str, tuple[NDArray, NDArray]]:
    """The lowest a wheel centre can be on each side: the rigid surface dilated by the wheel
    (on soil, the bed under the soil and the rigid parts of the course on it)."""
    left, right = rigid_profiles(terrain, on_soil)
    rigid = replace(terrain, z_left=left, z_right=right)
    return {side: rigid.wheel_centre_path(radius, side) for side in ("left", "right")}


def deep_wheels(centres: NDArray, lowest: dict[str, tuple[NDArray, NDArray]]) -> int:
    """Wheels whose centre is more than `MAX_DEPTH` below the lowest it can be.

    The heightfield carries the left profile for y > 0 and the right one for y < 0, and
    between its two middle columns (|y| < `TRACK_COLUMN_SPACING` / 2) it runs from one to
    the other: a wheel within a column spacing of the middle is held to the lower side's.
    """
    deep = 0
    for x, y, z in centres:
        if not COURSE_X[0] < x < COURSE_X[1]:
            continue
        sides = ("left", "right") if abs(y) < TRACK_COLUMN_SPACING else (
            ("left",) if y > 0 else ("right",))
        floor = min(np.interp(x, *lowest[side]) for side in sides)
        deep += int(z < floor - MAX_DEPTH)
    return deep
