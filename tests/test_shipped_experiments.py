"""Every shipped experiment config loads with its own reader (subfolders too), every file
in experiments/ is used, the README lists every top-level config, and the configs built on
hurdle.toml change only their own keys of it: a sweep is its starts and seeds, a batch its
batch tables (the base mechanism, not copies kept in step)."""

import re
import tomllib
from dataclasses import asdict
from pathlib import Path

import pytest

from hexleap.files import read_config, read_config_files

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
CONFIGS = sorted(EXPERIMENTS.rglob("*.toml"))
TOP = sorted(EXPERIMENTS.glob("*.toml"))
HURDLE = EXPERIMENTS / "hurdle.toml"


def _kind(path: Path) -> str:
    if path.parent.name == "params":
        return "params"
    tables = set(read_config(path))
    if tables == {"design"}:
        return "design"
    for kind, marks in (("batch", {"batch", "trial"}), ("refine", {"refine"}),
                        ("study", {"study"}), ("calibration", {"free", "targets"}),
                        ("leap", {"leap"})):
        if tables & marks:
            return kind
    return "experiment"


def _load(path: Path):
    kind = _kind(path)
    if kind == "params":
        from hexleap.params import load_params
        return load_params(path)
    if kind == "batch":
        from hexleap.lab.batch_config import load_batch_config
        from hexleap.lab.kinds import TRIAL_KINDS
        config = load_batch_config(path)
        for i in range(config.trials):
            TRIAL_KINDS[config.kind].validate(config.spec(i))
        return config
    if kind == "refine":
        from hexleap.sim.leap_refine import Approaches, load_refine_config
        s, config, leap, base = load_refine_config(path)
        start = Approaches.__new__(Approaches)  # its start sequence, no approaches run
        start.settings, start.config, start.leap, start.base = s, config, leap, base
        start._start_sequence()
        return s
    if kind == "design":
        from hexleap.config_tables import from_table
        from hexleap.planning.margin_design import DesignSettings
        return from_table(DesignSettings, read_config(path)["design"], "design")
    if kind == "study":
        from hexleap.model.studies import load_study
        return load_study(path)
    if kind == "calibration":
        from hexleap.model.calibration import load_config
        cfg = load_config(path)
        assert cfg.free and cfg.targets
        return cfg
    if kind == "leap":
        from hexleap.sim.leap_config import leap_sequence, load_leap_config
        config, leap, base = load_leap_config(path)
        leap_sequence(config, leap, base), leap_sequence(config, leap, base, "B")
        if leap.model_design:
            assert (base / leap.model_design).is_file()
        assert leap.sweep_seeds is None or len(leap.sweep_seeds) == len(leap.sweep_starts)
        return leap
    from hexleap.sim.config import load_config
    return load_config(path)


def test_there_are_configs_of_every_kind_and_few_at_the_top():
    kinds = {_kind(p) for p in CONFIGS}
    assert kinds == {"params", "batch", "refine", "study", "calibration", "leap", "experiment",
                     "design"}
    assert len(TOP) <= 15, [p.name for p in TOP]
    for name in ("lab_default", "hurdle", "hurdle_trials", "hurdle_sweep", "ditch", "run",
                 "regulation_fig10", "stride_regulation"):
        assert EXPERIMENTS / f"{name}.toml" in TOP, name


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: str(p.relative_to(EXPERIMENTS)))
def test_every_shipped_config_loads(path):
    assert _load(path) is not None


def test_the_readme_lists_every_top_level_config_with_the_command_that_runs_it():
    readme = (EXPERIMENTS / "README.md").read_text()
    for path in TOP:
        line = next((ln for ln in readme.splitlines() if ln.startswith(f"| `{path.name}` |")),
                    None)
        assert line is not None, f"experiments/README.md does not list {path.name}"
        assert f"experiments/{path.name}" in line, f"{path.name}: no command on its line"
    for folder in ("studies", "params", "sequences"):
        assert f"`{folder}/`" in readme, folder


def test_every_sequence_file_is_used_by_a_config():
    """A sequence or design file no config names is a leftover (git history keeps them);
    a ``.refine.json`` beside a used sequence is its refinement record, a ``_design.toml``
    its design's ``[design]`` table, a ``_refine.toml`` the refinement that wrote it."""
    named = set()
    for path in CONFIGS:
        leap = read_config(path).get("leap", {})
        for key in ("sequence", "sequence_b", "grippy_sequence", "model_design"):
            if key in leap:
                named.add((path.parent / leap[key]).resolve())
    for f in sorted((EXPERIMENTS / "sequences").iterdir()):
        used = f.with_name(f.name.replace(".refine.json", ".json")
                           .replace("_design.toml", ".json")
                           .replace("_refine.toml", ".json")).resolve()
        assert used in named, f"experiments/sequences/{f.name} is named by no config"


def test_the_shipped_design_table_is_the_one_its_prediction_was_designed_with():
    """``sequences/hurdle_design.toml`` is what ``plan leap --design`` ran: the design's
    prediction file records the settings the search used (its first round's)."""
    import json

    from hexleap.config_tables import from_table
    from hexleap.planning.margin_design import DesignSettings
    table = from_table(DesignSettings, read_config(
        EXPERIMENTS / "sequences" / "hurdle_design.toml")["design"], "design")
    used = json.loads((EXPERIMENTS / "sequences" / "hurdle_prediction.json").read_text())
    assert used["settings"] == json.loads(json.dumps(asdict(table)))


def test_the_grippy_leap_lands_as_the_designed_one_and_is_its_knots_sequence():
    """``sequences/hurdle_grippy.json`` (what its note says): the refined first and second
    steps with the designed sequence's landing knots, and its table the sequence its knots
    make on hurdle.toml's gait, not a table edited by hand."""
    import numpy as np

    from hexleap.control.leap_controller import sequence_from_knots
    from hexleap.planning.leap_sequence import LeapSequence, SequenceKnots
    from hexleap.sim.leap_config import load_leap_config
    gait = load_leap_config(HURDLE)[0].gait
    designed = LeapSequence.load(EXPERIMENTS / "sequences" / "hurdle.json")
    grippy = LeapSequence.load(EXPERIMENTS / "sequences" / "hurdle_grippy.json")
    landing = ("land_angle", "t_land", "land_stagger", "land_backward")
    assert {n: grippy.knots[n] for n in landing} == {n: designed.knots[n] for n in landing}
    assert grippy.knots["release2"] != designed.knots["release2"]  # its own second step
    built = sequence_from_knots(SequenceKnots(**grippy.knots), gait).as_saved()
    assert np.array_equal(np.asarray(built.q), np.asarray(grippy.q))


def _own_keys(path: Path, stop: Path) -> set[tuple[str, ...]]:
    """The (table, key) pairs the files between ``path`` and its base ``stop`` write."""
    own = set()
    for f in read_config_files(path)[1]:
        if f == stop.resolve():
            return own
        for table, value in tomllib.loads(f.read_text()).items():
            if isinstance(value, dict):
                own |= {(table, k) for k in value}
            elif table != "base":
                own.add((table,))
    raise AssertionError(f"{path.name} is not based on {stop.name}")


ON_HURDLE = {
    "hurdle_sweep.toml": {("run", "initial_noise"), ("leap", "sweep_starts"),
                          ("leap", "sweep_seeds")},
    "hurdle_heldout.toml": {("run", "initial_noise"), ("leap", "sweep_starts"),
                            ("leap", "sweep_seeds")},
    "regulation_fig10.toml": {("run", "initial_noise"), ("leap", "sweep_starts"),
                              ("leap", "sweep_seeds")},
    "hurdle_trials.toml": set(), "lab_default.toml": set(), "stride_regulation.toml": set(),
    "refine_hurdle.toml": set(),
}
"""The configs that measure hurdle.toml's leap, and the robot / leap keys each may change."""


@pytest.mark.parametrize("name", sorted(ON_HURDLE))
def test_a_config_on_hurdle_is_hurdles_leap_but_for_its_own_keys(name):
    from hexleap.sim.leap_config import leap_config_from_dict

    path = EXPERIMENTS / name
    own = _own_keys(path, HURDLE)
    experiment_keys = {k for k in own if k[0] in ("params", "model", "gait", "run", "leap")}
    assert experiment_keys == ON_HURDLE[name], experiment_keys
    tables = {k: v for k, v in read_config(path).items()
              if k in ("params", "model", "gait", "run", "leap")}
    config, leap = leap_config_from_dict(tables, path.parent)
    shipped_config, shipped = leap_config_from_dict(read_config(HURDLE), HURDLE.parent)
    assert config.params == shipped_config.params
    for section in ("model", "gait", "run"):
        mine, theirs = asdict(getattr(config, section)), asdict(getattr(shipped_config, section))
        differ = {k for k in mine if mine[k] != theirs[k]}
        assert differ <= {k for t, *k2 in own if t == section for k in k2}, (section, differ)
    mine, theirs = asdict(leap), asdict(shipped)
    for key in ("sequence", "sequence_b", "model_design"):  # the same files, however named
        mine[key] = mine[key] and (path.parent / mine[key]).resolve()
        theirs[key] = theirs[key] and (HURDLE.parent / theirs[key]).resolve()
    differ = {k for k in mine if mine[k] != theirs[k]}
    assert differ <= {k for t, *k2 in own if t == "leap" for k in k2}, differ


def test_the_paper_mode_studies_are_the_physical_ones_in_the_papers_model():
    from hexleap.model.studies import load_study
    for paper in sorted((EXPERIMENTS / "studies").glob("*_paper.toml")):
        physical = paper.with_name(paper.name.replace("_paper", ""))
        a, b = load_study(paper).settings, load_study(physical).settings
        assert (a.mode, b.mode) == ("paper", "physical")
        assert asdict(a) | {"mode": None} == asdict(b) | {"mode": None}, paper.name


def test_no_config_comment_tells_history():
    pattern = re.compile(r"session[ -]?[0-9]|issue ?#?[0-9]|round [0-9]", re.I)
    for path in [*CONFIGS, EXPERIMENTS / "README.md"]:
        hits = [ln for ln in path.read_text().splitlines() if pattern.search(ln)]
        assert not hits, (path.name, hits)
