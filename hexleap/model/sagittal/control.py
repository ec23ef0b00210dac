"""The hips' drive: the robot's leap control at the 500 Hz ticks, a constant voltage, or the
motors off.

The robot's leap control is :class:`hexleap.control.buehler_clock.PDVoltage` on the hip
references of :class:`hexleap.control.leap_controller.LeapReference` (the sequence as run --
tripod B's mirrored --, unwrapped to the running clock at the trigger, the resumed running
clock after the sequence's resume time), evaluated at every control tick and held until the
next (zero-order hold). The references are open loop, so they are tabulated once per run at the
ticks (:class:`HipReferences`, the robot's own code computing them) and only the PD law runs in
the compiled loop (:func:`pd_voltages`, the same arithmetic as ``PDVoltage``: equal to the last
bit). A lumped pair takes its two legs' mean reference (the right leg's unwrapped to the left's)
and drives both its motors with one voltage.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
from numba import njit

from hexleap.control.buehler_clock import GaitParams
from hexleap.control.leap_controller import LeapReference
from hexleap.errors import HexleapError
from hexleap.model.sagittal.structure import L_HIP_DOF, PAIR_LEGS, SIX_LEGS, SagittalModel
from hexleap.planning.leap_sequence import TWO_PI

PD_TABLE, CONSTANT_VOLTAGE, MOTORS_OFF = 0, 1, 2
"""Control modes of the compiled loop: the PD law on tabulated references, fixed voltages,
no motor (open circuit: no torque, no back-EMF)."""


@njit(cache=True)
def pd_voltages(kp, kd, supply, q_ref, w_ref, q, qd, leg_i, volt):
    """``PDVoltage``'s law, V = clip(kp (q_ref - q) + kd (w_ref - w), +-supply), per leg."""
    for leg in range(leg_i.shape[0]):
        dof = leg_i[leg, L_HIP_DOF]
        v = (q_ref[leg] - q[dof]) * kp
        v += kd * (w_ref[leg] - qd[dof])
        volt[leg] = min(max(v, -supply), supply)


@dataclass(frozen=True)
class HipReferences:
    """Hip angle [rad] and speed [rad/s] references at the control ticks, in the robot's leg
    order (:data:`~hexleap.model.sagittal.structure.SIX_LEGS`): row j is tick
    ``first_tick + j``, at time (first_tick + j) * ``control_dt``."""

    first_tick: int
    q: np.ndarray
    w: np.ndarray
    control_dt: float

    @classmethod
    def of_leap(cls, reference: LeapReference, t_start: float, t_end: float,
                control_dt: float) -> "HipReferences":
        """The references of ``reference`` at every tick from the one in progress at
        ``t_start`` to the first at or after ``t_end`` (read in time order, as the robot's
        controller reads them)."""
        reference = copy.deepcopy(reference)  # reading past the resume time sets its shift
        first = int(np.floor(t_start / control_dt + 1e-9))
        last = int(np.ceil(t_end / control_dt - 1e-9))
        ticks = np.arange(first, max(last, first) + 1)
        q = np.zeros((len(ticks), len(SIX_LEGS)))
        w = np.zeros_like(q)
        for j, tick in enumerate(ticks):
            q[j], w[j] = reference.reference(tick * control_dt)
        return cls(first, q, w, control_dt)

    @classmethod
    def hold(cls, angles, t_start: float, t_end: float, control_dt: float) -> "HipReferences":
        """Constant references (angles [rad], six or one; speed 0) over [t_start, t_end]."""
        first = int(np.floor(t_start / control_dt + 1e-9))
        n = max(int(np.ceil(t_end / control_dt - 1e-9)) - first, 0) + 1
        q = np.broadcast_to(np.asarray(angles, dtype=float), (n, len(SIX_LEGS))).copy()
        return cls(first, q, np.zeros_like(q), control_dt)

    def for_model(self, model: SagittalModel) -> tuple[np.ndarray, np.ndarray]:
        """(q, w) in the model's legs: the robot's six, or each lumped pair's mean."""
        if model.legs_per_model_leg == 1:
            return self.q, self.w
        cols = []
        for pair in model.legs:
            a, b = (SIX_LEGS.index(leg) for leg in PAIR_LEGS[pair])
            qa = self.q[:, a]
            qb = qa + np.remainder(self.q[:, b] - qa + np.pi, TWO_PI) - np.pi
            cols.append((0.5 * (qa + qb), 0.5 * (self.w[:, a] + self.w[:, b])))
        return (np.column_stack([c[0] for c in cols]), np.column_stack([c[1] for c in cols]))


@dataclass(frozen=True)
class Control:
    """How the hips are driven: :func:`leap_control`, :func:`constant_voltage` or
    :func:`motors_off`."""

    mode: int
    kp: float = 0.0
    kd: float = 0.0
    references: HipReferences | None = None
    voltages: tuple[float, ...] = ()


def leap_control(reference: LeapReference, gait: GaitParams, t_start: float,
                 t_end: float, control_dt: float) -> Control:
    """The robot's leap control (PD on the leap's references, ``gait``'s gains) over
    [t_start, t_end] (trial time)."""
    return Control(PD_TABLE, gait.kp, gait.kd,
                   HipReferences.of_leap(reference, t_start, t_end, control_dt))


def table_control(references: HipReferences, gait: GaitParams) -> Control:
    """The PD law on given references (e.g. a recorded trial's)."""
    return Control(PD_TABLE, gait.kp, gait.kd, references)


def constant_voltage(voltages) -> Control:
    """Every model leg's motor at a fixed terminal voltage [V] (clipped to the supply by the
    caller's choice: the driver applies what it is given)."""
    v = tuple(float(x) for x in np.atleast_1d(voltages))
    return Control(CONSTANT_VOLTAGE, voltages=v)


def motors_off() -> Control:
    """No motor torque at all (open circuit): free legs on their armature."""
    return Control(MOTORS_OFF)


def check_control(control: Control, model: SagittalModel) -> None:
    if control.mode == CONSTANT_VOLTAGE and len(control.voltages) not in (1, model.nlegs):
        raise HexleapError(f"constant_voltage needs 1 or {model.nlegs} voltages, got "
                           f"{len(control.voltages)}")
    if control.mode == PD_TABLE and control.references is None:
        raise HexleapError("the PD control needs hip references")


__all__ = ["Control", "HipReferences", "leap_control", "table_control", "constant_voltage",
           "motors_off", "pd_voltages", "PD_TABLE", "CONSTANT_VOLTAGE", "MOTORS_OFF"]
