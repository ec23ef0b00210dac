"""One physics step as MuJoCo's ``implicitfast`` integrator takes it, and the run loop, compiled.

A step at state (q, qd), time t (MuJoCo's order):

1. kinematics, mass matrix (armature included), bias forces;
2. qfrc_smooth = motor + passive - bias: eq. (8) with the driver's current clip at the held
   voltage (MuJoCo's ``dcmotor`` with ``forcerange``), rim springs and dampers;
3. the contacts at this state and their forces (:mod:`~hexleap.model.sagittal.contact`), solved
   against M;
4. qacc = (M + h D)^-1 (qfrc_smooth + J' f), D the velocity derivative of the damping and of
   the unclipped motors (MuJoCo: ``M - h qDeriv``; a clipped motor's force does not change
   with speed, so it adds none);
5. semi-implicit Euler: qd += h qacc, q += h qd.

The run loop (:func:`run`) calls the 500 Hz control at every control tick (the voltage is held
between ticks), records the state and the tick's mean contact forces at every tick, follows
each leg's contact intervals and the flights (ground contact of no robot geom for at least
:data:`hexleap.model.flight.MIN_FLIGHT_S`, the robot trial's flight, at physics-step resolution)
and stops at a time, some time after a take-off, or at a landing.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

import hexleap.model.sagittal.contact as ct
from hexleap.model.flight import MIN_FLIGHT_S
from hexleap.model.sagittal.control import CONSTANT_VOLTAGE, MOTORS_OFF, PD_TABLE, pd_voltages
from hexleap.model.sagittal.dynamics import (N_S, S_ANG, S_W, bias_forces, com_state, factor,
                                             kinematics, mass_matrix, solve)
from hexleap.model.sagittal.structure import (D_DAMPING, D_MADR, D_NANC, D_STIFFNESS, K_BACK_EMF,
                                              K_CURRENT_LIMIT, K_GRAVITY, K_LATERAL, K_MOTORS,
                                              K_RESISTANCE, K_ROLL_DOF, K_ROOT_DOFS, K_SWEEPS,
                                              K_TIMESTEP, K_TOLERANCE, K_TORQUE_PER_AMP,
                                              L_HIP_DOF)

# --- the work space (a tuple, see :func:`workspace`) ---------------------------------------
W_BS, W_COMP, W_WRENCH, W_M, W_L, W_DINV, W_M2, W_L2, W_DINV2, W_VEC = range(10)
(W_CON_F, W_CON_I, W_PATH, W_NPATH, W_ROWJ, W_ROWY, W_H, W_ROWV, W_WARM, W_WARM_KEYS,
 W_STATE, W_HR, W_GR, W_COL_ROW, W_COL_COEF, W_BEST, W_STEP) = range(10, 27)
V_QFRC, V_QACC_SMOOTH, V_QFRC_CONSTRAINT, V_BIAS, V_DIAG = range(5)
N_VEC = 5
R_G, R_F, R_RES, R_VEL, R_AREF, R_RDIAG, R_A0 = range(7)
N_ROWV = 7
# the step's outputs (W_STEP): per model leg floor force (x, z), then the shell's, the
# obstacle's total (x, z), contact counts, solver status
(ST_NC, ST_STATUS, ST_SHELL_FX, ST_SHELL_FZ, ST_SHELL_ON, ST_OBST_FX, ST_OBST_FZ,
 ST_OBST_ON) = range(8)
ST_LEG = 8  # + 3 l: fx, fz, touching (floor)


def workspace(model, max_depth: int | None = None):
    """The compiled step's work arrays for ``model`` (a tuple; see the W_* indices);
    ``max_depth``: the longest dof path (default: the model's)."""
    nb, nv, nm = model.nb, model.nv, model.n_mass
    if max_depth is None:
        max_depth = int(model.dof_i[:, D_NANC].max())
    lateral = int(model.consts[K_LATERAL])
    ncmax = ct.contact_capacity(nb, lateral)
    nkeys = ct.warm_keys(nb, lateral)
    nr = 2 * ncmax
    return (np.zeros((nb, N_S)), np.zeros((nb, 4)), np.zeros((nb, 3)), np.zeros(nm),
            np.zeros(nm), np.zeros(nv), np.zeros(nm), np.zeros(nm), np.zeros(nv),
            np.zeros((N_VEC, nv)),
            np.zeros((ncmax, ct.N_CF)), np.zeros((ncmax, ct.N_CI), dtype=np.int64),
            np.zeros((ncmax, max_depth), dtype=np.int64), np.zeros(ncmax, dtype=np.int64),
            np.zeros((nr, max_depth)), np.zeros((nr, max_depth)), np.zeros((nr, nr)),
            np.zeros((N_ROWV, nr)), np.zeros((nkeys, 2)),
            np.full(ncmax + 1, -1, dtype=np.int64), np.zeros(ncmax, dtype=np.int64),
            np.zeros((nr, nr)), np.zeros(2 * nr), np.zeros(nr, dtype=np.int64), np.zeros(nr),
            np.zeros(5), np.zeros(ST_LEG + 3 * model.nlegs))


@njit(cache=True)
def physics_step(mod, work, q, qd, volt, motor_mode, mu, obst, clearance):
    """One step from (q, qd) in place (see the module docstring). The step's contact
    outputs are in ``work[W_STEP]`` (ST_* columns; forces on the robot, world axes)."""
    body_f, body_i, dof_f, dof_i, leg_i, consts, cpc = mod
    bs = work[W_BS]
    M = work[W_M]
    L = work[W_L]
    dinv = work[W_DINV]
    M2 = work[W_M2]
    L2 = work[W_L2]
    dinv2 = work[W_DINV2]
    vec = work[W_VEC]
    out = work[W_STEP]
    nv = q.shape[0]
    h = consts[K_TIMESTEP]
    kinematics(body_f, body_i, q, qd, bs)
    mass_matrix(body_f, body_i, dof_f, dof_i, bs, work[W_COMP], M)
    bias = vec[V_BIAS]
    bias_forces(body_f, body_i, dof_i, bs, consts[K_GRAVITY], work[W_WRENCH], bias)
    qfrc = vec[V_QFRC]
    diag = vec[V_DIAG]
    for i in range(nv):
        d = dof_f[i, D_DAMPING]
        qfrc[i] = -bias[i] - dof_f[i, D_STIFFNESS] * q[i] - d * qd[i]
        diag[i] = h * d
    # eq. (8) with the current clip
    if motor_mode != MOTORS_OFF:
        nmot = consts[K_MOTORS]
        gain = consts[K_TORQUE_PER_AMP]
        emf = consts[K_BACK_EMF]
        res_ohm = consts[K_RESISTANCE]
        imax = consts[K_CURRENT_LIMIT]
        for leg in range(leg_i.shape[0]):
            dof = leg_i[leg, L_HIP_DOF]
            cur = (volt[leg] - emf * qd[dof]) / res_ohm
            if cur >= imax:
                cur = imax
            elif cur <= -imax:
                cur = -imax
            else:
                diag[dof] += h * nmot * gain * emf / res_ohm
            qfrc[dof] += nmot * gain * cur
    factor(dof_i, M, L, dinv)
    qs = vec[V_QACC_SMOOTH]
    for i in range(nv):
        qs[i] = qfrc[i]
    solve(dof_i, L, dinv, qs)
    # contacts at this state
    con_f = work[W_CON_F]
    con_i = work[W_CON_I]
    roll = int(consts[K_ROLL_DOF])
    phi = q[roll] if roll >= 0 else 0.0
    nc = ct.detect(body_f, body_i, consts, bs, q[0], q[1], phi, obst, cpc, con_f, con_i,
                   work[W_BEST], clearance)
    qc = vec[V_QFRC_CONSTRAINT]
    for i in range(nv):
        qc[i] = 0.0
    for k in range(out.shape[0]):
        out[k] = 0.0
    out[ST_NC] = nc
    warm = work[W_WARM]
    keys = work[W_WARM_KEYS]
    if nc > 0:
        path = work[W_PATH]
        npath = work[W_NPATH]
        rowj = work[W_ROWJ]
        rowy = work[W_ROWY]
        H = work[W_H]
        rv = work[W_ROWV]
        ct.jacobian_rows(body_i, dof_i, bs, L, dinv, con_f, con_i, nc, path, npath, rowj,
                         rowy, phi)
        for c in range(nc):
            for r in range(2 * c, 2 * c + 2):
                rv[R_A0, r] = ct.row_dot(path, npath, rowj, c, r, qs)
                rv[R_VEL, r] = ct.row_dot(path, npath, rowj, c, r, qd)
        ct.reference(consts, con_f, nc, rv[R_VEL], rv[R_AREF], rv[R_RDIAG])
        ct.delassus(con_i, nc, path, npath, rowy, dinv, H, int(consts[K_ROOT_DOFS]))
        f = rv[R_F]
        g = rv[R_G]
        for r in range(2 * nc):
            H[r, r] += rv[R_RDIAG, r]
            g[r] = rv[R_A0, r] - rv[R_AREF, r]
        for c in range(nc):
            key = con_i[c, ct.C_KEY]
            f[2 * c] = warm[key, 0]
            f[2 * c + 1] = warm[key, 1]
        status = ct.solve_contacts(H, g, mu, nc, f, int(consts[K_SWEEPS]), consts[K_TOLERANCE],
                                   work[W_STATE], rv[R_RES], work[W_HR], work[W_GR],
                                   work[W_COL_ROW], work[W_COL_COEF])
        out[ST_STATUS] = status
        # forget the last step's warm starts, keep this one's
        k = 0
        while keys[k] >= 0:
            warm[keys[k], 0] = 0.0
            warm[keys[k], 1] = 0.0
            k += 1
        for c in range(nc):
            key = con_i[c, ct.C_KEY]
            warm[key, 0] = f[2 * c]
            warm[key, 1] = f[2 * c + 1]
            keys[c] = key
        keys[nc] = -1
        for c in range(nc):
            for r in range(2):
                fr = f[2 * c + r]
                if fr != 0.0:
                    row = 2 * c + r
                    for t in range(npath[c]):
                        qc[path[c, t]] += rowj[row, t] * fr
            nx = con_f[c, ct.C_NX]
            nz = con_f[c, ct.C_NZ]
            fn = f[2 * c]
            ftan = f[2 * c + 1]
            fx = fn * nx + ftan * nz
            fz = fn * nz - ftan * nx
            kind = con_i[c, ct.C_KIND]
            if kind == ct.FLOOR_PIECE:
                leg = con_i[c, ct.C_LEG]
                out[ST_LEG + 3 * leg] += fx
                out[ST_LEG + 3 * leg + 1] += fz
                out[ST_LEG + 3 * leg + 2] = 1.0
            elif kind == ct.FLOOR_SHELL:
                out[ST_SHELL_FX] += fx
                out[ST_SHELL_FZ] += fz
                out[ST_SHELL_ON] = 1.0
            else:
                out[ST_OBST_FX] += fx
                out[ST_OBST_FZ] += fz
                out[ST_OBST_ON] = 1.0
    else:
        k = 0
        while keys[k] >= 0:
            warm[keys[k], 0] = 0.0
            warm[keys[k], 1] = 0.0
            k += 1
        keys[0] = -1
    # (M + h D) qacc = qfrc_smooth + J' f
    for k in range(M.shape[0]):
        M2[k] = M[k]
    for i in range(nv):
        M2[dof_i[i, D_MADR]] += diag[i]
    factor(dof_i, M2, L2, dinv2)
    qa = qs  # reuse: qacc_smooth is no longer needed
    for i in range(nv):
        qa[i] = qfrc[i] + qc[i]
    solve(dof_i, L2, dinv2, qa)
    for i in range(nv):
        qd[i] += h * qa[i]
        q[i] += h * qd[i]
    return nc


# --- the run ------------------------------------------------------------------------------
# record columns (rec_s): t, COM x, z, vx, vz (world), pitch, pitch rate, roll, roll rate
RS_T, RS_X, RS_Z, RS_VX, RS_VZ, RS_PITCH, RS_RATE, RS_ROLL, RS_ROLL_RATE = range(9)
N_RS = 9
# flight columns: lift-off (first airborne state), touch-down (first contact after; nan:
# none yet), the take-off state (last contact state: t, COM x, z, vx, vz, pitch, rate, roll,
# roll rate), the stance it ended
(FL_OFF, FL_ON, FL_T, FL_X, FL_Z, FL_VX, FL_VZ, FL_PITCH, FL_RATE, FL_ROLL, FL_ROLL_RATE,
 FL_STANCE) = range(12)
N_FL = 12
N_LAST = 9
"""Entries of a take-off state (FL_T .. FL_ROLL_RATE)."""
STOP_TIME, STOP_AFTER_TAKEOFF, STOP_LANDING, STOP_DIVERGED = range(4)


@njit(cache=True)
def _interval(iv, niv, j, t, on, prev_on, h):
    """Open (t) or close (t - h: the last contact state) contact interval j."""
    if on and not prev_on:
        if niv[j] < iv.shape[1]:
            iv[j, niv[j], 0] = t
            iv[j, niv[j], 1] = np.nan
        niv[j] += 1
    elif prev_on and not on:
        k = niv[j] - 1
        if k < iv.shape[1]:
            iv[j, k, 1] = t - h


@njit(cache=True)
def run(mod, work, q, qd, t0, g0, nsteps, substeps, ctrl_mode, kp, kd, supply, ref_q, ref_w,
        volt_const, volt, tick0, mu_stance, stance0, obst, after_takeoff, takeoff_count,
        stop_landing, min_count_air, rec_s, rec_hq, rec_hw, rec_v, rec_fx, rec_fz, rec_on, rec_obst, iv, niv,
        flights, clearance):
    """Run up to ``nsteps`` steps from (q, qd) at time t0 (global step index g0: a tick
    where g0 % substeps == 0). ``volt`` holds the voltages in effect (updated at every
    tick); ``ref_q``/``ref_w`` row j is tick tick0 + j's reference. Returns (steps done,
    records, flights, stop reason)."""
    body_f = mod[0]
    consts = mod[5]
    leg_i = mod[4]
    h = consts[K_TIMESTEP]
    roll = int(consts[K_ROLL_DOF])
    nl = leg_i.shape[0]
    bs = work[W_BS]
    out = work[W_STEP]
    min_air = int(math.ceil(MIN_FLIGHT_S / h - 1e-9))
    nrec = 0
    nfl = 0
    stance = stance0
    takeoffs = 0
    landings = 0
    airborne = 0
    in_flight = False
    counted = False  # the flight in progress began after a contact (a take-off)
    seen_contact = False
    prev_on = np.zeros(nl + 1, dtype=np.bool_)
    last = np.full(N_LAST, np.nan)  # the last contact state: t, COM x, z, vx, vz, pitch,
    # rate, roll, roll rate
    steps_in_rec = 0
    reason = STOP_TIME
    t_takeoff = np.inf
    t_liftoff = np.inf
    hq = np.empty(nl)
    hw = np.empty(nl)
    k = 0
    while k < nsteps:
        t = t0 + k * h
        gk = g0 + k
        tick = gk % substeps == 0
        record = tick or k == 0
        if tick:
            j = gk // substeps - tick0
            if ctrl_mode == PD_TABLE:
                j = min(max(j, 0), ref_q.shape[0] - 1)
                pd_voltages(kp, kd, supply, ref_q[j], ref_w[j], q, qd, leg_i, volt)
            elif ctrl_mode == CONSTANT_VOLTAGE:
                for leg in range(nl):
                    volt[leg] = volt_const[leg]
        if record:
            for leg in range(nl):
                hq[leg] = q[leg_i[leg, L_HIP_DOF]]
                hw[leg] = qd[leg_i[leg, L_HIP_DOF]]
        rx = q[0]
        rz = q[1]
        phi = q[roll] if roll >= 0 else 0.0
        phi_w = qd[roll] if roll >= 0 else 0.0
        mu = mu_stance[min(stance, mu_stance.shape[0]) - 1]
        physics_step(mod, work, q, qd, volt, ctrl_mode, mu, obst, clearance)
        if not (math.isfinite(q[0]) and math.isfinite(q[1]) and math.isfinite(q[2])):
            reason = STOP_DIVERGED
            k += 1
            break
        # bs holds this step's starting state t, out its contacts
        shell_on = out[ST_SHELL_ON] > 0.0
        on_ground = shell_on
        for leg in range(nl):
            if out[ST_LEG + 3 * leg + 2] > 0.0:
                on_ground = True
        if record:
            if nrec > 0:
                _close_record(rec_fx, rec_fz, rec_on, rec_obst, nrec - 1, steps_in_rec)
            if nrec < rec_s.shape[0]:
                cx, cz, vx, vz = com_state(body_f, bs)
                rec_s[nrec, RS_T] = t
                rec_s[nrec, RS_X] = rx + cx
                rec_s[nrec, RS_Z] = rz + cz
                rec_s[nrec, RS_VX] = vx
                rec_s[nrec, RS_VZ] = vz
                rec_s[nrec, RS_PITCH] = bs[0, S_ANG]
                rec_s[nrec, RS_RATE] = bs[0, S_W]
                rec_s[nrec, RS_ROLL] = phi
                rec_s[nrec, RS_ROLL_RATE] = phi_w
                for leg in range(nl):
                    rec_hq[nrec, leg] = hq[leg]
                    rec_hw[nrec, leg] = hw[leg]
                    rec_v[nrec, leg] = volt[leg] if ctrl_mode != MOTORS_OFF else 0.0
                for j in range(nl + 1):
                    rec_fx[nrec, j] = 0.0
                    rec_fz[nrec, j] = 0.0
                    rec_on[nrec, j] = 0.0
                for j in range(3):
                    rec_obst[nrec, j] = 0.0
                nrec += 1
            steps_in_rec = 0
        if nrec > 0 and nrec <= rec_s.shape[0]:
            r = nrec - 1
            for leg in range(nl):
                rec_fx[r, leg] += out[ST_LEG + 3 * leg]
                rec_fz[r, leg] += out[ST_LEG + 3 * leg + 1]
                if out[ST_LEG + 3 * leg + 2] > 0.0:
                    rec_on[r, leg] = 1.0
            rec_fx[r, nl] += out[ST_SHELL_FX]
            rec_fz[r, nl] += out[ST_SHELL_FZ]
            if shell_on:
                rec_on[r, nl] = 1.0
            rec_obst[r, 0] += out[ST_OBST_FX]
            rec_obst[r, 1] += out[ST_OBST_FZ]
            if out[ST_OBST_ON] > 0.0:
                rec_obst[r, 2] = 1.0
        steps_in_rec += 1
        # contact intervals (per leg, then the shell)
        for j in range(nl + 1):
            on = shell_on if j == nl else out[ST_LEG + 3 * j + 2] > 0.0
            _interval(iv, niv, j, t, on, prev_on[j], h)
            prev_on[j] = on
        # flights
        landed = False
        if on_ground:
            if in_flight:
                if nfl - 1 < flights.shape[0]:
                    flights[nfl - 1, FL_ON] = t
                in_flight = False
                if counted and t - t_liftoff < min_count_air - 1e-12:
                    # a touch-down's bounce, not a step's flight: the stance goes on
                    takeoffs -= 1
                    stance -= 1
                    if takeoffs < takeoff_count:
                        t_takeoff = np.inf
                elif counted:
                    landings += 1
                    landed = True
            airborne = 0
            seen_contact = True
            cx, cz, vx, vz = com_state(body_f, bs)
            last[0] = t
            last[1] = rx + cx
            last[2] = rz + cz
            last[3] = vx
            last[4] = vz
            last[5] = bs[0, S_ANG]
            last[6] = bs[0, S_W]
            last[7] = phi
            last[8] = phi_w
        else:
            airborne += 1
            if airborne >= min_air and not in_flight:
                in_flight = True
                counted = seen_contact
                t_liftoff = t - (airborne - 1) * h
                if nfl < flights.shape[0]:
                    flights[nfl, FL_OFF] = t - (airborne - 1) * h
                    flights[nfl, FL_ON] = np.nan
                    for c in range(N_LAST):
                        flights[nfl, FL_T + c] = last[c] if seen_contact else np.nan
                    flights[nfl, FL_STANCE] = stance if seen_contact else stance - 1
                nfl += 1
                if seen_contact:
                    stance += 1
                    takeoffs += 1
                    if takeoffs == takeoff_count:
                        t_takeoff = t - (airborne - 1) * h
        k += 1
        if stop_landing and landed and landings >= takeoff_count:
            reason = STOP_LANDING
            break
        if t0 + k * h >= t_takeoff + after_takeoff - 1e-12:
            reason = STOP_AFTER_TAKEOFF
            break
    if nrec > 0:
        _close_record(rec_fx, rec_fz, rec_on, rec_obst, nrec - 1, steps_in_rec)
    for j in range(nl + 1):
        if prev_on[j]:
            kk = niv[j] - 1
            if kk < iv.shape[1]:
                iv[j, kk, 1] = t0 + (k - 1) * h
    return k, nrec, nfl, reason


@njit(cache=True)
def _close_record(rec_fx, rec_fz, rec_on, rec_obst, r, n):
    """Impulse sums -> mean forces over the record's n steps."""
    if r >= rec_fx.shape[0] or n == 0:
        return
    for j in range(rec_fx.shape[1]):
        rec_fx[r, j] /= n
        rec_fz[r, j] /= n
    rec_obst[r, 0] /= n
    rec_obst[r, 1] /= n
