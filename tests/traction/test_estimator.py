"""The contact-angle estimator on synthetic, exact kinematics of both rovers."""

import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from smac_gym.rover.assets import urdf_path
from smac_gym.rover.geometry import SIDES, WHEEL_ORDER, WHEEL_POSITIONS, RoverGeometry
from smac_gym.rover.jit import HAVE_NUMBA
from smac_gym.rover.kinematics import PlanarKinematics, _chain_rate, _rolled_rate
from smac_gym.traction import estimator as estimator_module
from smac_gym.traction.estimator import ContactAngleEstimator

ROVERS = ("rocker_bogie", "crab")


def motion(t, joints, off_axis=0.0):
    """A rover state as exact functions of time: pitch, suspension angles, body velocity.

    The body moves along its own axis, as a rover's does to within a few degrees, or
    ``off_axis`` (rad) at most away from it."""
    pitch = 0.12 * math.sin(0.9 * t)
    angles = np.array([0.15 * math.sin(1.3 * t + j) for j in range(joints)])
    speed, heading = 0.15 + 0.03 * math.sin(0.7 * t), -pitch + off_axis * math.sin(1.1 * t)
    return pitch, angles, speed * np.array([math.cos(heading), math.sin(heading)])


def truth(kinematics, t, joints, h=1e-6, off_axis=0.0):
    """Exact readings and contact angles at time t: every wheel rolls without slip."""
    pitch, angles, body = motion(t, joints, off_axis)
    ahead, behind = motion(t + h, joints, off_axis), motion(t - h, joints, off_axis)
    pitch_rate = (ahead[0] - behind[0]) / (2 * h)
    angle_rates = (ahead[1] - behind[1]) / (2 * h)
    r = kinematics.geometry.wheel_radius
    motors, angles_true = np.zeros(6), np.zeros(6)
    for side in SIDES:
        for position in WHEEL_POSITIONS:
            k = WHEEL_ORDER.index(f"{position}_{side}")
            rate = (np.subtract(kinematics.wheel_centre(*ahead[:2], side, position),
                                kinematics.wheel_centre(*behind[:2], side, position)) / (2 * h))
            velocity = body + rate
            carrier = (kinematics.carrier_pitch(*ahead[:2], side, position)
                       - kinematics.carrier_pitch(*behind[:2], side, position)) / (2 * h)
            motors[k] = np.linalg.norm(velocity) / r - carrier
            angles_true[k] = math.atan2(velocity[1], velocity[0])
    return (pitch, pitch_rate, angles, angle_rates, motors), angles_true


def rocker_bogie_estimator():
    """The rocker-bogie's kinematics, a fresh estimator at 20 Hz and its joint count."""
    geometry = RoverGeometry.from_urdf(urdf_path("rocker_bogie"))
    return (PlanarKinematics(geometry), ContactAngleEstimator(geometry, 0.05),
            len(geometry.suspension_joints))


@pytest.mark.parametrize("rover", ROVERS)
def test_exact_kinematics_give_the_contact_angles_to_half_a_degree(rover):
    geometry = RoverGeometry.from_urdf(urdf_path(rover))
    kinematics = PlanarKinematics(geometry)
    estimator = ContactAngleEstimator(geometry, 0.05)
    joints = len(geometry.suspension_joints)
    worst = 0.0
    for t in np.arange(0.0, 12.0, 0.05):
        readings, expected = truth(kinematics, t, joints)
        estimate = estimator.update(*readings)
        worst = max(worst, float(np.max(np.abs(estimate - expected))))
        assert np.abs(expected).max() > 0.0
    assert math.degrees(worst) < 0.5


@pytest.mark.parametrize("rover", ROVERS)
def test_a_body_moving_off_its_axis_costs_less_than_that_angle(rover):
    """Where the suspension says little about the direction, the body's axis decides:
    moving up to 4° off it (a rover moves 3.7° RMS off it, docs/traction.md), the
    estimate errs by less than that angle."""
    geometry = RoverGeometry.from_urdf(urdf_path(rover))
    kinematics = PlanarKinematics(geometry)
    estimator = ContactAngleEstimator(geometry, 0.05)
    joints = len(geometry.suspension_joints)
    off_axis = math.radians(4.0)
    worst = 0.0
    for t in np.arange(0.0, 12.0, 0.05):
        readings, expected = truth(kinematics, t, joints, off_axis=off_axis)
        worst = max(worst, float(np.max(np.abs(estimator.update(*readings) - expected))))
    assert worst < off_axis


@pytest.mark.parametrize("rover", ROVERS)
def test_a_uniform_slope_under_a_still_suspension_reads_as_its_slope(rover):
    """The singular case: nothing in the suspension moves, so the wheels (here within ±2 %
    of each other) say how fast the body moves, not in which direction; the body's axis
    decides, also after driving on level ground first.  Slopes 0-45° both ways, 45°
    itself included (the earlier solver's matrix JᵀJ + w·11ᵀ was singular there)."""
    geometry = RoverGeometry.from_urdf(urdf_path(rover))
    joints = len(geometry.suspension_joints)
    still = np.zeros(joints)
    speed = 0.15 / geometry.wheel_radius
    noise = np.random.default_rng(0)
    for slope in np.radians(np.arange(-45.0, 46.0, 5.0)):
        estimator = ContactAngleEstimator(geometry, 0.05)
        for pitch in [0.0] * 20 + [-slope] * 40:  # level, then the slope (nose up: pitch < 0)
            estimate = estimator.update(pitch, 0.0, still, still,
                                        speed * (1.0 + noise.uniform(-0.02, 0.02, 6)))
        assert np.degrees(np.max(np.abs(estimate - slope))) < 1.0, np.degrees(slope)
        assert estimator.fitted


def test_a_pitch_a_hair_from_45_degrees_reads_the_slope():
    """The issue's case: the earlier compiled update raised ZeroDivisionError here."""
    geometry = RoverGeometry.from_urdf(urdf_path("rocker_bogie"))
    estimator = ContactAngleEstimator(geometry, 0.05)
    joints = len(geometry.suspension_joints)
    estimate = estimator.update(-0.7853983044624329, 0.0, [0.0] * joints, [0.0] * joints,
                                [1.875] * 6)
    np.testing.assert_allclose(estimate, 0.7853983044624329, atol=1e-6)


@pytest.mark.parametrize("fault, dropped", [
    ({"pitch": math.nan}, "attitude"), ({"pitch": 10.0}, "attitude"),
    ({"pitch_rate": math.inf}, "attitude"), ({"pitch_rate": 1e3}, "attitude"),
    ({"angle": math.nan}, "suspension"), ({"angle": 4.0}, "suspension"),
    ({"angle_rate": -math.inf}, "suspension"), ({"angle_rate": 50.0}, "suspension"),
])
def test_an_impossible_attitude_or_suspension_reading_drops_the_tick(fault, dropped):
    kinematics, estimator, joints = rocker_bogie_estimator()
    for t in np.arange(0.0, 1.0, 0.05):
        estimator.update(*truth(kinematics, t, joints)[0])
    before = estimator.contact_angles.copy()
    pitch, pitch_rate, angles, rates, motors = truth(kinematics, 1.0, joints)[0]
    pitch = fault.get("pitch", pitch)
    pitch_rate = fault.get("pitch_rate", pitch_rate)
    angles[1] = fault.get("angle", angles[1])
    rates[2] = fault.get("angle_rate", rates[2])
    velocity = estimator.body_velocity
    estimate = estimator.update(pitch, pitch_rate, angles, rates, motors)
    np.testing.assert_array_equal(estimate, before)  # held: nothing reached the filter
    np.testing.assert_array_equal(estimator.body_velocity, velocity)
    assert estimator.dropped == (dropped,) and not estimator.fitted
    readings, expected = truth(kinematics, 1.05, joints)
    estimate = estimator.update(*readings)  # and the next good tick is read as usual
    assert estimator.fitted and math.degrees(np.max(np.abs(estimate - expected))) < 0.5


@pytest.mark.parametrize("reading", [math.nan, math.inf, 1e160, -40.0])
def test_an_impossible_motor_speed_leaves_its_wheel_out(reading):
    """Non-finite, overflowing the squares (1e160 rad/s raised ZeroDivisionError before), or
    past the motor's limit: the wheel is left out, the other five still fit."""
    geometry = RoverGeometry.from_urdf(urdf_path("rocker_bogie"))
    kinematics = PlanarKinematics(geometry)
    estimator = ContactAngleEstimator(geometry, 0.05, max_motor_speed=12.0)
    joints = len(geometry.suspension_joints)
    for t in np.arange(0.0, 1.0, 0.05):
        estimator.update(*truth(kinematics, t, joints)[0])
    (pitch, pitch_rate, angles, rates, motors), expected = truth(kinematics, 1.0, joints)
    motors[WHEEL_ORDER.index("front_left")] = reading
    estimate = estimator.update(pitch, pitch_rate, angles, rates, motors)
    assert math.degrees(np.max(np.abs(estimate - expected))) < 0.5
    assert estimator.dropped == ("motor",) and estimator.fitted


def test_without_a_given_motor_limit_a_huge_motor_speed_is_still_dropped():
    """The default limit (`MAX_MOTOR_SPEED`): a first reading of 1e160 rad/s seeded the
    filter's velocity with 1e158 m/s, which no later tick could pull back."""
    geometry = RoverGeometry.from_urdf(urdf_path("crab"))
    estimator = ContactAngleEstimator(geometry, 0.05)  # no max_motor_speed
    joints = len(geometry.suspension_joints)
    for huge in (1e160, 1e300, math.inf):
        estimator.update(0.0, 0.0, np.zeros(joints), np.zeros(joints),
                         [huge, 1.875, 1.875, 1.875, 1.875, 1.875])
        assert estimator.dropped == ("motor",) and estimator.fitted
        np.testing.assert_allclose(estimator.body_velocity, [0.15, 0.0], atol=1e-9)


def test_a_lost_solve_is_reported_as_not_fitting():
    """A solve that does not end on a finite velocity keeps the prior, and says so (the
    earlier solver returned the prior while reporting a fit)."""
    used = [(0.0, 0.0, 0.15)] * 6  # per wheel: its centre's rate (x, z), |rim speed|
    used[0] = (0.0, 0.0, 1e200)  # its square overflows: the normal equations are lost
    fits, *_ = estimator_module._solve(used, 0.15, 0.0, 1e3, 0.0, 1e3, 0.0, 1.0, 1e3)
    assert not fits


def test_at_rest_the_last_estimate_is_held():
    kinematics, estimator, joints = rocker_bogie_estimator()
    readings, expected = truth(kinematics, 1.0, joints)
    before = estimator.update(*readings).copy()
    pitch, _, angles, _, _ = readings
    after = estimator.update(pitch, 0.0, angles, np.zeros(joints), np.zeros(6))
    np.testing.assert_array_equal(after, before)


def test_below_a_fifth_of_the_nominal_speed_the_estimate_is_held():
    """The last slow ticks of a stop read noise (each wheel's error is a larger share of a
    slower mean): under 0.03 m/s of mean rim speed they are not used."""
    kinematics, estimator, joints = rocker_bogie_estimator()
    readings, _ = truth(kinematics, 1.0, joints)
    before = estimator.update(*readings).copy()
    pitch, _, angles, _, _ = readings
    noise = np.random.default_rng(3)
    for _ in range(5):  # 0.02 m/s, with the suspension rates' noise
        after = estimator.update(pitch, 0.0, angles, noise.normal(0.0, 0.05, joints),
                                 np.full(6, 0.02 / estimator.radius))
    np.testing.assert_array_equal(after, before)


def test_one_glitched_wheel_does_not_seed_the_first_estimate():
    """The first estimate starts at the wheels' median speed: a wheel reading five times
    the others (under the motor's limit), on a tick the slip test then cannot fit, leaves
    the body at the others' speed, not at their mean."""
    geometry = RoverGeometry.from_urdf(urdf_path("rocker_bogie"))
    estimator = ContactAngleEstimator(geometry, 0.05)
    joints = len(geometry.suspension_joints)
    motors = np.full(6, 0.15 / geometry.wheel_radius)
    motors[0] *= 5.0
    estimator.update(0.0, 0.0, np.zeros(joints), np.zeros(joints), motors)
    assert not estimator.fitted
    np.testing.assert_allclose(estimator.body_velocity, (0.15, 0.0), atol=1e-9)


def test_level_ground_with_a_still_suspension_reads_level():
    geometry = RoverGeometry.from_urdf(urdf_path("crab"))
    estimator = ContactAngleEstimator(geometry, 0.05)
    joints = len(geometry.suspension_joints)
    speed = 0.15 / geometry.wheel_radius
    for _ in range(5):
        estimate = estimator.update(0.0, 0.0, np.zeros(joints), np.zeros(joints),
                                    np.full(6, speed))
    np.testing.assert_allclose(estimate, 0.0, atol=1e-9)


def test_a_slipping_wheels_speed_does_not_spoil_the_estimate():
    kinematics, estimator, joints = rocker_bogie_estimator()
    left = [WHEEL_ORDER.index(f"{p}_left") for p in WHEEL_POSITIONS]
    for t in np.arange(0.0, 1.0, 0.05):
        estimator.update(*truth(kinematics, t, joints)[0])
    (pitch, pitch_rate, angles, rates, motors), expected = truth(kinematics, 1.0, joints)
    motors[WHEEL_ORDER.index("front_left")] *= 3.0  # no rigid motion rolls it that fast
    estimate = estimator.update(pitch, pitch_rate, angles, rates, motors)
    # the wheel speeds are set aside for the last body velocity, the suspension's rates
    # still used: within 2 degrees (fitting the slipping wheel put them 16-22 degrees off)
    assert math.degrees(np.max(np.abs(estimate[left] - expected[left]))) < 2.5


def test_reversing_reads_the_same_ground():
    geometry = RoverGeometry.from_urdf(urdf_path("rocker_bogie"))
    kinematics = PlanarKinematics(geometry)
    joints = len(geometry.suspension_joints)
    readings, expected = truth(kinematics, 2.0, joints)
    pitch, pitch_rate, angles, rates, motors = readings
    forwards = ContactAngleEstimator(geometry, 0.05).update(*readings)
    # the same instant run backwards: every rate and wheel speed negated
    backwards = ContactAngleEstimator(geometry, 0.05).update(pitch, -pitch_rate, angles, -rates,
                                                      -motors)
    np.testing.assert_allclose(backwards, forwards, atol=1e-9)
    assert math.degrees(np.max(np.abs(forwards - expected))) < 1.0


@pytest.mark.parametrize("rover", ROVERS)
def test_side_centre_rates_are_the_wheel_centres_derivatives(rover):
    """`side_centre_rates` (the shared links once, the CRAB's rolling bogie by `_rolled_rate`,
    both analytic) against a fine central difference of `wheel_centre` and `carrier_pitch`."""
    geometry = RoverGeometry.from_urdf(urdf_path(rover))
    kinematics = PlanarKinematics(geometry)
    joints = len(geometry.suspension_joints)
    h = 1e-6
    for t in (0.3, 2.0, 7.5):
        pitch, angles, _ = motion(t, joints)
        ahead, behind = motion(t + h, joints), motion(t - h, joints)
        pitch_rate = (ahead[0] - behind[0]) / (2 * h)
        angle_rates = (ahead[1] - behind[1]) / (2 * h)
        for side in SIDES:
            rates = kinematics.side_centre_rates(pitch, pitch_rate, angles.tolist(),
                                                 angle_rates.tolist(), side)
            for position, (vx, vz, carrier) in zip(WHEEL_POSITIONS, rates, strict=True):
                centre = np.subtract(kinematics.wheel_centre(*ahead[:2], side, position),
                                     kinematics.wheel_centre(*behind[:2], side, position))
                turn = (kinematics.carrier_pitch(*ahead[:2], side, position)
                        - kinematics.carrier_pitch(*behind[:2], side, position))
                np.testing.assert_allclose((vx, vz, carrier), (*centre / (2 * h), turn / (2 * h)),
                                           atol=1e-8)
                assert abs(vx) + abs(vz) > 1e-4  # the suspension moves: not a trivial zero


def test_the_rolling_bogies_shortcut_is_the_general_chain_rate_to_the_bit():
    """`_rolled_rate` (the CRAB's rear wheels, hung by one joint about x) against
    `_chain_rate` on the same wheels' full chains: the same value, to the bit, on random
    readings (the shortcut drops only operations on entries that stay 0 or 1)."""
    noise = np.random.default_rng(0)
    for rover, hung in (("rocker_bogie", 0), ("crab", 2)):
        kinematics = PlanarKinematics(RoverGeometry.from_urdf(urdf_path(rover)))
        joints = len(kinematics.geometry.suspension_joints)
        rows = [(plan.rolled[w].tolist(), plan.chains[w].tolist())
                for plan in kinematics.rate_plans.values() for w in range(3)
                if plan.rolled[w][2] >= 0]
        assert len(rows) == hung
        for _ in range(2000):
            pitch, pitch_rate = noise.uniform(-0.7, 0.7), noise.uniform(-3.0, 3.0)
            angles = noise.uniform(-0.6, 0.6, joints).tolist()
            angle_rates = noise.uniform(-3.0, 3.0, joints).tolist()
            for link, chain in rows:
                assert (_rolled_rate(pitch, pitch_rate, angles, angle_rates, link)
                        == _chain_rate(pitch, pitch_rate, angles, angle_rates, chain))


@pytest.mark.parametrize("rover", ROVERS)
def test_the_compiled_update_is_its_python_to_the_bit(rover):
    """numba's `_update` against the same code run as Python (``py_func``), on noisy
    readings: a stale compile cache or a compiler that rounds differently fails here."""
    geometry = RoverGeometry.from_urdf(urdf_path(rover))
    kinematics = PlanarKinematics(geometry)
    compiled = ContactAngleEstimator(geometry, 0.05)
    python = ContactAngleEstimator(geometry, 0.05, compiled=False)
    joints = len(geometry.suspension_joints)
    noise = np.random.default_rng(0)
    for t in np.arange(0.0, 6.0, 0.05):
        pitch, pitch_rate, angles, rates, motors = truth(kinematics, t, joints)[0]
        rates = rates + noise.normal(0.0, 0.05, joints)
        motors = motors * (1.0 + noise.normal(0.0, 0.2, 6))  # some ticks slip past the gate
        expected = compiled.update(pitch, pitch_rate, angles, rates, motors)
        np.testing.assert_array_equal(python.update(pitch, pitch_rate, angles, rates, motors),
                                      expected)
        np.testing.assert_array_equal(python.body_velocity, compiled.body_velocity)
        assert (python.fitted, python.dropped) == (compiled.fitted, compiled.dropped)
    # compared: numba's, on arrays, and Python, on lists
    assert estimator_module._update.is_compiled == HAVE_NUMBA and not python.compiled


@pytest.mark.skipif(not HAVE_NUMBA, reason="the fast extra (numba) is not installed")
@pytest.mark.parametrize("rover", ROVERS)
def test_compiled_and_python_agree_on_twenty_thousand_fuzzed_ticks(rover):
    """Cruising, slowing, near rest and reversing, slipping wheels, glitched and missing
    readings: a rounding that differs between numba and CPython (``x ** 2`` did, on one tick
    in 5 000 here) shows, where a hundred clean ticks miss it."""
    geometry = RoverGeometry.from_urdf(urdf_path(rover))
    kinematics = PlanarKinematics(geometry)
    compiled = ContactAngleEstimator(geometry, 0.05, compiled=True)
    python = ContactAngleEstimator(geometry, 0.05, compiled=False)
    joints = len(geometry.suspension_joints)
    rng = np.random.default_rng(7)
    clean = [truth(kinematics, t, joints)[0] for t in np.arange(0.0, 6.0, 0.05)]
    for tick in range(20000):  # the old ``x ** 2`` differed on about 4 of them
        pitch, pitch_rate, angles, rates, motors = clean[tick % len(clean)]
        scale = rng.choice([1.0, 1.0, 0.3, 0.15, -1.0])  # cruising, slowing, near rest, back
        motors = motors * scale * (1.0 + rng.normal(0.0, 0.2, 6))
        rates = rates * scale + rng.normal(0.0, 0.05, joints)
        pitch = pitch + rng.normal(0.0, 0.01)
        if rng.random() < 0.03:
            motors[rng.integers(6)] = rng.choice([np.nan, np.inf, 5e3])
        if rng.random() < 0.01:
            pitch = rng.choice([np.nan, 10.0, -math.pi / 4])
        expected = compiled.update(pitch, pitch_rate, angles, rates, motors).copy()
        np.testing.assert_array_equal(python.update(pitch, pitch_rate, angles, rates, motors),
                                      expected, err_msg=f"tick {tick}")
        np.testing.assert_array_equal(python.body_velocity, compiled.body_velocity)
        if tick % 500 == 499:
            compiled.reset()
            python.reset()


@pytest.mark.integration  # a full traverse (or a subprocess)
def test_without_numba_the_update_runs_as_python():
    """numba blocked: the estimator imports, runs its Python, and a policy drives with it."""
    script = textwrap.dedent("""
        import sys
        sys.modules["numba"] = None  # as if not installed
        import gymnasium as gym
        import smac_gym
        from smac_gym.policies import ContactAnglePolicy
        from smac_gym.traction import estimator
        assert not estimator.HAVE_NUMBA
        env = gym.make("smac_gym/Crab-v0", terrain="step")
        policy = ContactAnglePolicy(env)
        obs, _ = env.reset(seed=0)
        for t in range(20):
            obs, *_ = env.step(policy.predict(obs, episode_start=t == 0)[0])
        assert not policy.estimator.compiled
        print("python update", policy.contact_angles.round(3))
    """)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stderr
    assert "python update" in result.stdout


def test_the_compiled_update_without_numba_is_refused(monkeypatch):
    monkeypatch.setattr(estimator_module, "HAVE_NUMBA", False)
    geometry = RoverGeometry.from_urdf(urdf_path("rocker_bogie"))
    with pytest.raises(ValueError, match="needs numba"):
        ContactAngleEstimator(geometry, 0.05, compiled=True)
    assert not ContactAngleEstimator(geometry, 0.05).compiled  # where not installed: Python


def test_readings_of_the_wrong_length_are_refused():
    geometry = RoverGeometry.from_urdf(urdf_path("crab"))
    estimator = ContactAngleEstimator(geometry, 0.05)
    joints = len(geometry.suspension_joints)
    with pytest.raises(ValueError, match="suspension angles"):
        estimator.update(0.0, 0.0, np.zeros(joints - 1), np.zeros(joints), np.ones(6))
    with pytest.raises(ValueError, match="6 motor speeds"):
        estimator.update(0.0, 0.0, np.zeros(joints), np.zeros(joints), np.ones(4))


@pytest.mark.integration  # a full traverse (or a subprocess)
@pytest.mark.skipif(not HAVE_NUMBA, reason="the fast extra (numba) is not installed")
def test_compiling_writes_nothing_into_the_package(tmp_path):
    """No disk cache: a read-only install cannot fail on one, nor an edit run stale code."""
    package = Path(estimator_module.__file__).resolve().parents[1]
    before = {p: p.stat().st_mtime_ns for p in package.rglob("*") if p.suffix in (".nbi", ".nbc")}
    script = textwrap.dedent("""
        import numpy as np
        from smac_gym.rover.assets import urdf_path
        from smac_gym.rover.geometry import RoverGeometry
        from smac_gym.traction import estimator
        e = estimator.ContactAngleEstimator(RoverGeometry.from_urdf(urdf_path("crab")), 0.05)
        n = len(e.geometry.suspension_joints)
        e.update(0.01, 0.0, np.zeros(n), np.zeros(n), np.ones(6))
        assert estimator._update.is_compiled
    """)
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                            timeout=300, env={"PATH": "/usr/bin:/bin", "HOME": str(tmp_path)})
    assert result.returncode == 0, result.stderr
    after = {p: p.stat().st_mtime_ns for p in package.rglob("*") if p.suffix in (".nbi", ".nbc")}
    assert after == before  # none written, none rewritten
