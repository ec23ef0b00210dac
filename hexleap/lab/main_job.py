"""``hexleap lab run``: the lab's default experiment end to end -- a batch, its report, and a
rerun recording of one trial (from its stored full state, not run again) -- telling the user
where each is and how to open it.

```
out/<config name>/              the batch's results directory (``hexleap report`` reads it)
out/<config name>/report/       report.html, report.md and the figures
out/<config name>/trial_NNNN.rrd  the recording (``rerun out/<config name>/trial_NNNN.rrd``)
```
"""

from __future__ import annotations

from pathlib import Path

from hexleap.lab.batch import run_batch
from hexleap.lab.batch_config import TrialSpec, load_batch_config
from hexleap.lab.report import write_report
from hexleap.lab.store import ResultStore
from hexleap.lab.trial import TrialOutcome

DEFAULT_OUT = Path("out")


def record_trial(spec: TrialSpec, outcome: TrialOutcome, path: Path) -> Path | None:
    """Write the rerun recording of a finished trial from its stored ``outcome`` (the batch
    keeps the full state, ``sim_qpos``: nothing is run again); None for a kind without
    physics (no scene to record)."""
    from hexleap.lab import kinds, recording

    kind = kinds.TRIAL_KINDS[spec.kind]
    if kind.build_model is None or "sim_qpos" not in outcome.arrays:
        return None
    recording.write_recording(path, kind.build_model(spec), outcome)
    return path


def run_main_job(config_path: str | Path, out: Path | None = None, trials: int | None = None,
                 workers: int = 2, progress: bool = True, filmstrip: bool = True,
                 paper_numbers: str | Path | None = None) -> dict:
    config = load_batch_config(config_path)
    out = Path(out) if out else DEFAULT_OUT / config.name
    summary = run_batch(config, out, trials=trials, workers=workers, progress=progress)
    print(f"batch:     {summary.trials} trials of kind '{config.kind}' in {out} "
          f"({summary.ran} run now, {summary.failed} failed) in {summary.wall_s:.0f} s; "
          f"table {summary.table}")
    html, md = write_report(out, out / "report", paper_numbers=paper_numbers,
                            filmstrip=filmstrip)
    print(f"report:    {html}  (open it in a browser: {html.resolve().as_uri()}; Markdown "
          f"twin {md.name})")
    store = ResultStore(out)
    rows = store.rows()
    ok = [r["trial"] for r in rows if not r.get("failed")]
    rrd = None
    if ok:
        first = ok[0]
        rrd = record_trial(config.spec(first), store.load(first), out / f"trial_{first:04d}.rrd")
    if rrd is not None:
        print(f"recording: {rrd}  (view it: rerun {rrd})")
    else:
        print("recording: not made -- " + ("every trial failed (see the report)" if not ok else
              f"'{config.kind}' trials have no MuJoCo scene to record"))
    return {"out": out, "report": html, "markdown": md, "recording": rrd,
            "summary": summary}
