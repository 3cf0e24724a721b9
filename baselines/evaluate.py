"""Baseline evaluation: policies × courses × seeds; the metrics table and the paper's figures.

    python baselines/evaluate.py                      # the paper's courses, all policies
    python baselines/evaluate.py --terrains step hill --frictions high --episodes 10
    python baselines/evaluate.py --policies uniform smac oracle ppo --frictions high --episodes 10
    python baselines/evaluate.py --courses paper random:high     # the suite and random courses
    python baselines/evaluate.py --courses pool       # the sand pool, smoothed and slack sand

By default it runs the paper's courses (`DEFAULT_SUITE`: step, hill and
smooth_step at high friction; the sand pool's brick step, wooden hill and
stones on the smoothed and the slack sand) for uniform speed, SMAC and its
oracle, contact-angle traction control and its oracle (``--policies ppo``,
``sac``, ``smac+ppo`` or ``smac+sac`` adds a learned policy: the model in
``agents/trained/<name>_<rover>``, ``+`` written ``_``, or ``--model PATH``, a
folder written by ``agents/train.py``; ``smac_ground_speed``, ``smac_sinkage``,
``smac_sensors``, ``smac_joint`` and ``smac_joint_sensors`` add SMAC's variants of the
paper's outlook, their env made with the optional sensors they read, docs/outlook.md), and
writes to ``--out``: ``summary.json`` / ``.csv`` / ``.md`` (the table, also
printed), ``episodes.csv`` (every episode's metrics, by seed: policies on the
same course and seed drove the same ground), ``run.json`` (command line, seeds,
versions) and the
figures: profiled vs true wheel paths (paper Fig. 5), wheel centres against
time (Fig. 6), commanded vs ideal wheel speeds (Fig. 7), belief snapshots
(Fig. 3) and slip/energy bars.  Metrics: see `smac_gym.evaluation.metrics`.  The same
``--seed`` gives the same table whatever ``--workers``.

A run replaces the outputs of an earlier run in ``--out`` (the files named
above, `OUTPUTS`, figures included, even those this run does not draw); other
files there are left alone.  ``--out`` is checked for writing, and model
folders for their files, before any episode runs.  SIGINT (Ctrl-C) or SIGTERM
stops the worker processes and exits with status 128 + the signal's number.
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import importlib.util
import itertools
import json
import logging
import multiprocessing
import os
import platform
import signal
import sys
import tempfile
import threading
import time
import zipfile
from collections.abc import Callable, Iterator
from importlib import metadata
from pathlib import Path
from typing import Any


def _say_stopped(signum: int, outcome: str) -> None:
    """The one line a signal's stop prints on stderr."""
    sys.stderr.write(f"\nevaluate.py: stopped by {signal.Signals(signum).name}; {outcome}\n")
    sys.stderr.flush()


def _stop_while_importing(signum: int, frame: Any) -> None:
    """SIGINT or SIGTERM before `main` takes over: nothing has started, so stop now, saying so."""
    _say_stopped(signum, "no results written")
    raise SystemExit(128 + signum)


if __name__ == "__main__":  # the imports below take a second or two
    for _signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(_signum, _stop_while_importing)

from tqdm import tqdm

import smac_gym  # noqa: F401  (registers the environments)
from smac_gym.evaluation import plots
from smac_gym.evaluation.episode import Trace
from smac_gym.evaluation.metrics import DIG_IN_DEPTH
from smac_gym.evaluation.run_folder import RunFolder
from smac_gym.evaluation.summary import (
    DEFAULT_SUITE,
    INDOOR_SUITE,
    METRICS,
    PAPER_SUITE,
    POOL_SUITE,
    ROVERS,
    episode_cost,
    format_table,
    ground_spec,
    run_seeds,
    summarize,
)
from smac_gym.policies.learned import rl_models
from smac_gym.policies.registry import LEARNED, POLICIES, VARIANTS
from smac_gym.rover.ground import GROUND_PRESETS, Ground
from smac_gym.rover.sensors import MAX_NOISE_SCALE
from smac_gym.rover.state import GRAVITIES, gravity_of
from smac_gym.rover.terrain import PRESETS

#: The shipped models: agents/trained/<algo>_<rover>.
TRAINED = Path(__file__).resolve().parents[1] / "agents" / "trained"
#: Every file a run writes in --out (a new run replaces them all).
OUTPUTS = ("summary.json", "summary.csv", "summary.md", "episodes.csv", "run.json",
           "slip_energy.png", "fig5_wheel_paths.png", "fig6_wheel_xz_time.png", "fig3_belief.png",
           "fig7_wheel_speeds.png", "fig9_sand_profile.png", "fig10_brick_step_speeds.png")
#: The files of a model folder (agents/train.py writes them).
MODEL_FILES = ("config.yml", "model.zip", "vecnormalize.pkl")


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived (``written``: after the outputs were in place)."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum
        self.written = False


def _interrupt(signum: int, frame: Any) -> None:
    raise Interrupted(signum)


class HelpWithDefaults(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default, but not an absent one (None): its help says what happens."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        return action.help if action.default is None else super()._get_help_string(action)


#: The names ``--courses`` takes for a suite of courses.
SUITES = {"default": DEFAULT_SUITE, "indoor": INDOOR_SUITE, "pool": POOL_SUITE,
          "paper": PAPER_SUITE}


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0],
                                     formatter_class=HelpWithDefaults)
    parser.add_argument("--rovers", nargs="+", default=["rocker_bogie"],
                        help=f"rovers, from: {', '.join(ROVERS)}")
    parser.add_argument("--policies", nargs="+", default=list(POLICIES),
                        help=f"policies, from: {', '.join([*POLICIES, *VARIANTS, *LEARNED])} "
                             "(smac_*: the optional ground sensors, the joint estimator)")
    parser.add_argument("--model", type=Path, help="model folder of the learned policy (without "
                        "it: agents/trained/<algo>_<rover>)")
    parser.add_argument("--terrains", nargs="+",
                        help=f"courses, from: {', '.join(PRESETS)} (with --frictions: every "
                             "pair; neither: the default suite)")
    parser.add_argument("--frictions", nargs="+",
                        help=f"grounds, from: {', '.join(GROUND_PRESETS)}, or a friction "
                             "coefficient μ (0.5)")
    parser.add_argument("--courses", nargs="+", metavar="TERRAIN:FRICTION",
                        help="courses as pairs, e.g. random:high, or suites: 'indoor' (the "
                             "paper's indoor obstacles), 'pool' (its sand pool on both sand "
                             "states), 'default' (both) or 'paper' (indoor and the sand rows "
                             "from before the pool) (instead of --terrains and --frictions)")
    parser.add_argument("--episodes", type=int, default=4,
                        help="seeds per policy and course (the committed tables: 12)")
    parser.add_argument("--seed", type=int, default=0, help="first seed")
    parser.add_argument("--out", type=Path, default=Path("runs/evaluation"), help="output folder")
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                        help="worker processes, or a local Ray's CPUs (the default is this "
                             "machine's cores)")
    parser.add_argument("--batch", type=int, default=4,
                        help="episodes per task (a task runs its seeds in one env)")
    parser.add_argument("--backend", choices=("pool", "ray"), default="pool",
                        help="a process pool on this machine, or Ray (the ray extra)")
    parser.add_argument("--gravity", default="earth",
                        help=f"{', '.join(GRAVITIES)} or a number in m/s² (every episode)")
    parser.add_argument("--sensor-noise", type=float, default=1.0,
                        help="scale of every sensor's noise, bias and quantization (0: exact "
                             f"readings; at most {MAX_NOISE_SCALE:g}; every episode)")
    parser.add_argument("--address", help="with --backend ray: a running Ray cluster's address "
                        "(ray start --head prints it); default: start a local Ray")
    args = parser.parse_args(argv)
    if args.gravity not in GRAVITIES:  # a name of GRAVITIES as it is, else a number in m/s²
        with contextlib.suppress(ValueError):
            args.gravity = float(args.gravity)
    try:
        gravity_of(args.gravity)
    except (ValueError, TypeError) as error:
        parser.error(f"--gravity: {error}")
    if not 0.0 <= args.sensor_noise <= MAX_NOISE_SCALE:  # NaN fails too
        parser.error(f"--sensor-noise must be in [0, {MAX_NOISE_SCALE:g}], got "
                     f"{args.sensor_noise}")
    checks = (("rover", args.rovers, ROVERS),
              ("policy", args.policies, [*POLICIES, *VARIANTS, *LEARNED]),
              ("terrain", args.terrains or [], PRESETS))
    for kind, names, valid in checks:
        for name in names:
            if name not in valid:
                parser.error(f"unknown {kind} {name!r}; valid: {', '.join(valid)}")
    for name in args.frictions or []:
        try:
            ground_spec(name)
        except (ValueError, TypeError) as error:
            parser.error(f"--frictions: {error}")
    if args.courses is not None:
        if args.terrains is not None or args.frictions is not None:
            parser.error("--courses replaces --terrains and --frictions: give one or the other")
        for course in args.courses:
            terrain, _, friction = course.partition(":")
            if course in SUITES:
                continue
            if terrain not in PRESETS or not friction:
                parser.error(f"--courses: {course!r} is not a suite ({', '.join(SUITES)}) nor "
                             f"TERRAIN:FRICTION with a terrain from: {', '.join(PRESETS)}")
            try:
                ground_spec(friction)
            except (ValueError, TypeError) as error:
                parser.error(f"--courses {course}: {error}")
    if args.episodes < 1 or args.workers < 1 or args.batch < 1:
        parser.error("--episodes, --workers and --batch must be at least 1")
    if args.address is not None and args.backend != "ray":
        parser.error("--address needs --backend ray")
    # found, not imported: an environment variable must be set first (run_tasks_ray)
    if args.backend == "ray" and importlib.util.find_spec("ray") is None:
        parser.error("--backend ray needs Ray: pip install -e '.[ray]'")
    learned = [p for p in args.policies if p in LEARNED]
    if args.model is not None and len(learned) != 1:
        parser.error("--model needs exactly one learned policy in --policies "
                     f"({', '.join(LEARNED)})")
    if learned:
        try:
            rl_models()
        except ModuleNotFoundError as error:
            parser.error(str(error))
    for policy in learned:
        for rover in args.rovers:
            folder = model_folder(args, policy, rover)
            if not (folder / "config.yml").is_file():
                parser.error(f"no {policy} model for {rover} in {folder}; train one with "
                             "agents/train.py (docs/training.md) or pass --model PATH")
            missing = [name for name in MODEL_FILES if not (folder / name).is_file()]
            if missing:
                parser.error(f"model folder {folder} lacks {', '.join(missing)} "
                             "(agents/train.py writes them)")
            if not zipfile.is_zipfile(folder / "model.zip"):
                parser.error(f"model folder {folder}: model.zip is not a readable zip file "
                             "(truncated?)")
    try:  # refused now rather than after the whole run
        args.out.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=args.out):
            pass
    except OSError as error:
        parser.error(f"--out {args.out}: cannot write there ({error.strerror or error})")
    return args


def model_folder(args: argparse.Namespace, policy: str, rover: str) -> Path:
    """The model folder of a learned policy: --model, or the shipped one
    (``agents/trained/ppo_rocker_bogie``, ``…/smac_ppo_rocker_bogie`` for ``smac+ppo``)."""
    if args.model is not None:
        return args.model
    return TRAINED / f"{policy.replace('+', '_')}_{rover}"


def courses(args: argparse.Namespace) -> list[tuple[str, str]]:
    """The (terrain, friction) pairs to run."""
    if args.courses is not None:
        pairs: list[tuple[str, str]] = []
        for course in args.courses:
            terrain, _, friction = course.partition(":")
            for pair in SUITES.get(course, [(terrain, friction)]):
                if pair not in pairs:
                    pairs.append(pair)
        return pairs
    if args.terrains is None and args.frictions is None:
        return list(DEFAULT_SUITE)
    terrains = args.terrains or ["step", "hill", "smooth_step"]
    return list(itertools.product(terrains, args.frictions or ["high"]))


def write_outputs(out: Path, rows: list[dict[str, Any]], traces: dict[tuple, Trace],
                  run: dict[str, Any]) -> list[Path]:
    """Write the summary files, the run record and the figures in place of an earlier run's
    (`OUTPUTS`), all of them or none (`RunFolder`); returns the figure paths.  Other files
    in ``out`` are left alone.
    """
    folder = RunFolder(out, replaces=OUTPUTS)
    try:
        with folder as partial:
            figures = _write(partial, rows, traces, run)
    except Interrupted as stopped:
        stopped.written = folder.moved  # it came during the renames: the outputs are in
        raise
    return [out / path.name for path in figures]


def _write(out: Path, rows: list[dict[str, Any]], traces: dict[tuple, Trace],
           run: dict[str, Any]) -> list[Path]:
    keys = ["rover", "policy", "terrain", "friction", "episodes"] + [
        k for m in METRICS for k in (m, f"{m}_ci95")]
    (out / "summary.json").write_text(json.dumps([{k: r[k] for k in keys} for r in rows],
                                                 indent=2))
    with open(out / "summary.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=keys)
        writer.writeheader()
        writer.writerows({k: ("" if r[k] is None else r[k]) for k in keys} for r in rows)
    (out / "summary.md").write_text(format_table(rows) + "\n")
    episode_keys = ["rover", "policy", "terrain", "friction", "seed", *METRICS]
    with open(out / "episodes.csv", "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=episode_keys)
        writer.writeheader()
        for r in rows:
            for episode in r["per_episode"]:
                writer.writerow({**{k: r[k] for k in episode_keys[:4]},
                                 **{k: episode[k] for k in episode_keys[4:]}})
    (out / "run.json").write_text(json.dumps(run, indent=2))
    figures = [plots.slip_energy_bars(rows, out / "slip_energy.png")]  # every figure in OUTPUTS
    smac = [t for (p, *_), t in traces.items() if p == "smac"]
    if smac:
        figures.append(plots.wheel_paths(smac[:3], out / "fig5_wheel_paths.png"))
        figures.append(plots.wheel_xz_time(smac[0], out / "fig6_wheel_xz_time.png"))
        figures.append(plots.beliefs(smac[0], out / "fig3_belief.png"))
    first = next(iter(traces.values()))
    same_course = [t for t in traces.values()
                   if (t.terrain, t.friction) == (first.terrain, first.friction)]
    figures.append(plots.wheel_speeds(same_course, out / "fig7_wheel_speeds.png"))
    # the paper's sand figures, from SMAC's traces of the first rover on the brick step
    rover = next(iter(traces))[3]
    bricks = [trace for (policy, terrain, _, on), trace in traces.items()
              if policy == "smac" and terrain == "brick_step" and on == rover]
    if any(Ground.make(ground_spec(trace.friction)).soil is not None for trace in bricks):
        figures.append(plots.sand_profile(bricks, out / "fig9_sand_profile.png"))
        figures.append(plots.brick_step_speeds(bricks, DIG_IN_DEPTH,
                                               out / "fig10_brick_step_speeds.png"))
    return figures


#: A job: (policy, terrain, friction, rover); a task: a job and the seeds it runs.
Job = tuple[str, str, str, str]
Task = tuple[Job, tuple[int, ...]]


class TaskFailed(Exception):
    """A task raised; the message says which task and what (one string: it crosses process
    boundaries by pickle)."""

    @classmethod
    def of(cls, task: Task, error: BaseException) -> TaskFailed:
        (policy, terrain, friction, rover), seeds = task
        return cls(f"policy {policy}, course {terrain}/{friction}, rover {rover}, seeds "
                   f"{seeds[0]}-{seeds[-1]}: {type(error).__name__}: {error}")


def make_tasks(jobs: list[Job], args: argparse.Namespace) -> list[Task]:
    """Every job's seeds, cut into tasks of ``--batch`` consecutive seeds."""
    seeds = list(range(args.seed, args.seed + args.episodes))
    return [(job, tuple(seeds[i : i + args.batch])) for job in jobs
            for i in range(0, len(seeds), args.batch)]


def task_cost(task: Task) -> float:
    """A task's expected cost, in rigid-ground episodes (`summary.episode_cost`)."""
    (_, _, friction, _), seeds = task
    return len(seeds) * episode_cost(friction)


class Progress(tqdm):
    """A progress bar over the tasks' expected cost (`task_cost`), so its ETA counts a sand
    episode as three rigid ones; it shows the episodes done beside it."""

    def __init__(self, tasks: list[Task]) -> None:
        super().__init__(total=sum(map(task_cost, tasks)), desc="evaluation",
                         bar_format="{l_bar}{bar}| [{elapsed}<{remaining}{postfix}]")
        self.episodes, self.done = sum(len(t[1]) for t in tasks), 0
        self.set_postfix_str(f"0/{self.episodes} episodes", refresh=False)

    def finished(self, task: Task) -> None:
        """Count ``task`` done."""
        self.done += len(task[1])
        self.set_postfix_str(f"{self.done}/{self.episodes} episodes", refresh=False)
        self.update(task_cost(task))


def _run(task: Task, args: argparse.Namespace) -> tuple[list[dict[str, Any]], Trace | None]:
    """One task's episodes (and the trace of a job's first seed)."""
    (policy, terrain, friction, rover), seeds = task
    model = model_folder(args, policy, rover) if policy in LEARNED else None
    return run_seeds(policy, terrain, friction, seeds, trace=seeds[0] == args.seed, rover=rover,
                     model=model, gravity=args.gravity, sensor_noise=args.sensor_noise)


def _run_task(work: tuple[Task, argparse.Namespace]) -> tuple[Task, Any]:
    """A worker's call: the task and its result."""
    task, args = work
    try:
        return task, _run(task, args)
    except Exception as error:
        raise TaskFailed.of(task, error) from error


def _worker_signals() -> None:
    """In a worker: Ctrl-C is the parent's to handle (it stops the pool), SIGTERM kills."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def run_tasks(tasks: list[Task], args: argparse.Namespace, progress: Progress
              ) -> dict[Task, Any]:
    """Every task's result, in worker processes; a signal stops them all (`Interrupted`)."""
    results = {}
    if args.workers == 1:
        for task in tasks:
            results[task] = _run_task((task, args))[1]
            progress.finished(task)
        return results
    pool = multiprocessing.Pool(min(args.workers, len(tasks)), initializer=_worker_signals)
    try:
        for task, result in pool.imap_unordered(_run_task, [(task, args) for task in tasks]):
            results[task] = result
            progress.finished(task)
        pool.close()
    except BaseException:
        pool.terminate()  # the workers are stopped, not waited for
        raise
    finally:
        pool.join()
    return results


def run_tasks_ray(tasks: list[Task], args: argparse.Namespace, progress: Progress
                  ) -> dict[Task, Any]:
    """Every task's result, one Ray task each (one CPU), on the cluster at ``--address`` or
    a local Ray with ``--workers`` CPUs.  At most two tasks per CPU are in flight
    (backpressure); the rest wait here.  A signal or a failed task cancels the rest."""
    # read when Ray is imported (see _ray_session)
    os.environ.setdefault("RAY_DISABLE_FAILURE_SIGNAL_HANDLER", "1")
    import ray  # the ray extra: only this backend needs it

    # an exception raised inside ray.wait's C code comes out as a SystemError: a signal
    # is noted here and raised between waits
    signals: list[int] = []

    def note(signum: int, frame: Any) -> None:
        signals.append(signum)

    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, note)
    todo, pending, results = list(reversed(tasks)), {}, {}
    with _ray_session(ray, args, signals):
        for signum in (signal.SIGINT, signal.SIGTERM):  # ours again, whatever Ray's start set
            signal.signal(signum, note)
        try:
            remote = ray.remote(num_cpus=1, max_retries=0)(_run)
            limit = 2 * max(1, int(ray.cluster_resources().get("CPU", 1)))
            while todo or pending:
                while todo and len(pending) < limit:
                    task = todo.pop()
                    pending[remote.remote(task, args)] = task
                done: list = []
                while not done:
                    if signals:
                        raise Interrupted(signals[0])
                    done, _ = ray.wait(list(pending), num_returns=1, timeout=0.5)
                ref = done[0]
                task = pending.pop(ref)
                try:
                    results[task] = ray.get(ref)
                except ray.exceptions.RayError as error:
                    raise TaskFailed.of(task, error.cause if isinstance(
                        error, ray.exceptions.RayTaskError) else error) from None
                progress.finished(task)
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
    if signals:  # one that came after the last wait, or while Ray shut down
        raise Interrupted(signals[0])
    return results


@contextlib.contextmanager
def _ray_session(ray: Any, args: argparse.Namespace, signals: list[int]) -> Iterator[None]:
    """Ray while the block runs: a new local Ray with ``--workers`` CPUs, or the cluster at
    ``--address``; shut down after it, however it ends.

    Ray's start cannot be interrupted cleanly from the main thread: ``ray.init``
    replaces the SIGTERM handler with one that exits at once (status 15, nothing
    cleaned up), a signal while it spawns its processes orphans some of them (its
    dashboard and runtime-env agents), and its core worker's failure handler turns a
    SIGTERM into an abort (status 134).  So Ray is started, and later shut down, in a
    helper thread that lives as long as the session (Ray's processes die with the
    thread that started them: Linux's parent-death signal), with that failure handler
    off (``RAY_DISABLE_FAILURE_SIGNAL_HANDLER``, which the caller sets before importing
    Ray, inherited by Ray's processes).  The main thread stays free to run the caller's
    signal handlers, which note a signal in ``signals``; the caller acts on it once Ray
    is up.  A start or a shutdown that a signal has waited on for `RAY_GRACE` seconds
    (Ray's own time-outs on an unreachable cluster run longer) ends the process there,
    with the message and status 128 + the signal's number.
    """
    if args.address is None:  # a new Ray, even beside another
        options = {"address": "local", "num_cpus": args.workers, "include_dashboard": False}
    else:
        options = {"address": args.address}
    up, finished = threading.Event(), threading.Event()
    failed: list[BaseException] = []

    def own() -> None:
        try:
            ray.init(**options, log_to_driver=False, configure_logging=False)
            up.set()
            finished.wait()
        except BaseException as error:  # noqa: BLE001  (raised in the main thread below)
            failed.append(error)
        finally:
            try:
                ray.shutdown()
            finally:
                up.set()

    worker_log = logging.getLogger("ray._private.worker")
    quiet = _Without("SIGTERM handler is not set")  # Ray's note that this is not the main thread
    worker_log.addFilter(quiet)
    thread = threading.Thread(target=own, name="ray", daemon=True)
    thread.start()
    try:
        _wait_for(lambda: up.is_set() or not thread.is_alive(), signals)
        worker_log.removeFilter(quiet)  # Ray's start is over (a no-op when removed again)
        if signals:
            raise Interrupted(signals[0])
        if failed:
            raise failed[0]
        yield
    finally:
        finished.set()
        _wait_for(lambda: not thread.is_alive(), signals)
        worker_log.removeFilter(quiet)


#: How long a signal waits for Ray to finish starting or shutting down, s.
RAY_GRACE = 30.0


def _wait_for(done: Callable[[], bool], signals: list[int]) -> None:
    """Wait in short steps (the main thread runs the signal handlers) until ``done()``; once
    a signal has waited `RAY_GRACE` seconds, exit with its status."""
    noted_at = None
    while not done():
        time.sleep(0.1)
        if signals and noted_at is None:
            noted_at = time.monotonic()
        if noted_at is not None and time.monotonic() - noted_at > RAY_GRACE:
            _say_stopped(signals[0], f"Ray did not finish starting or stopping within "
                         f"{RAY_GRACE:g} s; no results written")
            os._exit(128 + signals[0])  # Ray's processes die with this one


class _Without(logging.Filter):
    """Drops the log records whose message contains ``text``."""

    def __init__(self, text: str) -> None:
        super().__init__()
        self.text = text

    def filter(self, record: logging.LogRecord) -> bool:
        return self.text not in record.getMessage()


def versions(names: tuple[str, ...]) -> dict[str, str]:
    """The installed versions of ``names``; an optional one that is absent (numba) is left out."""
    found = {}
    for name in names:
        try:
            found[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            pass
    return found


def finish(args: argparse.Namespace, argv: list[str] | None, jobs: list[Job],
           tasks: list[Task], results: dict[Task, Any], started: float
           ) -> tuple[list[dict[str, Any]], dict[str, Any], list[Path]]:
    """The summary rows and run record of the finished tasks, written to ``args.out``."""
    by_job: dict[Job, list[Task]] = {job: [] for job in jobs}
    for task in tasks:  # in seed order within each job
        by_job[task[0]].append(task)
    rows, traces = [], {}
    for job, mine in by_job.items():
        rows.append(summarize(*job, [e for task in mine for e in results[task][0]]))
        if results[mine[0]][1] is not None:
            traces[job] = results[mine[0]][1]
    run = {
        "command": [sys.executable, *sys.argv] if argv is None else ["evaluate.py", *argv],
        "seeds": [args.seed, args.seed + args.episodes - 1],
        "wall_time_s": round(time.perf_counter() - started, 1),
        "workers": args.workers,
        "backend": args.backend,
        "batch": args.batch,
        "versions": versions(("smac_gym", "gymnasium", "pybullet", "numpy", "numba", "matplotlib")
                             + (("stable_baselines3", "torch")
                                if set(args.policies) & set(LEARNED) else ())),
        "models": {f"{p}_{r}": str(model_folder(args, p, r)) for p in args.policies
                   if p in LEARNED for r in args.rovers},
        "python": platform.python_version(),
        "machine": f"{platform.machine()}, {os.cpu_count()} cores",
    }
    figures = write_outputs(args.out, rows, traces, run)
    return rows, run, figures


def main(argv: list[str] | None = None) -> None:
    args = parse_args(argv)
    jobs = [(p, t, f, r) for r in args.rovers for t, f in courses(args) for p in args.policies]
    tasks = make_tasks(jobs, args)
    started = time.perf_counter()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, _interrupt)
    try:
        with Progress(tasks) as progress:
            backend = run_tasks_ray if args.backend == "ray" else run_tasks
            results = backend(tasks, args, progress)
        for signum in (signal.SIGINT, signal.SIGTERM):  # Ray's handlers gone: ours again
            signal.signal(signum, _interrupt)
        rows, run, figures = finish(args, argv, jobs, tasks, results, started)
    except Interrupted as interrupted:
        done = f"the results are in {args.out}" if interrupted.written else "no results written"
        _say_stopped(interrupted.signum, done)
        raise SystemExit(128 + interrupted.signum) from None
    except TaskFailed as failed:
        print(f"\nevaluate.py: a task failed ({failed}); no results written", file=sys.stderr)
        raise SystemExit(1) from None
    finally:
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
    print("\n" + format_table(rows))
    print(f"\nwrote {args.out}/summary.json, summary.csv, summary.md, episodes.csv, run.json and "
          f"{len(figures)} figures ({run['wall_time_s']} s)")


if __name__ == "__main__":
    main()
