"""``hexleap report DIR``: the lab report of a batch, in HTML and Markdown, with PNG figures.

It answers the paper's Sec. V questions from whatever the trials measured: stride regulation
(Fig. 10: distance to the obstacle, spread of d_j), repeatability (Fig. 11:
:mod:`~hexleap.report.repeatability`), model against robot (Fig. 12:
:mod:`~hexleap.report.model_vs_robot`), and a rendered filmstrip (Fig. 13:
:mod:`~hexleap.report.filmstrip`). The paper's numbers come from
:mod:`~hexleap.report.paper_numbers`, never written here. Measured arrays (``markers_*``)
are preferred; where a trial has none, the simulator's true state (``sim_*``) is used and
every caption says so (:class:`~hexleap.report.trial_view.Trial`).
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import numpy as np

from hexleap.control.buehler_clock import GaitParams
from hexleap.errors import HexleapError
from hexleap.files import output_dir, write_text
from hexleap.lab import analysis as A
from hexleap.lab.batch_config import stored_batch_config
from hexleap.lab.kinds import TRIAL_KINDS
from hexleap.lab.leap_kind import STOP_AFTER_TRIGGER_S
from hexleap.lab.store import ResultStore
from hexleap.report import filmstrip  # before MuJoCo is imported: it picks MUJOCO_GL's default
from hexleap.report import lab_figures as F
from hexleap.report.document import Document
from hexleap.report.formatting import fmt, mean_std
from hexleap.report.model_vs_robot import model_vs_robot_section
from hexleap.report.paper_numbers import load_paper_numbers, paper_value
from hexleap.report.repeatability import repeatability_section
from hexleap.report.trial_view import Trial, why_not_cleared

MAX_TRIALS_LOADED = 60
"""Trials whose arrays the figures use (the first finished ones); the table uses every row."""
OUTCOMES = ("cleared", "shell_touched_ground", "d_j", "first_step_distance", "second_step_distance",
            "landing_pitch_deg", "second_flight_s", "heading_change_deg", "forward_speed",
            "stride_length",
            "pitch_range_deg", "flight_fraction", "mean_height")
"""Row keys summarised in the report when present."""
REDUNDANT_IN_FIGURE = ("stride_length",)
"""Outcomes not plotted against the drawn values: stride length is forward speed x the
stride period (``measure()``), the same dots again."""
FIGURES = ("fig10_distance.png", "fig11_com.png", "fig12_model.png", "fig13_filmstrip.png",
           "parameters.png")

_SOURCE_WORDS = {"front, markers": "the front of the robot to the obstacle's near face, from the "
                                   "markers' rigid fit"}
"""Fig. 10's distance sources in words, for its caption."""



def write_report(results: str | Path, out: str | Path, paper_numbers: str | Path | None = None,
                 filmstrip: bool = True) -> tuple[Path, Path]:
    """Write ``report.html``, ``report.md`` and the figures into ``out``."""
    paper = load_paper_numbers(paper_numbers)
    store = ResultStore(results)
    if not Path(results).is_dir():
        if Path(results).exists():
            raise HexleapError(f"{results} is a file, not a batch results directory")
        raise HexleapError(f"results directory not found: {results}")
    manifest = store.manifest()
    finished = store.finished()
    if not finished:
        raise HexleapError(f"{results} holds no finished trials yet")
    out = output_dir(out, ("report.html", "report.md", *FIGURES))
    rows = store.rows(finished)
    for name in FIGURES:  # a figure these trials cannot draw must not linger from a last run
        (out / name).unlink(missing_ok=True)
    chosen = {i for i, r in zip(finished, rows) if not r.get("failed")}
    chosen = set(sorted(chosen)[:MAX_TRIALS_LOADED])
    trials = [Trial(i, r, store.load(i).arrays) for i, r in zip(finished, rows) if i in chosen]
    doc = Document(f"Lab report: {manifest.get('config_name', Path(results).name)}")
    _summary(doc, manifest, rows, trials, paper, results)
    if any(r.get("lab_stop") == "trigger" for r in rows):
        doc.p(f"These leap trials stopped {STOP_AFTER_TRIGGER_S:g} s after the leap's trigger "
              "(lab.stop = \"trigger\"): they measure the approach, the stride regulation and "
              "d_j, not the leap itself, so no success rate of clearing and no flight.")
    ok = sum(not r.get("failed") for r in rows)
    if ok > len(trials):
        doc.p(f"The figures use the first {len(trials)} of the {ok} trials that did not fail; "
              "the tables use every trial.")

    doc.h("Stride regulation: distance to the obstacle (Fig. 10)")
    r10 = F.fig10_distance(trials, out / "fig10_distance.png", paper)
    if r10["drawn"]:
        doc.figure("fig10_distance.png", ("Left: d" if r10["d_j"] else "D")
                   + "istance to the obstacle against time, one line per trial"
                   + (", coloured by start distance" if r10["varied"] else "")
                   + f" ({_SOURCE_WORDS.get(r10['source'], r10['source'])})"
                   + ("; dots: where the leap starts (d_j). Right: d_j against start distance; "
                      "the line is the mean, the band ±1 standard deviation." if r10["d_j"]
                      else "; drawn until the obstacle is reached."))
    else:
        doc.note("no trial recorded a distance to the obstacle.")
    paper_dj = paper_value(paper, "stride_regulation", "d_j_std")
    if len(r10["d_j"]) > 1:
        d = np.array(r10["d_j"])
        doc.table(["quantity", "these trials", "paper"],
                  [["d_j mean [m]", f"{d.mean():.3f}", "–"],
                   ["d_j std [m]", f"{d.std(ddof=1):.4f} (n = {len(d)})", fmt(paper_dj)]])
        doc.glance.append(["spread of d_j [m] (std)", f"{d.std(ddof=1):.4f}", fmt(paper_dj)])
    else:
        doc.note("d_j (where the leap starts) is not in these trials' records: they do not "
                 "leap, so its spread"
                 + (f" (paper: {paper_dj} m)" if paper_dj else "") + " cannot be compared.")

    repeatability_section(doc, trials, paper, out)
    model_vs_robot_section(doc, trials, paper, out)
    if filmstrip:
        _filmstrip_section(doc, manifest, trials, out)
    else:
        doc.h("Filmstrip (Fig. 13)")
        doc.note("the filmstrip was not rendered (--no-filmstrip).", "Not drawn")
    drawn = sorted({k for r in rows for k in r if "." in k})
    if len({r.get("start_distance") for r in rows}) > 1:
        drawn.insert(0, "start_distance")
    doc.h("Outcomes against the drawn parameters")
    outcomes = [o for o in OUTCOMES if o not in REDUNDANT_IN_FIGURE and any(
        isinstance(r.get(o), (int, float)) and not isinstance(r.get(o), bool) for r in rows)][:3]
    if F.fig_parameters(rows, drawn, outcomes, out / "parameters.png"):
        doc.figure("parameters.png", "Each trial's outcome against each value drawn for it "
                   "(crosses: failed trials).")
    else:
        doc.note("no parameter was drawn per trial (the config has no numeric [vary] entry).")
    _trial_table(doc, rows)
    doc.h("Run metadata")
    doc.table(["key", "value"], [[k, fmt(manifest.get(k))] for k in (
        "config_name", "config_path", "config_bases", "config_hash", "seed", "kind",
        "hexleap_version", "git_revision", "mujoco_version", "python", "created_utc")])
    doc.p("The batch config, its base merged in:")
    doc.code(manifest.get("config_text", ""))
    html_path, md_path = out / "report.html", out / "report.md"
    write_text(html_path, doc.html())
    write_text(md_path, doc.markdown())
    return html_path, md_path


def _summary(doc, manifest, rows, trials, paper, results) -> None:
    n, failed = len(rows), [r for r in rows if r.get("failed")]
    kinds = {k.split("_")[0] for t in trials for k in t.arrays} - {"sim", "model"}
    model = any(k.startswith("model_") for t in trials for k in t.arrays)
    doc.p(f"Results directory {results}: {n} finished trials of kind "
          f"'{manifest.get('kind')}' ({len(failed)} failed), master seed "
          f"{manifest.get('seed')}, config hash {str(manifest.get('config_hash'))[:12]}, git "
          f"revision {manifest.get('git_revision') or 'unknown'}. Instruments recorded: "
          f"{', '.join(sorted(kinds)) or 'none (only the simulator state)'}; model "
          f"prediction: {'yes' if model else 'no'}.")
    doc.at_a_glance()
    doc.h("Success rate")
    has_cleared = any(isinstance(r.get("cleared"), bool) for r in rows)
    if has_cleared:
        k = sum(r.get("cleared") is True and not r.get("failed") for r in rows)
        what = "trials that cleared the obstacle (a failed trial counts as not cleared)"
    else:
        k = n - len(failed)
        stopped = any(r.get("lab_stop") == "trigger" for r in rows)
        what = ("trials that ran to the end without diverging (" + (
            "stopped after the leap's trigger" if stopped else "these trials have no obstacle")
            + "; clearing it is not measured)")
    ci = A.success_interval(k, n)
    ps, pn = paper_value(paper, "experiments", "success_rate"), paper_value(paper, "experiments",
                                                                    "hurdle_trials")
    doc.table(["", "successes", "rate", "95 % CI (Clopper-Pearson, exact)", "95 % CI (Wilson)",
               "paper"],
              [[what, f"{k} of {n}", f"{100 * ci.rate:.0f} %",
                f"{100 * ci.low:.0f}–{100 * ci.high:.0f} %",
                f"{100 * ci.wilson_low:.0f}–{100 * ci.wilson_high:.0f} %",
                f"{100 * ps:.0f} % of {pn:.0f}" if has_cleared and ps is not None and pn
                else "–"]])
    doc.glance.append(["success rate (" + ("cleared" if has_cleared else "did not diverge")
                       + ", 95 % Clopper-Pearson)", f"{k} of {n}: {100 * ci.rate:.0f} % "
                       f"({100 * ci.low:.0f}–{100 * ci.high:.0f} %)",
                       f"{100 * ps:.0f} % of {pn:.0f}" if has_cleared and ps is not None and pn
                       else "–"])
    shell = [r for r in rows if isinstance(r.get("shell_touched_ground"), bool)
             and not r.get("failed")]
    if shell:
        hit = [r for r in shell if r["shell_touched_ground"]]
        phases = sorted({str(r.get("shell_ground_phase") or "?") for r in hit})
        words = (f"{len(hit)} of {len(shell)} trials" + (f", first in the controller's "
                 f"{' or '.join(phases)} phase" if hit else ""))
        doc.p(f"The chassis shell touched the ground in {words} (shell_touched_ground, "
              "shell_ground_s); reported beside cleared, not part of it.")
        doc.glance.append(["shell on the ground (not part of cleared)",
                           f"{len(hit)} of {len(shell)}", "–"])
    if failed:
        doc.p("Failed trials:")
        doc.table(["trial", "reason"], [[r["trial"], r.get("reason", "")] for r in failed])
    summary = []
    for key in OUTCOMES:
        vals = [r[key] for r in rows if isinstance(r.get(key), (int, float))
                and not isinstance(r.get(key), bool) and not r.get("failed")]
        if vals:
            v = np.array(vals, float)
            summary.append([F.label(key), len(v), mean_std(list(v)), fmt(float(v.min())),
                            fmt(float(v.max()))])
    if summary:
        windows = [r["measure_window_s"] for r in rows if not r.get("failed")
                   and isinstance(r.get("measure_window_s"), (int, float)) and r.get("measured")]
        window = (f" Speed, stride, pitch range, flight fraction and COM height are the "
                  f"simulation's own measurement (hexleap.sim measure(), true state) over the "
                  f"last {min(windows):.3g} s of each trial, after [run] measure_after."
                  if windows else "")
        doc.p("Outcomes over the trials that did not fail (mean ± standard deviation)."
              + window)
        doc.table(["quantity", "n", "mean ± std", "min", "max"], summary)


def _trial_table(doc, rows) -> None:
    doc.h("Trials")
    drawn = sorted({k for r in rows for k in r if "." in k})
    keys = ["trial", "seed", "start_distance", *drawn,
            *[o for o in OUTCOMES if any(o in r for r in rows)], "failed"]
    leap = any(isinstance(r.get("cleared"), bool) for r in rows)
    doc.table(keys + (["why not cleared"] if leap else []),
              [[fmt(r.get(k), 4) for k in keys] + ([why_not_cleared(r)] if leap else [])
               for r in rows])


def _filmstrip_section(doc: Document, manifest: dict, trials: list[Trial], out: Path) -> None:
    """Fig. 13: one trial re-posed from its recorded joint positions and rendered."""
    doc.h("Filmstrip (Fig. 13)")
    pick = [t for t in trials if "sim_qpos" in t.arrays and t.row.get("cleared", True)] or \
        [t for t in trials if "sim_qpos" in t.arrays]
    if not pick:
        doc.note("no trial recorded sim_qpos, so no trial can be re-posed for rendering.")
        return
    trial = pick[0]
    try:
        cfg = stored_batch_config(manifest)
        kind = TRIAL_KINDS[cfg.kind]
        if kind.build_model is None:
            raise HexleapError(f"trial kind {cfg.kind!r} has no scene builder")
        model = kind.build_model(cfg.spec(trial.index))
    except (HexleapError, OSError, KeyError) as exc:
        doc.note(f"trial {trial.index}'s scene could not be rebuilt to render it: {exc}",
                 "Not drawn")
        return
    t = trial.arrays["sim_time_s"]
    w = (trial._time("first_touchdown_s"), trial._time("landing_s"))
    if w[0] is not None and w[1] is not None:
        t0, t1, what = w[0] - 0.1, w[1] + 0.1, "the leap, from 0.1 s before P_A to after P_E"
    else:  # one gait period (two strides) at the end of the run
        period = 2 * float(trial.row.get("stride_period") or GaitParams().period / 2)
        t0, t1, what = max(t[0], t[-1] - period), t[-1], "the last gait period (two strides)"
    try:
        with warnings.catch_warnings():  # a failed GL backend warns too; the note says it all
            warnings.simplefilter("ignore")
            filmstrip.write_filmstrip(model, t, trial.arrays["sim_qpos"],
                                      trial.arrays["sim_com"][:, 0], t0, t1,
                                      out / "fig13_filmstrip.png",
                                      f"trial {trial.index}: {what}, fixed side camera")
    except Exception as exc:  # noqa: BLE001 -- a missing GL context must not lose the report
        gl = os.environ.get("MUJOCO_GL") or "unset"
        first = str(exc).splitlines()[0] if str(exc) else ""
        doc.note(f"the filmstrip needs an OpenGL context and MuJoCo could not make one "
                 f"(MUJOCO_GL={gl}; {type(exc).__name__}: {first[:160]}). Render it headless "
                 "with MUJOCO_GL=egl (a GPU or Mesa's EGL) or MUJOCO_GL=osmesa, or on a "
                 "display, and run `hexleap report DIR` again; `--no-filmstrip` skips it.",
                 "Not drawn")
        return
    doc.figure("fig13_filmstrip.png", f"Trial {trial.index} re-posed from its recorded "
               f"joint positions and rendered by MuJoCo: {what}, {t0:.2f}–{t1:.2f} s, six "
               "frames in reading order from one fixed side camera (the robot runs left to "
               "right).")
