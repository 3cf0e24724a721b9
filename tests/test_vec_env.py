"""The pinned subprocess vector env: its CPU plan and waiting rules (`smac_gym.vec_env`)."""

import multiprocessing as mp
import threading
import time

import pytest

from smac_gym import vec_env
from smac_gym.vec_env import SpinningConnection, spinning_envs


def test_cpu_plan_gives_each_env_a_cpu_and_the_learner_a_free_one(monkeypatch):
    monkeypatch.setattr(vec_env, "available_cpus", lambda: [0, 1])
    assert vec_env.cpu_plan(2, pin=True) == {"envs": [0, 1], "learner": 1}
    assert vec_env.cpu_plan(3, pin=True) == {"envs": [0, 1, 0], "learner": 0}
    assert vec_env.cpu_plan(2, pin=False) is None
    assert vec_env.cpu_plan(1, pin=True) is None  # one env: no subprocess
    monkeypatch.setattr(vec_env, "available_cpus", lambda: [4, 5, 6, 7])
    assert vec_env.cpu_plan(2, pin=True) == {"envs": [4, 5], "learner": 6}
    monkeypatch.setattr(vec_env, "available_cpus", lambda: None)  # not Linux
    assert vec_env.cpu_plan(2, pin=True) is None


def test_only_an_env_alone_on_a_cpu_without_the_learner_busy_waits():
    assert spinning_envs([0, 1], learner_cpu=1) == [True, False]
    assert spinning_envs([0, 1, 0], learner_cpu=0) == [False, True, False]
    assert spinning_envs([0, 1, 1], learner_cpu=2) == [True, False, False]
    assert spinning_envs([4, 5], learner_cpu=6) == [True, True]
    assert spinning_envs([0, 1], learner_cpu=None) == [False, False]  # learner anywhere


@pytest.mark.parametrize("delay", [0.0, 0.005, 0.05])  # before, within and after the polling
def test_spinning_connection_receives_what_was_sent_whenever_it_comes(delay):
    ours, theirs = mp.Pipe()
    connection = SpinningConnection(ours, spin_s=0.02)

    def answer():
        time.sleep(delay)
        theirs.send({"step": delay})

    sender = threading.Thread(target=answer)
    sender.start()
    assert connection.recv() == {"step": delay}
    sender.join()
    connection.send("next")
    assert theirs.recv() == "next"
    theirs.close()
    with pytest.raises(EOFError):
        connection.recv()
    connection.close()
