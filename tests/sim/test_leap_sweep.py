"""A leap sweep on the batch's Dask code path: the records of the serial sweep, a trial that
raises recorded as failed without the others lost, and a stored sweep resumed. (Tiny sweeps,
0.3 s trials, on an in-process cluster.)"""

import json
from dataclasses import replace
from pathlib import Path

import pytest

from hexleap.cli import main
from hexleap.errors import HexleapError
from hexleap.lab.kinds import TRIAL_KINDS
from hexleap.sim.leap_config import read_experiment
from hexleap.lab.sweep import SWEEP_KIND, run_sweep_batch
from hexleap.sim.leap_sweep import run_sweep

SWEEP = (Path(__file__).resolve().parents[2] / "experiments" / "hurdle_sweep.toml").as_posix()
SHORT_S = 0.3
"""Long enough to run a trial, far too short to leap: the records are compared, not judged."""


@pytest.fixture(scope="module")
def cluster():
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, protocol="tcp",
                      dashboard_address=":0") as c:
        yield c


def _sweep(tmp_path, starts=(2.91, 2.95, 2.99), seeds=(3, 4, 5)) -> Path:
    path = tmp_path / "sweep.toml"
    path.write_text(f'base = "{SWEEP}"\n[leap]\nsweep_starts = {list(starts)}\n'
                    f"sweep_seeds = {list(seeds)}\n")
    return path


def _same(out: dict) -> dict:
    """A sweep's output as JSON prints it, without the wall times."""
    out = json.loads(json.dumps({"summary": out["summary"], "trials": out["trials"]}))
    for r in out["trials"]:
        r.pop("wall_time_s", None)
    return out


def test_a_sweep_on_the_scheduler_gives_the_serial_sweeps_records(tmp_path, cluster):
    path = _sweep(tmp_path)
    serial = run_sweep(*read_experiment(path), duration=SHORT_S)
    batch = run_sweep_batch(path, SHORT_S, scheduler=cluster.scheduler_address,
                            progress=False)
    assert _same(batch) == _same(serial)
    assert [r["seed"] for r in batch["trials"]] == [3, 4, 5]


def test_a_failing_trial_is_a_failed_record_and_a_stored_sweep_resumes(tmp_path, cluster,
                                                                      monkeypatch):
    kind = TRIAL_KINDS[SWEEP_KIND]
    ran = []

    def fails_at_295(spec):
        ran.append(spec.index)
        if spec.start_distance == 2.95:
            raise RuntimeError("a broken trial")
        return kind.run(spec)

    monkeypatch.setitem(TRIAL_KINDS, SWEEP_KIND, replace(kind, run=fails_at_295))
    path, out = _sweep(tmp_path), tmp_path / "stored"
    first = run_sweep_batch(path, SHORT_S, out=out, scheduler=cluster.scheduler_address,
                            progress=False)
    failed = first["trials"][1]
    assert failed["failed"] and "RuntimeError: a broken trial" in failed["error"]
    assert (failed["start_distance"], failed["seed"]) == (2.95, 4)
    for record in first["trials"][::2]:  # the others: whole records (too short to leap)
        assert "transitions" in record and "broken" not in record["error"]
    assert first["summary"]["trials"] == 3 and "transitions" not in failed
    assert sorted(ran) == [0, 1, 2] and first["ran"] == 3

    (out / "trials" / "trial_0002.npz").unlink()  # killed before trial 2 was stored
    again = run_sweep_batch(path, SHORT_S, out=out, scheduler=cluster.scheduler_address,
                            progress=False)
    assert sorted(ran) == [0, 1, 2, 2] and again["ran"] == 1
    assert _same(again) == _same(first)
    with pytest.raises(HexleapError, match="holds results of another config"):
        run_sweep_batch(path, 2 * SHORT_S, out=out, scheduler=cluster.scheduler_address,
                        progress=False)


def test_sim_run_of_a_sweep_with_out_stores_it_and_sweep_flags_need_a_sweep(tmp_path, cluster,
                                                                          capsys):
    path, out = _sweep(tmp_path, (2.93,), (7,)), tmp_path / "stored"
    args = ["sim", "run", str(path), "--duration", str(SHORT_S), "--out", str(out),
            "--scheduler", cluster.scheduler_address]
    assert main([*args, "--json"]) == 1  # (not cleared: too short to leap)
    printed = json.loads(capsys.readouterr().out)
    assert [r["seed"] for r in printed["trials"]] == [7] and (out / "batch.json").is_file()
    main(args)
    assert f"sweep trials in {out} (0 run now, 1 already there)" in capsys.readouterr().out
    for flags in (["--workers", "2"], ["--out", str(tmp_path / "x")]):
        assert main(["sim", "run", str(Path(SWEEP).with_name("hurdle.toml")), *flags]) == 2
        err = capsys.readouterr().err
        assert f"{flags[0]} run a sweep's trials" in err and err.count("\n") == 1
