"""The robot parameter set: loading, overrides and validation."""

import dataclasses

import pytest

from hexleap.params import (ParameterError, default_params, describe, load_params,
                            params_from_dict)


def test_default_holds_the_papers_values():
    p = default_params()
    assert p.body.mass == 6.2 and p.body.pitch_inertia == 0.1258
    assert p.leg.radius == 0.065 and p.leg.spring_angle_deg == 35.0
    assert p.body.length == 0.47 and p.body.width == 0.37 and p.leg.mass == 0.068


def test_every_field_is_documented_with_its_source():
    p = default_params()
    for sec in dataclasses.fields(p):
        for f in dataclasses.fields(getattr(p, sec.name)):
            doc = f.metadata["doc"]
            assert "Paper" in doc or "Ours" in doc or "paper" in doc, (sec.name, f.name)
    assert "spring_stiffness" in describe(p)


def test_motor_derived_quantities_follow_eq_8():
    m = default_params().motor
    p = default_params()
    assert p.stall_torque == pytest.approx(
        m.voltage * m.torque_constant * m.gear_ratio * m.gear_efficiency / m.resistance)
    # at no-load speed the eq. (8) torque vanishes
    assert p.stall_torque - p.motor_damping * p.no_load_speed == pytest.approx(0, abs=1e-12)


def test_partial_file_overrides_the_default(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text("[body]\nhip_spacing = 0.18\n")
    p = load_params(f)
    assert p.body.hip_spacing == 0.18 and p.body.mass == 6.2


@pytest.mark.parametrize("text,needle", [
    ("[body]\nmas = 6.2\n", "unknown key [body] 'mas'"),
    ("[bdy]\nmass = 6.2\n", "unknown section [bdy]"),
    ("[body]\nmass = \"heavy\"\n", "[body] mass must be a number"),
    ("[body]\nmass = -1.0\n", "[body] mass = -1.0 is not physical"),
    ("[motor]\ngear_efficiency = 1.5\n", "[motor] gear_efficiency"),
    ("[leg]\nhip_offset = 0.07\n", "[leg] hip_offset"),
    ("[body]\nhip_spacing = 0.1\n", "[body] hip_spacing"),
    ("[body]\nmass = nan\n", "[body] mass"),
    ("[body\n", "not valid TOML"),
])
def test_bad_parameter_files_name_the_key(tmp_path, text, needle):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(ParameterError) as exc:
        load_params(f)
    assert needle in str(exc.value)
    assert str(f) in str(exc.value)


def test_a_complete_table_is_required_without_a_base():
    with pytest.raises(ParameterError, match="missing section"):
        params_from_dict({"body": default_params().to_dict()["body"]})


def test_round_trip_through_dict():
    p = default_params()
    assert params_from_dict(p.to_dict()) == p
