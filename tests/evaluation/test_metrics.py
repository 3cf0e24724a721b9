import gymnasium as gym
import numpy as np
import pytest

from smac_gym.evaluation import evaluate, format_table, metrics


def _infos(slips, energies, distance):
    n = len(slips)
    return [{"slip_velocity": np.full(6, s), "energy": e,
             "distance_travelled": distance * (k + 1) / n}
            for k, (s, e) in enumerate(zip(slips, energies, strict=True))]


def test_slip_and_energy_per_meter():
    infos = _infos([0.01, -0.02], [1.0, 3.0], distance=2.0)
    # Σ |slip| · dt over six wheels: (0.01 + 0.02) · 6 · 0.5 s = 0.09 m over 2 m
    assert metrics.slip_per_meter(infos, dt=0.5) == pytest.approx(0.045)
    assert metrics.energy_per_meter(infos) == pytest.approx(2.0)


def test_profile_rmse_compares_from_the_start_point():
    x = np.linspace(0, 1, 11)
    true = (np.linspace(-1, 2, 301), np.zeros(301))
    estimated = (x, np.where(x < 0.5, 1.0, 0.01))  # wrong before 0.5, 1 cm off after
    assert metrics.profile_rmse([estimated], [true], [0.5]) == pytest.approx(0.01)
    assert metrics.rmse([0.03, -0.04]) == pytest.approx(np.sqrt(0.00125))


def test_deviation_allows_five_percent_or_the_ci_whichever_is_wider():
    assert metrics.deviation([1.04, 1.04], [1.0, 1.0]) == (pytest.approx(0.04), True)
    assert metrics.deviation([1.10, 1.10], [1.0, 1.0]) == (pytest.approx(0.10), False)
    # the two means' CIs (12.706 · 0.05 / √2 ≈ 0.45 each) cover a 15 % difference
    assert metrics.deviation([1.10, 1.20], [1.0, 1.0]) == (pytest.approx(0.15), True)
    assert metrics.deviation([1.10, 1.20], [1.0, 1.0], tolerance=0.2)[1]


def test_ci95_uses_student_t():
    assert metrics.ci95([1.0]) == 0.0
    values = [1.0, 2.0, 3.0]
    assert metrics.ci95(values) == pytest.approx(4.303 * 1.0 / np.sqrt(3))


def test_time_to_goal_and_peaks():
    infos = [{"is_success": False, "wheel_torque": np.array([1.0, -3.0, 0, 0, 0, 0]),
              "contact_normal_force": np.array([20.0, 30, 0, 0, 0, 0])},
             {"is_success": True, "wheel_torque": np.zeros(6),
              "contact_normal_force": np.array([50.0, 0, 0, 0, 0, 0])}]
    assert metrics.time_to_goal(infos, dt=0.05) == pytest.approx(0.1)
    assert np.isnan(metrics.time_to_goal(infos[:1], dt=0.05))
    assert metrics.peak_wheel_torque(infos) == 3.0
    assert metrics.peak_normal_force(infos) == 50.0


def test_evaluate_row_and_table():
    row, trace = evaluate("uniform", "flat", "high", episodes=1, seed=0, trace=True)
    assert row["success_rate"] == 1.0 and row["slip_per_meter"] < 0.02
    assert row["terrain_rmse_cm"] is None and row["time_to_goal"] > 5
    assert len(trace.commands) == len(trace.true_centres) > 100
    table = format_table([row])
    assert "| uniform | flat | high | 100% |" in table and "—" in table


def test_the_interquartile_mean_drops_the_outer_quarters():
    assert metrics.iqm([1, 2, 3, 4]) == 2.5
    assert metrics.iqm([1, 2, 3, 4, 5, 6, 7, 8]) == 4.5
    assert metrics.iqm([1, 2, 3, 4, 5]) == 3.0  # the quarter boundary falls inside a value
    assert metrics.iqm([0.0, 0.0, 0.0, 100.0]) == 0.0  # one wild run does not move it


def test_the_stratified_bootstrap_ci_brackets_the_iqm():
    rng = np.random.default_rng(1)
    scores = rng.normal(1.0, 0.1, size=(5, 3)) + np.array([0.0, 1.0, 2.0])  # seeds × courses
    low, high = metrics.stratified_bootstrap_ci(scores)
    assert low < metrics.iqm(scores) < high
    assert scores.min() <= low and high <= scores.max()
    assert metrics.stratified_bootstrap_ci(np.ones((3, 2))) == (1.0, 1.0)


def test_cost_of_transport_is_energy_over_weight_times_distance():
    infos = _infos([0.0, 0.0], [30.0, 50.0], distance=4.0)
    # 80 J over 10 kg · 2 m/s² · 4 m
    assert metrics.cost_of_transport(infos, mass=10.0, gravity=2.0) == pytest.approx(1.0)


def test_sinkage_metrics_leave_out_the_wheels_off_the_soil():
    deep = metrics.DIG_IN_DEPTH + 0.01
    infos = [{"sinkage": np.array([0.01, 0.02, 0.0, 0.0, 0.0, 0.0])},
             {"sinkage": np.array([deep, 0.01, 0.0, 0.0, 0.0, 0.0])},
             {"sinkage": np.zeros(6)}, {"sinkage": np.array([0.01, 0, 0, 0, 0, 0.01])}]
    assert metrics.peak_sinkage(infos) == pytest.approx(deep)
    # the six wheel-steps on the soil, not the eighteen on a board or in the air
    assert metrics.mean_sinkage(infos) == pytest.approx((0.05 + deep + 0.01) / 6)
    assert metrics.dig_in_share(infos) == pytest.approx(0.25)
    assert metrics.dig_in_share(infos, depth=0.015) == pytest.approx(0.5)
    assert np.isnan(metrics.mean_sinkage([{"sinkage": np.zeros(6)}]))


def test_a_soil_episode_reports_its_sinkage_and_a_rigid_one_none():
    from smac_gym.evaluation.summary import run_seeds

    (rigid,), _ = run_seeds("uniform", "flat", "high", [0])
    assert np.isnan(rigid["peak_sinkage_mm"]) and 0.0 < rigid["cost_of_transport"] < 1.0
    assert np.isnan(rigid["deceleration_share"])  # the flat asks no wheel to slow down
    (sand,), _ = run_seeds("uniform", "wooden_hill", "sand_slack", [0])
    assert sand["deceleration_share"] == 0.0  # uniform speed slows for nothing
    # about the 17 mm static sinkage on the flat, deeper on the hill's far side and at rest
    assert 12.0 < sand["mean_sinkage_mm"] < sand["peak_sinkage_mm"] < 80.0
    assert 0.0 <= sand["dug_in_share"] < 0.5
    assert sand["cost_of_transport"] > rigid["cost_of_transport"]


def test_a_table_shows_the_soil_columns_only_where_some_row_has_them():
    rigid, _ = evaluate("uniform", "flat", "high", episodes=1)
    assert "cost of transport" in format_table([rigid])
    assert "sinkage" not in format_table([rigid])
    # an episode of a run from before a metric existed lacks it: no column, no error
    from smac_gym.evaluation.summary import summarize

    old = [{k: v for k, v in e.items() if k not in metrics_added()} for e in
           rigid["per_episode"]]
    table = format_table([summarize("uniform", "flat", "high", "rocker_bogie", old)])
    assert "cost of transport" not in table and "| uniform | flat | high | 100% |" in table


def metrics_added():
    return ("cost_of_transport", "deceleration_share", "peak_sinkage_mm", "mean_sinkage_mm",
            "dug_in_share", "rut_rmse_cm")


def test_the_deceleration_share_counts_only_where_slowing_was_asked():
    nominal = 0.5
    ideal = np.array([[0.5, 0.5], [0.3, 0.5], [0.2, 0.49], [0.5, 0.5]])
    # asked: 0.2 then 0.3 on wheel 0 (wheel 1's 0.49 is within DECELERATION_ASKED); the
    # policy slowed by 0.1 and 0.2 there, and by 0.4 where nobody asked (not counted)
    commanded = np.array([[0.1, 0.5], [0.4, 0.5], [0.3, 0.2], [0.5, 0.5]])
    share = metrics.deceleration_share(commanded, ideal, nominal, [0, 1])
    assert share == pytest.approx((0.1 + 0.2) / (0.2 + 0.3))
    assert metrics.deceleration_share(ideal, ideal, nominal, [0, 1]) == pytest.approx(1.0)
    assert metrics.deceleration_share(np.full((4, 2), nominal), ideal, nominal, [0]) == 0.0
    assert np.isnan(metrics.deceleration_share(ideal[:1], ideal[:1], nominal, [0, 1]))


def test_a_path_travelled_is_ordered_along_x():
    centres = np.array([[0.0, 0, 0.08], [0.2, 0, 0.09], [0.1, 0, 0.085], [0.3, 0, 0.1]])
    x, z = metrics.travelled_path(centres)
    assert list(x) == [0.0, 0.1, 0.2, 0.3] and list(z) == [0.08, 0.085, 0.09, 0.1]


def test_exact_sensors_estimate_the_contact_angles_better():
    from smac_gym.evaluation.summary import run_seeds

    (exact,), _ = run_seeds("contact_angle", "flat", "high", [0], sensor_noise=0.0)
    (noisy,), _ = run_seeds("contact_angle", "flat", "high", [0])
    assert exact["contact_angle_rmse_deg"] < noisy["contact_angle_rmse_deg"]


def test_a_seed_draws_the_same_random_course_and_start_at_every_sensor_noise():
    """What lets runs at different ``--sensor-noise`` be compared seed by seed."""
    grounds = []
    for noise in (0.0, 1.0, 3.0):
        env = gym.make("smac_gym/Crab-v0", terrain="random", sensor_noise=noise)
        _, info = env.reset(seed=5)
        terrain = env.unwrapped.terrain
        grounds.append((terrain.z_left, terrain.z_right, info["base_position"]))
        env.close()
    for ground in grounds[1:]:
        for drawn, first in zip(ground, grounds[0], strict=True):
            np.testing.assert_array_equal(drawn, first)
