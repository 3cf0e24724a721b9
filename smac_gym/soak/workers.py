"""Soak episodes in supervised worker processes: a worker that dies or hangs is counted and
replaced, and the soak goes on.

Each worker runs its own run of seeds (10⁶ apart per worker) until the deadline,
telling the parent over its own pipe which seed it starts and what each episode
counted.  A worker whose process ends without saying it is done (a segmentation
fault, an abort, the kernel's out-of-memory killer) counts one ``worker_deaths``; one
whose episode runs past ``episode_timeout`` is killed and counts one ``hangs``.  Both
are replaced by a worker that goes on from the next seed, and the seeds they were on
are kept (``died_on``, ``hung_on``) to be replayed with ``soak_episode``.
"""

from __future__ import annotations

import multiprocessing
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

#: Wall time one episode may take before its worker is counted as hung and killed, s.
EPISODE_TIMEOUT = 300.0


def _work(first_seed: int, deadline: float, episode: Callable[[int], Counter],
          pipe: Connection) -> None:
    """A worker: episodes from ``first_seed`` on until ``deadline``, reported over ``pipe``."""
    seed = first_seed
    while time.time() < deadline:
        pipe.send(("start", seed))
        counts = episode(seed)
        pipe.send(("done", seed, dict(counts), list(getattr(counts, "notes", ()))))
        seed += 1
    pipe.send(("finished", seed))


@dataclass
class _Worker:
    process: Any
    pipe: Connection
    seed: int  # the episode it is on (busy), or the next one
    busy: bool = False
    started: float = field(default_factory=time.time)


def supervise(episode: Callable[[int], Counter], minutes: float, workers: int, seed: int,
              tick: Callable[[], None] = lambda: None,
              episode_timeout: float = EPISODE_TIMEOUT) -> tuple[Counter, dict[str, list]]:
    """Run ``episode(seed)`` for ``minutes`` over ``workers`` processes.

    Returns the summed counts (``worker_deaths`` and ``hangs`` among them), and the seeds
    that killed or hung a worker and the episodes' notes on their failures (``died_on``,
    ``hung_on``, ``notes``).  ``tick`` is called about once a second.
    """
    deadline = time.time() + 60.0 * minutes
    context = multiprocessing.get_context()
    counts: Counter = Counter()
    lost: dict[str, list] = {"died_on": [], "hung_on": [], "notes": []}

    def start(first_seed: int) -> _Worker:
        ours, theirs = context.Pipe(duplex=False)
        process = context.Process(target=_work, args=(first_seed, deadline, episode, theirs),
                                  daemon=True)
        process.start()
        theirs.close()
        return _Worker(process, ours, first_seed)

    running = {k: start(seed + k * 10**6) for k in range(workers)}
    while running:
        ready = wait([w.pipe for w in running.values()], timeout=1.0)
        for k, worker in list(running.items()):
            if worker.pipe in ready:
                try:
                    message = worker.pipe.recv()
                except (EOFError, OSError):  # the process ended without saying it was done
                    worker.process.join()
                    _replace(running, k, worker, "worker_deaths", "died_on", counts, lost,
                             start, deadline)
                    continue
                if message[0] == "start":
                    worker.seed, worker.busy, worker.started = message[1], True, time.time()
                elif message[0] == "done":
                    counts.update(message[2])
                    lost["notes"].extend(message[3])
                    worker.seed, worker.busy = message[1] + 1, False
                else:  # finished
                    worker.process.join()
                    del running[k]
            elif worker.busy and time.time() - worker.started > episode_timeout:
                worker.process.kill()
                worker.process.join()
                _replace(running, k, worker, "hangs", "hung_on", counts, lost, start, deadline)
        tick()
    return counts, lost


def _replace(running: dict[int, _Worker], k: int, worker: _Worker, count: str, seeds: str,
             counts: Counter, lost: dict[str, list], start: Callable[[int], _Worker],
             deadline: float) -> None:
    """Count a lost worker and its seed, and start another on the next seed (before the
    deadline)."""
    counts[count] += 1
    if worker.busy:
        lost[seeds].append(worker.seed)
    worker.pipe.close()
    del running[k]
    if time.time() < deadline:
        running[k] = start(worker.seed + 1 if worker.busy else worker.seed)
