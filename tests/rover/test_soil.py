"""The wheel–soil model: the textbook equations, its limits, and bad parameters refused."""

import dataclasses
import math

import numpy as np
import pytest

from smac_gym.rover.soil import (
    SOIL_PRESETS,
    THETA_M,
    Soil,
    bolton_friction_angle,
    equilibrium,
    slip_sinkage_factor,
    soil_table,
    wheel_soil_forces,
)

SAND = SOIL_PRESETS["dry_sand"]
R, B = 0.08, 0.06  # the rovers' wheel


def textbook(soil, r, b, z, s, points=20001, grouser_height=0.0, grousers=0):
    """Wong–Reece with Lyasko's slip-sinkage, written out plainly on a fine grid (N, N, N·m).

    With grousers: the shear on the cylinder through the tips, r_s = r + λ·h, soil on soil,
    where λ = min(1, N·θ₁/2π) (`smac_gym.rover.wheel`); else at the rim, at δ.  On a
    compacted bed (`Soil.preconsolidation`) the soil under the surface was pressed d_c deep
    before: Bekker's stress of the depth below the loose surface, d_c higher, capped by the
    elastic reload E·(depth below the bed's surface).
    """
    c1, c2 = soil.max_stress_angle
    theta_1 = math.acos(1 - z / r)
    theta_m = (c1 + c2 * abs(s)) * theta_1
    theta = np.linspace(0.0, theta_1, points)
    equivalent = np.where(theta >= theta_m, theta,
                          theta_1 - theta / theta_m * (theta_1 - theta_m))
    a = soil.slip_sinkage * abs(s)
    factor = (1 + a) / (1 - 0.5 * a)
    below = r * (np.cos(equivalent) - math.cos(theta_1))  # the rim's depth below the surface
    preload = soil.preconsolidation_depth(b)
    sigma = (soil.k_c / b + soil.k_phi) * ((below + preload) / factor) ** soil.n
    if preload:
        sigma = np.minimum(sigma, soil.elastic_modulus * below)
    engaged = min(grousers * theta_1 / (2 * math.pi), 1.0)
    rs = r + engaged * grouser_height
    rim = soil.friction_angle if soil.rim_friction_angle is None else soil.rim_friction_angle
    tan_angle = engaged * math.tan(math.radians(soil.friction_angle)) + (1 - engaged) * math.tan(
        math.radians(rim))
    j = rs * (theta_1 - theta) - r * (1 - s) * (math.sin(theta_1) - np.sin(theta))
    tau = (soil.cohesion + sigma * tan_angle) * (1 - np.exp(-j / soil.shear_modulus))
    normal = b * np.trapezoid(r * sigma * np.cos(theta) + rs * tau * np.sin(theta), theta)
    pull = b * np.trapezoid(rs * tau * np.cos(theta) - r * sigma * np.sin(theta), theta)
    torque = rs * rs * b * np.trapezoid(tau, theta)
    return normal, pull, torque


@pytest.mark.parametrize("soil", list(SOIL_PRESETS))
@pytest.mark.parametrize(("z", "s"), [(0.01, 0.0), (0.02, 0.2), (0.03, 0.6)])
def test_the_arc_integrals_match_the_textbook_equations(soil, z, s):
    forces = wheel_soil_forces(SOIL_PRESETS[soil], R, B, z, s)
    normal, pull, torque = textbook(SOIL_PRESETS[soil], R, B, z, s)
    assert forces.normal_force == pytest.approx(normal, rel=0.01)
    assert forces.drawbar_pull == pytest.approx(pull, rel=0.02, abs=0.05)
    assert forces.resistive_torque == pytest.approx(torque, rel=0.01)


def test_a_wheel_out_of_the_soil_feels_nothing_and_no_load_sinks_nothing():
    forces = wheel_soil_forces(SAND, R, B, [0.0, -0.01], [0.3, 0.3])
    for value in (forces.normal_force, forces.drawbar_pull, forces.resistive_torque,
                  forces.lateral_force):
        np.testing.assert_array_equal(value, 0.0)
    sinkage, _ = equilibrium(SAND, R, B, 0.0, [0.0, 0.5])
    np.testing.assert_allclose(sinkage, 0.0, atol=1e-9)


def test_more_slip_makes_more_thrust_up_to_the_shear_strength():
    load, slips = 25.0, np.linspace(0.0, 0.9, 10)
    sinkage, forces = equilibrium(SAND, R, B, load, slips)
    gross_thrust = forces.resistive_torque / R
    assert np.all(np.diff(gross_thrust) > 0)
    # the net pull rises to a plateau near s = 0.6, where slip-sinkage's extra
    # compaction resistance catches up with the thrust (Ding et al.'s curves level off too)
    assert np.all(np.diff(forces.drawbar_pull[:7]) > 0)
    assert forces.drawbar_pull[-1] > 0.6 * forces.drawbar_pull.max()
    # the shear strength of the contact, c·A + W·tan φ, bounds the thrust
    area = R * B * np.arccos(1 - sinkage / R)
    strength = SAND.cohesion * area + load * math.tan(math.radians(SAND.friction_angle))
    assert np.all(gross_thrust < strength)
    assert gross_thrust[-1] > 0.7 * strength[-1]


def test_more_load_sinks_deeper_and_slip_sinks_deeper_still():
    sinkage = [equilibrium(SAND, R, B, load, 0.0)[0][0] for load in (10.0, 25.0, 60.0)]
    assert np.all(np.diff(sinkage) > 0)
    sinkage, forces = equilibrium(SAND, R, B, 25.0, [0.0, 0.3, 0.6])
    np.testing.assert_allclose(forces.normal_force, 25.0, rtol=1e-6)
    assert np.all(np.diff(sinkage) > 0)
    assert sinkage[-1] / sinkage[0] > 1.5  # slip-sinkage comes from the model


def test_slip_sinkage_factor_is_lyaskos():
    np.testing.assert_allclose(slip_sinkage_factor([0.0, 0.5, -0.5, 1.0, 3.0]),
                               [1.0, 2.0, 2.0, 4.0, 4.0])


def test_a_wheel_in_a_rut_pays_less_compaction_resistance():
    fresh_z, fresh = equilibrium(SAND, R, B, 25.0, 0.0)
    rut_z, rut = equilibrium(SAND, R, B, 25.0, 0.0, rut_depth=float(fresh_z[0]))
    # it sinks a little further, on a shorter arc than the rut's maker
    assert fresh_z[0] < rut_z[0] < 1.3 * fresh_z[0]
    assert rut.contact_angle[0] < 0.6 * fresh.contact_angle[0]
    assert rut.drawbar_pull[0] > fresh.drawbar_pull[0]  # resistance is negative pull


def test_skidding_drags_and_sideways_sliding_is_resisted():
    forces = wheel_soil_forces(SAND, R, B, 0.02, [-0.5, 0.0], lateral_slip=[0.0, 0.3])
    assert forces.drawbar_pull[0] < 0 and forces.resistive_torque[0] < 0
    assert forces.lateral_force[1] < 0  # against the slide


def test_at_rest_there_is_no_shear_and_no_compaction_resistance():
    forces = wheel_soil_forces(SAND, R, B, 0.02, 0.3, motion=0.0, rolling=0.0)
    assert forces.normal_force > 0
    assert forces.drawbar_pull == 0.0 and forces.resistive_torque == 0.0


@pytest.mark.parametrize(("field", "value"), [
    ("k_phi", -1.0), ("k_phi", 0.0), ("k_c", -5.0), ("n", 0.0), ("cohesion", -1.0),
    ("friction_angle", 0.0), ("friction_angle", 90.0), ("friction_angle", float("nan")),
    ("shear_modulus", 0.0), ("elastic_modulus", -1.0), ("preconsolidation", -1.0),
    ("preconsolidation", float("inf")),
])
def test_non_physical_soils_are_refused(field, value):
    params = {"name": "bad", "n": 1.0, "k_c": 1e3, "k_phi": 1e6, "cohesion": 0.0,
              "friction_angle": 30.0, "shear_modulus": 0.01, field: value}
    with pytest.raises(ValueError, match=field):
        Soil(**params)


CALIBRATED = Soil("calibrated", n=1.1, k_c=47e3, k_phi=7.5e6, cohesion=250.0,
                  friction_angle=31.9, shear_modulus=0.003, max_stress_angle=(0.38, 0.24),
                  slip_sinkage=1.9, rim_friction_angle=22.0, preconsolidation=1500.0)


@pytest.mark.parametrize(("z", "s", "height", "count"), [
    (0.01, 0.3, 0.0, 0), (0.01, 0.3, 0.01, 15), (0.02, 0.1, 0.005, 40), (0.03, 0.6, 0.01, 30)])
def test_grousers_and_the_fitted_coefficients_match_the_textbook(z, s, height, count):
    r, b = 0.15735, 0.165
    forces = wheel_soil_forces(CALIBRATED, r, b, z, s, grouser_height=height, grousers=count)
    normal, pull, torque = textbook(CALIBRATED, r, b, z, s, grouser_height=height,
                                    grousers=count)
    assert forces.normal_force == pytest.approx(normal, rel=0.01)
    assert forces.drawbar_pull == pytest.approx(pull, rel=0.02, abs=0.05)
    assert forces.resistive_torque == pytest.approx(torque, rel=0.01)


def test_grousers_pull_harder_than_the_smooth_rim_and_more_grousers_harder_still():
    pulls = [float(equilibrium(CALIBRATED, R, B, 25.0, 0.2, grouser_height=h,
                               grousers=n)[1].drawbar_pull[0])
             for h, n in ((0.0, 0), (0.005, 6), (0.005, 12), (0.01, 12))]
    assert pulls == sorted(pulls) and pulls[1] > pulls[0] + 1.0


def test_the_published_coefficients_are_the_defaults_to_the_bit():
    explicit = dataclasses.replace(SAND, max_stress_angle=THETA_M, slip_sinkage=1.0,
                                   rim_friction_angle=SAND.friction_angle)
    z, s = np.linspace(0.0, 0.05, 11), np.linspace(-1.0, 1.0, 11)
    for a, b in zip(dataclasses.astuple(wheel_soil_forces(SAND, R, B, z, s)),
                    dataclasses.astuple(wheel_soil_forces(explicit, R, B, z, s)), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize(("field", "value", "error"), [
    ("max_stress_angle", (0.7, 0.5), ValueError), ("max_stress_angle", (-0.1, 0.1), ValueError),
    ("max_stress_angle", 0.4, TypeError), ("slip_sinkage", 2.0, ValueError),
    ("slip_sinkage", -0.1, ValueError), ("rim_friction_angle", 0.0, ValueError),
    ("rim_friction_angle", float("nan"), ValueError)])
def test_bad_fitted_coefficients_are_refused(field, value, error):
    with pytest.raises(error, match=field):
        dataclasses.replace(SAND, **{field: value})


def test_a_soil_saved_is_the_soil_loaded(tmp_path):
    path = tmp_path / "soil.json"
    CALIBRATED.save(path)
    assert Soil.load(path) == CALIBRATED
    path.write_text('{"name": "x", "colour": "red"}')
    with pytest.raises(ValueError, match="unknown soil fields \\['colour'\\]"):
        Soil.load(path)
    path.write_text("[1, 2]")
    with pytest.raises(ValueError, match="JSON object"):
        Soil.load(path)
    path.write_text('{"name": "x", "n": 1.0}')
    with pytest.raises(ValueError, match="missing"):
        Soil.load(path)


def test_a_soil_parameter_must_be_a_number():
    with pytest.raises(TypeError, match="n must be a real number"):
        Soil("bad", n=True, k_c=0.0, k_phi=1e6, cohesion=0.0, friction_angle=30.0,
             shear_modulus=0.01)


def test_zero_width_or_radius_is_refused():
    with pytest.raises(ValueError, match="width"):
        wheel_soil_forces(SAND, R, 0.0, 0.01, 0.0)
    with pytest.raises(ValueError, match="radius"):
        equilibrium(SAND, -R, B, 25.0, 0.0)
    with pytest.raises(ValueError, match="width"):
        soil_table(SAND, R, 0.0)


@pytest.mark.parametrize("soil", list(SOIL_PRESETS))
def test_the_simulators_table_follows_the_quadrature(soil):
    rng = np.random.default_rng(0)
    table = soil_table(SOIL_PRESETS[soil], R, B)
    for _ in range(200):
        z, s, share = rng.uniform(0.002, 0.1), rng.uniform(-1, 1), rng.choice([0.0, 0.5, 0.95])
        lat, m, roll = rng.uniform(-0.5, 0.5), rng.uniform(0, 1), rng.uniform(0, 1)
        exact = wheel_soil_forces(SOIL_PRESETS[soil], R, B, z, s, share * z, lat, m, roll)
        normal, pull, torque, lateral, peak, angle = table.forces(z, s, share * z, lat, m, roll)
        # errors relative to the load, at least a wheel's share of the rover (25 N)
        scale = max(float(exact.normal_force), 25.0)
        assert abs(normal - exact.normal_force) < 0.05 * scale
        assert abs(pull - exact.drawbar_pull) < 0.05 * scale
        assert abs(torque - exact.resistive_torque) < 0.05 * scale * R
        assert lateral == pytest.approx(float(exact.lateral_force), rel=0.05, abs=0.05 * scale)
        assert peak == pytest.approx(float(exact.peak_stress))
        assert angle == pytest.approx(float(exact.contact_angle))


def test_bekkers_compaction_resistance_by_hand():
    """θ_m = 0 (the whole arc is the front region), n = 1, no shear: closed forms.

    With σ = k·r·(cos θ − cos θ₁), k = 10⁶ N/m³, r = 8 cm, b = 6 cm, z = 1 cm
    (θ₁ = acos 0.875 = 0.50536 rad):
    F_t = −r²·b·k·∫σ sin θ = −b·k·z²/2 = −3.000 N (Bekker's compaction resistance),
    F_n = r²·b·k·(θ₁/2 − sin 2θ₁/4) = 384·(0.25268 − 0.21185) = 15.68 N.
    """
    linear = Soil("linear", n=1.0, k_c=0.0, k_phi=1e6, cohesion=0.0, friction_angle=30.0,
                  shear_modulus=0.01, max_stress_angle=(0.0, 0.0))
    forces = wheel_soil_forces(linear, R, B, 0.01, 0.0, motion=0.0)
    assert forces.drawbar_pull == pytest.approx(-3.000, rel=2e-3)
    # the exit point θ = 0 carries no stress in the Wong–Reece distribution even as θ_m → 0:
    # half a cell of the 48-point rule short, 1.6 %
    assert forces.normal_force == pytest.approx(15.68, rel=0.02)
    assert forces.resistive_torque == 0.0


@pytest.mark.parametrize("soil", list(SOIL_PRESETS))
def test_the_tables_scalar_assembly_is_the_array_versions(soil, monkeypatch):
    """`SoilTable.forces` re-derives in floats what `wheel_soil_forces` does in arrays (the
    entry angle, the assembly from the arc integrals, the peak stress): fed the exact
    integrals instead of the table's, it gives the array version's forces to rounding."""
    from smac_gym.rover import soil as soil_module

    params = SOIL_PRESETS[soil]
    table = soil_table(params, R, B)
    rng = np.random.default_rng(1)
    for _ in range(100):
        z, s, share = rng.uniform(0.002, 0.2), rng.uniform(-1, 1), rng.choice([0.0, 0.5, 0.95])
        lat, m, roll = rng.uniform(-0.5, 0.5), rng.uniform(0, 1), rng.uniform(0, 1)
        # as both versions shift them (a compacted bed) and clip them
        preload = params.preconsolidation_depth(B)
        clipped = min(z + preload, soil_module.MAX_SINKAGE * R)
        rut = min(share * z + preload, clipped)
        exact_integrals = soil_module._arc_integrals(params, R, B, np.array([clipped]),
                                                     np.array([s]), np.array([rut]))[:, 0]
        monkeypatch.setattr(table, "integrals", lambda *_, exact=exact_integrals: list(exact))
        exact = wheel_soil_forces(params, R, B, z, s, share * z, lat, m, roll)
        scalar = table.forces(z, s, share * z, lat, m, roll)
        expected = (exact.normal_force, exact.drawbar_pull, exact.resistive_torque,
                    exact.lateral_force, exact.peak_stress, exact.contact_angle)
        np.testing.assert_allclose(scalar, [float(e) for e in expected], rtol=1e-9, atol=1e-9)


def test_the_table_cache_is_bounded_by_bytes():
    """Distinct soils each build a table; the cache keeps the recently used within its budget."""
    from smac_gym.rover import soil as soil_module

    first = soil_table(SAND, R, B)
    assert soil_table(SAND, R, B) is first  # built once
    assert 5e6 < first.nbytes < soil_module.TABLE_CACHE_BYTES
    others = [Soil(f"s{k}", n=1.0, k_c=1e3 * (k + 1), k_phi=1e6, cohesion=500.0,
                   friction_angle=30.0, shear_modulus=0.02) for k in range(8)]
    soil_table(others[0], R, B)
    assert soil_table(SAND, R, B) is first  # a hit: now the most recently used
    for other in others[1:]:
        soil_table(other, R, B)
    kept = soil_module._tables
    assert sum(t.nbytes for t in kept.values()) <= soil_module.TABLE_CACHE_BYTES
    assert list(kept)[-1][0] is others[-1] and (others[0], R, B) not in kept  # oldest out
    assert (SAND, R, B) not in kept and len(kept) >= 2


SMOOTHED, SLACK = SOIL_PRESETS["sand_smoothed"], SOIL_PRESETS["sand_slack"]


def test_a_compacted_bed_is_the_loose_soil_with_a_rut_under_its_whole_surface():
    """The definition: a wheel z deep in a bed pressed d_c deep feels what it would feel
    z + d_c deep in the loose soil, in a rut d_c deep."""
    loose = dataclasses.replace(SMOOTHED, preconsolidation=0.0)
    preload = SMOOTHED.preconsolidation_depth(B)
    assert (SMOOTHED.preconsolidation / SMOOTHED.bekker_modulus(B)) == pytest.approx(
        preload ** SMOOTHED.n)
    z, s, rut = np.array([0.004, 0.012, 0.03]), np.array([0.0, 0.3, -0.2]), 0.002
    bed = wheel_soil_forces(SMOOTHED, R, B, z, s, rut)
    same = wheel_soil_forces(loose, R, B, z + preload, s, rut + preload)
    for name in ("normal_force", "drawbar_pull", "resistive_torque", "peak_stress"):
        np.testing.assert_allclose(getattr(bed, name), getattr(same, name), rtol=1e-12)
    # out of the soil it feels nothing
    assert wheel_soil_forces(SMOOTHED, R, B, 0.0, 0.2).normal_force == 0.0


def test_a_compacted_bed_carries_light_loads_on_its_elastic_line_and_heavy_ones_sink():
    def sinkage(soil, load):
        return float(equilibrium(soil, R, B, load, 0.0)[0][0])

    # a light load, its stress near the bed's 2 kPa, dents the bed a fraction of the loose sand
    assert sinkage(SMOOTHED, 1.0) < sinkage(SLACK, 1.0) / 5
    # the rover's wheel load (about 25 N, 14 kPa) sinks it, less deep than the loose sand
    heavy, loose = sinkage(SMOOTHED, 25.0), sinkage(SLACK, 25.0)
    preload = SMOOTHED.preconsolidation_depth(B)
    assert loose - 1.5 * preload < heavy < loose - 0.5 * preload


def test_the_pools_two_sands_are_one_sand_at_two_densities():
    for field in ("n", "k_c", "k_phi", "cohesion", "shear_modulus"):
        assert getattr(SMOOTHED, field) == getattr(SLACK, field) == getattr(SAND, field)
    assert SLACK.friction_angle == SAND.friction_angle == 28.0 and SLACK.preconsolidation == 0.0
    assert SMOOTHED.friction_angle == pytest.approx(32.5) and SMOOTHED.preconsolidation == 2e3
    # the smoothed sand carries the rover shallower and pulls harder at the same slip
    pull = [float(equilibrium(soil, R, B, 25.0, 0.2)[1].drawbar_pull[0])
            for soil in (SMOOTHED, SLACK)]
    assert pull[0] > 1.5 * pull[1] > 0


def test_boltons_friction_angle():
    assert bolton_friction_angle(33.0, 0.2) == 33.0  # at or below D_R 0.2, no dilatancy
    assert bolton_friction_angle(33.0, 0.5) == pytest.approx(37.5)
    assert bolton_friction_angle(33.0, 1.0) == pytest.approx(45.0)  # I_R capped at 4
    with pytest.raises(ValueError, match="relative density"):
        bolton_friction_angle(33.0, 1.2)
