"""The sagittal state, named: the chassis origin, its roll, the hips and the rim hinges, and
their rates.

``q = (x, z, pitch, [roll,] per leg: hip, its rim hinges hip to toe)``, ``qd`` the same rates;
x, z the chassis origin (the middle hips' midpoint) in the world, pitch the paper's sign
(positive head down), roll about the chassis' forward axis (positive: the left side up; the
robot's body-x Euler angle after pitch), hip angles relative to the body (0 = straight down),
rim angles relative to the piece above. A model without roll holds it at zero (a state's roll
is not used). :meth:`SagittalState.vectors` and :meth:`SagittalState.of_vectors` convert;
:func:`outputs` gives what the robot's trial records: the whole robot's COM position and
velocity (MuJoCo's ``subtreecom``/``subtreelinvel`` of the chassis), pitch, pitch rate, roll
and roll rate.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from hexleap.errors import HexleapError
from hexleap.model.sagittal.dynamics import (N_S, S_CZ, com_state, kinematics, mass_matrix,
                                             multiply)
from hexleap.model.sagittal.structure import (B_MASS, D_STIFFNESS, K_GRAVITY,
                                              SagittalModel)


@dataclass(frozen=True)
class SagittalState:
    """One state of the sagittal robot (SI units, radians)."""

    x: float
    z: float
    pitch: float
    hip: np.ndarray
    """(nlegs,) hip angles, the model's leg order."""
    rim: np.ndarray
    """(nlegs, hinges) rim hinge angles, hip to toe."""
    vx: float = 0.0
    vz: float = 0.0
    pitch_rate: float = 0.0
    hip_rate: np.ndarray = field(default=None)
    rim_rate: np.ndarray = field(default=None)
    roll: float = 0.0
    roll_rate: float = 0.0

    def __post_init__(self) -> None:
        hip = np.asarray(self.hip, dtype=float)
        object.__setattr__(self, "hip", hip)
        object.__setattr__(self, "rim", np.asarray(self.rim, dtype=float).reshape(len(hip), -1))
        for name, like in (("hip_rate", self.hip), ("rim_rate", self.rim)):
            v = getattr(self, name)
            object.__setattr__(self, name, np.zeros_like(like) if v is None
                               else np.asarray(v, dtype=float).reshape(like.shape))

    @classmethod
    def at_rest(cls, model: SagittalModel, x: float = 0.0, z: float = 0.0,
                pitch: float = 0.0, hip=0.0) -> "SagittalState":
        """Still, rims undeflected, hips at ``hip`` (one value or one per leg)."""
        hips = np.broadcast_to(np.asarray(hip, dtype=float), (model.nlegs,)).copy()
        return cls(x, z, pitch, hips, np.zeros((model.nlegs, model.hinges_per_leg())))

    def vectors(self, model: SagittalModel) -> tuple[np.ndarray, np.ndarray]:
        """(q, qd) of ``model``."""
        if self.hip.shape != (model.nlegs,) or self.rim.shape[1] != model.hinges_per_leg():
            raise HexleapError(f"state of {self.hip.shape[0]} legs x {self.rim.shape[1]} "
                               f"hinges for a model of {model.nlegs} x "
                               f"{model.hinges_per_leg()}")
        q = np.zeros(model.nv)
        qd = np.zeros(model.nv)
        q[:3] = self.x, self.z, self.pitch
        qd[:3] = self.vx, self.vz, self.pitch_rate
        if model.has_roll:
            q[model.roll_dof] = self.roll
            qd[model.roll_dof] = self.roll_rate
        q[model.hip_dofs] = self.hip
        qd[model.hip_dofs] = self.hip_rate
        for leg, dofs in enumerate(model.rim_dofs):
            q[list(dofs)] = self.rim[leg]
            qd[list(dofs)] = self.rim_rate[leg]
        return q, qd

    @classmethod
    def of_vectors(cls, model: SagittalModel, q, qd) -> "SagittalState":
        q = np.asarray(q, dtype=float)
        qd = np.asarray(qd, dtype=float)
        rims = [list(d) for d in model.rim_dofs]
        r = model.roll_dof
        return cls(float(q[0]), float(q[1]), float(q[2]), q[model.hip_dofs].copy(),
                   np.array([q[d] for d in rims]).reshape(model.nlegs, -1), float(qd[0]),
                   float(qd[1]), float(qd[2]), qd[model.hip_dofs].copy(),
                   np.array([qd[d] for d in rims]).reshape(model.nlegs, -1),
                   float(q[r]) if r >= 0 else 0.0, float(qd[r]) if r >= 0 else 0.0)

    def mirrored(self) -> "SagittalState":
        """Left and right legs exchanged and the roll reversed (six legs; the robot's tripod
        mirror: its reflection in its sagittal plane)."""
        n = len(self.hip)
        if n != 6:
            raise HexleapError("only a six-leg state has a tripod mirror")
        swap = [3, 4, 5, 0, 1, 2]
        return replace(self, hip=self.hip[swap], rim=self.rim[swap],
                       hip_rate=self.hip_rate[swap], rim_rate=self.rim_rate[swap],
                       roll=-self.roll, roll_rate=-self.roll_rate)


def body_states(model: SagittalModel, q, qd) -> np.ndarray:
    """The kernels' per-body state array at (q, qd) (:mod:`~hexleap.model.sagittal.dynamics`)."""
    bs = np.zeros((model.nb, N_S))
    kinematics(model.body_f, model.body_i, np.asarray(q, float), np.asarray(qd, float), bs)
    return bs


def outputs(model: SagittalModel, state: SagittalState) -> dict[str, float]:
    """The whole robot's COM (x, z) and velocity, pitch and pitch rate, roll and roll rate
    (the trial's names; roll 0 for a model without it)."""
    q, qd = state.vectors(model)
    cx, cz, vx, vz = com_state(model.body_f, body_states(model, q, qd))
    roll = model.has_roll
    return {"x": state.x + cx, "z": state.z + cz, "vx": vx, "vz": vz, "pitch": state.pitch,
            "pitch_rate": state.pitch_rate, "roll": state.roll if roll else 0.0,
            "roll_rate": state.roll_rate if roll else 0.0}



def energy(model: SagittalModel, state: SagittalState) -> dict[str, float]:
    """Kinetic energy (1/2 qd' M qd, the hips' armature included), gravitational potential
    (from z = 0) and the rim springs' energy [J]."""
    q, qd = state.vectors(model)
    bs = body_states(model, q, qd)
    M = np.zeros(model.n_mass)
    mass_matrix(model.body_f, model.body_i, model.dof_f, model.dof_i, bs,
                np.zeros((model.nb, 4)), M)
    mv = np.zeros(model.nv)
    multiply(model.dof_i, M, qd, mv)
    g = model.consts[K_GRAVITY]
    return {"kinetic": 0.5 * float(qd @ mv),
            "gravity": float(g * (model.body_f[:, B_MASS] * (q[1] + bs[:, S_CZ])).sum()),
            "spring": 0.5 * float((model.dof_f[:, D_STIFFNESS] * q * q).sum())}


__all__ = ["SagittalState", "outputs", "body_states", "energy"]
