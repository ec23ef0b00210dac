"""One finished trial of a batch as the report reads it: its row and arrays, with the measured
source preferred (markers over the simulator's true state) and the derived quantities the
figures and tables compare (take-off states, the second step's forces and impulses).

What a trial row may carry (all optional; the leap runner provides them): ``cleared`` (bool),
``d_j`` [m], ``first_touchdown_s`` / ``second_touchdown_s`` / ``landing_s`` (P_A, P_C, P_E on
the trial clock), ``first_takeoff_s`` / ``second_takeoff_s`` (each step's take-off),
``first_step_distance``, ``second_step_distance``, ``landing_pitch_deg``,
``second_flight_s``. Arrays follow
:mod:`hexleap.lab.trial`.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hexleap.lab import analysis as A
from hexleap.lab.replay import QUANTITIES, STEPS
from hexleap.params import default_params

MEASURED, TRUTH = "markers", "simulator state, no markers in these trials"
IMPULSE_MARGIN_S = 0.005
"""The second stance's impulse window reaches this far into the flights on either side [s]:
in flight the robot's momentum changes by gravity alone, so the window need not hit the
contacts' exact first and last instants."""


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
        t0, t1 = self._time("second_takeoff_s"), self._time("landing_s")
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

    def robot_truth(self):
        """The robot's true state (the simulator's: whole-robot COM, its exact velocity,
        pitch and pitch rate) in :meth:`robot_state`'s keys, or None without it: what a model
        is compared with (a statement about the model, not about the instruments)."""
        names = ("sim_time_s", "sim_com", "sim_vx", "sim_vz", "sim_pitch", "sim_pitch_rate")
        if not self._has(*names):
            return None
        a = self.arrays
        return {"t": a["sim_time_s"], "x": a["sim_com"][:, 0], "z": a["sim_com"][:, 2],
                "vx": a["sim_vx"], "vz": a["sim_vz"], "pitch": a["sim_pitch"],
                "pitch_rate": a["sim_pitch_rate"], "source": "the simulator's state",
                "rates": "the simulator's exact velocities"}

    def robot_takeoff_state(self, step: str) -> dict[str, float] | None:
        """The robot at ``step``'s take-off from the trial record (the simulator's state at
        the take-off's physics step): t [s], vx, vz [m/s], pitch [rad], z [m]."""
        keys = {"vx": "vx", "vz": "vz", "pitch": "pitch_deg", "z": "z"}
        vals = {k: self.row.get(f"robot_takeoff_{step}_{v}") for k, v in keys.items()}
        vals["t"] = self._time(f"{step}_takeoff_s")
        if not all(isinstance(v, (int, float)) for v in vals.values()):
            return None
        vals["pitch"] = math.radians(vals["pitch"])
        return vals

    def replay_state(self):
        """The sagittal model's replay of this leap (``replay_*``: both steps from the robot's
        own state, a NaN row between them) in :meth:`robot_state`'s keys plus the floor's
        force on it (``grf_vertical``, ``grf_fore_aft`` [N]), or None."""
        names = ("replay_time_s", "replay_x", "replay_z", "replay_vx", "replay_vz",
                 "replay_pitch", "replay_pitch_rate")
        if not self._has(*names):
            return None
        a = self.arrays
        out = {k: a[f"replay_{k}"] for k in ("x", "z", "vx", "vz", "pitch", "pitch_rate")}
        out["t"] = a["replay_time_s"]
        for k in ("grf_vertical", "grf_fore_aft"):
            if self._has(f"replay_{k}"):
                out[k] = a[f"replay_{k}"]
        return out

    def replay_errors(self) -> dict[str, dict[str, float]] | None:
        """|model - robot| at each take-off of the trial's replay (its row's
        ``replay_error_<step>_<quantity>``), None when the trial has no complete replay."""
        out: dict[str, dict[str, float]] = {}
        for step in STEPS:
            vals = {q: self.row.get(f"replay_error_{step}_{q}") for q in QUANTITIES}
            if not all(isinstance(v, (int, float)) and math.isfinite(v) for v in vals.values()):
                return None
            out[step] = {q: float(v) for q, v in vals.items()}
        return out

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
        t_to = self._time("second_takeoff_s")
        out["robot_takeoff"] = None if t_to is None else t_to - t_c
        m_to = self._time("design_takeoff_second_t")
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
        t = self._time("second_takeoff_s")
        if t is not None:
            return t, "the trial's take-off"
        m = self.model_state()
        if m is not None:
            t = A.ballistic_start(m["t"], m["vx"], m["vz"])
            if t is not None:
                return t, "where the model's trajectory becomes a free flight"
        return None

    def design_takeoff(self) -> dict[str, float] | None:
        """The design's own predicted take-off of the leap's second step, from the row (a leap
        trial's ``design_takeoff_second_*``): vx, vz [m/s], pitch [rad], z [m]."""
        keys = {"vx": "vx", "vz": "vz", "pitch": "pitch_deg", "z": "z"}
        vals = {k: self.row.get(f"design_takeoff_second_{v}") for k, v in keys.items()}
        if not all(isinstance(v, (int, float)) for v in vals.values()):
            return None
        vals["pitch"] = math.radians(vals["pitch"])
        return vals

    def takeoff_differences(self) -> dict[str, float] | None:
        """The design minus the robot at the second take-off: vx, vz [m/s], pitch [deg], COM
        height [m]. The robot at its take-off: the record's state there (the simulator's, at
        the take-off's physics step) when the row has it, else its curve
        (:meth:`robot_state`) at :meth:`takeoff_time`; the model at its own predicted
        take-off when the row has it (the paper compares the take-off states), else at the
        same instant."""
        r, m, to = self.robot_state(), self.model_state(), self.takeoff_time()
        if r is None or m is None or to is None:
            return None
        t = to[0]
        own = self.design_takeoff() if self._time("second_takeoff_s") is not None else None
        at = self.robot_takeoff_state("second")
        out = {}
        for key in ("vx", "vz", "pitch", "z"):
            k = 180 / math.pi if key == "pitch" else 1.0
            model = own[key] if own else A.value_at(m["t"], m[key], t)
            robot = at[key] if at else A.value_at(r["t"], r[key], t)
            out[key] = k * (model - robot)
        return out

    def takeoff_comparison(self) -> str:
        """How :meth:`takeoff_differences` pairs the two take-offs (for the caption)."""
        to = self.takeoff_time()
        if to is None:
            return ""
        if self.design_takeoff() is not None and self._time("second_takeoff_s") is not None:
            robot = ("the simulator's state at its last physics step on the ground before the "
                     "second flight" if self.robot_takeoff_state("second") else
                     "its last sample on the ground before the second flight")
            return (f"each at its own take-off: the robot ({robot}), the design at its "
                    "predicted take-off")
        return to[1]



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
