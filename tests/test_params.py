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
            meta = f.metadata["setting"]  # the config_tables setting: doc, unit, bounds
            doc = meta.doc
            assert "Paper" in doc or "Ours" in doc or "paper" in doc, (sec.name, f.name)
            assert meta.unit or "[-]" in doc, (sec.name, f.name)  # a unit, or dimensionless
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
    ("[body]\nmass = \"heavy\"\n", "[body] mass = 'heavy' must be a number"),
    ("[body]\nmass = -1.0\n", "[body] mass = -1.0 must be > 0 kg"),
    ("[body]\nmass = 0\n", "[body] mass = 0 must be > 0 kg"),
    ("[leg]\nhip_offset = -0.001\n", "[leg] hip_offset = -0.001 must be >= 0 m"),
    ("[motor]\ngear_efficiency = 1.5\n", "[motor] gear_efficiency"),
    ("[leg]\nhip_offset = 0.07\n", "[leg] hip_offset"),
    ("[body]\nhip_spacing = 0.1\n", "[body] hip_spacing"),
    ("[body]\nmass = nan\n", "[body] mass = nan must be a finite number"),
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


def test_a_section_built_in_code_is_checked_like_a_file():
    body = default_params().body
    with pytest.raises(ParameterError, match=r"\[body\] mass = -2.0 must be > 0 kg"):
        dataclasses.replace(body, mass=-2.0)


def test_a_missing_key_without_a_base_is_named():
    data = default_params().to_dict()
    del data["motor"]["resistance"]
    with pytest.raises(ParameterError, match=r"missing key \[motor\] resistance"):
        params_from_dict(data)


def test_round_trip_through_dict():
    p = default_params()
    assert params_from_dict(p.to_dict()) == p


def test_describe_reads_each_fields_unit_bounds_and_doc_from_the_shared_settings():
    from hexleap.config_tables import allowed
    p = default_params()
    lines = describe(p).splitlines()
    for sec in dataclasses.fields(p):
        start = lines.index(f"[{sec.name}]")
        for f in dataclasses.fields(getattr(p, sec.name)):
            meta = f.metadata["setting"]
            line = next(line for line in lines[start + 1:] if line.split()[0] == f.name)
            value = getattr(getattr(p, sec.name), f.name)
            assert f"= {value:.6g} " in line and line.endswith(meta.doc), line
            assert (not meta.unit or f" {meta.unit} " in line) and allowed(meta) in line, line


def test_the_params_command_prints_the_set_in_effect(tmp_path, capsys):
    from hexleap.cli import main
    f = tmp_path / "p.toml"
    f.write_text("[body]\nhip_spacing = 0.18\n")
    assert main(["params", "--params", str(f)]) == 0
    out = capsys.readouterr().out
    assert "hip_spacing            = 0.18 " in out and "spring_stiffness" in out
    f.write_text("[body]\nmass = -1\n")
    assert main(["params", "--params", str(f)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "[body] mass = -1 must be > 0 kg" in err
