"""Where a stance's energy went: motor work, friction work and the springs each leg drops at
its lift-off, against the change of the record's mechanical energy
(:func:`stance_energy_balance`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hexleap.model.stance_dynamics import (
    FRICTION_WORK,
    K_SPRING,
    LEG_NAMES,
    MOTOR_WORK,
    OUT_DELTA,
    stance_energy,
)

ENERGY_BALANCE_TOL_J = 0.05
"""[J] Largest |unaccounted - lift-off springs| of a leap whose energy balance is called
consistent. The RK4 error of the energy over a whole stance at the default step is below
5e-3 J on the leaps looked at (first steps of the package default and the refit over
z0 = 0.09..0.125 m, the tests' leaps; worst, 1e-3..4e-3 J, where sliding legs run into
their arc limit, gamma_dot -> inf, ``arc_limit_s``; else 1e-8 J), so 0.05 J is ten times
that; the energies it must not hide are the lift-off springs (0.1..2 J each) and
touch-down transients (hundreds of J on the refit's second step), against ~15-20 J of
mechanical energy in a leap."""


def stance_energy_balance(C, t, y, legs, liftoff_s) -> dict:
    """The energy balance of a stance record (``energy_balance`` of a leap's summary).

    E_k = :func:`stance_energy` at record k (body, legs, rotors; gravity; springs), the legs
    as recorded: a leg in contact holds its spring energy 1/2 k delta^2; a lifted leg's
    record has delta = 0 and its coasting rate, so its kinetic and rotor energy stay in
    E_k and its spring energy does not. The record at a lift-off instant holds the leg
    still in contact (its forces just before the event), so each leg's ``liftoff_spring_j``
    is the spring energy it holds in the last record at its lift-off time; the model's
    massless rim drops it there (the leg leaves with its spring deflected).

    * residual R_k = (motor work - friction work)_k - (E_k - E_0): energy put in that is not
      found in the record (> 0: lost);
    * ``unaccounted_j``: R at the end of stance with the take-off's lifted legs' springs
      dropped too, i.e. (W_motor - W_friction) - (E_takeoff - E_0), E_takeoff the energy
      the body and legs carry into flight. It equals sum(``liftoff_spring_j``) when nothing
      else is lost; ``unexplained_j`` is the difference;
    * ``largest_jump_j``, ``at_s``: the largest change of R not explained by a lift-off
      (each leg's spring energy taken off R from the record after its lift-off record)
      between two successive records (signed, > 0: lost), and the later record's time;
    * ``consistent``: |``unexplained_j``| <= ``tolerance_j`` (:data:`ENERGY_BALANCE_TOL_J`).
    Legs that never lift off have ``liftoff_spring_j`` NaN (their springs stay in E)."""
    n = len(t)
    springs = {name: float("nan") for name in LEG_NAMES}
    out: dict[str, Any] = {"unaccounted_j": float("nan"), "liftoff_spring_j": springs,
                           "unexplained_j": float("nan"), "largest_jump_j": float("nan"),
                           "at_s": float("nan"), "tolerance_j": ENERGY_BALANCE_TOL_J,
                           "consistent": False}
    if C is None or n == 0:
        return out
    e = np.array([stance_energy(C, y[k], legs[k]) for k in range(n)])
    work = y[:, MOTOR_WORK] - y[:, FRICTION_WORK:FRICTION_WORK + 3].sum(axis=1)
    resid = work - (e - e[0])
    explained = np.zeros(n)   # lift-off spring energy dropped by record k
    at_end = 0.0              # springs of the legs leaving at the last record (take-off)
    for i, name in enumerate(LEG_NAMES):
        lo = liftoff_s.get(name, float("nan"))
        if not math.isfinite(lo):
            continue
        # the lift-off record: the last at or before the lift-off time (an adaptive
        # integrator's record may repeat the event instant), not a zero-length step's
        # record that already has the leg lifted (delta = 0)
        k = int(np.searchsorted(t, lo, side="right")) - 1
        if k < 0:
            continue
        while k > 0 and t[k - 1] == t[k] and legs[k, i, OUT_DELTA] == 0.0:
            k -= 1
        springs[name] = float(0.5 * C[K_SPRING] * legs[k, i, OUT_DELTA] ** 2)
        explained[k + 1:] += springs[name]
        if k == n - 1:
            at_end += springs[name]
    unaccounted = float(resid[-1] + at_end)
    total = sum(v for v in springs.values() if math.isfinite(v))
    out["unaccounted_j"] = unaccounted
    out["unexplained_j"] = unaccounted - total
    if n > 1:
        jumps = np.diff(resid - explained)
        j = int(np.argmax(np.abs(jumps)))
        out["largest_jump_j"] = float(jumps[j])
        out["at_s"] = float(t[j + 1])
    else:
        out["largest_jump_j"] = 0.0
        out["at_s"] = float(t[0])
    out["consistent"] = bool(abs(out["unexplained_j"]) <= ENERGY_BALANCE_TOL_J)
    return out
