"""Soak episodes in supervised worker processes: a worker that dies or hangs is counted and
replaced, and the soak goes on.

Each worker runs its own run of seeds (10⁶ apart per worker) until the deadline,
telling the parent over its own pipe which seed it starts and what each episode
counted; an exception that escapes an episode is reported as one ``exceptions`` with
a note.  A worker whose process ends without saying it is done (a segmentation
fault, an abort, the kernel's out-of-memory killer) counts one ``worker_deaths``; one
silent for longer than ``episode_timeout`` is killed and counts one ``hangs``.  Before
the deadline either is replaced by a worker that goes on from the next seed.  The
seed a worker died or hung on is kept (``died_on``, ``hung_on``) to be replayed with
``soak_episode``; a death between episodes leaves a note instead.  The soak ends when
every worker has finished its last episode: up to an episode past the deadline.
"""

from __future__ import annotations

import multiprocessing
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass, field
from multiprocessing.connection import Connection, wait
from typing import Any

#: Wall time a worker may stay silent (one episode, at most) before it is counted as hung
#: and killed, s.
EPISODE_TIMEOUT = 600.0
#: How long a finished or killed worker's process is waited for before it is killed, s.
JOIN_TIMEOUT = 10.0


def _work(first_seed: int, deadline: float, episode: Callable[[int], Counter],
          pipe: Connection) -> None:
    """A worker: episodes from ``first_seed`` on until ``deadline`` (time.time()), reported
    over ``pipe``."""
    seed = first_seed
    while time.time() < deadline:
        pipe.send(("start", seed))
        try:
            counts = episode(seed)
            notes = list(getattr(counts, "notes", ()))
        except Exception as error:  # noqa: BLE001  (reported; the worker goes on)
            counts = Counter(episodes=1, exceptions=1)
            notes = [f"seed {seed}: exceptions: {type(error).__name__}: {error}"[:300]]
        pipe.send(("done", seed, dict(counts), notes))
        seed += 1
    pipe.send(("finished", seed))


@dataclass
class _Worker:
    process: Any
    pipe: Connection
    seed: int  # the episode it is on (busy), or the next one
    busy: bool = False
    heard: float = field(default_factory=time.monotonic)  # its last message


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

    def lose(k: int, worker: _Worker, count: str) -> None:
        """Count a lost worker and its seed; start another on the next seed (before the
        deadline)."""
        if count == "hangs":
            worker.process.kill()
        _stop(worker.process)
        worker.pipe.close()
        counts[count] += 1
        if worker.busy:
            lost["died_on" if count == "worker_deaths" else "hung_on"].append(worker.seed)
        else:
            lost["notes"].append(f"a worker was lost ({count}) between episodes, before seed "
                                 f"{worker.seed}")
        del running[k]
        if time.time() < deadline:
            running[k] = start(worker.seed + 1 if worker.busy else worker.seed)

    running = {k: start(seed + k * 10**6) for k in range(workers)}
    while running:
        wait([w.pipe for w in running.values()], timeout=1.0)
        for k, worker in list(running.items()):
            while k in running and worker.pipe.poll():  # every message it has sent
                try:
                    message = worker.pipe.recv()
                except (EOFError, OSError):  # it ended without saying it was done
                    lose(k, worker, "worker_deaths")
                    break
                worker.heard = time.monotonic()
                if message[0] == "start":
                    worker.seed, worker.busy = message[1], True
                elif message[0] == "done":
                    counts.update(message[2])
                    lost["notes"].extend(message[3])
                    worker.seed, worker.busy = message[1] + 1, False
                else:  # finished
                    _stop(worker.process)
                    worker.pipe.close()
                    del running[k]
            if k in running and running[k] is worker and (
                    time.monotonic() - worker.heard > episode_timeout):
                lose(k, worker, "hangs")
        tick()
    return counts, lost


def _stop(process: Any) -> None:
    """Wait for ``process`` to end (briefly), then kill it."""
    process.join(JOIN_TIMEOUT)
    if process.is_alive():
        process.kill()
        process.join()
