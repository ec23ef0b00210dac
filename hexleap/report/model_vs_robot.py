"""The report's model-against-robot section (the paper's Fig. 12): the model's prediction beside
the robot's measured leap, the take-off differences against the paper's tolerance, and the
second step's forces and impulses."""

from __future__ import annotations

import math

import numpy as np

from hexleap.report import lab_figures as F
from hexleap.report.document import Document
from hexleap.report.formatting import fmt, mean_std, percent
from hexleap.report.paper_numbers import paper_value
from hexleap.report.trial_view import IMPULSE_MARGIN_S, Trial

PLATE_SHARE_WHOLE = 0.95
"""A plate that saw at least this share of a stance's needed vertical impulse is taken to
have seen all of it (the margin: the velocity samples' interpolation at the window's ends)."""


def model_vs_robot_section(doc: Document, trials: list[Trial], paper: dict, out) -> None:
    """Fig. 12: the model against the robot, with the paper's tolerance."""
    doc.h("Model against robot (Fig. 12)")
    with_model = [t for t in trials if t.model_state() is not None]
    if not with_model:
        doc.note("these trials carry no model prediction (model_* arrays), so the model "
                 "cannot be compared with the robot.")
        return
    r = F.fig12_model(with_model[0], out / "fig12_model.png", paper)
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
                 "leap). To run the design's own sequence, write it with `hexleap plan leap "
                 "--sequence FILE.json` and name it as [leap] sequence in a config with "
                 "base = \"hurdle.toml\".",
                 "Not the same leap")
    if r["drawn"]:
        _fig12_force_table(doc, with_model, r["grf"])
    diffs = [d for t in with_model for d in [t.takeoff_differences()] if d is not None]
    if not diffs:
        doc.note("no take-off instant in these trials, so no take-off differences.")
        return
    mv = "model_vs_robot"
    rows = [["forward velocity vx [m/s]", mean_std([d["vx"] for d in diffs]),
             fmt(paper_value(paper, mv, "final_velocity_difference"))],
            ["vertical velocity vz [m/s]", mean_std([d["vz"] for d in diffs]),
             fmt(paper_value(paper, mv, "final_velocity_difference"))],
            ["pitch [deg]", mean_std([d["pitch"] for d in diffs]),
             fmt(paper_value(paper, mv, "pitch_difference_deg"))],
            ["COM height [m]", mean_std([d["z"] for d in diffs]),
             fmt(paper_value(paper, mv, "vertical_com_difference"))]]
    doc.p(f"Model minus robot at take-off ({with_model[0].takeoff_comparison()}), mean ± std over "
          f"{len(diffs)} trials, beside the paper's stated model-robot differences (magnitudes: "
          "'around 0.1 m/s', '3 deg', 'within 0.01 m').")
    doc.table(["at take-off", "model − robot (these trials)", "paper (magnitude)"], rows)
    which = " (the model's design vs the robot's other sequence)" if other else ""
    doc.glance.extend([[f"model − robot at take-off{which}, {r[0]}", r[1], r[2]]
                       for r in rows])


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
                 mean_std([1e3 * v for v in stance]), mean_std([1e3 * v for v in
                                                                  model_stance])])
    plate_peak = [peak((x["plate"][0], x["plate"][1][:, 2]), 0.0, x["robot_takeoff"])
                  for x in g if x["plate"] is not None and x["robot_takeoff"] is not None]
    model_peak = [peak(x["model"][:2], 0.0, x["model_takeoff"]) for x in g
                  if x["model"] is not None and x["model_takeoff"] is not None]
    rows.append(["peak vertical force [N] (robot: on the plate)", mean_std(plate_peak),
                 mean_std(model_peak)])
    needed = [x["needed_impulse"] for x in g if "needed_impulse" in x]
    rows.append(["vertical impulse the stance needs, m Δvz + m g T [N s]", mean_std(needed),
                 mean_std([x["model_impulse"] for x in g if "model_impulse" in x])])
    seen = [(x["plate_impulse"], x["needed_impulse"]) for x in g
            if "plate_impulse" in x and "needed_impulse" in x]
    if seen:
        rows.append(["vertical impulse on the force plate [N s] (share of the robot's need)",
                     f"{mean_std([p for p, _ in seen])} ({percent([p / n for p, n in seen])})",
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
          f"{mean_std([x['model_touchdown_impulse'] for x in g])} N s, at P_C, drawn as "
          "no force).")
    doc.table(["second step", "robot", "model (its design)"], rows)
    doc.glance.append(["second stance's vertical impulse [N s], robot (m Δvz + m g T) / model",
                       f"{rows[2][1]} / {rows[2][2]}", "–"])
    if seen:
        doc.glance.append(["share of it the force plate weighed",
                           percent([p / n for p, n in seen]), "–"])
    if drawn.get("plate_sees") is False:
        doc.note("the force plate saw no contact in the second step of the trial drawn: the "
                 "figure shows only the model's forces.", "Force plate")
    elif seen and min(p / n for p, n in seen) < PLATE_SHARE_WHOLE:
        doc.note(f"the force plate does not carry the whole second step in every trial "
                 f"(as little as {100 * min(p / n for p, n in seen):.0f} % of the vertical "
                 "impulse the robot's momentum change needs): some legs stand off it. The "
                 "robot's curve is then a part of its ground reaction force, not all of it.",
                 "Force plate")
