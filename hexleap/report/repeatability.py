"""The report's repeatability section (the paper's Fig. 11): COM paths across trials, their
spread as a share of the COM height, and the second flight against a projectile."""

from __future__ import annotations

import numpy as np

from hexleap.lab import analysis as A
from hexleap.report import lab_figures as F
from hexleap.report.document import Document
from hexleap.report.formatting import fmt, mean_std
from hexleap.report.paper_numbers import paper_value
from hexleap.report.trial_view import MEASURED, Trial


def repeatability_section(doc: Document, trials: list[Trial], paper: dict, out) -> None:
    """Fig. 11: COM paths, their spread by phase, and the flight's projectile fit."""
    doc.h("Repeatability and flight (Fig. 11)")
    r = F.fig11_com(trials, out / "fig11_com.png", paper)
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
                                 paper_value(paper, sec, pk)))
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
    p_r = paper_value(paper, "second_step", "projectile_fit_R")
    if fits:
        rs = [f.r for _, f in fits]
        gs = [f.gravity for _, f in fits]
        how = fits[0][0].flight_window()[2]
        doc.glance.append(["flight against a projectile, R", mean_std(rs, 5), fmt(p_r, 5)])
        table = [["R (measured height vs fitted parabola)",
                  f"{mean_std(rs, 5)} (n = {len(rs)})", fmt(p_r, 5)],
                 ["gravity implied by the fit [m/s²]", mean_std(gs, 3), f"{A.G} (true)"]]
        truth_of = [(t, A.projectile_fit(t.arrays["sim_time_s"], t.arrays["sim_com"][:, 2],
                                         f.t0, f.t1))
                    for t, f in fits if t._has("sim_time_s", "sim_com")]
        truth_of = [(t, f) for t, f in truth_of if f is not None]
        truth = [f for _, f in truth_of]
        if src == MEASURED and truth:
            table += [["check: R of the true whole-robot COM (simulator)",
                       f"{mean_std([f.r for f in truth], 5)} (n = {len(truth)})", "–"],
                      ["check: its gravity from the fit [m/s²]",
                       mean_std([f.gravity for f in truth], 3), f"{A.G} (true)"]]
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
                     f"falls at {mean_std(free, 3)} m/s²")
    if hit:
        parts.append(f"in the {len(hit)} where the robot touched it (in the window or not), "
                     f"at {mean_std(hit, 3)} m/s²")
    return ("By the check rows, " + "; ".join(parts) + f" (g = {A.G}; docs/lab.md).")


def _rep_row(label: str, rep: A.Repeatability | None, paper_std: float | None) -> list[str]:
    p = f"{1000 * paper_std:.1f} mm" if paper_std is not None else "–"
    if rep is None:
        return [label, "–", "–", "–", p]
    return [label, f"{1000 * rep.std_m:.2f}", f"{rep.height_m:.3f}", f"{rep.percent:.2f} %", p]
