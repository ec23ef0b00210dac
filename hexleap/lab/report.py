"""``hexleap report DIR``: the lab report of a batch, in HTML and Markdown, with PNG figures.

It answers the paper's Sec. V questions from whatever the trials measured: stride regulation
(Fig. 10: distance to the obstacle, spread of d_j), repeatability (Fig. 11: COM paths from the
markers, their spread as % of the COM height, the flight against a projectile, the success
rate with its confidence interval), model against robot (Fig. 12, with the take-off
differences beside the paper's), and a rendered filmstrip (Fig. 13). The paper's numbers are
read from ``reported-numbers.toml``, never written here.

What a trial row may carry and the report reads (all optional; the leap runner provides them):
``cleared`` (bool), ``d_j`` [m], ``first_touchdown_s`` / ``second_touchdown_s`` /
``landing_s`` (P_A, P_C, P_E on the trial clock), ``takeoff_s`` (the leap's last take-off),
``first_step_distance``, ``second_step_distance``, ``landing_pitch_deg``, ``second_flight_s``.
Arrays follow :mod:`hexleap.lab.trial`. Measured arrays (``markers_*``) are preferred; where a
trial has none, the simulator's true state (``sim_*``) is used and every caption says so.
"""

from __future__ import annotations

import json
import math
import os
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hexleap.errors import HexleapError
from hexleap.lab import analysis as A
from hexleap.lab.store import ResultStore
from hexleap.report import filmstrip  # before MuJoCo is imported: it picks MUJOCO_GL's default
from hexleap.report.document import Document

_REPO = Path(__file__).resolve().parents[2]
PAPER_NUMBERS = _REPO.parent / "shared" / "paper" / "reported-numbers.toml"
"""Default location of the paper's numbers (beside the repository, as the README says)."""
MAX_TRIALS_LOADED = 60
"""Trials whose arrays the figures use (the first finished ones); the table uses every row."""
OUTCOMES = ("cleared", "d_j", "first_step_distance", "second_step_distance",
            "landing_pitch_deg", "second_flight_s", "heading_change_deg", "forward_speed",
            "stride_length",
            "pitch_range_deg", "flight_fraction", "mean_height")
"""Row keys summarised in the report when present."""
REDUNDANT_IN_FIGURE = ("stride_length",)
"""Outcomes not plotted against the drawn values: stride length is forward speed x the
stride period (``measure()``), the same dots again."""
MEASURED, TRUTH = "markers", "simulator state, no markers in these trials"
PLATE_SHARE_WHOLE = 0.95
"""A plate that saw at least this share of a stance's needed vertical impulse is taken to
have seen all of it (the margin: the velocity samples' interpolation at the window's ends)."""
IMPULSE_MARGIN_S = 0.005
"""The second stance's impulse window reaches this far into the flights on either side [s]:
in flight the robot's momentum changes by gravity alone, so the window need not hit the
contacts' exact first and last instants."""
FIGURES = ("fig10_distance.png", "fig11_com.png", "fig12_model.png", "fig13_filmstrip.png",
           "parameters.png")


# -- one trial's data --------------------------------------------------------------------------


@dataclass
class Trial:
    index: int
    row: dict[str, Any]
    arrays: dict[str, np.ndarray] = field(default_factory=dict)

    def _has(self, *names: str) -> bool:
        return all(n in self.arrays and len(self.arrays[n]) for n in names)

    def com(self):
        """(t, com (n, 3), source): markers if measured, else the simulator's truth."""
        if self._has("markers_time_s", "markers_com"):
            return self.arrays["markers_time_s"], self.arrays["markers_com"], MEASURED
        if self._has("sim_time_s", "sim_com"):
            return self.arrays["sim_time_s"], self.arrays["sim_com"], TRUTH
        return None

    def pitch(self):
        if self._has("markers_time_s", "markers_pitch"):
            return self.arrays["markers_time_s"], self.arrays["markers_pitch"], MEASURED
        if self._has("sim_time_s", "sim_pitch"):
            return self.arrays["sim_time_s"], self.arrays["sim_pitch"], TRUTH
        return None

    def hips(self):
        """(t, front, rear, source): the hip paths the markers rebuild (the simulator's state
        records no hip paths)."""
        names = ("markers_time_s", "markers_hip_front", "markers_hip_rear")
        if self._has(*names):
            return tuple(self.arrays[n] for n in names) + (MEASURED,)
        return None

    def plate(self):
        if self._has("plate_time_s", "plate_force"):
            return self.arrays["plate_time_s"], self.arrays["plate_force"]
        return None

    def _time(self, key: str) -> float | None:
        v = self.row.get(key)
        return float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None

    def x_reference(self, t, com) -> float:
        """Forward positions are drawn from P_A (the leap's first touch-down) when known, else
        from the trial's first sample."""
        ta = self._time("first_touchdown_s")
        x = com[:, 0]
        if ta is not None:
            return A.value_at(t, x, ta)
        ok = np.isfinite(x)
        return float(x[ok][0]) if ok.any() else 0.0

    def x_reference_label(self) -> str:
        return ("forward position from P_A [m]" if self._time("first_touchdown_s") is not None
                else "forward position from the start [m]")

    def x_at(self, when: float) -> float:
        c = self.com()
        if c is None:
            return math.nan
        t, com, _ = c
        return A.value_at(t, com[:, 0], when) - self.x_reference(t, com)

    def obstacle_distance(self):
        """(t, distance, source): the markers' front of the robot to the obstacle (a leap
        trial), else the rangefinder if it read, else the COM's distance to where the obstacle
        is (start distance minus the distance run)."""
        if self._has("markers_time_s", "markers_obstacle_distance"):
            return (self.arrays["markers_time_s"], self.arrays["markers_obstacle_distance"],
                    "front, markers")
        if self._has("range_time_s", "range_m"):
            return self.arrays["range_time_s"], self.arrays["range_m"], "rangefinder"
        c = self.com()
        d0 = self.row.get("start_distance")
        if c is None or not isinstance(d0, (int, float)):
            return None
        t, com, src = c
        x = com[:, 0]
        return t, d0 - (x - x[np.isfinite(x)][0]), ("COM, markers" if src == MEASURED
                                                    else "COM, simulator state")

    def flight_window(self):
        """(t0, t1, how): the leap's flight from the row, else the longest contact-free
        stretch of the simulator's contacts; None if neither is known."""
        t0, t1 = self._time("takeoff_s"), self._time("landing_s")
        flight = self._time("second_flight_s")
        if t0 is None and t1 is not None and flight is not None:
            t0 = t1 - flight  # the leap's record gives the flight's length and its end
        if t0 is not None and t1 is not None:
            return t0, t1, "take-off to landing (trial record)"
        if self._has("sim_time_s", "sim_contacts"):
            w = A.longest_flight(self.arrays["sim_time_s"], self.arrays["sim_contacts"])
            if w is not None:
                return w[0], w[1], "longest stretch without ground contact (simulator)"
        return None

    def flight_fit(self) -> A.ProjectileFit | None:
        w, c = self.flight_window(), self.com()
        if w is None or c is None:
            return None
        return A.projectile_fit(c[0], c[1][:, 2], w[0], w[1])

    def robot_state(self):
        """The robot's COM path, pitch and their rates, from the source :meth:`com` picks. The
        rates are the ones the trial recorded with that source (the markers' own filtered
        rates, ``markers_vx`` ...; the simulator's exact ``sim_vx`` ...); only a trial without
        them is differentiated here (:func:`analysis.smooth_derivative`). ``rates`` says
        which."""
        c, p = self.com(), self.pitch()
        if c is None or p is None:
            return None
        t, com, src = c
        tp, pitch, _ = p
        inst = "markers" if src == MEASURED else "sim"
        names = [f"{inst}_vx", f"{inst}_vz", f"{inst}_pitch_rate"]
        if self._has(*names) and all(len(self.arrays[n]) == len(t) for n in names):
            vx, vz, rate = (self.arrays[n] for n in names)
            rates = ("the markers' own rates (Savitzky-Golay, 11 frames, quadratic)"
                     if inst == "markers" else "the simulator's exact velocities")
        else:
            vx, vz = A.smooth_derivative(t, com[:, 0]), A.smooth_derivative(t, com[:, 2])
            rate = A.smooth_derivative(tp, pitch)
            rates = (f"a Savitzky-Golay derivative, {1000 * A.SAVGOL_WINDOW_S:.0f} ms window, "
                     "cubic")
        return {"t": t, "x": com[:, 0], "z": com[:, 2], "vx": vx, "vz": vz,
                "pitch": np.interp(t, tp, pitch), "pitch_rate": np.interp(t, tp, rate),
                "source": src, "rates": rates}

    def model_state(self):
        names = ("model_time_s", "model_x", "model_z", "model_pitch", "model_vx", "model_vz",
                 "model_pitch_rate")
        if not self._has(*names):
            return None
        a = self.arrays
        return {"t": a["model_time_s"], "x": a["model_x"], "z": a["model_z"],
                "pitch": a["model_pitch"], "vx": a["model_vx"], "vz": a["model_vz"],
                "pitch_rate": a["model_pitch_rate"]}

    def model_grf(self):
        """The model's predicted ground reaction force on the whole robot (``model_grf_*``):
        t [s, trial clock], vertical, fore_aft [N]; None if the trial has none."""
        names = ("model_grf_time_s", "model_grf_vertical", "model_grf_fore_aft")
        if not self._has(*names):
            return None
        a = self.arrays
        return {"t": a[names[0]], "vertical": a[names[1]], "fore_aft": a[names[2]]}

    def mass(self) -> float:
        """The robot's mass [kg]: the trial's ``robot_mass`` (what it simulated), else the
        package's."""
        m = self.row.get("robot_mass")
        if isinstance(m, (int, float)) and math.isfinite(m):
            return float(m)
        from hexleap.params import default_params
        return default_params().body.mass

    def second_step_grf(self) -> dict | None:
        """What Fig. 12's force panels compare, on one clock: seconds from the robot's second
        touch-down P_C (``second_touchdown_s``), where the model's second step starts too
        (:func:`hexleap.lab.leap_kind.model_arrays` anchors it there). Keys: ``t_c`` [s,
        trial clock]; ``plate`` (t, force (k, 3)) and ``model`` (t, vertical, fore_aft),
        each None if the trial lacks it; ``robot_takeoff`` / ``model_takeoff`` [s from P_C];
        and, with the robot's take-off known, the vertical impulses over its second stance
        (from P_C - :data:`IMPULSE_MARGIN_S` to the take-off + that, flight at both ends):
        ``plate_impulse``, ``needed_impulse`` (m dvz + m g T of the robot's own COM,
        ``velocity_source``), ``model_impulse`` (its force's integral plus its touch-down
        impact's impulse, ``model_touchdown_impulse``). None without P_C or without any
        force."""
        t_c = self._time("second_touchdown_s")
        plate, model = self.plate(), self.model_grf()
        if t_c is None or (plate is None and model is None):
            return None
        out: dict[str, Any] = {"t_c": t_c, "plate": None, "model": None}
        if plate is not None:
            out["plate"] = (plate[0] - t_c, plate[1])
        if model is not None:
            out["model"] = (model["t"] - t_c, model["vertical"], model["fore_aft"])
        t_to = self._time("takeoff_s")
        out["robot_takeoff"] = None if t_to is None else t_to - t_c
        m_to = self._time("model_takeoff_second_t")
        out["model_takeoff"] = m_to
        if t_to is not None:
            t0, t1 = t_c - IMPULSE_MARGIN_S, t_to + IMPULSE_MARGIN_S
            for src, name in (("sim", "the simulator's whole-robot COM velocity"),
                              ("markers", "the markers' COM velocity")):
                if self._has(f"{src}_time_s", f"{src}_vz"):
                    out["needed_impulse"] = A.vertical_impulse_needed(
                        self.arrays[f"{src}_time_s"], self.arrays[f"{src}_vz"], self.mass(),
                        t0, t1)
                    out["velocity_source"] = name
                    break
            if plate is not None:
                out["plate_impulse"] = A.impulse(plate[0], plate[1][:, 2], t0, t1)
        jump = self.row.get("model_touchdown_impulse_second")
        out["model_touchdown_impulse"] = (float(jump) if isinstance(jump, (int, float))
                                          and math.isfinite(jump) else 0.0)
        if model is not None and m_to is not None:
            out["model_impulse"] = (A.impulse(model["t"], model["vertical"], t_c, t_c + m_to)
                                    + out["model_touchdown_impulse"])
        return out

    def takeoff_time(self):
        """(t, how) of the take-off the model and robot are compared at."""
        t = self._time("takeoff_s")
        if t is not None:
            return t, "the trial's take-off"
        m = self.model_state()
        if m is not None:
            t = A.ballistic_start(m["t"], m["vx"], m["vz"])
            if t is not None:
                return t, "where the model's trajectory becomes a free flight"
        return None

    def model_takeoff(self) -> dict[str, float] | None:
        """The model's own predicted take-off of the leap's second step, from the row (a leap
        trial's ``model_takeoff_second_*``): vx, vz [m/s], pitch [rad], z [m]."""
        keys = {"vx": "vx", "vz": "vz", "pitch": "pitch_deg", "z": "z"}
        vals = {k: self.row.get(f"model_takeoff_second_{v}") for k, v in keys.items()}
        if not all(isinstance(v, (int, float)) for v in vals.values()):
            return None
        vals["pitch"] = math.radians(vals["pitch"])
        return vals

    def takeoff_differences(self) -> dict[str, float] | None:
        """Model minus robot at take-off: vx, vz [m/s], pitch [deg], COM height [m]. The robot
        at its take-off (:meth:`takeoff_time`); the model at its own predicted take-off when
        the row has it (the paper compares the take-off states), else at the same instant."""
        r, m, to = self.robot_state(), self.model_state(), self.takeoff_time()
        if r is None or m is None or to is None:
            return None
        t = to[0]
        own = self.model_takeoff() if self._time("takeoff_s") is not None else None
        out = {}
        for key in ("vx", "vz", "pitch", "z"):
            k = 180 / math.pi if key == "pitch" else 1.0
            model = own[key] if own else A.value_at(m["t"], m[key], t)
            out[key] = k * (model - A.value_at(r["t"], r[key], t))
        return out

    def takeoff_comparison(self) -> str:
        """How :meth:`takeoff_differences` pairs the two take-offs (for the caption)."""
        to = self.takeoff_time()
        if to is None:
            return ""
        if self.model_takeoff() is not None and self._time("takeoff_s") is not None:
            return ("each at its own take-off: the robot at its last tick on the ground before "
                    "the second flight, the model at its predicted take-off")
        return to[1]


_SOURCE_WORDS = {"front, markers": "the front of the robot to the obstacle's near face, from the "
                                   "markers' rigid fit"}
"""Fig. 10's distance sources in words, for its caption."""


def why_not_cleared(row: dict) -> str:
    """A leap trial's reason for not clearing, from its record ("" if it cleared)."""
    if row.get("cleared") is True:
        return ""
    if row.get("failed"):
        return f"failed: {row.get('reason', '')}"
    why = []
    touched = row.get("touched_obstacle")
    if isinstance(touched, str) and touched not in ("", "[]"):
        why.append(f"touched {', '.join(json.loads(touched))}")
    if row.get("passed_in_flight") is False:
        why.append("a leg on the ground between the hurdle's faces (not passed in flight)")
    if row.get("landed_upright") is False:
        why.append("did not land upright")
    if row.get("note"):
        why.append(str(row["note"]))
    return "; ".join(why) or "–"


# -- helpers ------------------------------------------------------------------------------------


def load_paper_numbers(path: str | Path | None) -> tuple[dict[str, Any], str]:
    """The paper's numbers and, when they are missing, a note saying so. A file the user names
    must exist; the default (beside the repository) may be absent, e.g. in an install."""
    path = Path(path) if path else PAPER_NUMBERS
    try:
        with open(path, "rb") as fh:
            return tomllib.load(fh), ""
    except FileNotFoundError:
        if path != PAPER_NUMBERS:
            raise HexleapError(f"--paper-numbers {path} not found") from None
        return {}, (f"the paper's reported numbers were not found at the default {path}, so "
                    "every 'paper' column is empty (–). Give the file with `hexleap report DIR "
                    "--paper-numbers reported-numbers.toml` (or `hexleap lab run ... "
                    "--paper-numbers FILE`).")
    except tomllib.TOMLDecodeError as exc:
        raise HexleapError(f"{path} is not valid TOML: {exc}") from None


def _paper(paper: dict, section: str, key: str):
    v = paper.get(section, {}).get(key)
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _fmt(v: Any, digits: int = 3) -> str:
    if isinstance(v, bool) or v is None:
        return "–" if v is None else str(v)
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.{digits}g}"
    return str(v)


def _mean_std(values: list[float], digits: int = 3) -> str:
    v = np.array([x for x in values if math.isfinite(x)])
    if not len(v):
        return "–"
    return (f"{v.mean():.{digits}g} ± {v.std(ddof=1):.2g}" if len(v) > 1
            else f"{v[0]:.{digits}g}")


# -- the report -------------------------------------------------------------------------------


def write_report(results: str | Path, out: str | Path, paper_numbers: str | Path | None = None,
                 filmstrip: bool = True) -> tuple[Path, Path]:
    """Write ``report.html``, ``report.md`` and the figures into ``out``."""
    from hexleap.files import output_dir, write_text
    from hexleap.report import lab_figures as F

    store = ResultStore(results)
    if not Path(results).is_dir():
        raise HexleapError(f"results directory not found: {results}")
    manifest = store.manifest()
    finished = store.finished()
    if not finished:
        raise HexleapError(f"{results} holds no finished trials yet")
    out = output_dir(out, ("report.html", "report.md", *FIGURES))
    paper, paper_missing = load_paper_numbers(paper_numbers)
    rows = store.rows(finished)
    for name in FIGURES:  # a figure these trials cannot draw must not linger from a last run
        (out / name).unlink(missing_ok=True)
    chosen = {i for i, r in zip(finished, rows) if not r.get("failed")}
    chosen = set(sorted(chosen)[:MAX_TRIALS_LOADED])
    trials = [Trial(i, r, store.load(i).arrays) for i, r in zip(finished, rows) if i in chosen]
    doc = Document(f"Lab report: {manifest.get('config_name', Path(results).name)}")
    if paper_missing:
        doc.note(paper_missing, "Paper numbers missing")
    _summary(doc, manifest, rows, trials, paper, results)
    if any(r.get("lab_stop") == "trigger" for r in rows):
        from hexleap.lab.leap_kind import STOP_AFTER_TRIGGER_S
        doc.p(f"These leap trials stopped {STOP_AFTER_TRIGGER_S:g} s after the leap's trigger "
              "(lab.stop = \"trigger\"): they measure the approach, the stride regulation and "
              "d_j, not the leap itself, so no success rate of clearing and no flight.")
    ok = sum(not r.get("failed") for r in rows)
    if ok > len(trials):
        doc.p(f"The figures use the first {len(trials)} of the {ok} trials that did not fail; "
              "the tables use every trial.")

    doc.h("Stride regulation: distance to the obstacle (Fig. 10)")
    r10 = F.fig10_distance(trials, out / "fig10_distance.png")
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
    paper_dj = _paper(paper, "stride_regulation", "d_j_std")
    if len(r10["d_j"]) > 1:
        d = np.array(r10["d_j"])
        doc.table(["quantity", "these trials", "paper"],
                  [["d_j mean [m]", f"{d.mean():.3f}", "–"],
                   ["d_j std [m]", f"{d.std(ddof=1):.4f} (n = {len(d)})", _fmt(paper_dj)]])
        doc.glance.append(["spread of d_j [m] (std)", f"{d.std(ddof=1):.4f}", _fmt(paper_dj)])
    else:
        doc.note("d_j (where the leap starts) is not in these trials' records: they do not "
                 "leap, so its spread"
                 + (f" (paper: {paper_dj} m)" if paper_dj else "") + " cannot be compared.")

    _fig11(doc, F, trials, paper, out)
    _fig12(doc, F, trials, paper, out)
    if filmstrip:
        _fig13(doc, manifest, trials, out)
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
    doc.table(["key", "value"], [[k, _fmt(manifest.get(k))] for k in (
        "config_name", "config_path", "config_hash", "seed", "kind", "experiment_path",
        "hexleap_version", "git_revision", "mujoco_version", "python", "created_utc")])
    doc.p("The batch config:")
    doc.code(manifest.get("config_text", ""))
    html_path, md_path = out / "report.html", out / "report.md"
    write_text(html_path, doc.html())
    write_text(md_path, doc.markdown())
    return html_path, md_path


def _summary(doc, manifest, rows, trials, paper, results) -> None:
    from hexleap.report import lab_figures as F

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
    ps, pn = _paper(paper, "experiments", "success_rate"), _paper(paper, "experiments",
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
    if failed:
        doc.p("Failed trials:")
        doc.table(["trial", "reason"], [[r["trial"], r.get("reason", "")] for r in failed])
    summary = []
    for key in OUTCOMES:
        vals = [r[key] for r in rows if isinstance(r.get(key), (int, float))
                and not isinstance(r.get(key), bool) and not r.get("failed")]
        if vals:
            v = np.array(vals, float)
            summary.append([F.label(key), len(v), _mean_std(list(v)), _fmt(float(v.min())),
                            _fmt(float(v.max()))])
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


def _fig11(doc, F, trials, paper, out) -> None:
    doc.h("Repeatability and flight (Fig. 11)")
    r = F.fig11_com(trials, out / "fig11_com.png")
    if not r["drawn"]:
        doc.note("no COM trajectory in these trials (neither markers nor simulator state).")
        return
    src = r["source"]
    doc.figure("fig11_com.png", f"Left: COM height against forward position of every trial "
               f"(grey; from the {src}), their mean and ±1 standard deviation across trials in "
               f"{100 * A.BIN_M:.0f} cm bins of forward position"
               + ("; dotted: the mean P_A, P_C, P_E (touch-downs and landing)" if any(
                   isinstance(t.row.get("first_touchdown_s"), float) for t in trials) else "")
               + (". Middle: front and rear hip paths (the midpoints of the front and of the "
                  "rear hip axes), each trial thin, their mean bold" if r["hips"] else "")
               + (". Right: one trial's flight and its projectile fit (shaded: the flight)."
                  if r["fits"] else "."))
    if src != MEASURED:
        doc.note("markers: these trials carry no markers_com, so the COM shown is the "
                 "simulator's true state, without measurement noise.")
    profile = r["profile"]
    rows = []
    phases = [("first step (P_A to P_C)", "first_touchdown_s", "second_touchdown_s",
               "vertical_std", "first_step"),
              ("second step (P_C to P_E)", "second_touchdown_s", "landing_s", "vertical_std",
               "second_step")]
    split = all(isinstance(t.row.get(k), float) for t in trials for k in (
        "first_touchdown_s", "second_touchdown_s", "landing_s"))
    if split:
        for label, k0, k1, pk, sec in phases:
            x0 = np.nanmean([t.x_at(t.row[k0]) for t in trials])
            x1 = np.nanmean([t.x_at(t.row[k1]) for t in trials])
            rows.append(_rep_row(label, A.repeatability(profile, x0, x1),
                                 _paper(paper, sec, pk)))
            doc.glance.append([f"COM height spread, {label}",
                               f"{rows[-1][1]} mm ({rows[-1][3]} of the COM height)",
                               rows[-1][4]])
    else:
        rows.append(_rep_row("the whole common path (no leap phases recorded)",
                             A.repeatability(profile), None))
    doc.p(f"Repeatability: the standard deviation of the COM height across trials at the same "
          f"forward position ({100 * A.BIN_M:.0f} cm bins, only where every trial has a sample), "
          "averaged over the phase, as a percentage of the mean COM height."
          + (" Marker noise adds to it: a bin holds few samples." if src == MEASURED else
             " From the simulator's state: no measurement noise in it."))
    doc.table(["phase", "std [mm]", "COM height [m]", "% of COM height", "paper (std)"], rows)
    fits = r["fits"]
    p_r = _paper(paper, "second_step", "projectile_fit_R")
    if fits:
        rs = [f.r for _, f in fits]
        gs = [f.gravity for _, f in fits]
        how = fits[0][0].flight_window()[2]
        doc.glance.append(["flight against a projectile, R", _mean_std(rs, 5), _fmt(p_r, 5)])
        table = [["R (measured height vs fitted parabola)",
                  f"{_mean_std(rs, 5)} (n = {len(rs)})", _fmt(p_r, 5)],
                 ["gravity implied by the fit [m/s²]", _mean_std(gs, 3), f"{A.G} (true)"]]
        truth_of = [(t, A.projectile_fit(t.arrays["sim_time_s"], t.arrays["sim_com"][:, 2],
                                         f.t0, f.t1))
                    for t, f in fits if t._has("sim_time_s", "sim_com")]
        truth_of = [(t, f) for t, f in truth_of if f is not None]
        truth = [f for _, f in truth_of]
        if src == MEASURED and truth:
            table += [["check: R of the true whole-robot COM (simulator)",
                       f"{_mean_std([f.r for f in truth], 5)} (n = {len(truth)})", "–"],
                      ["check: its gravity from the fit [m/s²]",
                       _mean_std([f.gravity for f in truth], 3), f"{A.G} (true)"]]
        doc.table(["flight against a projectile", "these trials", "paper"], table)
        doc.p(f"Flight window: {how}; the fit is a least-squares parabola in time of the COM "
              f"height from the {src}, at least {1000 * A.MIN_FLIGHT_S:.0f} ms of flight."
              + (" The markers give a point fixed in the body (the robot's nominal COM in the "
                 "chassis frame); in flight the legs recirculate and the body pitches, so the "
                 "whole robot's COM moves within the body and the body-fixed point is not a "
                 "free projectile: the check rows fit the simulator's whole-robot COM over the "
                 "same window. " + _truth_note(truth_of)
                 if src == MEASURED and truth else ""))
    else:
        doc.note(f"no flight of at least {1000 * A.MIN_FLIGHT_S:.0f} ms in these trials, so "
                 "no projectile fit" + (f" (paper: R = {p_r})" if p_r else "") + ".")


def _truth_note(truth_of) -> str:
    """What the whole-robot COM's projectile fits say: a flight touched by nothing falls at
    g (tested); a touch of the obstacle inside the window is a force the parabola cannot
    know (the trial's touched_obstacle names it)."""
    def touched(t) -> bool:
        v = t.row.get("touched_obstacle")
        return isinstance(v, str) and v not in ("", "[]")

    free = [f.gravity for t, f in truth_of if not touched(t)]
    hit = [f.gravity for t, f in truth_of if touched(t)]
    parts = []
    if free:
        parts.append(f"in the {len(free)} flight(s) where nothing touched the obstacle that COM "
                     f"falls at {_mean_std(free, 3)} m/s²")
    if hit:
        parts.append(f"in the {len(hit)} where the robot touched it (in the window or not), "
                     f"at {_mean_std(hit, 3)} m/s²")
    return ("By the check rows, " + "; ".join(parts) + f" (g = {A.G}; docs/lab.md).")


def _rep_row(label: str, rep: A.Repeatability | None, paper_std: float | None) -> list[str]:
    p = f"{1000 * paper_std:.1f} mm" if paper_std is not None else "–"
    if rep is None:
        return [label, "–", "–", "–", p]
    return [label, f"{1000 * rep.std_m:.2f}", f"{rep.height_m:.3f}", f"{rep.percent:.2f} %", p]


def _fig12(doc, F, trials, paper, out) -> None:
    doc.h("Model against robot (Fig. 12)")
    with_model = [t for t in trials if t.model_state() is not None]
    if not with_model:
        doc.note("these trials carry no model prediction (model_* arrays), so the model "
                 "cannot be compared with the robot.")
        return
    r = F.fig12_model(with_model[0], out / "fig12_model.png")
    if r["drawn"]:
        grf = r["grf"]
        forces = ""
        if grf["drawn"]:
            forces = (" Bottom middle and right: the second step's vertical and fore-aft ground "
                      "reaction forces on the robot, both curves on one clock from the second "
                      "touch-down P_C (the robot's: the end of its first flight in the trial "
                      "record; the model's second step is started there, so the two "
                      "touch-downs coincide); dotted: the robot's (black) and the model's "
                      "(red) take-off. Robot (solid): the force plate, which weighs only the "
                      "legs standing on it. Model (dashed): the sum of its three legs' "
                      "forces (each of the second step's model legs stands for two real legs, "
                      "so the sum is all six legs) from the design file.")
            if not grf["model"]:
                forces += (" The design file records no forces (written before the planner "
                           "recorded them): re-run `hexleap plan leap --out`.")
        doc.figure("fig12_model.png", "The three-leg model's prediction (dashed) against the "
                   f"robot (from the {r['source']}; velocities and pitch rate: {r['rates']}): "
                   "top, forward and vertical velocity, pitch and pitch rate on the trial's "
                   "clock (each model step started at the robot's touch-down of that step); "
                   "bottom left, the COM path." + forces)
    other = sorted({str(t.row.get("leap_sequence")) for t in with_model
                    if t.row.get("model_design_is_sequence") is False})
    if other:
        design = with_model[0].row.get("model_design", "")
        doc.note(f"the robot ran the leap sequence {', '.join(other)} (relative to the "
                 f"experiment file), not the model's design {design}. The shipped sequence was "
                 "refined on the robot by optimisation (from an earlier model design), and "
                 "its knots differ from this design's (docs/leap.md). So every model-robot "
                 "difference in this section measures the refinement plus the model's error, "
                 "not the model's error alone (the paper's comparison runs the model's own "
                 "leap). Trials of "
                 "experiments/hurdle_model_sequence.toml run the design's own sequence.",
                 "Not the same leap")
    if r["drawn"]:
        _fig12_force_table(doc, with_model, r["grf"])
    diffs = [d for t in with_model for d in [t.takeoff_differences()] if d is not None]
    if not diffs:
        doc.note("no take-off instant in these trials, so no take-off differences.")
        return
    mv = "model_vs_robot"
    rows = [["forward velocity vx [m/s]", _mean_std([d["vx"] for d in diffs]),
             _fmt(_paper(paper, mv, "final_velocity_difference"))],
            ["vertical velocity vz [m/s]", _mean_std([d["vz"] for d in diffs]),
             _fmt(_paper(paper, mv, "final_velocity_difference"))],
            ["pitch [deg]", _mean_std([d["pitch"] for d in diffs]),
             _fmt(_paper(paper, mv, "pitch_difference_deg"))],
            ["COM height [m]", _mean_std([d["z"] for d in diffs]),
             _fmt(_paper(paper, mv, "vertical_com_difference"))]]
    doc.p(f"Model minus robot at take-off ({with_model[0].takeoff_comparison()}), mean ± std over "
          f"{len(diffs)} trials, beside the paper's stated model-robot differences (magnitudes: "
          "'around 0.1 m/s', '3 deg', 'within 0.01 m').")
    doc.table(["at take-off", "model − robot (these trials)", "paper (magnitude)"], rows)
    which = " (the model's design vs the robot's other sequence)" if other else ""
    doc.glance.extend([[f"model − robot at take-off{which}, {r[0]}", r[1], r[2]]
                       for r in rows])


def _percent(shares: list[float]) -> str:
    v = 100 * np.array(shares, float)
    return (f"{v.mean():.0f} ± {v.std(ddof=1):.0f} %, {v.min():.0f}–{v.max():.0f} %"
            if len(v) > 1 else f"{v[0]:.0f} %")


def _fig12_force_table(doc, trials, drawn: dict) -> None:
    """The second step's forces over the trials: stance time, peak vertical force, vertical
    impulse (what the robot's own momentum change needs, what the plate saw, what the model
    predicts)."""
    if not drawn.get("drawn"):
        return
    g = [x for t in trials for x in [t.second_step_grf()] if x is not None]
    rows = []

    def peak(series, t0, t1):
        if series is None:
            return math.nan
        t, f = series
        s = (t >= t0) & (t <= t1) & np.isfinite(f)
        return float(f[s].max()) if s.any() else math.nan

    stance = [x["robot_takeoff"] for x in g if x["robot_takeoff"] is not None]
    model_stance = [x["model_takeoff"] for x in g if x["model_takeoff"] is not None]
    rows.append(["second stance, P_C to take-off [ms]",
                 _mean_std([1e3 * v for v in stance]), _mean_std([1e3 * v for v in
                                                                  model_stance])])
    plate_peak = [peak((x["plate"][0], x["plate"][1][:, 2]), 0.0, x["robot_takeoff"])
                  for x in g if x["plate"] is not None and x["robot_takeoff"] is not None]
    model_peak = [peak(x["model"][:2], 0.0, x["model_takeoff"]) for x in g
                  if x["model"] is not None and x["model_takeoff"] is not None]
    rows.append(["peak vertical force [N] (robot: on the plate)", _mean_std(plate_peak),
                 _mean_std(model_peak)])
    needed = [x["needed_impulse"] for x in g if "needed_impulse" in x]
    rows.append(["vertical impulse the stance needs, m Δvz + m g T [N s]", _mean_std(needed),
                 _mean_std([x["model_impulse"] for x in g if "model_impulse" in x])])
    seen = [(x["plate_impulse"], x["needed_impulse"]) for x in g
            if "plate_impulse" in x and "needed_impulse" in x]
    if seen:
        rows.append(["vertical impulse on the force plate [N s] (share of the robot's need)",
                     f"{_mean_std([p for p, _ in seen])} ({_percent([p / n for p, n in seen])})",
                     "–"])
    doc.p(f"The second step's forces over {len(g)} trials (mean ± std; robot: from P_C to its "
          f"last tick on the ground; the impulse windows reach {1000 * IMPULSE_MARGIN_S:.0f} ms "
          "beyond P_C and the take-off, in a leap into the flights, where only gravity "
          "acts). The robot's need is "
          f"its own COM's momentum change ({g[0].get('velocity_source', '–')}) and gravity's "
          "impulse: what a plate under every leg would read (it counts every force on the "
          "robot: a touch of the hurdle too). The model's is the time integral "
          "of its predicted force over its stance plus the impulse of its touch-down impact "
          "(its held legs meet the ground plastically: "
          f"{_mean_std([x['model_touchdown_impulse'] for x in g])} N s, at P_C, drawn as "
          "no force).")
    doc.table(["second step", "robot", "model (its design)"], rows)
    doc.glance.append(["second stance's vertical impulse [N s], robot (m Δvz + m g T) / model",
                       f"{rows[2][1]} / {rows[2][2]}", "–"])
    if seen:
        doc.glance.append(["share of it the force plate weighed",
                           _percent([p / n for p, n in seen]), "–"])
    if drawn.get("plate_sees") is False:
        doc.note("the force plate saw no contact in the second step of the trial drawn: the "
                 "figure shows only the model's forces.", "Force plate")
    elif seen and min(p / n for p, n in seen) < PLATE_SHARE_WHOLE:
        doc.note(f"the force plate does not carry the whole second step in every trial "
                 f"(as little as {100 * min(p / n for p, n in seen):.0f} % of the vertical "
                 "impulse the robot's momentum change needs): some legs stand off it. The "
                 "robot's curve is then a part of its ground reaction force, not all of it.",
                 "Force plate")


def _fig13(doc, manifest, trials, out) -> None:
    from hexleap.lab.batch_config import batch_config_from_dict
    from hexleap.lab.kinds import TRIAL_KINDS

    doc.h("Filmstrip (Fig. 13)")
    pick = [t for t in trials if "sim_qpos" in t.arrays and t.row.get("cleared", True)] or \
        [t for t in trials if "sim_qpos" in t.arrays]
    if not pick:
        doc.note("no trial recorded sim_qpos, so no trial can be re-posed for rendering.")
        return
    trial = pick[0]
    try:
        text = manifest["config_text"]
        cfg = batch_config_from_dict(tomllib.loads(text), Path(manifest["config_path"]), text)
        if cfg.config_hash != manifest["config_hash"]:
            raise HexleapError("the config or its experiment file changed since the batch ran")
        kind = TRIAL_KINDS[cfg.kind]
        if kind.build_model is None:
            raise HexleapError(f"trial kind {cfg.kind!r} has no scene builder")
        model = kind.build_model(cfg.spec(trial.index))
    except (HexleapError, OSError, KeyError, tomllib.TOMLDecodeError) as exc:
        doc.note(f"trial {trial.index}'s scene could not be rebuilt to render it: {exc}",
                 "Not drawn")
        return
    t = trial.arrays["sim_time_s"]
    w = (trial._time("first_touchdown_s"), trial._time("landing_s"))
    if w[0] is not None and w[1] is not None:
        t0, t1, what = w[0] - 0.1, w[1] + 0.1, "the leap, from 0.1 s before P_A to after P_E"
    else:  # one gait period (two strides) at the end of the run
        from hexleap.control import GaitParams  # the default clock's, if the row does not say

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


def _trial_table(doc, rows) -> None:
    doc.h("Trials")
    drawn = sorted({k for r in rows for k in r if "." in k})
    keys = ["trial", "seed", "start_distance", *drawn,
            *[o for o in OUTCOMES if any(o in r for r in rows)], "failed"]
    leap = any(isinstance(r.get("cleared"), bool) for r in rows)
    doc.table(keys + (["why not cleared"] if leap else []),
              [[_fmt(r.get(k), 4) for k in keys] + ([why_not_cleared(r)] if leap else [])
               for r in rows])
