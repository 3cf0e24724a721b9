"""Subprocess envs pinned to CPUs, for training on few cores (Linux; elsewhere unpinned).

- `available_cpus`, `pin_to_cpu` and `pinned` place a process on one CPU, and
  `cpu_plan` says which CPU each env and the learner get;
- `PinnedSubprocVecEnv` is stable-baselines3's ``SubprocVecEnv`` with each
  env's process on its own CPU and, where a CPU holds nothing but one env (or
  nothing but the learner), busy-waiting instead of sleeping between steps.

These matter most to SB3's lockstep loop (``agents/train.py --lockstep``), where
the learner and the envs exchange messages at every step; `smac_gym.rollouts`
builds on `PinnedSubprocVecEnv` for rollouts collected in the env processes.

Why busy-wait: on this project's 2-core reference machine (a VM on a shared
host) a process that sleeps between steps leaves its virtual CPU idle, and
waking it costs time.  In a one-off ping-pong test between two pinned
processes (a small message each way, every 3 ms), a round trip took 0.38–0.75
ms (median) with both sleeping in between and 0.20–0.29 ms with both polling;
a PPO vector step lasts about 5 ms.  In training (``agents/bench_train.py``,
15 paired runs on two days) busy-waiting beat sleeping in 12, by a median of
14 % (README, "Training throughput").  An env alone on its CPU therefore
polls its pipe while the learner computes the next actions, and the learner
polls for those envs once every env that shares its CPU has answered (before
that it sleeps, giving that env the CPU).  Polling stops after ``spin_s`` and
falls back to a blocking receive, so a learner busy elsewhere (an update, an
evaluation) does not keep an idle env spinning.  What is computed does not
change, only where and how the processes wait.
"""

from __future__ import annotations

import contextlib
import multiprocessing as mp
import os
import time
from collections.abc import Callable, Iterator, Sequence
from functools import partial
from multiprocessing.connection import Connection
from typing import Any

import gymnasium as gym
import numpy as np
from stable_baselines3.common.vec_env import SubprocVecEnv
from stable_baselines3.common.vec_env.base_vec_env import CloudpickleWrapper, VecEnvStepReturn
from stable_baselines3.common.vec_env.subproc_vec_env import _stack_obs, _worker

#: How long a receive polls before it blocks, s (a PPO vector step takes ~5 ms here).
SPIN_S = 0.02


def available_cpus() -> list[int] | None:
    """The CPUs this process may run on (Linux), else None (no pinning possible)."""
    if not hasattr(os, "sched_getaffinity"):
        return None
    return sorted(os.sched_getaffinity(0))


def pin_to_cpu(cpu: int | None) -> None:
    """Keep this process on one CPU (Linux; ``None`` or elsewhere: nothing happens).

    Measured on the 2-core reference machine (PPO, 2 subprocess envs,
    ``agents/bench_train.py``): left to the scheduler, a woken env often lands
    on the core the other env is using (README, "Training throughput").
    Pinning changes where the work runs, not what it computes.
    """
    if cpu is not None and hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {cpu})


@contextlib.contextmanager
def pinned(cpu: int | None) -> Iterator[None]:
    """This process on one CPU for the duration (`pin_to_cpu`), then back where it was."""
    previous = available_cpus()
    pin_to_cpu(cpu)
    try:
        yield
    finally:
        if cpu is not None and previous is not None:
            os.sched_setaffinity(0, previous)


def cpu_plan(n_envs: int, pin: bool) -> dict[str, Any] | None:
    """Which CPU each subprocess env and the learner get, or None (no pinning).

    Env ``k`` gets ``cpus[k % len(cpus)]``; the learner the first CPU no env
    has, else the last env's (the learner and the envs take turns: it waits
    while they step).
    """
    cpus = available_cpus() if pin and n_envs > 1 else None
    if not cpus:
        return None
    envs = [cpus[k % len(cpus)] for k in range(n_envs)]
    return {"envs": envs, "learner": cpus[n_envs] if len(cpus) > n_envs else envs[-1]}


class SpinningConnection:
    """One end of a pipe whose ``recv`` polls for up to ``spin_s`` seconds before blocking.

    Stands in for the ``Connection`` that stable-baselines3's worker loop
    receives its commands on (it uses ``recv``, ``send`` and ``close``).
    """

    def __init__(self, connection: Connection, spin_s: float = SPIN_S) -> None:
        self.connection = connection
        self.spin_s = spin_s

    def recv(self) -> Any:
        """The next message: polls, then blocks (EOFError once the other end is closed)."""
        poll = self.connection.poll
        if not poll():
            deadline = time.perf_counter() + self.spin_s
            while not poll() and time.perf_counter() < deadline:
                pass
        return self.connection.recv()

    def send(self, message: Any) -> None:
        """Send ``message`` (pickled)."""
        self.connection.send(message)

    def close(self) -> None:
        """Close this end."""
        self.connection.close()


def spinning_envs(cpus: Sequence[int], learner_cpu: int | None) -> list[bool]:
    """Per env (on ``cpus[k]``): whether it is alone on its CPU, without the learner.

    Those envs busy-wait for their commands.  With the learner unpinned
    (``learner_cpu`` None) none does: it might be on any CPU.
    """
    if learner_cpu is None:
        return [False] * len(cpus)
    return [cpu != learner_cpu and list(cpus).count(cpu) == 1 for cpu in cpus]


def _pinned_env(cpu: int | None, env_fn: Callable[[], gym.Env]) -> gym.Env:
    """Runs in env's subprocess: pin it to ``cpu`` (None: not pinned), then build the env."""
    pin_to_cpu(cpu)
    return env_fn()


class PinnedSubprocVecEnv(SubprocVecEnv):
    """``SubprocVecEnv`` with env ``k``'s process on ``cpus[k]``, busy-waiting where that is free.

    Args:
        env_fns: one env constructor per subprocess.
        cpus: the CPU of each env's process (several envs may share one; None:
            that process is left to the scheduler).
        learner_cpu: the CPU the process that steps this vector env is pinned
            to; None if it is not pinned (then nobody busy-waits).
        spin: busy-wait where a CPU holds a single env and not the learner
            (that env polls for commands) and, on the learner's side, for
            the envs on other CPUs.  False: SB3's blocking receives throughout.
        spin_s: how long a receive polls before it blocks, s.
        worker: the subprocesses' loop, called with (command pipe end, the
            learner's end, the env constructor wrapped, ``*worker_args``).

    By default the subprocesses run SB3's own worker loop
    (``subproc_vec_env._worker``, like ``_stack_obs`` a private function of
    SB3; used as in SB3 2.9.2).
    """

    def __init__(self, env_fns: Sequence[Callable[[], gym.Env]], cpus: Sequence[int | None],
                 learner_cpu: int | None, spin: bool = True, spin_s: float = SPIN_S,
                 worker: Callable[..., None] = _worker, worker_args: tuple[Any, ...] = ()) -> None:
        if len(cpus) != len(env_fns):
            raise ValueError(f"{len(env_fns)} envs but {len(cpus)} CPUs: one CPU per env")
        spin = spin and learner_cpu is not None
        #: Per env: whether its process busy-waits for commands (`spinning_envs`).
        self.env_spins = spinning_envs(cpus, learner_cpu) if spin else [False] * len(cpus)
        # the learner first sleeps on the envs that share its CPU, then polls the others
        beside = [k for k, cpu in enumerate(cpus) if cpu == learner_cpu]
        self._receive_order = beside + [k for k in range(len(cpus)) if k not in beside]
        self._poll_from = len(beside) if spin else len(cpus)

        # SubprocVecEnv.__init__ with the pinned env constructors and the polling pipe ends
        self.waiting = False
        self.closed = False
        ctx = mp.get_context("forkserver" if "forkserver" in mp.get_all_start_methods()
                             else "spawn")
        self.remotes, self.work_remotes = zip(*[ctx.Pipe() for _ in env_fns], strict=True)
        self.processes = []
        for work_remote, remote, env_fn, cpu, spins in zip(
                self.work_remotes, self.remotes, env_fns, cpus, self.env_spins, strict=True):
            commands = SpinningConnection(work_remote, spin_s) if spins else work_remote
            args = (commands, remote, CloudpickleWrapper(partial(_pinned_env, cpu, env_fn)),
                    *worker_args)
            process = ctx.Process(target=worker, args=args, daemon=True)
            process.start()
            self.processes.append(process)
            work_remote.close()
        self._polling = [SpinningConnection(remote, spin_s) for remote in self.remotes]
        self.remotes[0].send(("get_spaces", None))
        observation_space, action_space = self.remotes[0].recv()
        super(SubprocVecEnv, self).__init__(len(env_fns), observation_space, action_space)

    @property
    def busy_waits(self) -> bool:
        """Whether any process polls: an env for its commands, or the learner for results."""
        return any(self.env_spins) or self._poll_from < len(self.remotes)

    def step_wait(self) -> VecEnvStepReturn:
        """SB3's ``step_wait``, receiving in `_receive_order` (sleep beside, poll elsewhere)."""
        results: list[Any] = [None] * len(self.remotes)
        for position, k in enumerate(self._receive_order):
            remote = self._polling[k] if position >= self._poll_from else self.remotes[k]
            results[k] = remote.recv()
        self.waiting = False
        obs, rews, dones, infos, self.reset_infos = zip(*results, strict=True)
        return _stack_obs(obs, self.observation_space), np.stack(rews), np.stack(dones), infos
