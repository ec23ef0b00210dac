"""The one config helper: typed tables, bounds, unknown keys, one-line errors."""

from __future__ import annotations

from dataclasses import dataclass

import pytest

from hexleap.config_tables import check_fields, check_number, describe, from_table, setting
from hexleap.control import GaitParams
from hexleap.errors import HexleapError
from hexleap.robot.config import ModelConfig
from hexleap.sim.config import RunSettings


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
                                          (RunSettings, "run")])
def test_every_experiment_section_documents_every_key(cls, section):
    text = describe(cls, section)
    for name in cls.__dataclass_fields__:
        assert f"| {name} |" in text
