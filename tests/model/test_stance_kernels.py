"""The stance right-hand side's scalar kernels (hexleap.model.stance_dynamics) compute each
angle's cosine and sine once where hexleap.model.leg's kernels recompute them; the arithmetic
is the same term for term, so they must agree with leg.py to the last bit, on the arc and on
the toe, rolling and sliding."""

import math

import numpy as np
import pytest

from hexleap.model.leg import LegGeometry, hip_position, solve_leg, solve_sliding_leg
from hexleap.model.stance_dynamics import solve_leg_cs, solve_sliding_leg_cs
from hexleap.params import default_params

GEOM = LegGeometry.from_params(default_params()).as_array()


@pytest.mark.parametrize("toe", [0.0, 1.0])
def test_scalar_leg_solver_equals_leg_py_bit_for_bit(toe):
    rng = np.random.default_rng(7)
    g = GEOM
    solved = 0
    for _ in range(300):
        beta, gamma = rng.uniform(-1.2, 0.2), rng.uniform(-1.2, 0.2)
        hx, hz = hip_position(g, beta, gamma, 0.01, toe)
        b0, g0 = beta + rng.normal(0, 0.05), gamma + rng.normal(0, 0.05)
        ref = solve_leg(g, hx, hz, 0.01, b0, g0, toe)
        got = solve_leg_cs(g[0], g[1], g[2], g[3], g[4], hx, hz, 0.01, b0, g0, toe)
        assert got[:3] == ref
        if ref[2]:
            solved += 1
            assert got[3:] == (math.cos(ref[0]), math.sin(ref[0]), math.cos(ref[1]),
                               math.sin(ref[1]))
    assert solved > 250  # the comparison covers converged solves, not only failures


@pytest.mark.parametrize("toe", [0.0, 1.0])
def test_scalar_sliding_leg_solver_equals_leg_py_bit_for_bit(toe):
    rng = np.random.default_rng(8)
    g = GEOM
    for _ in range(300):
        beta, hz, g0 = rng.uniform(-1.2, 0.3), rng.uniform(0.0, 0.12), rng.uniform(-1.5, 0.5)
        ref = solve_sliding_leg(g, hz, beta, toe, g0)
        got = solve_sliding_leg_cs(g[0], g[1], g[2], g[3], g[4], hz, math.cos(beta),
                                   math.sin(beta), toe, g0)
        assert got == ref


@pytest.mark.parametrize("toe", [0.0, 1.0])
def test_a_rolling_legs_statics_share_its_kinematic_singularity(toe):
    """The determinant of the leg's statics (the two moment balances that give f and N) is
    the determinant of its rolling Jacobian d(hip)/d(beta, gamma): where the upper segment
    and the contact vector are in line (the leg at the end of its reach) the forces pass
    through a pole. (This is where the solve_ivp reference cannot finish the package
    default's own second step: hexleap.model.reference.SINGULAR_DET.)"""
    from hexleap.model.leg import contact_from_pivot, hip_jacobian, rotate
    rng = np.random.default_rng(9)
    g = GEOM
    for _ in range(200):
        beta, gamma = rng.uniform(-3.0, 0.5), rng.uniform(-3.0, 0.5)
        j11, j12, j21, j22 = hip_jacobian(g, beta, gamma, toe)
        csx, csz = contact_from_pivot(g, gamma, toe)
        sx, sz = rotate(beta, g[1], g[2])
        dm = -(sz + csz) * csx + (sx + csx) * csz
        assert j11 * j22 - j12 * j21 == pytest.approx(dm, rel=1e-9, abs=1e-15)


def test_the_default_second_steps_hind_leg_reaches_its_singularity_and_the_reference_says_so():
    """The package default's own second step started as the paper starts it (legs turning as
    rolling needs; held legs meet the ground with an impact instead): the hind leg rolls
    into its kinematic singularity 12 ms into the stance (|det J| falls by two orders of
    magnitude from its touch-down value), where the solve_ivp reference stops. Its
    diagnosis, from the fast path's state there, names the leg and the singularity."""
    from hexleap.model.leg import hip_jacobian
    from hexleap.model.reference import SINGULAR_DET, _event_failure
    from hexleap.model.stance_dynamics import (MODE_CLIP, MODE_CONTACT, MODE_JAM, MODE_SLIP,
                                               MODE_TOE, N_MODE, OUT_BETA, OUT_CLIP,
                                               OUT_CONTACT_X, OUT_GAMMA, OUT_JAM, OUT_SLIP,
                                               OUT_TOE, ModelConstants)
    from hexleap.model.two_step import two_step_leap
    p = default_params()
    second = two_step_leap(p, leg_rate=None).second   # the legs turning as rolling needs
    C = ModelConstants(p, 2).array()
    legs = second.legs

    def det(k, i):
        j11, j12, j21, j22 = hip_jacobian(GEOM, legs[k, i, OUT_BETA], legs[k, i, OUT_GAMMA],
                                          legs[k, i, OUT_TOE])
        return abs(j11 * j22 - j12 * j21)

    lo = second.liftoff_s["hind"]
    k = int(np.searchsorted(second.t, lo)) - 1     # the last record before it left
    assert det(k, 0) < SINGULAR_DET < 1e-2 * det(0, 0)
    # the legs' modes and rolling constants at that record, as the integrator held them
    modes = np.zeros((3, N_MODE))
    xref, warm = np.zeros(3), np.zeros((3, 2))
    for i, name in enumerate(("hind", "middle", "front")):
        modes[i, MODE_CONTACT] = float(second.liftoff_s[name] > second.t[k])
        modes[i, MODE_TOE], modes[i, MODE_SLIP] = legs[k, i, OUT_TOE], legs[k, i, OUT_SLIP]
        modes[i, MODE_CLIP], modes[i, MODE_JAM] = legs[k, i, OUT_CLIP], legs[k, i, OUT_JAM]
        warm[i] = legs[k, i, OUT_BETA], legs[k, i, OUT_GAMMA]
        xref[i] = legs[k, i, OUT_CONTACT_X] - GEOM[0] * legs[k, i, OUT_GAMMA] * (
            1.0 - legs[k, i, OUT_TOE])
    why = _event_failure(C, modes, xref, warm, {"t": second.t[k], "y": second.y[k]},
                         ValueError("f(a) and f(b) must have different signs"))
    assert "hind leg reaches its kinematic singularity" in why
