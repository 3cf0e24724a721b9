"""baselines/slip_floor.py: rigid ground's slip as the launch, the net slip and the fight."""


import gymnasium as gym
import numpy as np
import pytest

from smac_gym.evaluation.metrics import slip_per_meter
from tests.helpers import ROOT, load_script

slip_floor = load_script(ROOT / "baselines" / "slip_floor.py", "slip_floor")


def test_the_parts_add_up_to_the_evaluations_slip_per_metre():
    slips = np.array([[0.3, 0.0, 0.0, 0.3, 0.0, 0.0],       # the launch
                      [-0.1, -0.2, -0.1, -0.3, -0.1, 0.0],  # all one way: all net
                      [0.1, -0.2, 0.1, -0.3, 0.2, 0.1]])    # 0.0 net: all fight
    parts = slip_floor.split_slip(slips, 0.05, 2.0)
    infos = [{"slip_velocity": row, "distance_travelled": 2.0} for row in slips]
    assert parts["total"] == pytest.approx(slip_per_meter(infos, 0.05), rel=1e-12)
    assert parts["launch"] == pytest.approx(0.6 * 0.05 / 2.0)
    assert parts["net"] == pytest.approx(0.8 * 0.05 / 2.0)
    assert parts["fight"] == pytest.approx(1.0 * 0.05 / 2.0)


def test_on_flat_ground_the_slip_is_the_launch_and_the_net_not_a_fight():
    env = gym.make("smac_gym/RockerBogie-v0", terrain="flat", friction="high")
    parts = slip_floor.episode(env, "uniform", seed=0)
    env.close()
    assert parts["launch"] > 0.2 * parts["total"]  # spinning up from rest
    assert parts["net"] > 5.0 * parts["fight"]  # the wheels slip together


def test_wheels_slipping_one_way_never_fight_below_zero():
    """The fight is Σ|s| − |Σ s| tick by tick, not the total less the other parts, whose
    rounding left it at −1e-19 where every wheel slips one way."""
    noise = np.random.default_rng(0)
    for _ in range(500):
        slips = -noise.uniform(0.0, 1e-4, (40, 6))
        assert slip_floor.split_slip(slips, 0.05, 1.5)["fight"] >= 0.0


@pytest.mark.parametrize("args, message", [(["--rovers", "mars"], "choose from 'rocker_bogie'"),
                                           (["--seeds", "1"], "at least 2")])
def test_bad_arguments_are_refused_before_any_episode(args, message, tmp_path, capsys):
    with pytest.raises(SystemExit) as stop:
        slip_floor.main([*args, "--out", str(tmp_path / "run")])
    assert stop.value.code == 2 and not (tmp_path / "run").exists()
    assert message in capsys.readouterr().err
