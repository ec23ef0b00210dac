"""Run the sagittal model: from a state at a trial time, under a control, to a stop.

:func:`simulate` is the public run: one compiled loop
(:func:`hexleap.model.sagittal.integrator.run`) from the start to the stop, Python only before
and after. It returns a :class:`SagittalRun`: the trajectory at the control ticks
(:class:`Trajectory`), each leg's contact intervals, every flight (:class:`Flight`: at least
:data:`hexleap.model.flight.MIN_FLIGHT_S` with no robot geom on the floor, at physics-step
resolution, with its take-off state), and the obstacle clearance (the smallest
robot-obstacle distance over the run, negative: penetration, capped as the robot's trial caps
it).

Times are trial times: control ticks fall at whole multiples of the control period, as on the
robot, so a run may start between two ticks (a stance's first physics step); the voltage of the
tick in progress is then ``voltage0`` (the robot's, when replaying it) or the control's value
at the start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hexleap.errors import HexleapError
import hexleap.model.sagittal.integrator as it
from hexleap.model.sagittal.contact import N_O, O_ON, O_TOP, O_X0, O_X1
from hexleap.model.sagittal.control import (CONSTANT_VOLTAGE, MOTORS_OFF, PD_TABLE, Control,
                                            check_control)
from hexleap.model.sagittal.state import SagittalState
from hexleap.model.sagittal.structure import SagittalModel
from hexleap.robot.scenes import CLEARANCE_CAP_M, HURDLE_DEPTH_M, HURDLE_HEIGHT_M

MAX_FLIGHTS = 64
"""Flights a run can report (a leap has two, its landing bounces a few more)."""
_STOP_NAMES = {it.STOP_TIME: "time", it.STOP_AFTER_TAKEOFF: "after_takeoff",
               it.STOP_LANDING: "landing", it.STOP_DIVERGED: "diverged"}


@dataclass(frozen=True)
class Obstacle:
    """A box on the floor across the runway (the hurdle): near face at ``x`` [m]. A ``ghost``
    is measured but not touched: the robot passes through it, and the run's clearance is the
    signed distance of that unhindered leap (how deep it would go in), a measure that keeps
    falling as a leap gets worse, where a real touch stops the robot near zero."""

    x: float
    height: float = HURDLE_HEIGHT_M
    depth: float = HURDLE_DEPTH_M
    ghost: bool = False

    def array(self) -> np.ndarray:
        a = np.zeros(N_O)
        a[O_ON] = 2.0 if self.ghost else 1.0
        a[O_X0], a[O_X1], a[O_TOP] = self.x, self.x + self.depth, self.height
        return a


@dataclass(frozen=True)
class Stop:
    """When a run ends: at ``t_end`` (trial time) at the latest; earlier ``after_takeoff``
    seconds after the ``takeoffs``-th take-off of the run, or (``at_landing``) at the
    touch-down that ends that take-off's flight. A flight shorter than ``min_flight`` (a
    touch-down's bounce: the legs leave the floor for a few ms) is kept among the run's
    flights but counts neither as a take-off nor as a new stance."""

    t_end: float
    after_takeoff: float | None = None
    takeoffs: int = 1
    at_landing: bool = False
    min_flight: float = 0.0


@dataclass(frozen=True)
class Flight:
    """An airborne interval of at least MIN_FLIGHT_S. ``liftoff``: its first airborne
    physics state; ``touchdown``: the first contact state after it (None: still flying at
    the end). ``takeoff``: the last contact state before it (t, COM x, z, vx, vz, pitch,
    pitch_rate, roll, roll_rate), None for a flight already in progress at the start.
    ``stance``: the stance it ended (1 = the leap's first step)."""

    liftoff: float
    touchdown: float | None
    takeoff: dict | None
    stance: int


@dataclass
class Trajectory:
    """At the start and at every control tick t: the state at t (COM, pitch, roll, hips),
    the voltage set at t, and over the tick that starts at t the mean contact forces on the
    robot (per leg and the shell: ``fn`` the floor's normal, ``ft`` its tangential, world
    z and x) and whether it touched (the floor; the obstacle: ``obstacle_contact``)."""

    t: np.ndarray
    x: np.ndarray
    z: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    pitch: np.ndarray
    pitch_rate: np.ndarray
    hip: np.ndarray
    hip_rate: np.ndarray
    voltage: np.ndarray
    fn: np.ndarray
    ft: np.ndarray
    contact: np.ndarray
    shell_fn: np.ndarray
    shell_ft: np.ndarray
    shell_contact: np.ndarray
    obstacle_force: np.ndarray
    obstacle_contact: np.ndarray
    roll: np.ndarray = field(default=None)
    """Roll [rad] (0 without roll), and its rate [rad/s]."""
    roll_rate: np.ndarray = field(default=None)


@dataclass
class SagittalRun:
    """What :func:`simulate` returns."""

    trajectory: Trajectory
    contact_intervals: dict[str, list[tuple[float, float]]]
    """Per model leg and ``"shell"``: [(first, last) contact state time] on the floor."""
    flights: list[Flight]
    clearance: float | None
    """Smallest robot-obstacle signed distance over the run [m] (None: no obstacle)."""
    final: SagittalState
    t_end: float
    stop: str
    steps: int
    legs: tuple[str, ...] = field(default=())

    def takeoff(self, n: int = 1) -> dict | None:
        """The n-th take-off state of the run (1-based), or None."""
        taken = [f for f in self.flights if f.takeoff is not None]
        return taken[n - 1].takeoff if len(taken) >= n else None


def _initial_voltage(model: SagittalModel, control: Control, q, qd, t_start) -> np.ndarray:
    if control.mode == MOTORS_OFF:
        return np.zeros(model.nlegs)
    if control.mode == CONSTANT_VOLTAGE:
        return np.broadcast_to(np.array(control.voltages), (model.nlegs,)).copy()
    refs = control.references
    qr, wr = refs.for_model(model)
    j = min(max(int(math.floor(t_start / refs.control_dt + 1e-9)) - refs.first_tick, 0),
            len(qr) - 1)
    supply = model.params.motor.voltage
    v = (qr[j] - q[model.hip_dofs]) * control.kp
    v += control.kd * (wr[j] - qd[model.hip_dofs])
    return np.clip(v, -supply, supply)


def simulate(model: SagittalModel, state: SagittalState, t_start: float, control: Control,
             stop: Stop, *, obstacle: Obstacle | None = None, stance: int = 1,
             voltage0=None) -> SagittalRun:
    """Run ``model`` from ``state`` at trial time ``t_start`` under ``control`` until
    ``stop``. ``stance``: the stance the run starts in or before (1: the leap's first step,
    2: its second; the friction follows it, ``[sagittal] friction_*``). ``voltage0``: the
    voltages in effect until the first tick (default: the control's at the start)."""
    check_control(control, model)
    h = model.config.timestep
    control_dt = 1.0 / model.params.electronics.control_rate
    substeps = max(1, round(control_dt / h))
    if abs(substeps * h - control_dt) > 1e-9:
        raise HexleapError(f"timestep {h} s does not divide the control period {control_dt} s")
    g0 = int(round(t_start / h))
    if abs(g0 * h - t_start) > 1e-6 * h:
        raise HexleapError(f"t_start = {t_start} s is not on the {h} s step grid")
    nsteps = max(0, int(math.ceil((stop.t_end - t_start) / h - 1e-9)))
    q, qd = state.vectors(model)
    volt = (_initial_voltage(model, control, q, qd, t_start) if voltage0 is None
            else np.asarray(voltage0, dtype=float).reshape(model.nlegs).copy())
    if control.mode == PD_TABLE:
        ref_q, ref_w = (np.ascontiguousarray(a) for a in control.references.for_model(model))
        tick0 = control.references.first_tick
        if abs(control.references.control_dt - control_dt) > 1e-12:
            raise HexleapError("the references' control period is not the robot's")
    else:
        ref_q = ref_w = np.zeros((1, model.nlegs))
        tick0 = 0
    volt_const = (np.broadcast_to(np.array(control.voltages, dtype=float), (model.nlegs,)).copy()
                  if control.mode == CONSTANT_VOLTAGE else np.zeros(model.nlegs))
    s = model.settings
    floor = model.params.ground.friction
    mu = np.array([s.friction(1, floor), s.friction(2, floor), s.friction(3, floor)])
    obst = obstacle.array() if obstacle is not None else np.zeros(N_O)
    nrec = nsteps // substeps + 2
    nl = model.nlegs
    rec_s = np.zeros((nrec, it.N_RS))
    rec_hq = np.zeros((nrec, nl))
    rec_hw = np.zeros((nrec, nl))
    rec_v = np.zeros((nrec, nl))
    rec_fx = np.zeros((nrec, nl + 1))
    rec_fz = np.zeros((nrec, nl + 1))
    rec_on = np.zeros((nrec, nl + 1))
    rec_obst = np.zeros((nrec, 3))
    iv = np.zeros((nl + 1, nsteps // 2 + 2, 2))
    niv = np.zeros(nl + 1, dtype=np.int64)
    flights = np.zeros((MAX_FLIGHTS, it.N_FL))
    clearance = np.array([CLEARANCE_CAP_M])
    mod = model_arrays(model)
    work = it.workspace(model)
    after = math.inf if stop.after_takeoff is None else float(stop.after_takeoff)
    steps, n_rec, n_fl, reason = it.run(
        mod, work, q, qd, float(t_start), g0, nsteps, substeps, control.mode,
        float(control.kp), float(control.kd), float(model.params.motor.voltage), ref_q, ref_w,
        volt_const, volt, tick0, mu, int(stance), obst, after, int(stop.takeoffs),
        bool(stop.at_landing), float(stop.min_flight), rec_s, rec_hq, rec_hw, rec_v, rec_fx, rec_fz, rec_on, rec_obst,
        iv, niv, flights, clearance)
    n = min(n_rec, nrec)
    traj = Trajectory(
        t=rec_s[:n, it.RS_T].copy(), x=rec_s[:n, it.RS_X].copy(), z=rec_s[:n, it.RS_Z].copy(),
        vx=rec_s[:n, it.RS_VX].copy(), vz=rec_s[:n, it.RS_VZ].copy(),
        pitch=rec_s[:n, it.RS_PITCH].copy(), pitch_rate=rec_s[:n, it.RS_RATE].copy(),
        hip=rec_hq[:n].copy(), hip_rate=rec_hw[:n].copy(), voltage=rec_v[:n].copy(),
        fn=rec_fz[:n, :nl].copy(), ft=rec_fx[:n, :nl].copy(), contact=rec_on[:n, :nl] > 0,
        shell_fn=rec_fz[:n, nl].copy(), shell_ft=rec_fx[:n, nl].copy(),
        shell_contact=rec_on[:n, nl] > 0, obstacle_force=rec_obst[:n, :2].copy(),
        obstacle_contact=rec_obst[:n, 2] > 0, roll=rec_s[:n, it.RS_ROLL].copy(),
        roll_rate=rec_s[:n, it.RS_ROLL_RATE].copy())
    names = list(model.legs) + ["shell"]
    intervals = {name: [(float(a), float(b)) for a, b in iv[j, :min(niv[j], iv.shape[1])]]
                 for j, name in enumerate(names)}
    fl = []
    for row in flights[:min(n_fl, MAX_FLIGHTS)]:
        take = None
        if math.isfinite(row[it.FL_T]):
            take = {"t": float(row[it.FL_T]), "x": float(row[it.FL_X]),
                    "z": float(row[it.FL_Z]), "vx": float(row[it.FL_VX]),
                    "vz": float(row[it.FL_VZ]), "pitch": float(row[it.FL_PITCH]),
                    "pitch_rate": float(row[it.FL_RATE]), "roll": float(row[it.FL_ROLL]),
                    "roll_rate": float(row[it.FL_ROLL_RATE])}
        on = float(row[it.FL_ON])
        fl.append(Flight(float(row[it.FL_OFF]), on if math.isfinite(on) else None, take,
                         int(row[it.FL_STANCE])))
    return SagittalRun(traj, intervals, fl,
                       float(clearance[0]) if obstacle is not None else None,
                       SagittalState.of_vectors(model, q, qd), float(t_start + steps * h),
                       _STOP_NAMES[reason], int(steps), tuple(model.legs))


def model_arrays(model: SagittalModel) -> tuple:
    """The compiled kernels' view of ``model``."""
    return (model.body_f, model.body_i, model.dof_f, model.dof_i, model.leg_i, model.consts,
            int(model.settings.contacts_per_piece))


__all__ = ["simulate", "Stop", "Obstacle", "Flight", "Trajectory", "SagittalRun",
           "model_arrays"]
