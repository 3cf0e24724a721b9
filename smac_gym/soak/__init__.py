"""Soak test: random, extreme and invalid input on random courses and grounds, counting what
breaks.

    python -m smac_gym.soak --minutes 15            # all cores
    python -m smac_gym.soak --minutes 0.5 --json    # one JSON line last

Each episode draws from its seed (`smac_gym.soak.draws`): a rover (rocker-bogie or
CRAB); a course (every preset, ``random`` included, or a random profile from
`Terrain.from_profile` with random rigid stretches and deep dips); a ground (every
preset, a random μ, or random `Soil` parameters inside and at the edges of the ranges
`Soil` accepts); now and then random sensor noise, reward weights and rates; an action
mode (uniform random, bang-bang, sticky random, all wheels reversing, turning on the
spot), and now and then invalid actions.  Episodes are
fresh envs (a fifth of them 1 200 steps long), envs reused over three episodes whose
resets switch course and ground, or replays of one seed compared bit for bit
(`smac_gym.soak.episode`).  SMAC (`smac_gym.policies.SMACPolicy`) reads every
observation beside it.  Workers are supervised (`smac_gym.soak.workers`).

Failures (each should stay 0; the exit status is 1 when one is not):

- ``exceptions``: anything the env raised that it should not have (the episode ends);
- ``non_finite``: NaN or infinite values in the observation, the reward, its terms or
  the ground truth of ``info`` (the soil's readings and energy included), after reset
  and at every step;
- ``explosions``: a body speed above 5 m/s or a jump of more than 0.5 m in one step;
- ``deep_wheels``: a wheel centre more than 2 cm below the lowest place the rigid
  surface allows (the course, or on soil the bed under it, dilated by the wheel);
- ``smac_failures``: SMAC raising, or returning a non-finite action;
- ``bad_actions_accepted``: a NaN, infinite or misshapen action not refused with
  ``ValueError`` (text: ``TypeError``);
- ``nondeterministic``: a replay that differs from the first run of its seed;
- ``worker_deaths``, ``hangs``: a worker process that died (a segmentation fault, say)
  or whose episode ran past `EPISODE_TIMEOUT`; it is replaced and the soak goes on.

Also counted (what ran): ``episodes``, ``steps`` (on rigid ground, a soil preset, a random
soil), ``fresh`` / ``reuse`` / ``replay``,
``long_episodes``, ``course_*``, ``ground_*``, ``settings_*``, ``ground_switches``, ``refused`` (a
world the rover cannot rest on, refused with a clear ``ValueError`` as it must be),
``bad_actions_refused``, ``huge_actions`` (finite, out of range: clipped),
``determinism_checks`` and ``embedded_*``: steps with a wheel past the soil model's depth
(`MAX_SINKAGE`, where it stalls), by ground (never on a soil preset so far).
A note names each episode's first failure of each kind, with its seed.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections import Counter
from typing import Any

from tqdm import tqdm

from smac_gym.soak.episode import soak_episode
from smac_gym.soak.workers import EPISODE_TIMEOUT, supervise

__all__ = ["EPISODE_TIMEOUT", "FAILURES", "main", "run", "soak_episode"]

#: The counts that must stay 0.
FAILURES = ("exceptions", "non_finite", "explosions", "deep_wheels", "smac_failures",
            "bad_actions_accepted", "nondeterministic", "worker_deaths", "hangs")
#: What ran, in the printed order (and every ``course_*`` and ``ground_*`` count).
RAN = ("episodes", "steps", "steps_on_rigid", "steps_on_soil_preset", "steps_on_fuzzed_soil",
       "fresh", "reuse", "replay", "long_episodes", "ground_switches",
       "refused", "bad_actions_refused", "huge_actions", "determinism_checks")


def run(minutes: float, workers: int, seed: int = 0, progress: bool = False,
        episode_timeout: float = EPISODE_TIMEOUT) -> dict[str, Any]:
    """Soak for ``minutes`` over ``workers`` processes: the summed counts, the seeds that
    killed or hung a worker (``died_on``, ``hung_on``) and the notes on failures
    (``notes``).

    With ``progress``, a bar of the elapsed time on stderr.
    """
    started = time.time()
    with tqdm(total=round(60.0 * minutes), unit="s", desc="soak", disable=not progress,
              bar_format="{l_bar}{bar}| {n:.0f}/{total} s") as bar:
        def tick() -> None:
            bar.update(min(time.time() - started, bar.total) - bar.n)

        counts, lost = supervise(soak_episode, minutes, workers, seed, tick, episode_timeout)
    return {**ordered(counts), **lost}


def ordered(counts: Counter) -> dict[str, int]:
    """Every count, what ran first (courses and grounds by kind), the failures last."""
    kinds = sorted(key for key in counts if key != "ground_switches" and key.startswith(
        ("course_", "ground_", "settings_", "embedded_")))
    return {key: int(counts.get(key, 0)) for key in (*RAN, *kinds, *FAILURES)}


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
    result = run(args.minutes, args.workers, args.seed, progress=True)
    wall = round(time.perf_counter() - started, 1)
    for key, value in result.items():
        if key == "notes":
            for note in value[:20]:
                print(f"  {note}")
            continue
        if key in ("died_on", "hung_on"):
            if value:
                print(f"{key:<22}{' '.join(map(str, value))}  (replay: soak_episode(seed))")
            continue
        print(f"{key:<22}{value:>10}{'   <- failure' if key in FAILURES and value else ''}")
    print(f"({wall} s, {args.workers} workers)")
    if args.json:
        print(json.dumps({**result, "wall_s": wall, "workers": args.workers}))
    return 1 if any(result[key] for key in FAILURES) else 0
