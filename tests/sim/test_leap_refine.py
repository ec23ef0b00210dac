"""The on-robot refinement's pieces: a rollout from a kept approach is the full trial's leap,
a ghost rollout leaves the obstacle solid, the loss ranks what the issue asks for, and bad
[refine] tables are one-line errors. (A whole search is minutes: `hexleap sim refine`.)"""

import json
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from hexleap.control.leap_controller import plan_entry
from hexleap.errors import HexleapError
from hexleap.planning.leap_sequence import LeapSequence
from hexleap.robot.builder import ROBOT_CONTACT_PRIORITY
from hexleap.sim.leap_refine import (Approaches, CandidateLosses, LossJournal, RefineSettings,
                                     RolloutSetup, candidate_key, dask_evaluator, journal_path,
                                     load_refine_config, loss_identity, rollout_loss, search)
from hexleap.sim.leap_analysis import LeapTrialResult
from hexleap.sim.leap_trial import run_leap_trial

REFINE = "experiments/refine_hurdle.toml"
HURDLE = (Path(__file__).resolve().parents[2] / "experiments" / "hurdle.toml").as_posix()


@pytest.fixture(scope="module")
def one_approach():
    s, config, leap, base = load_refine_config(REFINE)
    s = replace(s, start_distances=(3.0,), seeds=(0,))
    return s, (config, leap, base), Approaches(s, config, leap, base)


def test_a_rollout_from_the_kept_approach_is_the_full_trials_leap(one_approach):
    s, (config, leap, lbase), ap = one_approach
    config = replace(config, run=replace(config.run, seed=0))
    full = run_leap_trial(config, replace(leap, start_distance=3.0), lbase, sequence=ap.start)
    (roll,) = ap.rollouts(ap.x0())
    assert roll.d_j == full.d_j
    assert roll.second_flight_s == full.second_flight_s
    assert roll.landing_pitch_deg == full.landing_pitch_deg
    assert roll.touched_obstacle == full.touched_obstacle
    assert roll.robot_takeoff == full.robot_takeoff


def test_a_ghost_rollout_passes_through_and_leaves_the_obstacle_solid(one_approach):
    s, base, ap = one_approach
    trial = ap.trials[0][0]
    m, obst = trial.sim.model, trial.obstacle
    before = m.geom_contype[obst].copy(), m.geom_conaffinity[obst].copy()
    (ghost,) = ap.rollouts(ap.x0(), ghost=True)
    assert ghost.touched_obstacle == []  # nothing to touch
    assert np.array_equal(m.geom_contype[obst], before[0])
    assert np.array_equal(m.geom_conaffinity[obst], before[1])
    # moving the obstacle back by 5 cm makes an unhindered leap go deeper into it or no less
    x = ap.x0()
    x[-1] = 0.05
    (far,) = ap.rollouts(x, ghost=True)
    assert far.second_flight_s == ghost.second_flight_s  # the ghost does not change the leap
    assert far.obstacle_clearance != ghost.obstacle_clearance


def test_the_loss_prefers_clearance_a_flight_over_it_and_an_upright_landing():
    s = RefineSettings()
    good = LeapTrialResult(cleared=True, obstacle_clearance=0.02, passed_in_flight=True,
                           landed_upright=True, landing_pitch_deg=2.0, heading_change_deg=0.0,
                           second_flight_s=0.3)
    assert rollout_loss(good, s).loss == 0.0
    worse = [replace(good, obstacle_clearance=0.005), replace(good, touched_obstacle=["hurdle"]),
             replace(good, passed_in_flight=False), replace(good, landed_upright=False),
             replace(good, landing_pitch_deg=-20.0), replace(good, heading_change_deg=30.0),
             replace(good, second_flight_s=None)]
    for w in worse:
        assert rollout_loss(w, s).loss > 0.0, w


@pytest.mark.parametrize("table, word", [
    ({"free": "a_release1 wings"}, "wings"),
    ({"free": "a_release1", "half_width": [1.0, 2.0]}, "half_width"),
    ({"start_distances": [3.0], "seeds": [0, 1]}, "one seed per start distance"),
    ({"seeds": [0.5, 1, 2]}, "whole numbers"),
    ({"max_shift": -1.0}, "max_shift"),
    ({"generations": 0}, "generations"),
    ({"colour": 1}, "colour"),
    ({"start_knots": "land_backward=2 wings=1"}, "wings"),
    ({"start_knots": "land_backward"}, "land_backward"),
    ({"start_knots": "hold2=fast"}, "hold2"),
    ({"tripod": "C"}, "tripod"),
    ({"approach_frictions": [0.0]}, "approach_frictions"),
    ({"start_knots": ""}, "start_knots"),
])
def test_bad_refine_tables_are_one_line_errors(tmp_path, table, word):
    with pytest.raises(HexleapError, match=word) as err:
        load_refine_config(_write(tmp_path, table))
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("table, says", [
    ({"experiment": "hurdle.toml"},
     'experiment is the old form; write base = "hurdle.toml" at the top of the refine config'),
    ({"d_j": 0.38}, r"\[refine\] d_j is the old form; write \[leap\] d_j = 0.38"),
    ({"d_j_b": 0.35}, r"\[refine\] d_j_b is the old form; write \[leap\] d_j_b = 0.35"),
    ({"start_sequence": "s.json"},
     r'start_sequence is the old form; write \[leap\] sequence = "s.json" \(tripod A or both\) '
     r'or sequence_b = "s.json" \(tripod B\)'),
])
def test_the_old_refine_keys_are_one_line_errors_saying_the_new_form(tmp_path, table, says):
    with pytest.raises(HexleapError, match=says) as err:
        load_refine_config(_write(tmp_path, table))
    assert "\n" not in str(err.value)


def test_a_refine_config_is_its_base_experiment_with_a_refine_table(tmp_path):
    """The refine config's own [leap] keys change its base's (paths relative to the file
    that wrote them); without a [refine] table it is not a refine config."""
    path = _write(tmp_path, {"generations": 2}, leap={"d_j": 0.37, "sequence": "mine.json"})
    s, config, leap, base = load_refine_config(path)
    _, shipped, shipped_base = load_refine_config(REFINE)[1:]
    assert s.generations == 2 and leap.d_j == 0.37
    assert (base / leap.sequence) == tmp_path / "mine.json"
    assert (base / leap.model_design).resolve() == (
        shipped_base / shipped.model_design).resolve()
    (tmp_path / "none.toml").write_text(f'base = "{HURDLE}"\n')
    with pytest.raises(HexleapError, match=r"no \[refine\] table"):
        load_refine_config(tmp_path / "none.toml")


def test_start_knots_change_the_sequence_the_search_starts_from(one_approach):
    s, experiment, ap = one_approach
    start = _start_only(replace(s, start_knots="land_backward=1 land_stagger=0.01"), experiment)
    assert start.start.knots["land_backward"] == 1.0
    assert start.start.knots["land_stagger"] == 0.01
    assert not np.allclose(start.start.q, ap.start.q)  # a different landing swing
    with pytest.raises(HexleapError, match="t_land"):  # a change that is no sequence
        start.settings = replace(s, start_knots="t_land=0.9")
        start._start_sequence()


def test_the_search_starts_from_the_leap_sequence_the_refine_config_names(one_approach,
                                                                           tmp_path):
    """A refine config that names the sequence to start from ([leap] sequence_b for tripod B,
    relative to the refine file, here in a folder of its own) starts there whatever its base
    ships; a missing or knotless file is named with the key."""
    s, (config, leap, lbase), ap = one_approach
    other = lbase / "sequences" / "ditch.json"  # a sequence the base does not run
    (tmp_path / "start.json").write_text(other.read_text())
    (tmp_path / "bare.json").write_text(json.dumps({"q": [[0.0] * 6] * 3}))
    path = _write(tmp_path, {"tripod": "B"}, leap={"sequence_b": "start.json"})
    s2, *experiment = load_refine_config(path)
    start = _start_only(s2, experiment)
    assert start.start.knots == LeapSequence.load(other).knots
    assert start.start.knots != LeapSequence.load(lbase / leap.sequence_file("B")).knots
    for name, word in (("none_such.json", "not found"), ("bare.json", "no knots")):
        start.leap = replace(experiment[1], sequence_b=name)
        with pytest.raises(HexleapError, match=f"sequence_b = '{name}'.*{word}"):
            start._start_sequence()


def test_the_refine_configs_leap_targets_set_what_the_approaches_regulate_to(one_approach):
    """The refine config's [leap] d_j / d_j_b (changing its base's) are what the approaches
    regulate to (d_j_b = d_j: one target whichever tripod's touch-down ends the plan)."""
    s, (config, leap, lbase), _ = one_approach
    own_b = round(leap.d_j + 0.01, 4)  # B's own target, as a refine config may set it
    leap = replace(leap, d_j_b=own_b)
    s = replace(s, start_distances=(leap.start_distance,), seeds=(config.run.seed,))
    targets = []
    for d_j, d_j_b in ((leap.d_j, leap.d_j_b), (leap.d_j, leap.d_j), (0.38, 0.38)):
        trial = Approaches(s, config, replace(leap, d_j=d_j, d_j_b=d_j_b), lbase).trials[0][0]
        plan = plan_entry(trial.ctl.transitions)
        assert plan is not None
        targets.append(plan["d_j"])
        if d_j_b == leap.d_j_b:  # B's own target: the shipped start's leap is led by B
            assert [t["lead_tripod"] for t in trial.ctl.transitions
                    if "lead_tripod" in t] == ["B"]
    assert targets == [leap.d_j_b, leap.d_j, 0.38]


def test_approaches_run_on_the_floors_named_in_turn(one_approach):
    """``approach_frictions``: approach i on entry i mod n, each its own compiled floor; the
    same start and seed on a grippier floor reaches another trigger state."""
    s, (config, leap, lbase), nominal = one_approach
    grippy = Approaches(replace(s, approach_frictions=(1.3, 0.7)), config, leap, lbase)
    robot = nominal.trials[0][0].sim.model.geom_priority == ROBOT_CONTACT_PRIORITY
    assert robot.any()
    for ap, mu in ((nominal, config.params.ground.friction), (grippy, 1.3)):
        assert np.allclose(ap.trials[0][0].sim.model.geom_friction[robot, 0], mu)
    assert not np.allclose(grippy.trials[0][1]["qpos"], nominal.trials[0][1]["qpos"])


def test_an_approach_led_by_the_other_tripod_is_refused(one_approach):
    """A sequence is refined for one lead tripod (the gait's two touch-down states differ):
    an approach whose regulation ends on the other tripod's touch-down is named, not used."""
    s, (config, leap, lbase), _ = one_approach
    assert s.tripod == "both"  # the shipped refinement's approaches: leaps led by either tripod
    config = replace(config, run=replace(config.run, seed=0))
    lead = run_leap_trial(config, replace(leap, start_distance=3.0), lbase,
                          duration=5.0).transitions
    lead = [t["lead_tripod"] for t in lead if t["state"] == "first_step"][0]
    other = {"A": "B", "B": "A"}[lead]
    with pytest.raises(HexleapError, match=f"led by tripod {lead}.*tripod = '{other}'"):
        Approaches(replace(s, tripod=other), config, leap, lbase)


def test_cli_refine_with_a_bad_table_exits_2_naming_it(tmp_path):
    path = _write(tmp_path, {"free": "a_release1 wings", "half_width": [1.0, 1.0]})
    run = subprocess.run([sys.executable, "-m", "hexleap", "sim", "refine", path, "--out",
                          str(tmp_path / "s.json")], capture_output=True, text=True)
    assert run.returncode == 2
    assert "wings" in run.stderr and "Traceback" not in run.stderr


def _start_only(s, experiment) -> Approaches:
    """An :class:`Approaches` with only its start sequence built (no approaches run)."""
    start = Approaches.__new__(Approaches)
    start.settings = s
    start.config, start.leap, start.base = experiment
    start._start_sequence()
    return start


def _write(tmp_path, table, leap=None) -> str:
    """A refine config in ``tmp_path`` based on the shipped hurdle experiment: its [refine]
    ``table`` (and [leap] changes)."""
    def value(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(v)
    text = (f'base = "{HURDLE}"\n[refine]\n'
            + "".join(f"{k} = {value(v)}\n" for k, v in table.items())
            + ("[leap]\n" + "".join(f"{k} = {value(v)}\n" for k, v in leap.items()) if leap
               else ""))
    path = tmp_path / "refine.toml"
    path.write_text(text)
    return str(path)


# -- the journal: a killed refinement resumes without repeating a rollout ------------------------


class _CountingLoss:
    """A cheap deterministic loss that records every candidate it is asked for (its key) and
    raises once it has answered ``fail_after`` of them: a refinement killed mid-search."""

    def __init__(self, fail_after: int | None = None) -> None:
        self.keys: list[str] = []
        self.fail_after = fail_after

    def __call__(self, x) -> float:
        if self.fail_after is not None and len(self.keys) >= self.fail_after:
            raise RuntimeError("killed")
        self.keys.append(candidate_key(x))
        x = np.asarray(x, dtype=float)
        return float(np.sum((x - [0.3, -0.2, 0.01]) ** 2) + 0.1 * np.sin(7 * x[0]))


_SEARCH = RefineSettings(free="a_release1 t_release1", half_width=(1.0, 1.0), generations=4,
                         popsize=3, seed=3)
_X0, _BOUNDS = np.zeros(3), [(-1.0, 1.0), (-1.0, 1.0), (-0.04, 0.04)]
_IDENTITY = {"refine": "r", "experiment": "e", "files": "f"}


def _search(journal, loss):
    losses = CandidateLosses(journal, lambda xs: ((i, loss(x)) for i, x in enumerate(xs)))
    result, start = search(losses, _X0, _BOUNDS, _SEARCH)
    return result, start, losses


def test_a_resumed_refinement_repeats_no_rollout_and_ends_as_an_uninterrupted_one(tmp_path):
    whole = _CountingLoss()
    ref, ref_start, _ = _search(LossJournal(None, _IDENTITY), whole)
    assert len(set(whole.keys)) == len(whole.keys) > 30  # (no candidate rolled out twice)

    path = tmp_path / "hop.refine-journal.jsonl"
    first = _CountingLoss(fail_after=13)
    with pytest.raises(RuntimeError, match="killed"):
        _search(LossJournal(path, _IDENTITY), first)
    assert len(path.read_text().splitlines()) == 1 + 13  # the header, a line per loss
    with open(path, "a") as fh:
        fh.write('{"key": "cut sho')  # a line the kill cut short: dropped on reading

    again = _CountingLoss()
    journal = LossJournal(path, _IDENTITY)
    assert journal.read == 13
    result, start, losses = _search(journal, again)
    assert not set(again.keys) & set(first.keys)  # none repeated
    assert len(again.keys) == losses.rolled_out == len(whole.keys) - 13
    assert sorted(first.keys + again.keys) == sorted(whole.keys)
    assert np.array_equal(result.x, ref.x) and result.fun == ref.fun and start == ref_start
    assert result.nfev == ref.nfev

    done = _CountingLoss()  # a finished refinement run again rolls out nothing
    assert np.array_equal(_search(LossJournal(path, _IDENTITY), done)[0].x, ref.x)
    assert done.keys == []


def test_a_journal_of_another_refinement_is_refused_naming_it(tmp_path):
    s, config, leap, base = load_refine_config(REFINE)
    mine = loss_identity(s, config, leap, base)
    path = tmp_path / "hop.refine-journal.jsonl"
    LossJournal(path, mine).add("k", [0.0], 1.5)
    # the search's own settings choose candidates, not their losses: the journal holds
    assert loss_identity(replace(s, generations=3, popsize=7, seed=9), config, leap,
                         base) == mine
    assert LossJournal(path, mine)["k"] == 1.5
    for other, says in (
            (loss_identity(replace(s, clearance_target=0.02), config, leap, base),
             r"its \[refine\] settings differ"),
            (loss_identity(s, config, replace(leap, d_j=0.37), base), "its experiment differ")):
        with pytest.raises(HexleapError, match=says) as err:
            LossJournal(path, other)
        assert str(path) in str(err.value) and "\n" not in str(err.value)
    assert LossJournal(path, mine)["k"] == 1.5  # (refused, not changed)
    (tmp_path / "notes.jsonl").write_text("my notes\n")
    with pytest.raises(HexleapError, match="notes.jsonl is not a refine journal"):
        LossJournal(tmp_path / "notes.jsonl", mine)


def test_the_cli_refuses_another_refinements_journal_and_a_bad_scheduler_first(tmp_path,
                                                                               capsys):
    from hexleap.cli import main

    out = tmp_path / "hop.json"
    LossJournal(journal_path(out), _IDENTITY)
    assert main(["sim", "refine", REFINE, "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "hop.refine-journal.jsonl is the journal of another refinement" in err
    assert err.count("\n") == 1
    assert main(["sim", "refine", REFINE, "--out", str(tmp_path / "b.json"), "--scheduler",
                 "tcp://127.0.0.1"]) == 2
    err = capsys.readouterr().err
    assert "must be tcp://HOST:PORT" in err and err.count("\n") == 1


def test_a_refinement_on_the_dask_path_resumes_from_its_journal(tmp_path, monkeypatch):
    """The rollouts as Dask tasks (an in-process cluster here, so the counting loss is
    shared): the losses of an uninterrupted serial search, nothing rolled out twice."""
    from distributed import Client, LocalCluster

    from hexleap.sim import leap_refine

    whole = _CountingLoss()
    ref = _search(LossJournal(None, _IDENTITY), whole)[0]
    counted = _CountingLoss(fail_after=20)

    class Counted:  # the worker's approaches: the counting loss
        def __init__(self, *args):
            pass

        def loss(self, x):
            return counted(x)

    monkeypatch.setattr(leap_refine, "Approaches", Counted)
    setup = RolloutSetup(_SEARCH, None, None, Path("."), "k")
    path = tmp_path / "j.jsonl"
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        def run():
            losses = CandidateLosses(LossJournal(path, _IDENTITY),
                                     dask_evaluator(client, setup))
            return search(losses, _X0, _BOUNDS, _SEARCH)[0]
        with pytest.raises(RuntimeError, match="killed"):
            run()
        while any(client.processing().values()):  # a task still running ends (it raises)
            time.sleep(0.01)
        journalled = set(LossJournal(path, _IDENTITY).losses)
        assert 0 < len(journalled) <= 20
        rolled = len(counted.keys)
        counted.fail_after = None
        result = run()
    new = counted.keys[rolled:]
    assert not set(new) & journalled and len(new) == len(whole.keys) - len(journalled)
    assert np.array_equal(result.x, ref.x) and result.fun == ref.fun


def test_an_edge_triggered_refinement_with_a_shift_is_refused(tmp_path):
    """An edge trigger leaps at the touch-down nearest d_j wherever the edge lies: a rollout
    against a shifted ditch is a leap no trial can run, so a shift is a one-line error."""
    ditch = Path(HURDLE).parent.as_posix() + "/ditch.toml"
    cfg = tmp_path / "r.toml"
    cfg.write_text(f'base = "{ditch}"\n[refine]\nmax_shift = 0.01\n')
    with pytest.raises(HexleapError, match="max_shift = 0.01: an edge trigger") as err:
        load_refine_config(cfg)
    assert "\n" not in str(err.value)
    cfg.write_text(f'base = "{ditch}"\n[refine]\nmax_shift = 0.0\n')
    settings, _, leap, _ = load_refine_config(cfg)
    assert leap.trigger == "ditch_edge" and settings.max_shift == 0.0
