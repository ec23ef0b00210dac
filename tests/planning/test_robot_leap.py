"""The robot's shipped hurdle leap kept in the package (hexleap/data/robot_leap.json) and the
sagittal model's prediction of it (``hexleap model two-step``): the paper's method on one
trial, without MuJoCo in the loop."""

import json

import pytest

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.lab.replay import tolerance
from hexleap.planning.robot_leap import load_robot_leap, predict_robot_leap
from hexleap.report.paper_numbers import load_paper_numbers

TOL = tolerance(load_paper_numbers())


@pytest.fixture(scope="module")
def prediction():
    return predict_robot_leap(load_robot_leap())


def test_the_model_predicts_the_robots_leap_within_the_papers_tolerance(prediction):
    """Both take-offs of the robot's leap, predicted from its trigger alone (the second
    through the model's own first flight and touch-down), within the paper's Fig. 12
    differences, and at the same instants to the stance-time tolerance."""
    for step in ("first", "second"):
        e = prediction["error"][step]
        assert e["vx"] <= TOL["vx_m_s"] and e["vz"] <= TOL["vz_m_s"], (step, e)
        assert e["pitch_deg"] <= TOL["pitch_deg"] and e["z"] <= TOL["z_m"], (step, e)
        assert e["t"] <= TOL["stance_s"], (step, e)


def test_the_predicted_leap_is_clean_and_as_long_as_the_robots(prediction):
    """A clean leap (two flights, over the hurdle, clear of it, upright), and the model's
    step lengths within a tenth of the robot's: the robot's two steps, not another leap."""
    assert prediction["ok"], prediction["reason"]
    m, r = prediction["model"], prediction["robot"]
    assert m["passed"] and m["upright"] and m["clearance"] > 0
    for key in ("first_step_distance", "second_step_distance"):
        assert abs(m[key] - r[key]) < 0.1 * r[key], key
    # the second step's thrust pushes up: the robot's rise over its take-off is positive
    assert m["rise"] > 0.02


def test_a_missing_or_broken_robot_leap_file_is_a_one_line_error(tmp_path):
    with pytest.raises(HexleapError, match="robot leap file not found: .*nope.json"):
        load_robot_leap(tmp_path / "nope.json")
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"trigger": {}}))
    with pytest.raises(HexleapError, match="has no sequence, gait, model, scene, robot"):
        load_robot_leap(bad)


def test_two_step_defaults_to_the_sagittal_model_and_refuses_mixed_options(capsys):
    assert main(["model", "two-step", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["model_kind"] == "sagittal" and out["within_tolerance"]
    code = main(["model", "two-step", "--model", "sagittal", "--second-z0", "0.1"])
    assert code == 2
    assert "--second-z0: a three-leg model option" in capsys.readouterr().err


def test_the_robot_leap_file_is_written_only_of_a_default_robots_hurdle_leap():
    """The file stands for the package default robot's hurdle leap: a ditch trial, or a trial
    of another parameter set, is refused in one line naming why."""
    from dataclasses import replace
    from types import SimpleNamespace

    from hexleap.params import default_params
    from hexleap.sim.leap_prediction import robot_leap_record

    p = default_params()
    heavier = replace(p, body=replace(p.body, mass=p.body.mass * 1.05))
    ditch = SimpleNamespace(config=SimpleNamespace(params=p), leap=SimpleNamespace(scene="ditch"))
    with pytest.raises(HexleapError, match="holds a hurdle leap, not a ditch's"):
        robot_leap_record(ditch, "")
    other = SimpleNamespace(config=SimpleNamespace(params=heavier),
                            leap=SimpleNamespace(scene="hurdle"))
    with pytest.raises(HexleapError, match="the package default robot's"):
        robot_leap_record(other, "")
