"""The report's model-against-robot section (the paper's Fig. 12): the sagittal model's replay
of each trial's own leap and the three-leg model's design beside the robot's leap, the replay's
|model - robot| at both take-offs against the paper's tolerance, the design's take-off
differences (another leap, labelled so), and the second step's forces and impulses."""

from __future__ import annotations

import math

import numpy as np

from hexleap.errors import HexleapError
from hexleap.lab.replay import QUANTITIES, STEPS, tolerance
from hexleap.model.sagittal.settings import read_identified
from hexleap.report import lab_figures as F
from hexleap.report.document import Document
from hexleap.report.formatting import fmt, mean_std, percent
from hexleap.report.paper_numbers import paper_value
from hexleap.report.trial_view import IMPULSE_MARGIN_S, Trial

PLATE_SHARE_WHOLE = 0.95
"""A plate that saw at least this share of a stance's needed vertical impulse is taken to
have seen all of it (the margin: the velocity samples' interpolation at the window's ends)."""


def model_vs_robot_section(doc: Document, trials: list[Trial], paper: dict, out) -> None:
    """Fig. 12: the model against the robot, with the paper's tolerance: the sagittal model's
    replay of each trial's own leap (its error), and the design the leap came from."""
    doc.h("Model against robot (Fig. 12)")
    with_replay = [t for t in trials if t.replay_errors() is not None]
    with_design = [t for t in trials if t.model_state() is not None]
    if not with_replay and not with_design:
        doc.note("these trials carry no model replay (replay_* arrays) and no model "
                 "prediction (model_* arrays), so the model cannot be compared with the "
                 "robot.")
        return
    drawn = next((t for t in trials if t.replay_state() is not None
                  and t.model_state() is not None), (with_replay or with_design)[0])
    r = F.fig12_model(drawn, out / "fig12_model.png", paper)
    if r["drawn"]:
        _fig12_caption(doc, r)
    if with_replay:
        _replay_table(doc, trials, with_replay, paper)
    else:
        doc.note("these trials carry no replay of the sagittal model (replay_* row keys: "
                 "trials run before the lab replayed them, or without their full state); "
                 "`hexleap lab replay DIR` replays them from their stored state.",
                 "No replay")
    other = sorted({str(t.row.get("leap_sequence")) for t in with_design
                    if t.row.get("model_design_is_sequence") is False})
    if other:
        design = with_design[0].row.get("model_design", "")
        doc.note(f"the robot ran the leap sequence {', '.join(other)} (relative to the "
                 f"experiment file), not the model's design {design}: a sequence refined "
                 "on the robot by optimisation (as the ditch's is) has knots of its own "
                 "(docs/leap.md). So every design-robot "
                 "difference in this section measures the refinement plus the model's error, "
                 "not the model's error alone; the replay above is the model's error alone "
                 "(the paper's comparison runs the model's own leap). To run the design's own "
                 "sequence, write it with `hexleap plan leap --sequence FILE.json` and name it "
                 "as [leap] sequence in a config with base = \"hurdle.toml\".",
                 "The design is not the leap the robot ran")
    if r["drawn"] and with_design:
        _fig12_force_table(doc, with_design, r["grf"])
    diffs = [d for t in with_design for d in [t.takeoff_differences()] if d is not None]
    if not diffs:
        if with_design:
            doc.note("no take-off instant in these trials, so no design-robot take-off "
                     "differences.")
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
    doc.p(f"The design against the robot: the three-leg model's design minus the robot at the "
          f"second take-off ({with_design[0].takeoff_comparison()}), mean ± std over "
          f"{len(diffs)} trials, beside the paper's stated model-robot differences "
          "(magnitudes: 'around 0.1 m/s', '3 deg', 'within 0.01 m')."
          + (" Not the model's error: the design is another leap than the one the robot ran."
             if other else ""))
    doc.table(["at the second take-off", "design − robot (these trials)",
               "paper (magnitude)"], rows)
    which = " (another leap)" if other else ""
    doc.glance.extend([[f"design − robot at the second take-off{which}, {r[0]}", r[1], r[2]]
                       for r in rows])


def _fig12_caption(doc: Document, r: dict) -> None:
    grf = r["grf"]
    forces = ""
    if grf["drawn"]:
        forces = (" Bottom middle and right: the second step's vertical and fore-aft ground "
                  "reaction forces on the robot, on one clock from the second touch-down P_C; "
                  "dotted: the robot's (black), the replay's (green) and the design's (red) "
                  "take-off. Robot (black): the force plate, which weighs only the legs "
                  "standing on it. Replay (green): the floor's whole force on the sagittal "
                  "model (every leg and the shell), mean over each tick. Design (red, dashed): "
                  "the sum of its three legs' forces (each of the second step's model legs "
                  "stands for two real legs), from the design file, its second step started "
                  "at P_C.")
        if not grf["model"]:
            forces += (" The design file records no forces (written before the planner "
                       "recorded them): re-run `hexleap plan leap --out`.")
    models = []
    if r.get("replay"):
        models.append("the sagittal model's replay of this very leap (green: each step started "
                      "from the robot's own state, at the trigger and at the last tick before "
                      "the second touch-down, driven by the robot's own leap control)")
    if r.get("design"):
        models.append("the three-leg model's design (red, dashed: each step started at the "
                      "robot's touch-down of that step)")
    doc.figure("fig12_model.png", f"The robot ({r['source']}; {r['rates']}) against "
               + " and ".join(models) + ": top, forward and vertical velocity, pitch and pitch "
               "rate on the trial's clock; bottom left, the COM path. Purple: the paper's "
               "model-robot tolerance about the robot's state at each take-off." + forces)


def _replay_table(doc: Document, trials: list[Trial], with_replay: list[Trial],
                  paper: dict) -> None:
    """The replay's |model - robot| at both take-offs over the trials, beside the paper's
    tolerance; which parameters the model replayed with and what it was identified on."""
    try:
        tol = tolerance(paper)
    except HexleapError:
        tol = {q: None for q in QUANTITIES}
    errors = [t.replay_errors() for t in with_replay]
    names = {"vx_m_s": ("COM forward velocity vx [m/s]", 3),
             "vz_m_s": ("COM vertical velocity vz [m/s]", 3), "pitch_deg": ("pitch [deg]", 2),
             "z_m": ("COM height [m]", 4), "stance_s": ("stance time [ms]", 1)}
    rows = []
    for q in QUANTITIES:
        name, dec = names[q]
        k = 1000.0 if q == "stance_s" else 1.0
        cells = []
        for step in STEPS:
            v = np.array([e[step][q] for e in errors]) * k
            cells.append(f"{np.median(v):.{dec}f} ({v.max():.{dec}f})")
        limit = tol[q]
        cells.append("–" if limit is None else f"{k * limit:.{dec}f}"
                     + (" (ours; the paper gives none)" if q == "stance_s" else ""))
        rows.append([name, *cells])
    skipped = [t for t in trials if t not in with_replay and t.row.get("replay_reason")]
    frictions = sorted({(t.row.get("replay_friction_first_step"),
                         t.row.get("replay_friction_second_step")) for t in with_replay},
                       key=str)
    used = "; ".join(f"friction_first_step {a}, friction_second_step {b}"
                     for a, b in frictions)
    ident = read_identified().get("identification", {})
    fitted = {(int(x["seed"]), round(float(x["start_distance"]), 9))
              for x in ident.get("trials", [])}
    own = [t.index for t in with_replay
           if (t.row.get("seed"), round(float(t.row.get("start_distance", math.nan)), 9))
           in fitted]
    doc.p(f"The model's replay against the robot: the sagittal model (hexleap.model.sagittal) "
          f"replays each trial's own leap from the robot's state, step by step, with the "
          f"robot's control, and is compared at each take-off (the last physics state on the "
          f"ground; stance time from the stance's start). Median (worst) |model − robot| over "
          f"{len(with_replay)} trials, beside the paper's tolerance. The model replayed with "
          f"[sagittal] {used or '–'} (identified on batch {ident.get('batch', '?')!r}, "
          f"{len(fitted)} trials; `hexleap lab replay DIR` replays with the current "
          "parameters).")
    doc.table(["|model − robot| (replay)", "first take-off", "second take-off",
               "paper's tolerance"], rows)
    if own:
        doc.note(f"{len(own)} of these {len(with_replay)} trials (trials "
                 f"{', '.join(map(str, own))}) are ones the model was identified on: for them "
                 "this is not a held-out judgement.", "Training trials")
    if skipped:
        doc.note("not replayed: " + "; ".join(f"trial {t.index}: {t.row['replay_reason']}"
                                             for t in skipped), "Replay")
    for k, q in enumerate(QUANTITIES):
        doc.glance.append([f"model replay − robot at the first / second take-off, median (worst) |·|, "
                           f"{names[q][0]}", f"{rows[k][1]} / {rows[k][2]}", rows[k][3]])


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
          f"take-off, its last physics state on the ground; the impulse windows reach {1000 * IMPULSE_MARGIN_S:.0f} ms "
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
