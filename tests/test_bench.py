import json

import pytest

from smac_gym import bench


@pytest.mark.integration
def test_bench_prints_one_json_object_last_and_writes_its_run_folder(capsys, tmp_path):
    status = bench.main(["--json", "--blocks", "50", "--traverses", "1", "--check",
                         "--out", str(tmp_path)])
    figures = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert json.loads((tmp_path / "bench.json").read_text()) == figures
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["command"][:3] == ["python", "-m", "smac_gym.bench"] and "cores" in run["machine"]
    summary = (tmp_path / "summary.md").read_text()
    assert "`real_time_factor`" in summary and str(figures["real_time_factor"]) in summary
    assert status == (1 if figures["missed"] else 0)
    for key in ("physics_steps_per_s", "env_steps_per_s", "substeps", "real_time_factor",
                "reset_ms", "reset_new_terrain_ms", "smac_update_us", "smac_share_of_env_step",
                "contact_angle_update_us", "crab_contact_angle_update_us",
                "contact_angle_over_smac_update", "contact_angle_python_update_us",
                "contact_angle_python_over_smac_update", "paired_smac_update_us",
                "crab_paired_smac_update_us"):
        assert figures[key] > 0, key
    assert figures["substeps"] == 24  # 480 Hz physics under 20 Hz control
    # the ratios are over SMAC's update on the same ticks
    for rover in ("", "crab_"):
        smac = figures[f"{rover}paired_smac_update_us"]
        assert figures[f"{rover}contact_angle_over_smac_update"] == pytest.approx(
            figures[f"{rover}contact_angle_update_us"] / smac, rel=1e-2)
        assert figures[f"{rover}contact_angle_python_over_smac_update"] == pytest.approx(
            figures[f"{rover}contact_angle_python_update_us"] / smac, rel=1e-2)


def test_missed_targets_are_named():
    figures = {"env_step_over_physics": 1.2, "real_time_factor": 20.0, "reset_ms": 0.1,
               "smac_update_us": 90.0, "smac_share_of_env_step": 0.06}
    assert bench.missed(figures) == ["env_step_over_physics", "smac_share_of_env_step"]
    assert bench.missed({**figures, "env_step_over_physics": 1.1,
                         "smac_share_of_env_step": 0.05}) == []
