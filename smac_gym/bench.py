"""Speed benchmark: ``python -m smac_gym.bench [--out DIR] [--json] [--collision]``.

Measures, in one run on one machine (timings are meant to be compared as
ratios, machines are noisy):

* ``physics_steps_per_s``: bare ``stepSimulation`` calls in the environment's
  own world, the rover rolling over the ``step`` course (the wheel servos'
  torques, which `RoverSim.run` sets before each physics step, are not set:
  this is PyBullet's own cost);
* ``env_steps_per_s``: ``env.step`` with `UniformSpeedPolicy` on the same
  traverse; ``env_step_over_physics`` is one env step's time divided by
  ``substeps`` bare physics steps (target ≤ 1.10: the servos, the state and
  the sensors together within a tenth of the physics);
* ``real_time_factor``: simulated seconds per wall-clock second (target ≥ 15);
* ``reset_ms``: median ``reset()`` on an unchanged course (target ≤ 5 ms);
* ``reset_new_terrain_ms``: median ``reset()`` that swaps the course;
* ``smac_update_us``: median time of one SMAC estimator update (both sides:
  kinematics, localization, profiling) per control tick over a traverse of the
  ``step`` course, and ``smac_share_of_env_step`` (target ≤ 100 µs and ≤ 5 %);
  ``smac_control_us``: the wheel-speed controller that follows it (both sides);
* ``joint_update_us``: the same for SMAC's joint estimator (`JointEstimator`, a
  particle filter over position and profile; pure numpy, so the same with or
  without numba), and ``joint_share_of_env_step`` (target ≤ 1 ms and ≤ 30 %);
* ``contact_angle_update_us``: median time of one contact-angle estimator update
  (both sides) per control tick over traverses of the ``step`` course (target
  ≤ 50 µs), ``contact_angle_control_us`` the rest of `ContactAnglePolicy`'s
  tick (its controller); ``crab_contact_angle_update_us`` the same update on
  the CRAB, whose rolling rear bogie needs 3-D kinematics (target ≤ 50 µs);
  ``contact_angle_over_smac_update`` (and ``crab_…``) the update over SMAC's
  (target ≤ 0.25), SMAC's estimator updated in the same traverses
  (``paired_smac_update_us``, ``crab_paired_smac_update_us``); each of the three
  updates is timed on its own third of the ticks, where it runs first after the
  physics step, interleaved tick by tick, so the machine's speed all but cancels in the
  ratio; ``contact_angle_python_update_us``
  (and ``crab_…``) the same update run as Python (what runs without numba) on the
  same readings, and its ratios over SMAC's, ``contact_angle_python_over_smac_update``
  and ``crab_…`` (target ≤ 0.25);
* ``sand_env_steps_per_s``, ``sand_over_rigid_env_step`` and
  ``sand_real_time_factor``: ``env.step`` on the ``hill`` course on sand (the
  soil model at every physics step), blocks alternating with the same step on
  the rigid hill (targets ≤ 1.3 and ≥ 12).

The env step and the bare physics steps alternate, block by block, and the
medians are reported.
``--collision`` adds the measurement behind the terrain's collision
representation: a heightfield at several resolutions against convex pieces.
Figures past their target are marked ``MISSED``; ``--check`` makes the
command exit with status 1 when any is.  With ``--json`` the last line
printed is one JSON object (``missed`` lists the figures past their target).

Every run writes a run folder, ``--out`` (default ``runs/bench``): ``bench.json``
(the figures), ``summary.md`` (the table), ``run.json`` (the command, wall time,
versions and the machine: CPU model, cores, memory).  ``docs/performance.md``
embeds the committed one, ``--out docs/performance/bench``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation.docs import run_record
from smac_gym.evaluation.run_folder import RunFolder
from smac_gym.policies import ContactAnglePolicy, SMACPolicy, UniformSpeedPolicy
from smac_gym.rover.assets import urdf_path
from smac_gym.rover.geometry import RoverGeometry
from smac_gym.rover.ground import Ground
from smac_gym.rover.sim import SIM_HZ, RoverSim
from smac_gym.rover.terrain import COURSE_X, RESOLUTION, Terrain
from smac_gym.rover.world import TRACK_COLUMN_SPACING, TRACK_COLUMNS
from smac_gym.traction.estimator import ContactAngleEstimator


def _time_steps(env: gym.Env, blocks: int) -> tuple[float, float]:
    """Median wall time of one env step and of one bare physics step, s.

    Blocks alternate, in the same world and state: one ``env.step`` of the
    uniform-speed policy, then ``substeps`` bare ``stepSimulation`` calls (the
    wheels coast: no servo torques).  Alternating at this grain cancels the drift of a
    shared machine's speed out of the ratio.
    """
    rover = env.unwrapped
    policy = UniformSpeedPolicy(env)
    step_simulation = rover.sim.client.stepSimulation
    observation, _ = env.reset(seed=0)
    env_times, physics_times = [], []
    episode = 0
    for _ in range(blocks):
        start = time.perf_counter()
        observation, _, terminated, truncated, _ = env.step(policy.predict(observation)[0])
        middle = time.perf_counter()
        for _ in range(rover.substeps):
            step_simulation()
        end = time.perf_counter()
        env_times.append(middle - start)
        physics_times.append((end - middle) / rover.substeps)
        if terminated or truncated:
            episode += 1
            observation, _ = env.reset(seed=episode)
    return statistics.median(env_times), statistics.median(physics_times)


def _time_grounds(rigid: gym.Env, soft: gym.Env, blocks: int) -> tuple[float, float]:
    """Median wall time of one env step on rigid ground and on soil, s, blocks alternating.

    Both envs drive the uniform-speed policy over the same course.
    """
    times: dict[int, list[float]] = {0: [], 1: []}
    envs = (rigid, soft)
    policies = [UniformSpeedPolicy(env) for env in envs]
    observations = [env.reset(seed=0)[0] for env in envs]
    for _ in range(blocks):
        for k, (env, policy) in enumerate(zip(envs, policies, strict=True)):
            action = policy.predict(observations[k])[0]
            start = time.perf_counter()
            observations[k], _, terminated, truncated, _ = env.step(action)
            times[k].append(time.perf_counter() - start)
            if terminated or truncated:
                observations[k], _ = env.reset(seed=len(times[k]))
    return statistics.median(times[0]), statistics.median(times[1])


def _time_resets(env: gym.Env, repeats: int, new_terrain: bool) -> float:
    """Median reset time, ms; ``new_terrain`` alternates two courses."""
    courses = ["hill", "step"]
    times = []
    for k in range(repeats):
        options = {"terrain": courses[k % 2]} if new_terrain else None
        start = time.perf_counter()
        env.reset(seed=k, options=options)
        times.append(time.perf_counter() - start)
    env.reset(options={"terrain": "step"})
    return 1e3 * statistics.median(times)


def _time_smac(env: gym.Env, episodes: int = 3, estimator: str = "grid") -> tuple[float, float]:
    """Median µs of SMAC's estimator update and of its controller, timed inside traverses."""
    policy = SMACPolicy(env, estimator=estimator)
    estimator = policy.estimator
    updates, controls = [], []
    for seed in range(episodes):
        observation, _ = env.reset(seed=seed)
        policy.reset(observation)
        while True:
            start = time.perf_counter()
            estimator.update(observation)
            middle = time.perf_counter()
            action = policy.act()
            end = time.perf_counter()
            updates.append(middle - start)
            controls.append(end - middle)
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    return 1e6 * statistics.median(updates), 1e6 * statistics.median(controls)


def _time_contact_angles(env_id: str, episodes: int = 3) -> dict[str, float]:
    """Median µs, timed inside traverses of the step: ``update``, the contact-angle
    estimator's update; ``control``, the rest of `ContactAnglePolicy.predict` (its
    controller); ``python``, the same update run as Python (what runs without numba) on
    the same readings by a second estimator; ``smac``, SMAC's estimator update on the same
    ticks' observations (a third estimator), the reference the ratios are taken against.

    All three update on every tick, and each is timed on the ticks where it runs first
    after the physics step, which has emptied the CPU's caches, as each does in its own
    policy: they take that place in turn, tick by tick, so each figure is the median of
    a third of the ticks, and the machine's speed, which changes within a run, all but
    cancels in the ratios.  ``control`` is the policy's tick less the two updates in it, timed on
    the ticks where SMAC's update runs first.
    """
    env = gym.make(env_id, terrain="step")
    policy = ContactAnglePolicy(env)
    smac = SMACPolicy(env)
    estimator = policy.estimator
    shadow = ContactAngleEstimator(estimator.geometry, estimator.dt, estimator.max_motor_speed,
                                   compiled=False)
    estimator_update = estimator.update
    updates, controls, pythons, smacs = [], [], [], []
    first = "smac"  # which update runs first after this tick's physics step
    inside = 0.0  # s, the two updates' time in this tick's policy

    def timed_update(*args: Any) -> Any:
        nonlocal inside
        order = (shadow.update, estimator_update)
        if first == "compiled":
            order = order[::-1]
        inside = 0.0
        for update in order:
            start = time.perf_counter()
            update(*args)
            elapsed = time.perf_counter() - start
            inside += elapsed
            if update is order[0] and first != "smac":
                (updates if update is estimator_update else pythons).append(elapsed)
        return estimator.contact_angles

    estimator.update = timed_update  # type: ignore[method-assign]
    tick = 0
    for seed in range(episodes):
        observation, _ = env.reset(seed=seed)
        smac.reset(observation)
        while True:
            first = ("python", "compiled", "smac")[tick % 3]
            tick += 1
            if first == "smac":
                start = time.perf_counter()
                smac.estimator.update(observation)
                middle = time.perf_counter()
                action, _ = policy.predict(observation)
                smacs.append(middle - start)
                controls.append(time.perf_counter() - middle - inside)
            else:
                action, _ = policy.predict(observation)
                smac.estimator.update(observation)
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    env.close()
    return {"update": 1e6 * statistics.median(updates),
            "python": 1e6 * statistics.median(pythons),
            "control": 1e6 * statistics.median(controls), "smac": 1e6 * statistics.median(smacs)}


def run(blocks: int = 2000, resets: int = 200, traverses: int = 3) -> dict[str, Any]:
    """Measure the environment on the ``step`` course; returns the figures (the estimators
    timed over ``traverses`` traverses each)."""
    env = gym.make("smac_gym/RockerBogie-v0", terrain="step")
    rover = env.unwrapped
    _time_steps(env, blocks=100)  # warm up
    env_step, physics_step = _time_steps(env, blocks)
    smac_update, smac_control = _time_smac(env, traverses)
    joint_update, _ = _time_smac(env, traverses, estimator="joint")
    contact = _time_contact_angles("smac_gym/RockerBogie-v0", traverses)
    crab = _time_contact_angles("smac_gym/Crab-v0", traverses)
    # on the hill, which the rover crosses on both grounds (on sand the step is a
    # rigid ledge it stays stuck at)
    rigid = gym.make("smac_gym/RockerBogie-v0", terrain="hill")
    sand = gym.make("smac_gym/RockerBogie-v0", terrain="hill", friction="sand")
    _time_grounds(rigid, sand, blocks=50)  # warm up
    rigid_step, sand_step = _time_grounds(rigid, sand, blocks)
    rigid.close()
    sand.close()
    result = {
        "physics_steps_per_s": round(1.0 / physics_step, 1),
        "env_steps_per_s": round(1.0 / env_step, 1),
        "substeps": rover.substeps,
        "env_step_over_physics": round(env_step / (rover.substeps * physics_step), 3),
        "real_time_factor": round(rover.dt / env_step, 2),
        "reset_ms": round(_time_resets(env, resets, new_terrain=False), 3),
        "reset_new_terrain_ms": round(_time_resets(env, resets // 4, new_terrain=True), 3),
        "smac_update_us": round(smac_update, 1),
        "smac_share_of_env_step": round(smac_update * 1e-6 / env_step, 4),
        "joint_update_us": round(joint_update, 1),
        "joint_share_of_env_step": round(joint_update * 1e-6 / env_step, 4),
        "smac_control_us": round(smac_control, 1),
        "contact_angle_update_us": round(contact["update"], 1),
        "contact_angle_control_us": round(contact["control"], 1),
        "crab_contact_angle_update_us": round(crab["update"], 1),
        "contact_angle_over_smac_update": round(contact["update"] / contact["smac"], 3),
        "crab_contact_angle_over_smac_update": round(crab["update"] / crab["smac"], 3),
        "contact_angle_python_update_us": round(contact["python"], 1),
        "crab_contact_angle_python_update_us": round(crab["python"], 1),
        "contact_angle_python_over_smac_update": round(contact["python"] / contact["smac"], 3),
        "crab_contact_angle_python_over_smac_update": round(crab["python"] / crab["smac"], 3),
        "paired_smac_update_us": round(contact["smac"], 1),
        "crab_paired_smac_update_us": round(crab["smac"], 1),
        "sand_env_steps_per_s": round(1.0 / sand_step, 1),
        "sand_over_rigid_env_step": round(sand_step / rigid_step, 3),
        "sand_real_time_factor": round(rover.dt / sand_step, 2),
        "machine": machine(),
    }
    env.close()
    return result


# --------------------------------------------------- collision representation
def _replace_ground(sim: RoverSim, kind: str, resolution: float) -> None:
    """Swap the simulator's course for an 8 cm step at x = 1 m built as ``kind``."""
    client = sim.client
    client.removeBody(sim.terrain_id)
    x = np.arange(COURSE_X[0], COURSE_X[1] + resolution / 2, resolution)
    if kind == "heightfield":
        data = np.repeat(np.where(x >= 1.0, 0.08, 0.0)[:, None], TRACK_COLUMNS, axis=1)
        shape = client.createCollisionShape(
            client.GEOM_HEIGHTFIELD, meshScale=[resolution, TRACK_COLUMN_SPACING, 1.0],
            heightfieldData=data.T.ravel().tolist(), numHeightfieldRows=len(x),
            numHeightfieldColumns=TRACK_COLUMNS)
        bodies = [client.createMultiBody(0, shape, basePosition=[x.mean(), 0.0, 0.04])]
    else:  # convex pieces: a plane, and a box whose face is the step
        plane = client.createCollisionShape(client.GEOM_PLANE)
        box = client.createCollisionShape(client.GEOM_BOX, halfExtents=[3.0, 1.0, 0.04])
        bodies = [client.createMultiBody(0, plane),
                  client.createMultiBody(0, box, basePosition=[4.0, 0.0, 0.04])]
    for body in bodies:
        client.changeDynamics(body, -1, lateralFriction=0.9)


def compare_collision(seconds: float = 12.0) -> list[dict[str, Any]]:
    """Physics speed and step sharpness of heightfield resolutions vs convex pieces.

    The rover, wheels at the uniform speed, drives for ``seconds`` over an 8 cm
    step.  Reported: physics steps per second (with the wheel servos), the horizontal run of the
    step face (one grid cell for a heightfield, 0 for a box) and whether the
    rover got over the step.
    """
    geometry = RoverGeometry.from_urdf(urdf_path("rocker_bogie"))
    rows = []
    for kind, resolution in [("heightfield", 0.005), ("heightfield", 0.01),
                             ("heightfield", 0.02), ("convex pieces", 0.0)]:
        sim = RoverSim(geometry, Terrain.preset("flat"), Ground.make("high"), 1 / SIM_HZ)
        _replace_ground(sim, kind, resolution or RESOLUTION)
        sim.command_wheel_speeds(np.full(6, 0.15 / geometry.wheel_radius))
        steps = int(seconds * SIM_HZ)
        start = time.perf_counter()
        result = sim.run(steps)  # the wheel servos need their torques at every physics step
        rate = steps / (time.perf_counter() - start)
        rows.append({"representation": kind, "resolution_m": resolution,
                     "physics_steps_per_s": round(rate), "step_face_run_m": resolution,
                     "climbed": bool(sim.state(result.soil).base_position[2] > 0.30)})
        sim.close()
    return rows


#: Targets: figure -> (comparison, bound), e.g. ``("<=", 1.10)``.
TARGETS: dict[str, tuple[str, float]] = {
    "env_step_over_physics": ("<=", 1.10), "real_time_factor": (">=", 15.0),
    "reset_ms": ("<=", 5.0), "smac_update_us": ("<=", 100.0),
    "smac_share_of_env_step": ("<=", 0.05),
    "joint_update_us": ("<=", 1000.0), "joint_share_of_env_step": ("<=", 0.30),
    "contact_angle_update_us": ("<=", 50.0), "crab_contact_angle_update_us": ("<=", 50.0),
    "contact_angle_over_smac_update": ("<=", 0.25),
    "crab_contact_angle_over_smac_update": ("<=", 0.25),
    "contact_angle_python_over_smac_update": ("<=", 0.25),
    "crab_contact_angle_python_over_smac_update": ("<=", 0.25),
    "sand_over_rigid_env_step": ("<=", 1.3), "sand_real_time_factor": (">=", 12.0),
}


def missed(result: dict[str, Any]) -> list[str]:
    """The figures of ``result`` that miss their `TARGETS`."""
    return [key for key, (comparison, bound) in TARGETS.items() if key in result
            and not (result[key] <= bound if comparison == "<=" else result[key] >= bound)]


def machine() -> str:
    """The machine in words: CPU model, cores, memory (from ``/proc`` where there is one)."""
    model, memory = platform.processor() or platform.machine(), ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
        for line in Path("/proc/meminfo").read_text().splitlines():
            if line.startswith("MemTotal"):
                memory = f", {int(line.split()[1]) / 2**20:.0f} GiB"
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores{memory}, python {platform.python_version()}"


def table(result: dict[str, Any]) -> str:
    """The figures as a Markdown table: value, target, and whether it is met."""
    lines = ["| figure | value | target | |", "|---|---|---|---|"]
    for key, value in result.items():
        if key in ("collision", "missed", "machine"):
            continue
        comparison, bound = TARGETS.get(key, ("", ""))
        target = f"{comparison.replace('<=', '≤').replace('>=', '≥')} {bound}" if comparison else ""
        verdict = "missed" if key in result["missed"] else "met" if comparison else ""
        lines.append(f"| `{key}` | {value} | {target} | {verdict} |")
    if result.get("collision"):
        lines += ["", "| representation | grid (m) | physics steps/s | step face run (m) "
                      "| climbed |", "|---|---|---|---|---|"]
        lines += [f"| {r['representation']} | {r['resolution_m']} | {r['physics_steps_per_s']} "
                  f"| {r['step_face_run_m']} | {r['climbed']} |" for r in result["collision"]]
    return "\n".join(lines)


def write_run(out: Path, result: dict[str, Any], command: list[str], started: float) -> None:
    """The run folder: ``bench.json``, ``summary.md`` and ``run.json``, all of them or none
    (`RunFolder`)."""
    record = run_record(command, started)
    record["machine"] = result["machine"]
    with RunFolder(out) as folder:
        for name, text in (("bench.json", json.dumps(result, indent=2)),
                           ("summary.md", table(result)),
                           ("run.json", json.dumps(record, indent=2))):
            (folder / name).write_text(text + "\n")


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print it; returns the exit status (1: ``--check`` and a miss)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--json", action="store_true", help="print one JSON object last")
    parser.add_argument("--blocks", type=int, default=2000,
                        help="alternating env-step / physics timing blocks")
    parser.add_argument("--traverses", type=int, default=3,
                        help="traverses of the step over which each estimator is timed")
    parser.add_argument("--collision", action="store_true",
                        help="also compare heightfield resolutions with convex pieces")
    parser.add_argument("--check", action="store_true",
                        help="exit with status 1 if a figure misses its target")
    parser.add_argument("--out", type=Path, default=Path("runs/bench"),
                        help="run folder written (docs: --out docs/performance/bench)")
    args = parser.parse_args(argv)
    started = time.perf_counter()
    if args.traverses < 1:
        parser.error("--traverses must be at least 1")
    result = run(blocks=args.blocks, traverses=args.traverses)
    if args.collision:
        result["collision"] = compare_collision()
    result["missed"] = missed(result)
    command = ["python", "-m", "smac_gym.bench", *(sys.argv[1:] if argv is None else argv)]
    write_run(args.out, result, command, started)
    status = 1 if args.check and result["missed"] else 0
    if args.json:
        print(json.dumps(result))
        return status
    print(f"{'figure':<26}{'value':>14}  target")
    for key, value in result.items():
        if key in ("collision", "missed"):
            continue
        comparison, bound = TARGETS.get(key, ("", ""))
        target = f"{comparison.replace('<=', '≤').replace('>=', '≥')} {bound}" if comparison else ""
        mark = "  MISSED" if key in result["missed"] else ""
        print(f"{key:<26}{value!s:>14}  {target}{mark}")
    for row in result.get("collision", []):
        print(f"  {row['representation']:<14} {row['resolution_m']:.3f} m: "
              f"{row['physics_steps_per_s']:>6} steps/s, step face run {row['step_face_run_m']} m,"
              f" climbed {row['climbed']}")
    if result["missed"]:
        print(f"missed: {', '.join(result['missed'])}")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
