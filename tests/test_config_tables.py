"""The one config helper: typed tables, bounds, unknown keys, one-line errors."""

from __future__ import annotations

import dataclasses
from dataclasses import MISSING, dataclass
from pathlib import Path

import pytest

from hexleap.config_tables import (check_fields, check_number, describe, from_table,
                                   params_file, setting)
from hexleap.control import GaitParams
from hexleap.errors import HexleapError
from hexleap.robot.config import ModelConfig
from hexleap.robot.scenes import SceneSettings
from hexleap.sim.config import RunSettings
from hexleap.sim.leap_config import LeapSettings
from hexleap.sim.leap_refine import RefineSettings


@dataclass(frozen=True)
class Demo:
    length: float = setting(1.0, "A length.", unit="m", lo=0.0, lo_open=True, hi=10.0)
    count: int = setting(3, "A count.", lo=1)
    kind: str = setting("a", "A kind.", choices=("a", "b"))
    triple: tuple[float, float, float] = setting((0.1, 0.2, 0.3), "Three.", lo=0.0, length=3)

    def __post_init__(self):
        check_fields(self, "demo")


def test_the_default_plus_a_diff_is_typed():
    d = from_table(Demo, {"length": 2, "triple": [1, 2, 3]}, "demo")
    assert d == Demo(length=2.0, triple=(1.0, 2.0, 3.0))
    assert isinstance(d.length, float) and isinstance(d.triple, tuple)
    assert from_table(Demo, None, "demo") == Demo()


@pytest.mark.parametrize("table, words", [
    ({"lenght": 2.0}, ["unknown key [demo] 'lenght'", "length"]),
    ({"length": 0.0}, ["[demo] length = 0.0", "(0, 10] m"]),
    ({"length": "far"}, ["[demo] length = 'far'", "number"]),
    ({"length": float("inf")}, ["[demo] length", "finite"]),
    ({"count": 2.5}, ["[demo] count = 2.5", "integer"]),
    ({"count": True}, ["[demo] count = True"]),
    ({"kind": "c"}, ["[demo] kind = 'c'", "a, b"]),
    ({"triple": [1.0, 2.0]}, ["[demo] triple", "3 numbers"]),
    ({"triple": [1.0, -2.0, 3.0]}, ["[demo] triple[1] = -2.0"]),
    ({"length": "2.0"}, ["[demo] length = '2.0' must be a number"]),  # quoted: a typo
    ({"count": "4"}, ["[demo] count = '4' must be an integer"]),
    ({"triple": [1.0, "2", 3.0]}, ["[demo] triple[1] = '2' must be a number"]),
])
def test_bad_values_give_one_line_errors_naming_section_key_and_value(table, words):
    with pytest.raises(HexleapError) as info:
        from_table(Demo, table, "demo")
    message = str(info.value)
    assert "\n" not in message
    for w in words:
        assert w in message


def test_direct_construction_is_checked_the_same_way():
    with pytest.raises(HexleapError, match=r"\[demo\] count = 0"):
        Demo(count=0)


def test_check_number_for_flags():
    assert check_number("--duration", 5, lo=0.0, lo_open=True, unit="s") == 5.0
    with pytest.raises(HexleapError, match=r"--duration = -1.0 must be > 0 s"):
        check_number("--duration", -1.0, lo=0.0, lo_open=True, unit="s")


@pytest.mark.parametrize("cls, section", [(ModelConfig, "model"), (GaitParams, "gait"),
                                          (RunSettings, "run"), (LeapSettings, "leap"),
                                          (RefineSettings, "refine"),
                                          (SceneSettings, "scene")])
def test_every_experiment_section_documents_every_key(cls, section):
    text = describe(cls, section)
    for name in cls.__dataclass_fields__:
        assert f"| {name} |" in text


@dataclass(frozen=True)
class Required:
    mass: float = setting(MISSING, "A mass with no default.", unit="kg", lo=0.0, lo_open=True)
    count: int = setting(2, "A count.", lo=1)


class DemoError(HexleapError):
    pass


def test_a_required_key_must_be_given_unless_a_base_gives_it():
    with pytest.raises(HexleapError, match=r"missing key \[req\] mass"):
        from_table(Required, {"count": 3}, "req")
    r = from_table(Required, {"mass": 2}, "req")
    assert r.mass == 2.0 and isinstance(r.mass, float)  # checked as a float although required
    assert from_table(Required, {"count": 5}, "req", base=r) == Required(mass=2.0, count=5)
    with pytest.raises(HexleapError, match=r"\[req\] mass = 'x' must be a number"):
        from_table(Required, {"mass": "x"}, "req")
    assert "| mass | (required) | kg | > 0 |" in describe(Required, "req")


def test_the_error_class_can_be_the_callers():
    with pytest.raises(DemoError, match=r"\[req\] mass = -1 must be > 0 kg"):
        from_table(Required, {"mass": -1}, "req", error=DemoError)
    with pytest.raises(DemoError, match=r"unknown key \[req\] 'mas'"):
        from_table(Required, {"mas": 1.0}, "req", error=DemoError)
    with pytest.raises(DemoError, match="--n = 0 must be >= 1"):
        check_number("--n", 0, lo=1, integer=True, error=DemoError)


def test_the_parameter_file_is_a_top_level_path_relative_to_the_config(tmp_path):
    assert params_file({}, tmp_path) is None
    assert params_file({"params": "p.toml"}, tmp_path) == tmp_path / "p.toml"
    assert params_file({"params": "/abs/p.toml"}, tmp_path) == Path("/abs/p.toml")
    with pytest.raises(HexleapError, match="params = 3 must be a path"):
        params_file({"params": 3}, tmp_path)


def test_the_old_params_table_is_an_error_that_gives_the_new_form():
    with pytest.raises(HexleapError) as info:
        params_file({"params": {"file": "p.toml"}})
    message = str(info.value)
    assert "\n" not in message and "[params] table is the old form" in message
    assert 'params = "p.toml"' in message


@dataclass(frozen=True)
class Inner:
    height: float | None = setting(None, "A height; not set: the caller's.", unit="m", lo=0.0)
    sweep: tuple[float, ...] = setting((1.0, 2.0), "Any number of values.", unit="s", lo=0.0)

    def __post_init__(self):
        check_fields(self, "outer.inner")


@dataclass(frozen=True)
class Outer:
    name: str = setting("x", "A name.")
    inner: Inner = dataclasses.field(default_factory=Inner)

    def __post_init__(self):
        check_fields(self, "outer")


def test_an_optional_field_is_none_until_given_and_then_checked():
    assert Inner().height is None
    assert from_table(Inner, {"height": 1}, "outer.inner").height == 1.0
    with pytest.raises(HexleapError, match=r"\[outer.inner\] height = 'tall' must be a number"):
        from_table(Inner, {"height": "tall"}, "outer.inner")
    with pytest.raises(HexleapError, match=r"\[outer.inner\] height = -1 must be >= 0 m"):
        from_table(Inner, {"height": -1}, "outer.inner")
    assert "| height | (not set) | m | >= 0 |" in describe(Inner, "outer.inner")


def test_a_tuple_annotated_with_ellipsis_takes_any_number_of_values():
    assert from_table(Inner, {"sweep": [1, 2, 3, 4]}, "outer.inner").sweep == (1.0, 2.0, 3.0, 4.0)
    with pytest.raises(HexleapError, match=r"\[outer.inner\] sweep = 3 must be a list of numbers"):
        from_table(Inner, {"sweep": 3}, "outer.inner")
    with pytest.raises(HexleapError, match=r"\[outer.inner\] sweep\[1\] = -2 must be >= 0 s"):
        from_table(Inner, {"sweep": [1, -2]}, "outer.inner")


def test_a_sub_table_is_read_and_checked_as_its_own_section():
    o = from_table(Outer, {"inner": {"height": 2}}, "outer")
    assert o.inner == Inner(height=2.0) and o.name == "x"
    assert from_table(Outer, {}, "outer").inner == Inner()
    with pytest.raises(HexleapError, match=r"unknown key \[outer.inner\] 'width'"):
        from_table(Outer, {"inner": {"width": 2}}, "outer")
    with pytest.raises(HexleapError, match=r"\[outer.inner\] must be a table of key = value"):
        from_table(Outer, {"inner": 3}, "outer")
    assert "| inner | (table) |" in describe(Outer, "outer")


def test_check_value_checks_one_value_as_a_field_naming_it_as_told():
    from hexleap.config_tables import check_value
    assert check_value(Demo, "length", 2, "[demo.sweep] length[0]") == 2.0
    with pytest.raises(HexleapError,
                       match=r"\[demo.sweep\] length\[3\] = 0 must be in \(0, 10\] m"):
        check_value(Demo, "length", 0, "[demo.sweep] length[3]")


def test_describe_values_shows_each_value_with_the_fields_unit_bounds_and_doc():
    from hexleap.config_tables import describe_values
    text = describe_values(Demo(length=2.5), "demo")
    lines = text.splitlines()
    assert lines[0] == "[demo]"
    length = next(line for line in lines if line.split()[0] == "length")
    for word in ("= 2.5", " m ", "in (0, 10]", "A length."):
        assert word in length
