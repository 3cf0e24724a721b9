import json

from smac_gym import bench


def test_bench_prints_one_json_object_last(capsys):
    bench.main(["--json", "--blocks", "50"])
    figures = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    for key in ("physics_steps_per_s", "env_steps_per_s", "substeps", "real_time_factor",
                "reset_ms", "reset_new_terrain_ms", "smac_update_us", "smac_share_of_env_step"):
        assert figures[key] > 0, key
    assert figures["substeps"] == 12
