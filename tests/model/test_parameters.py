"""Parameter objects: Table values, validation naming the field, cache keys."""

import dataclasses

import pytest

from slope_env.model import (
    CALIBRATED,
    LITERAL,
    PAPER_FRONT_SOIL,
    PAPER_REAR_SOIL,
    PAPER_VEHICLE,
    ModelOptions,
    TractionModel,
)


def test_table_values():
    assert PAPER_VEHICLE.weight == 5880.0
    assert (PAPER_VEHICLE.front_radius, PAPER_VEHICLE.rear_radius) == (15.0, 15.0)
    assert (PAPER_VEHICLE.front_width, PAPER_VEHICLE.rear_width) == (10.0, 10.0)
    assert PAPER_VEHICLE.wheelbase == 50.0 and PAPER_VEHICLE.cg_height == 20.0
    assert PAPER_VEHICLE.hitch_distance == 50.0
    assert PAPER_VEHICLE.rear_peripheral_speed == 7.07
    # line pressure W / 4B = 14.7 kN/m = 147 N/cm (Table 2)
    assert PAPER_VEHICLE.weight / (4 * PAPER_VEHICLE.rear_width) == pytest.approx(147.0)
    assert PAPER_FRONT_SOIL.k_c == 85.9 and PAPER_REAR_SOIL.k_c == 87.3
    assert PAPER_FRONT_SOIL.k_0 == 2.08 and PAPER_FRONT_SOIL.n_0 == 1.04
    assert PAPER_REAR_SOIL.a == 2.68 and PAPER_FRONT_SOIL.a == 2.66
    assert PAPER_REAR_SOIL.m_c == 0.0 and PAPER_REAR_SOIL.m_f == 0.434


@pytest.mark.parametrize("obj,field,value", [
    (PAPER_VEHICLE, "rear_radius", 0.0),
    (PAPER_VEHICLE, "front_radius", -1.0),
    (PAPER_VEHICLE, "front_width", 0.0),
    (PAPER_VEHICLE, "weight", -5.0),
    (PAPER_VEHICLE, "wheelbase", 0.0),
    (PAPER_VEHICLE, "eccentricity_range", (-0.5, 0.3)),
    (PAPER_VEHICLE, "safety_eccentricity_range", (-0.1, 0.6)),
    (PAPER_VEHICLE, "hook_height_range", (-1.0, 60.0)),
    (PAPER_VEHICLE, "cg_height", float("nan")),
    (PAPER_REAR_SOIL, "n", 0.0),
    (PAPER_REAR_SOIL, "n", 2.0),
    (PAPER_REAR_SOIL, "n_r", 2.5),
    (PAPER_REAR_SOIL, "k_c", -1.0),
    (PAPER_REAR_SOIL, "k_phir", -0.1),
    (PAPER_REAR_SOIL, "m_f", 0.0),
    (PAPER_REAR_SOIL, "a", -2.0),
    (PAPER_FRONT_SOIL, "k_0", -2.0),
    (PAPER_FRONT_SOIL, "V_0", 0.0),
    (CALIBRATED, "penetration_speed", "fast"),
    (CALIBRATED, "penetration_speed_factor", -1.0),
    (CALIBRATED, "slip_sinkage_pressure_scale", 0.0),
    (CALIBRATED, "quadrature_nodes", 2),
])
def test_invalid_values_name_the_field(obj, field, value):
    with pytest.raises(ValueError, match=field):
        dataclasses.replace(obj, **{field: value})


def test_model_rejects_wrong_types_and_missing_k0():
    with pytest.raises(TypeError, match="vehicle"):
        TractionModel(vehicle=PAPER_REAR_SOIL)
    with pytest.raises(ValueError, match="k_0"):
        TractionModel(front_soil=PAPER_REAR_SOIL)


def test_cache_key_tracks_every_parameter():
    base = TractionModel()
    assert base.cache_key == TractionModel().cache_key
    changed = [
        TractionModel(vehicle=dataclasses.replace(PAPER_VEHICLE, cg_height=21.0)),
        TractionModel(rear_soil=dataclasses.replace(PAPER_REAR_SOIL, m_f=0.44)),
        TractionModel(front_soil=dataclasses.replace(PAPER_FRONT_SOIL, k_0=2.0)),
        TractionModel(options=LITERAL),
        base.with_options(quadrature_nodes=16),
    ]
    keys = {m.cache_key for m in changed}
    assert base.cache_key not in keys and len(keys) == len(changed)
    # the display name is not part of the physics
    assert (TractionModel(options=dataclasses.replace(CALIBRATED, name="x")).cache_key
            == base.cache_key)


def test_literal_is_uncalibrated():
    assert LITERAL.penetration_speed == "plate"           # ξ = 1
    assert LITERAL.slip_sinkage_pressure_scale == 10.0    # p in kPa
    assert ModelOptions() == dataclasses.replace(LITERAL, name="custom")
