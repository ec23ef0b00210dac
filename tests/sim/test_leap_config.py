"""The [leap] table is read like every other section (``setting()`` fields, ``from_table``):
each bad value is a one-line error naming the key and the value, "not given" is the key left
out (None), the regulation's defaults are written once (the paper's), and a config is read
once per command."""

import tomllib
from collections import Counter
from dataclasses import fields
from pathlib import Path

import pytest

import hexleap.files
from hexleap.config_tables import from_table
from hexleap.control.leap_controller import RegulationSettings
from hexleap.errors import HexleapError
from hexleap.sim.leap_config import LeapSettings, load_leap_config, read_experiment

REPO = Path(__file__).resolve().parents[2]
HURDLE = REPO / "experiments" / "hurdle.toml"


@pytest.mark.parametrize("key, value", [
    ("scene", "wall"), ("trigger", "sound"), ("trigger", "edge"), ("start_distance", 0.1), ("start_distance", 25.0),
    ("d_j", 0.0), ("d_j", 2.5), ("d_j_b", 2.0), ("d_j_b", -0.1), ("trigger_time", -1.0),
    ("p_inc", 1.0), ("p_inc", -0.1), ("p_dec", 0.0), ("p_dec", 1.5), ("stride_map", [1, 2, 3]),
    ("stride_map", [0.001, 0.02, 0.1, "a"]), ("slack_strides", -1), ("slack_strides", 51),
    ("slack_strides", 2.5), ("slack_strides", True), ("replan_min_strides", 51),
    ("replan_min_strides", -2), ("spread_lead_strides", 1), ("running_height", 0.0),
    ("sweep_starts", [3.0, 0.1]), ("sweep_seeds", [1.5]), ("sweep_seeds", [-1]),
    ("sequence", 3), ("knots", ["a"]), ("learn_stride_map", 1),
    ("learn_stride_map", "true"), ("stride_map_prior_strides", 0.0),
    ("stride_map_prior_strides", -4.0), ("stride_map_prior_strides", 1001.0),
    ("stride_map_prior_strides", "4"), ("stride_map_prior_strides", True),
    ("feedback", "closed"), ("feedback", True), ("feedback_apex2", [0.3]),
    ("feedback_pitch2", [0.0, 120.0]), ("feedback_landing_gain", -0.5),
    ("feedback_pitch_gain", 6.0), ("slippery_accel_std", 0.0), ("slippery_accel_std", "10"),
    ("slippery_d_j", -0.1), ("slippery_d_j", 2.5), ("learn_stride_scale", 1),
    ("slippery_window_s", [0.2]), ("slippery_window_s", [0.2, 11.0]),
])
def test_a_bad_leap_value_is_one_line_naming_the_key_and_the_value(key, value):
    table = {key: value}
    if key == "sweep_seeds":
        table["sweep_starts"] = [3.0] * len(value)
    with pytest.raises(HexleapError) as err:
        from_table(LeapSettings, table, "leap")
    msg = str(err.value)
    assert "\n" not in msg and f"[leap] {key}" in msg, msg
    shown = value if not isinstance(value, list) else [x for x in value if x != 3.0][-1]
    assert repr(shown) in msg or repr(value) in msg, msg


def test_the_leap_tables_cross_checks_are_one_line_errors():
    for table, says in (({"scene": "ditch"}, "cannot see a ditch"),
                        ({"trigger": "ditch_edge"}, "needs scene = \"ditch\", got 'hurdle'"),
                        ({"sweep_starts": [2.9, 3.0], "sweep_seeds": [1]}, "1 seeds for 2"),
                        ({"feedback": "landing"}, "'landing' needs feedback_apex2"),
                        ({"feedback": "both", "feedback_apex2": [0.34, 0.34]},
                         "'both' needs feedback_pitch2"),
                        ({"grippy_accel_std": 8.3, "slippery_accel_std": 8.0},
                         "slippery_accel_std 8.0 m/s\\^2 must be above grippy_accel_std 8.3"),
                        ({"learn_stride_scale": True}, "needs replan_min_strides"),
                        ({"slippery_window_s": [0.3, 0.32]}, "must span at least 0.05 s"),
                        ({"learn_stride_scale": True, "learn_stride_map": True,
                          "replan_min_strides": 3}, "two learners of one map")):
        with pytest.raises(HexleapError, match=says) as err:
            from_table(LeapSettings, table, "leap")
        assert "\n" not in str(err.value) and "[leap]" in str(err.value)


def test_not_given_is_none_and_the_toml_leaves_the_key_out():
    leap = from_table(LeapSettings, tomllib.loads('scene = "hurdle"\nd_j = 0.3\n'), "leap")
    for key in ("sequence", "sequence_b", "knots", "d_j_b", "replan_min_strides",
                "model_design", "sweep_starts", "sweep_seeds"):
        assert getattr(leap, key) is None, key
    assert leap.sequence_file("B") is None  # the knots, for both tripods


@pytest.mark.parametrize("key, value, means", [
    ("d_j_b", 0.0, "d_j for both"), ("replan_min_strides", 0, "one-shot plan"),
    ("sequence", "", None), ("sequence_b", "", None), ("model_design", "", None),
    ("knots", [], None), ("sweep_starts", [], None),
])
def test_an_old_spelling_of_not_given_is_an_error_that_says_leave_it_out(key, value, means):
    with pytest.raises(HexleapError, match=f"{key} = .*leave the key out") as err:
        from_table(LeapSettings, {key: value}, "leap")
    assert "\n" not in str(err.value)
    if means:
        assert means in str(err.value)


def test_the_regulations_defaults_are_written_once_and_are_the_papers():
    """[leap] takes its regulation knobs' defaults, docs and bounds from the controller's
    RegulationSettings; the defaults are the paper's p_inc / p_dec (Sec. IV)."""
    paper = tomllib.loads((REPO / "hexleap" / "data" / "reported_numbers.toml").read_text())
    reg = {f.name: f for f in fields(RegulationSettings)}
    leap = {f.name: f for f in fields(LeapSettings)}
    shared = ("p_inc", "p_dec", "d_j_b", "slack_strides", "spread_lead_strides",
              "replan_min_strides", "learn_stride_map", "learn_stride_scale",
              "stride_map_prior_strides", "slippery_accel_std", "slippery_d_j",
              "slippery_window_s")
    for name in shared:
        assert leap[name].default == reg[name].default, name
        assert leap[name].metadata["setting"] is reg[name].metadata["setting"], name
    assert (LeapSettings().p_inc, LeapSettings().p_dec) == (
        paper["stride_regulation"]["p_increase"], paper["stride_regulation"]["p_decrease"])


def test_a_leap_config_is_read_once_per_command(tmp_path, monkeypatch, capsys):
    """`hexleap sim run` reads the config (and its base) once: one read per file."""
    from hexleap.cli import main
    from hexleap.sim import leap_trial

    reads = Counter()
    real = hexleap.files.read_toml

    def counting(path, *args, **kwargs):
        reads[Path(path).resolve()] += 1
        return real(path, *args, **kwargs)

    monkeypatch.setattr(hexleap.files, "read_toml", counting)

    class Stub:
        failed, cleared, error, transitions = False, True, "", []

        def to_dict(self):
            return {"cleared": True}

    monkeypatch.setattr(leap_trial, "run_leap_trial", lambda *a, **k: Stub())
    cfg = tmp_path / "mine.toml"
    cfg.write_text(f'base = "{HURDLE.as_posix()}"\n[run]\nseed = 4\n')
    assert main(["sim", "run", str(cfg), "--json"]) == 0
    capsys.readouterr()
    assert reads[cfg.resolve()] == 1 and reads[HURDLE.resolve()] == 1, reads
    assert max(reads.values()) == 1, reads


def test_read_experiment_says_whether_the_config_has_a_leap(tmp_path):
    config, leap, base = read_experiment(REPO / "experiments" / "run.toml")
    assert leap is None and config.run.duration == 10.0
    config, leap, base = read_experiment(HURDLE)
    assert leap is not None and base == HURDLE.parent
    with pytest.raises(HexleapError, match="no \\[leap\\] table"):
        load_leap_config(REPO / "experiments" / "run.toml")


def test_the_stride_map_is_learned_only_when_asked_and_the_trial_passes_it_on():
    """learn_stride_map defaults to false (the shipped configs plan with the given map,
    unchanged); set, the trial's regulation carries it and its prior weight, and a bad
    prior weight in a config is a one-line error naming the file, the key and the value."""
    from hexleap.sim.leap_config import leap_config_from_dict
    assert LeapSettings().learn_stride_map is False
    assert RegulationSettings.__dataclass_fields__["learn_stride_map"].default is False
    _, shipped, _ = load_leap_config(HURDLE)
    assert shipped.learn_stride_map is False
    _, leap = leap_config_from_dict({"leap": {"learn_stride_map": True,
                                              "stride_map_prior_strides": 2.5}}, REPO)
    assert leap.learn_stride_map and leap.stride_map_prior_strides == 2.5


def test_a_bad_prior_weight_in_a_file_names_the_file_key_and_value(tmp_path):
    cfg = tmp_path / "bad.toml"
    cfg.write_text(f'base = "{HURDLE.as_posix()}"\n[leap]\nlearn_stride_map = true\n'
                   "stride_map_prior_strides = -1\n")
    with pytest.raises(HexleapError) as err:
        load_leap_config(cfg)
    msg = str(err.value)
    assert "\n" not in msg and "bad.toml" in msg
    assert "[leap] stride_map_prior_strides = -1" in msg, msg
