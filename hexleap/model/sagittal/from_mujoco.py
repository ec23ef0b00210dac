"""The MuJoCo robot's state as a sagittal state, and the robot's named outputs to compare with.

:func:`state_from_mujoco` reads the robot through its named accessors
(:class:`hexleap.sim.readout.RobotReadout`) and joints (:mod:`hexleap.robot.constants`):
pitch (the IMU quaternion's, the trial's sign), pitch rate (the body-y gyro), roll (the
tilt of the body's lateral axis, :meth:`~hexleap.sim.readout.RobotReadout.roll`: the model's
roll exactly) and roll rate (the body-x gyro), the hips'
angles and speeds, the rim hinges' angles and rates, the chassis origin and its velocity
(world x, z). The robot also yaws and drifts sideways a little, which the model cannot hold
(nor its roll, when roll is held at zero); ``match="com"`` (the default) then places the
chassis origin so that the sagittal robot's whole-body COM and its velocity are the MuJoCo
robot's exactly (the robot's ``subtreecom`` / ``subtreelinvel`` of the chassis, x and z: the
quantities a replay is judged on), ``match="root"`` keeps the chassis origin's own position
and velocity. For a robot moving in its sagittal plane the two agree
(tests/model/sagittal/test_from_mujoco.py).

A six-leg state maps to a lumped model as each pair's mean (the right hip unwrapped to the
left's), to a rigid-leg model without its rim hinges, to an ``rslip`` model with its torsion
hinge at rest.
"""

from __future__ import annotations

import copy
from dataclasses import replace

import mujoco
import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.sagittal.state import SagittalState, outputs
from hexleap.model.sagittal.structure import PAIR_LEGS, SIX_LEGS, SagittalModel
from hexleap.robot import constants as C
from hexleap.sim.readout import RobotReadout

MATCHES = ("com", "root")


def _rim_addresses(m: mujoco.MjModel) -> tuple[list[list[int]], list[list[int]]]:
    qadr, dadr = [], []
    for leg in SIX_LEGS:
        a, b = [], []
        k = 1
        while mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, C.rim_joint(leg, k)) >= 0:
            j = m.joint(C.rim_joint(leg, k))
            a.append(int(m.jnt_qposadr[j.id]))
            b.append(int(m.jnt_dofadr[j.id]))
            k += 1
        qadr.append(a)
        dadr.append(b)
    return qadr, dadr


def robot_reading(mj_model: mujoco.MjModel, mj_data: mujoco.MjData) -> dict:
    """The robot's state in the sagittal model's terms, from a copy of ``mj_data`` brought up
    to date (``mj_forward``; the caller's data is not touched). Six legs, robot order."""
    d = copy.copy(mj_data)
    mujoco.mj_forward(mj_model, d)
    r = RobotReadout(mj_model, d)
    ix = r.index
    qadr, dadr = _rim_addresses(mj_model)
    root_v = d.qvel[ix.root_dof:ix.root_dof + 3]
    com, com_v = r.com_position(), r.com_velocity()
    return {
        "x": float(r.root_position()[0]), "z": float(r.root_position()[2]),
        "vx": float(root_v[0]), "vz": float(root_v[2]),
        "pitch": r.pitch(), "pitch_rate": r.pitch_rate(),
        "roll": r.roll(), "roll_rate": r.roll_rate(),
        "hip": r.hip_angles(), "hip_rate": r.hip_speeds(),
        "rim": np.array([[d.qpos[a] for a in adr] for adr in qadr]).reshape(6, -1),
        "rim_rate": np.array([[d.qvel[a] for a in adr] for adr in dadr]).reshape(6, -1),
        "com_x": float(com[0]), "com_z": float(com[2]),
        "com_vx": float(com_v[0]), "com_vz": float(com_v[2]),
    }


def state_from_reading(model: SagittalModel, reading: dict, *, match: str = "com"
                       ) -> SagittalState:
    """A sagittal state of ``model`` from a robot reading (:func:`robot_reading`, or the
    same keys from a recording; ``roll`` and ``roll_rate`` may be missing: 0)."""
    if match not in MATCHES:
        raise HexleapError(f"match = {match!r}; known: {', '.join(MATCHES)}")
    hip, hip_w = np.asarray(reading["hip"], float), np.asarray(reading["hip_rate"], float)
    rim, rim_w = np.asarray(reading["rim"], float), np.asarray(reading["rim_rate"], float)
    nh = model.hinges_per_leg()
    if model.legs_per_model_leg == 2:
        idx = [[SIX_LEGS.index(leg) for leg in PAIR_LEGS[p]] for p in model.legs]
        a, b = (np.array([i[0] for i in idx]), np.array([i[1] for i in idx]))
        qb = hip[a] + np.remainder(hip[b] - hip[a] + np.pi, 2 * np.pi) - np.pi
        hip, hip_w = 0.5 * (hip[a] + qb), 0.5 * (hip_w[a] + hip_w[b])
        rim, rim_w = 0.5 * (rim[a] + rim[b]), 0.5 * (rim_w[a] + rim_w[b])
    if rim.shape[1] != nh:
        if nh == 0 or model.layout == "rslip":
            rim, rim_w = np.zeros((len(hip), nh)), np.zeros((len(hip), nh))
        else:
            raise HexleapError(f"the robot's legs have {rim.shape[1]} rim hinges, the model's "
                               f"{nh}")
    state = SagittalState(reading["x"], reading["z"], reading["pitch"], hip, rim,
                          reading["vx"], reading["vz"], reading["pitch_rate"], hip_w, rim_w,
                          float(reading.get("roll", 0.0)) if model.has_roll else 0.0,
                          float(reading.get("roll_rate", 0.0)) if model.has_roll else 0.0)
    if match == "root":
        return state
    out = outputs(model, state)
    return replace(state, x=state.x + reading["com_x"] - out["x"],
                   z=state.z + reading["com_z"] - out["z"],
                   vx=state.vx + reading["com_vx"] - out["vx"],
                   vz=state.vz + reading["com_vz"] - out["vz"])


def state_from_mujoco(model: SagittalModel, mj_model: mujoco.MjModel, mj_data: mujoco.MjData,
                      *, match: str = "com") -> SagittalState:
    """The MuJoCo robot's state (``mj_model``, ``mj_data``) as a state of ``model``."""
    return state_from_reading(model, robot_reading(mj_model, mj_data), match=match)


def state_from_sim(model: SagittalModel, sim: RobotReadout, *, match: str = "com"
                   ) -> SagittalState:
    """The same from a :class:`~hexleap.sim.simulation.RobotSim` (or any readout)."""
    return state_from_mujoco(model, sim.model, sim.data, match=match)


def robot_outputs(mj_model: mujoco.MjModel, mj_data: mujoco.MjData) -> dict[str, float]:
    """What the trial records of the MuJoCo robot, in :func:`outputs`' names: COM x, z,
    vx, vz (``subtreecom``, ``subtreelinvel``), pitch and pitch rate, roll and roll rate."""
    r = robot_reading(mj_model, mj_data)
    return {"x": r["com_x"], "z": r["com_z"], "vx": r["com_vx"], "vz": r["com_vz"],
            "pitch": r["pitch"], "pitch_rate": r["pitch_rate"], "roll": r["roll"],
            "roll_rate": r["roll_rate"]}


def sagittal_kinetic_energy(mj_model: mujoco.MjModel, mj_data: mujoco.MjData, *,
                            roll: bool = False) -> float:
    """The MuJoCo robot's kinetic energy in its sagittal motion [J]: 1/2 v' M v (armature
    included) with the root's lateral, roll and yaw rates set to zero (``roll``: its roll
    rate kept, the motion of a model with roll)."""
    d = copy.copy(mj_data)
    ix = RobotReadout(mj_model, d).index
    a = ix.root_dof
    d.qvel[a + 1] = 0.0   # lateral
    if not roll:
        d.qvel[a + 3] = 0.0   # roll (body x)
    d.qvel[a + 5] = 0.0   # yaw (body z)
    mujoco.mj_forward(mj_model, d)
    mv = np.zeros(mj_model.nv)
    mujoco.mj_mulM(mj_model, d, mv, d.qvel)
    return 0.5 * float(d.qvel @ mv)


def mujoco_state(model: SagittalModel, mj_model: mujoco.MjModel, state: SagittalState
                 ) -> tuple[np.ndarray, np.ndarray]:
    """(qpos, qvel) of the MuJoCo robot moving in its sagittal plane in ``state`` (a six-leg
    model of the robot's own leg variant), rolled by its roll about the world's forward axis
    (a model with roll; read back, the roll is exact and the pitch and pitch rate within
    1 - cos(roll))."""
    if model.legs_per_model_leg != 1:
        raise HexleapError("a lumped state has no single MuJoCo robot state")
    ix = RobotReadout(mj_model, mujoco.MjData(mj_model)).index
    qadr, dadr = _rim_addresses(mj_model)
    qpos = mj_model.qpos0.copy()
    qvel = np.zeros(mj_model.nv)
    a, v = ix.root_qpos, ix.root_dof
    roll, rate = (state.roll, state.roll_rate) if model.has_roll else (0.0, 0.0)
    cp, sp = np.cos(state.pitch / 2), np.sin(state.pitch / 2)
    cr, sr = np.cos(roll / 2), np.sin(roll / 2)
    qpos[a:a + 3] = state.x, 0.0, state.z
    # the model's kinematics: the pitch, then the roll about the world's forward axis
    qpos[a + 3:a + 7] = cr * cp, sr * cp, cr * sp, sr * sp
    # its angular velocity (roll rate about the world x, pitch rate about the rolled y) in
    # the body frame
    qvel[v:v + 6] = (state.vx, 0.0, state.vz, rate * np.cos(state.pitch), state.pitch_rate,
                     rate * np.sin(state.pitch))
    qpos[ix.hip_qpos] = state.hip
    qvel[ix.hip_dof] = state.hip_rate
    for leg in range(6):
        if len(qadr[leg]) != state.rim.shape[1]:
            raise HexleapError("the MuJoCo robot's legs are of another variant")
        qpos[qadr[leg]] = state.rim[leg]
        qvel[dadr[leg]] = state.rim_rate[leg]
    return qpos, qvel


__all__ = ["state_from_mujoco", "state_from_sim", "state_from_reading", "robot_reading",
           "robot_outputs", "sagittal_kinetic_energy", "mujoco_state"]
