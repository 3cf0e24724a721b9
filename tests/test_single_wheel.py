"""``smac_gym.single_wheel``: the rig's table and comparison, the model's steady state, and
soil parameters fitted to measurements (``--fit``)."""

import dataclasses
import json

import numpy as np
import pytest

from smac_gym import Soil, Wheel, single_wheel
from smac_gym.rover.soil import SOIL_PRESETS, equilibrium
from smac_gym.single_wheel import (
    PARAMETERS,
    ding2011,
    fit_soil,
    predict,
    read_measurements,
    steady_state,
)


def test_compare_prints_the_table_and_writes_the_plot(tmp_path, capsys):
    assert single_wheel.main(["--compare", "--slips", "0.0", "0.3", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "RMS error against the measurements" in out and "largest simulated-vs-model" in out
    assert (tmp_path / "single_wheel.png").stat().st_size > 10_000
    result = json.loads((tmp_path / "single_wheel.json").read_text())
    assert [row["slip"] for row in result["rows"]] == [0.0, 0.3]
    assert result["largest_model_difference"] < 0.05


@pytest.mark.parametrize("argv, message", [
    (["--compare", "--load", "50"], "--compare needs"),
    (["--slips", "1.0"], "--slips must lie in"),
    (["--width", "0"], "--radius and --width must be positive"),
    (["--soil", "mud"], "invalid choice"),
])
def test_bad_arguments_are_refused(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_info:
        single_wheel.main(argv)
    assert exit_info.value.code == 2
    assert message in capsys.readouterr().err


# --------------------------------------------------------------- the model alone
DING = Wheel(0.15735, 0.165)
SIMULANT = SOIL_PRESETS["ding2011_simulant"]


def test_steady_state_is_the_soil_models_equilibrium():
    state = steady_state(DING, SIMULANT, 80.0, [0.0, 0.3])
    sinkage, forces = equilibrium(SIMULANT, 0.15735, 0.165, 80.0, [0.0, 0.3])
    np.testing.assert_array_equal(state.sinkage, sinkage)
    np.testing.assert_array_equal(state.drawbar_pull, forces.drawbar_pull)
    np.testing.assert_array_equal(state.torque, forces.resistive_torque)
    np.testing.assert_allclose(state.normal_force, 80.0, rtol=1e-9)
    # driving harder: more sinkage (slip-sinkage) and more torque
    assert state.sinkage[1] > state.sinkage[0] and state.torque[1] > state.torque[0]


def test_grousers_raise_the_pull_of_a_wheel():
    smooth = steady_state(DING, SIMULANT, 80.0, 0.2)
    lugged = steady_state(Wheel(0.15735, 0.165, grouser_height=0.01, grousers=30), SIMULANT,
                          80.0, 0.2)
    assert lugged.drawbar_pull[0] > smooth.drawbar_pull[0] + 1.0


@pytest.mark.parametrize(("kwargs", "error", "message"), [
    ({"radius": 0.0, "width": 0.1}, ValueError, "radius"),
    ({"radius": 0.1, "width": -1.0}, ValueError, "width"),
    ({"radius": 0.1, "width": 0.1, "grouser_height": 0.01}, ValueError, "both"),
    ({"radius": 0.1, "width": 0.1, "grousers": 12}, ValueError, "both"),
    ({"radius": 0.1, "width": 0.1, "grouser_height": 0.2, "grousers": 12}, ValueError,
     "grouser_height"),
    ({"radius": 0.1, "width": 0.1, "grouser_height": 0.01, "grousers": 2.5}, TypeError,
     "integer"),
])
def test_impossible_wheels_are_refused(kwargs, error, message):
    with pytest.raises(error, match=message):
        Wheel(**kwargs)


def test_steady_state_refuses_bad_input():
    with pytest.raises(ValueError, match="slip"):
        steady_state(DING, SIMULANT, 80.0, [0.1, 1.0])
    with pytest.raises(ValueError, match="load"):
        steady_state(DING, SIMULANT, -1.0, 0.1)
    with pytest.raises(TypeError, match="Wheel"):
        steady_state((0.15, 0.16), SIMULANT, 80.0, 0.1)


# ---------------------------------------------------------------- the fit
def synthetic(soil: Soil):
    """Ding's slips, measured exactly on ``soil`` (the model's own figures)."""
    data = ding2011()
    return dataclasses.replace(data, values=predict(soil, data), source="synthetic")


def test_the_fit_recovers_the_parameters_the_data_was_made_with():
    truth = dataclasses.replace(SIMULANT, shear_modulus=0.004, slip_sinkage=0.7)
    chosen = [p for p in PARAMETERS if p.name in ("shear_modulus", "slip_sinkage")]
    fit = fit_soil(synthetic(truth), SIMULANT, chosen, starts=1, cross_validate=False)
    assert fit.values["shear_modulus"] == pytest.approx(0.004, rel=0.02)
    assert fit.values["slip_sinkage"] == pytest.approx(0.7, rel=0.02)
    assert fit.rms_after["drawbar_pull"] < 0.05 < fit.rms_before["drawbar_pull"]
    assert fit.undetermined == {}


def test_a_parameter_the_data_cannot_see_is_reported_undetermined():
    """θ_m's slope with slip, c₂, does nothing on data taken at zero slip."""
    data = ding2011()
    zero_slip = dataclasses.replace(data, slip=np.zeros(len(data)) + np.arange(6) * 1e-9)
    chosen = [p for p in PARAMETERS if p.name in ("max_stress_c2", "modulus_scale")]
    fit = fit_soil(zero_slip, SIMULANT, chosen, starts=1, cross_validate=False)
    assert "max_stress_c2" in fit.undetermined and "modulus_scale" not in fit.undetermined


def write_csv(path, rows, header="wheel_radius_m,wheel_width_m,vertical_load_N,slip,"
                                 "drawbar_pull_N,sinkage_m,driving_torque_Nm"):
    path.write_text(header + "\n" + "\n".join(rows) + "\n")
    return path


GOOD = ["0.15735,0.165,80,0.0,-6.5,0.005,0.0", "0.15735,0.165,80,0.2,14.5,0.0075,4.2",
        "0.15735,0.165,80,0.4,15.0,0.0125,5.0"]


@pytest.mark.parametrize(("rows", "header", "message"), [
    (GOOD, "wheel_radius_m,wheel_width_m,vertical_load_N,slip,drawbar_pull_N,sinkage_m",
     "missing columns \\['driving_torque_Nm'\\]"),
    (GOOD[:1] + ["0.15735,0.165,80,0.0,-6.0,0.005,0.1"], None, "one slip only"),
    (GOOD[:2] + ["0.15735,0.165,80,0.4,nan,0.0125,5.0"], None, "line 4: drawbar_pull_N is not"),
    (GOOD[:2] + ["0.15735,0.165,-80,0.4,15,0.0125,5.0"], None, "negative vertical load"),
    (GOOD[:2] + ["0.15735,0.165,80,1.2,15,0.0125,5.0"], None, "slip must lie"),
    (GOOD[:2] + ["0.15735,0.165,80,0.4,15,0.0125,five"], None, "not a number"),
    ([], None, "no measurements"),
])
def test_bad_measurement_files_are_refused(tmp_path, rows, header, message):
    path = write_csv(tmp_path / "data.csv", rows, *([header] if header else []))
    with pytest.raises(ValueError, match=message):
        read_measurements(path)


def test_fit_writes_a_soil_the_env_can_drive_on(tmp_path, capsys):
    import gymnasium as gym

    data = write_csv(tmp_path / "data.csv", [
        f"0.15735,0.165,80,{s},{p},{z},{t}" for s, p, z, t in
        ((0.0, -6.5, 0.005, 0.0), (0.1, 11.0, 0.0055, 3.0), (0.3, 15.0, 0.01, 4.8),
         (0.6, 15.0, 0.0175, 5.3))])
    out = tmp_path / "fit"
    assert single_wheel.main(["--fit", str(data), "--out", str(out), "--parameters",
                              "shear_modulus", "slip_sinkage", "--starts", "1"]) == 0
    assert "leave-one-slip-out" in capsys.readouterr().out
    result = json.loads((out / "fit.json").read_text())
    assert result["rms_after"]["sinkage"] < result["rms_before"]["sinkage"]
    assert set(result["cross_validation"]) == {"drawbar_pull", "sinkage", "torque"}
    assert (out / "fit.png").stat().st_size > 10_000 and (out / "summary.md").exists()
    soil = Soil.load(out / "soil.json")
    assert soil.shear_modulus == pytest.approx(result["values"]["shear_modulus"])
    env = gym.make("smac_gym/RockerBogie-v0", terrain="flat", friction=soil)
    try:
        env.reset(seed=0)
        env.step(np.full(6, 0.5, dtype=np.float32))
        assert env.unwrapped.ground.soil == soil
    finally:
        env.close()


@pytest.mark.slow
def test_the_fit_to_ding2011_meets_the_issues_targets():
    """Issue 34's acceptance, measured: all six slips, then leave-one-slip-out (about 10 s)."""
    fit = fit_soil(ding2011(), SIMULANT)
    assert fit.rms_after["drawbar_pull"] <= 2.0 and fit.rms_after["sinkage"] <= 0.002
    assert fit.rms_after["torque"] <= 0.6
    assert fit.cross_validation["drawbar_pull"] <= 3.0
    assert fit.cross_validation["sinkage"] <= 0.003
