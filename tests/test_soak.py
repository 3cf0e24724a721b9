"""The soak: its counters count, a dead or hung worker is counted and replaced, and a short
soak finds nothing."""

import faulthandler
import os
import signal
import time
from collections import Counter

import numpy as np
import pytest

from smac_gym import soak
from smac_gym.policies import SMACPolicy
from smac_gym.rover.world import SOIL_DEPTH
from smac_gym.soak import draws, episode, workers


def test_a_wheel_below_the_lowest_possible_centre_is_counted():
    path = (np.array([-1.5, 8.5]), np.array([0.08, 0.08]))
    lowest = {"left": path, "right": path}
    centres = np.array([[1.0, 0.3, 0.07], [1.0, -0.3, 0.05], [9.0, 0.3, -1.0]])  # last: off course
    assert episode.deep_wheels(centres, lowest) == 1
    # near the middle of the track the heightfield runs from one side's profile to the other's
    lowest["right"] = (path[0], path[1] - 0.2)
    assert episode.deep_wheels(np.array([[1.0, 0.1, 0.0], [1.0, 0.4, 0.0]]), lowest) == 1


def test_on_soil_the_lowest_centre_is_the_bed_under_the_soil():
    terrain = draws.Terrain.preset("flat")
    on_rigid = episode._lowest_centres(terrain, False, 0.08)["left"][1]
    on_soil = episode._lowest_centres(terrain, True, 0.08)["left"][1]
    np.testing.assert_allclose(on_rigid, 0.08)
    np.testing.assert_allclose(on_soil, 0.08 - SOIL_DEPTH)


def test_smac_raising_is_counted_and_the_soak_goes_on(monkeypatch):
    def broken(self, *args, **kwargs):
        raise ValueError("cells outside the profile's buffer")

    monkeypatch.setattr(SMACPolicy, "predict", broken)
    counts = soak.soak_episode(3)
    # SMAC is asked before every step
    assert counts["steps"] > 0 and counts["exceptions"] == 0
    assert counts["smac_failures"] >= counts["steps"]
    assert "cells outside the profile's buffer" in counts.notes[0]


def test_an_accepted_bad_action_is_counted(monkeypatch):
    monkeypatch.setitem(draws.BAD_ACTIONS, "nan", (np.zeros(6, np.float32), ValueError))
    counts = episode.EpisodeCounts(0)
    env = pytest.importorskip("gymnasium").make("smac_gym/RockerBogie-v0", terrain="flat")
    try:
        env.reset(seed=0)
        rng = np.random.default_rng(0)
        while not counts["bad_actions_accepted"]:
            episode._bad_actions(env, rng, counts)
    finally:
        env.close()
    assert "nan action accepted" in counts.notes[0]


def test_the_draws_cover_preset_and_profile_courses_and_every_kind_of_ground():
    kinds = Counter()
    for seed in range(200):
        rng = np.random.default_rng(seed)
        kinds[draws.draw_course(rng)[0]] += 1
        kinds[draws.draw_ground(rng)[0]] += 1
    assert all(kinds[k] > 10 for k in ("preset", "profile", "friction", "random_soil"))


def _dies_on_seed_5(seed):
    if seed == 5:
        faulthandler.disable()  # pytest's: it would print the dying worker's stack
        os.kill(os.getpid(), signal.SIGSEGV)
    time.sleep(0.05)
    return Counter(episodes=1)


def _hangs_on_seed_5(seed):
    time.sleep(60 if seed == 5 else 0.05)
    return Counter(episodes=1)


def test_a_worker_that_dies_is_counted_and_replaced():
    counts, lost = workers.supervise(_dies_on_seed_5, 0.05, 1, 0)
    assert counts["worker_deaths"] == 1 and lost["died_on"] == [5]
    assert counts["episodes"] > 10  # its replacement went on from seed 6


def test_a_worker_that_hangs_is_killed_counted_and_replaced():
    started = time.time()
    counts, lost = workers.supervise(_hangs_on_seed_5, 0.05, 1, 0, episode_timeout=1.0)
    assert counts["hangs"] == 1 and lost["hung_on"] == [5]
    assert counts["episodes"] > 10 and time.time() - started < 20


@pytest.mark.integration
def test_a_15_second_soak_counts_no_failure(capsys):
    status = soak.main(["--minutes", "0.25"])
    captured = capsys.readouterr()
    out = captured.out
    assert "soak:" in captured.err and "15/15 s" in captured.err  # the progress bar
    counts = {line.split()[0]: int(line.split()[1]) for line in out.splitlines()
              if len(line.split()) >= 2 and line.split()[1].isdigit()}
    assert status == 0, out
    # it did real work; how much in 15 s is the machine's speed, not the soak's correctness
    # (in 30 s a loaded 2-core machine ended 8 and 9 episodes in two runs, a quiet one more)
    assert counts["episodes"] >= 1 and counts["steps"] >= 250
    assert all(counts[key] == 0 for key in soak.FAILURES), out
