"""The one base mechanism of every config: ``base = "other.toml"`` and the diff, read by
:func:`hexleap.files.read_config` (merged key by key, the config's own values winning, every
path relative to the file that wrote it; a cycle or a missing base a one-line error)."""

import tomllib

import pytest

from hexleap.errors import HexleapError
from hexleap.files import read_config, read_config_files, toml_text, with_base


def _write(path, text):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return path


def test_tables_merge_key_by_key_and_the_configs_own_values_win(tmp_path):
    _write(tmp_path / "top.toml", '[gait]\nperiod = 0.35\nkp = 100.0\n[run]\nduration = 7.0\n'
           '[study]\nkind = "leap_sweep"\n[study.base]\nz0 = 0.1\npitch_deg = 0.0\n')
    _write(tmp_path / "mid.toml", 'base = "top.toml"\n[gait]\nkp = 90.0\n[study.base]\nz0 = 0.2\n')
    cfg = _write(tmp_path / "own.toml", 'base = "mid.toml"\n[run]\nseed = 3\n'
                 '[leap]\nd_j = 0.3\n')
    data, files = read_config_files(cfg)
    assert data == {"gait": {"period": 0.35, "kp": 90.0},
                    "run": {"duration": 7.0, "seed": 3},
                    "study": {"kind": "leap_sweep", "base": {"z0": 0.2, "pitch_deg": 0.0}},
                    "leap": {"d_j": 0.3}}
    assert [f.name for f in files] == ["own.toml", "mid.toml", "top.toml"]


def test_a_list_is_replaced_whole(tmp_path):
    _write(tmp_path / "a.toml", "[leap]\nsweep_starts = [2.9, 3.0, 3.1]\n")
    cfg = _write(tmp_path / "b.toml", 'base = "a.toml"\n[leap]\nsweep_starts = [3.0]\n')
    assert read_config(cfg) == {"leap": {"sweep_starts": [3.0]}}


def test_paths_resolve_relative_to_the_file_that_wrote_them(tmp_path):
    """A config in a subfolder bases itself on a top-level one: the base's sequence and
    parameter file still name the base's files; the config's own paths stay its own."""
    _write(tmp_path / "hurdle.toml", 'params = "params/robot.toml"\n'
           '[leap]\nsequence = "sequences/a.json"\nsequence_b = "sequences/b.json"\n'
           'model_design = "design.json"\n')
    cfg = _write(tmp_path / "sub" / "deeper" / "mine.toml",
                 'base = "../../hurdle.toml"\n[leap]\nsequence_b = "b_here.json"\n')
    data = read_config(cfg)
    assert data == {"params": "../../params/robot.toml",
                    "leap": {"sequence": "../../sequences/a.json", "sequence_b": "b_here.json",
                             "model_design": "../../design.json"}}
    assert (cfg.parent / data["leap"]["sequence"]).resolve() == \
        (tmp_path / "sequences" / "a.json").resolve()
    # an absolute path stays as it is
    _write(tmp_path / "abs.toml", f'params = "{tmp_path / "p.toml"}"\n')
    assert read_config(_write(tmp_path / "sub" / "c.toml", 'base = "../abs.toml"\n')) == \
        {"params": str(tmp_path / "p.toml")}


def test_a_base_of_a_base_in_another_folder_keeps_its_paths(tmp_path):
    _write(tmp_path / "x" / "top.toml", '[leap]\nsequence = "s.json"\n')
    _write(tmp_path / "y" / "mid.toml", 'base = "../x/top.toml"\n')
    cfg = _write(tmp_path / "z" / "w" / "own.toml", 'base = "../../y/mid.toml"\n')
    assert read_config(cfg) == {"leap": {"sequence": "../../x/s.json"}}


@pytest.mark.parametrize("files, word", [
    ({"a.toml": 'base = "a.toml"\n'}, r"cycle \(a\.toml -> a\.toml\)"),
    ({"a.toml": 'base = "b.toml"\n', "b.toml": 'base = "a.toml"\n'},
     r"cycle \(a\.toml -> b\.toml -> a\.toml\)"),
    ({"a.toml": 'base = "none_such.toml"\n'}, r"base = 'none_such\.toml'.*not found.*none_such"),
    ({"a.toml": 'base = "b.toml"\n', "b.toml": 'base = "gone.toml"\n'}, r"b\.toml.*gone\.toml"),
    ({"a.toml": "base = 3\n"}, r"base = 3 must be the path"),
    ({"a.toml": 'base = "b.toml"\n', "b.toml": "[x\n"}, r"b\.toml is not valid TOML"),
])
def test_bad_bases_are_one_line_errors_naming_the_file(tmp_path, files, word):
    for name, text in files.items():
        _write(tmp_path / name, text)
    with pytest.raises(HexleapError, match=word) as err:
        read_config(tmp_path / "a.toml")
    assert "\n" not in str(err.value) and "a.toml" in str(err.value)


def test_with_base_resolves_an_already_parsed_config(tmp_path):
    _write(tmp_path / "a.toml", "[run]\nduration = 2.0\n")
    data = {"base": "a.toml", "run": {"seed": 1}}
    assert with_base(data, tmp_path / "b.toml") == {"run": {"duration": 2.0, "seed": 1}}
    assert data == {"base": "a.toml", "run": {"seed": 1}}  # not changed


def test_a_resolved_config_writes_back_to_the_same_tables():
    """The text a batch stores (its config with the base merged in) reads back to the
    config: dotted [set] names, inline [vary] tables, strings that need escapes."""
    data = {"params": "p.toml", "batch": {"trials": 5, "seed": 2026},
            "set": {"lab.stop": "trigger", "run.initial_noise": 0.01},
            "vary": {"trial.start_distance": {"linspace": [2.92, 3.08, 5]},
                     "params.motor.voltage": {"normal": [24.0, 0.5], "min": 22.0}},
            "leap": {"note": 'a "quoted"\\ path\nand a line\x7f', "knots": [1, 2.5]}}
    assert tomllib.loads(toml_text(data, "a header\nof two lines")) == data


def test_every_file_setting_of_a_config_is_a_path_key():
    """A setting that names a file is rebased when its config is a base: it must be one of
    the reader's PATH_KEYS (a new file setting left out would name the wrong file)."""
    from dataclasses import fields

    from hexleap.files import PATH_KEYS
    from hexleap.sim.leap_config import LeapSettings
    from hexleap.sim.leap_refine import RefineSettings

    for cls, section in ((LeapSettings, "leap"), (RefineSettings, "refine")):
        for f in fields(cls):
            doc = f.metadata["setting"].doc
            if "file" in doc and isinstance(f.default, (str, type(None))):
                assert (section, f.name) in PATH_KEYS, (section, f.name)
    assert ("params",) in PATH_KEYS
