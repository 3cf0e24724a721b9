"""The soak script: its counters count, and a short soak finds nothing."""

import numpy as np
import pytest

from smac_gym import soak
from smac_gym.policies import SMACPolicy


def test_a_wheel_below_the_lowest_possible_centre_is_counted():
    path = (np.array([-1.5, 8.5]), np.array([0.08, 0.08]))
    lowest = {"left": path, "right": path}
    centres = np.array([[1.0, 0.3, 0.07], [1.0, -0.3, 0.05], [9.0, 0.3, -1.0]])  # last: off course
    assert soak._deep_wheels(centres, lowest) == 1


def test_smac_raising_is_counted_and_the_soak_goes_on(monkeypatch):
    def broken(self, *args, **kwargs):
        raise ValueError("cells outside the profile's buffer")

    monkeypatch.setattr(SMACPolicy, "predict", broken)
    counts = soak.soak_episode(3)
    # SMAC is asked before every step
    assert counts["steps"] > 0 and counts["exceptions"] == 0
    assert counts["smac_failures"] >= counts["steps"]


@pytest.mark.integration
def test_a_30_second_soak_counts_no_failure(capsys):
    status = soak.main(["--minutes", "0.5"])
    captured = capsys.readouterr()
    out = captured.out
    assert "soak:" in captured.err and "30/30 s" in captured.err  # the progress bar
    counts = {line.split()[0]: int(line.split()[1]) for line in out.splitlines()
              if line.split() and line.split()[0] in ("episodes", "steps", *soak.FAILURES)}
    assert status == 0, out
    assert counts["episodes"] >= 10 and counts["steps"] >= 2000
    assert all(counts[key] == 0 for key in soak.FAILURES), out
