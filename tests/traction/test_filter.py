import numpy as np
import pytest

from smac_gym.traction.filter import AlphaBetaFilter


def test_a_steady_change_is_followed_a_tick_ahead_where_a_low_pass_lags():
    ramp = 0.01 * np.arange(60.0)  # rad, one value per tick
    trend, low_pass = AlphaBetaFilter(1, 0.5, 0.1, gate=0.1), AlphaBetaFilter(1, 0.5, 0.0, 0.1)
    for value in ramp:
        ahead, lagging = trend.update(np.array([value])), low_pass.update(np.array([value]))
    last = len(ramp) - 1
    assert ahead[0] == pytest.approx(0.01 * (last + 1), abs=1e-5)  # the next tick's value
    assert lagging[0] == pytest.approx(0.01 * (last - 1), abs=1e-5)  # (1 − α)/α = 1 tick behind


def test_a_jump_past_the_gate_restarts_the_trend_which_barely_overshoots():
    steps = np.r_[np.zeros(10), np.full(30, 1.0)]  # an edge: 1 rad at once
    gated, ungated = AlphaBetaFilter(1, 0.5, 0.1, gate=0.1), AlphaBetaFilter(1, 0.5, 0.1, np.inf)
    gated_out = [gated.update(np.array([v]))[0] for v in steps]
    ungated_out = [ungated.update(np.array([v]))[0] for v in steps]
    # the trend starts again once the level is within the gate: a percent past the edge
    assert max(gated_out) < 1.02 and gated_out[-1] == pytest.approx(1.0, abs=2e-3)
    assert max(ungated_out) > 1.15  # without the gate the jump's trend carries it 20 % past


def test_noise_is_held_back_and_reset_forgets():
    noise = np.random.default_rng(0).normal(0.2, 0.05, (400, 6))
    f = AlphaBetaFilter(6, 0.5, 0.1, gate=0.1)
    out = np.array([f.update(row) for row in noise])
    assert np.all(np.std(out[50:], axis=0) < 0.8 * np.std(noise[50:], axis=0))
    assert np.allclose(out[50:].mean(axis=0), 0.2, atol=0.01)
    f.reset()
    assert not f.level.any() and not f.trend.any()


@pytest.mark.parametrize("smoothing, gain, gate", [(0.0, 0.1, 0.1), (1.5, 0.1, 0.1),
                                                   (0.5, -0.1, 0.1), (0.5, 0.1, 0.0),
                                                   (0.5, 0.1, np.nan)])
def test_gains_out_of_range_are_refused(smoothing, gain, gate):
    with pytest.raises(ValueError, match="smoothing"):
        AlphaBetaFilter(6, smoothing, gain, gate)


def test_a_non_finite_value_leaves_its_channel_on_its_prediction():
    f = AlphaBetaFilter(2, 0.5, 0.1, gate=0.1)
    for value in 0.01 * np.arange(20.0):
        f.update(np.array([value, value]))
    ahead = f.level + f.trend
    out = f.update(np.array([np.nan, np.inf]))
    np.testing.assert_allclose(out, ahead + f.trend)  # predicted on, the trend kept
    assert np.all(np.isfinite(f.level)) and np.all(np.isfinite(f.trend))
    assert np.isfinite(f.update(np.array([0.2, 0.2]))).all()  # and it goes on
