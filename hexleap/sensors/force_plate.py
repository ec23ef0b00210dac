"""A force plate set into the runway: the ground reaction force the robot gets from a 0.4 x
0.6 m patch of the floor, sampled at 1 kHz.

The paper's plate is a Bertec 4060-07 (Sec. V): 0.4 m x 0.6 m (the "4060"), flush with the
runway. We lay it 0.4 m fore-aft by 0.6 m across: the robot's tracks are 0.45 m apart (shell
plus legs), so only across does the plate carry all six legs of a robot standing on it.
We model it as a *region of the floor*, not a separate geom: a box flush with a plane would
give a leg on it two overlapping contacts (plane and box) and a stiffer ground exactly where we
measure. The floor's contacts whose contact point lies inside the plate's rectangle
are the plate's; the force on the robot is summed over them from MuJoCo's constraint forces
(``mj_contactForce``, rotated to the world frame). Obstacles or other static geoms on the
plate are not counted (the real plate would weigh them once, a constant offset it is zeroed
for).

Recorded: the ground reaction force *on the robot*, world frame (x fore-aft, y lateral, z up;
standing: +m g), and the centre of pressure (NaN without load). Rate: ``RATE_HZ`` = 1 kHz, the
force-plate class's usual rate; it must divide the physics rate (4 kHz by default). Each sample
is the mean force of the physics steps since the last one (:meth:`ForcePlate.add_step`, called
once per step with that step's forces solved), stamped at the mean of their start times: a real
plate's anti-alias low-pass, as a boxcar. The samples' sum times the sample period is then the
integrator's own impulse, whatever the rate; one physics state a sample would alias a leg's
impact, whose spike lasts a few physics steps (0.25 ms each), into a 1-2 ms sample period.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from hexleap.config_tables import check_fields, setting
from hexleap.errors import HexleapError
from hexleap.robot import constants as C

RATE_HZ = 1000.0
"""Force plate sampling rate [Hz] (Bertec-class; ours)."""
SIZE_M = (0.4, 0.6)
"""Plate extent fore-aft (x) and across (y) [m]: a Bertec 4060 (paper Sec. V), laid across."""
CENTER_M = (0.0, 0.0)
"""Default plate centre on the runway [m]: under the robot's start."""


SECTION = "instruments.plate"
"""The force plate's config table (``[instruments.plate]`` of an experiment)."""


@dataclass(frozen=True)
class PlateSpec:
    """Where the plate lies in the runway and how fast it samples."""

    center: tuple[float, float] = setting(CENTER_M, "Plate centre (x, y) on the runway.",
                                          unit="m")
    size: tuple[float, float] = setting(SIZE_M, "Plate extent fore-aft and across.", unit="m",
                                        lo=0.0, lo_open=True)
    rate: float = setting(RATE_HZ, "Sampling rate; must divide the physics rate.", unit="Hz",
                          lo=0.0, lo_open=True)

    def __post_init__(self) -> None:
        check_fields(self, SECTION)


class ForcePlate:
    """Reads the plate's force from a model's contacts; keeps its own sample list."""

    prefix = "plate"

    def __init__(self, model: mujoco.MjModel, spec: PlateSpec | None = None) -> None:
        self.spec = spec or PlateSpec()
        self.model = model
        self.floor = model.geom(C.FLOOR).id
        # the robot: every geom on a moving body (the world body's geoms are the scenery)
        self.robot = model.geom_bodyid != 0
        dt = model.opt.timestep
        self.every = round(1.0 / (self.spec.rate * dt))  # physics steps between samples
        if self.every < 1 or abs(self.every * dt * self.spec.rate - 1.0) > 1e-6:
            raise HexleapError(f"[{SECTION}] rate = {self.spec.rate!r} Hz must divide the "
                               f"physics rate {1 / dt:g} Hz")
        cx, cy = self.spec.center
        hx, hy = self.spec.size[0] / 2, self.spec.size[1] / 2
        self.lo = np.array([cx - hx, cy - hy])
        self.hi = np.array([cx + hx, cy + hy])
        self._f6 = np.zeros(6)
        self._elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._root, self.reach = _robot_reach(model, self.robot)
        # the steps since the last sample: their forces' sum, the vertical forces' moment
        # about the origin (x, y) and their start times' sum
        self._k = 0
        self._f_sum = np.zeros(3)
        self._m_sum = np.zeros(2)
        self._t_sum = 0.0
        self._h = dt
        self.times: list[float] = []
        self.forces: list[np.ndarray] = []
        self.cops: list[np.ndarray] = []

    def force(self, data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
        """Ground reaction force on the robot (3,) [N] and centre of pressure (2,) [m]."""
        nc = data.ncon
        if nc:
            con = data.contact
            xy = con.pos[:nc, :2]
            inside = ((xy >= self.lo) & (xy <= self.hi)).all(axis=1)
            if inside.any():  # most samples of a run have no contact on the plate: cheap exit
                g1, g2 = con.geom1[:nc], con.geom2[:nc]
                on = inside & (con.efc_address[:nc] >= 0) & (
                    ((g1 == self.floor) & self.robot[g2]) | ((g2 == self.floor) & self.robot[g1]))
                idx = np.flatnonzero(on)
                if len(idx):
                    f = self._contact_forces(data, idx)
                    f[g1[idx] != self.floor] *= -1.0  # the force on the robot, not the floor
                    total = f.sum(axis=0)
                    if total[2] > 1e-9:
                        return total, (f[:, 2] @ xy[idx]) / total[2]
                    return total, np.full(2, np.nan)
        return np.zeros(3), np.full(2, np.nan)

    def _contact_forces(self, data: mujoco.MjData, idx: np.ndarray) -> np.ndarray:
        """World-frame force (k, 3) geom1 exerts on geom2 in each contact ``idx``.

        The contact frame's rows are the normal (from geom1 to geom2) and two tangents. With
        elliptic cones and condim >= 3 the frame-local force is the constraint force itself
        (what ``mj_contactForce`` returns), read here for all contacts at once."""
        con = data.contact
        frame = con.frame[idx].reshape(-1, 3, 3)
        if self._elliptic and (con.dim[idx] >= 3).all():
            local = data.efc_force[con.efc_address[idx][:, None] + np.arange(3)]
        else:
            local = np.empty((len(idx), 3))
            for j, i in enumerate(idx):
                mujoco.mj_contactForce(self.model, data, int(i), self._f6)
                local[j] = self._f6[:3]
        return np.einsum("kij,ki->kj", frame, local)

    def add_step(self, data: mujoco.MjData) -> None:
        """One physics step just taken (``mj_step`` or ``mj_step2``: ``data``'s contacts and
        constraint forces are those the step integrated, from the state it started at); every
        ``every``-th call writes a sample, the mean over the steps since the last."""
        # most steps of a run the robot is nowhere near the plate: no contact to look at
        x, y = data.xpos[self._root, :2].tolist()
        if (self.lo[0] - self.reach <= x <= self.hi[0] + self.reach
                and self.lo[1] - self.reach <= y <= self.hi[1] + self.reach):
            f, cop = self.force(data)
            self._f_sum += f
            if f[2] > 1e-9:
                self._m_sum += f[2] * cop
        self._t_sum += data.time - self._h
        self._k += 1
        if self._k == self.every:
            k, fz = self._k, self._f_sum[2]
            self.times.append(self._t_sum / k)
            self.forces.append(self._f_sum / k)
            self.cops.append(self._m_sum / fz if fz > 1e-9 else np.full(2, np.nan))
            self._k, self._t_sum = 0, 0.0
            self._f_sum = np.zeros(3)
            self._m_sum = np.zeros(2)

    def arrays(self) -> dict[str, np.ndarray]:
        """``plate_time_s``, ``plate_force`` (k, 3) [N], ``plate_cop`` (k, 2) [m]."""
        return {"plate_time_s": np.array(self.times),
                "plate_force": np.array(self.forces).reshape(-1, 3),
                "plate_cop": np.array(self.cops).reshape(-1, 2)}


REACH_MARGIN_M = 0.02
"""Added to the robot's rigid reach: what a flexible leg's bending could add [m], generous."""


def _robot_reach(model: mujoco.MjModel, robot: np.ndarray) -> tuple[int, float]:
    """The free-floating root body and the farthest any robot geom can get from it [m]: for
    each geom, its leg's hip (the root's child body it hangs from) as far as it is now, plus
    the geom's distance from that hip and its bounding sphere, however the hips turn."""
    root = int(model.jnt_bodyid[np.flatnonzero(model.jnt_type == mujoco.mjtJoint.mjJNT_FREE)[0]])
    data = mujoco.MjData(model)
    if model.nkey:
        mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_kinematics(model, data)
    reach = 0.0
    for g in np.flatnonzero(robot):
        b = int(model.geom_bodyid[g])
        while b != root and int(model.body_parentid[b]) != root:
            b = int(model.body_parentid[b])
        hip = np.linalg.norm(data.xpos[b] - data.xpos[root])
        reach = max(reach, hip + np.linalg.norm(data.geom_xpos[g] - data.xpos[b])
                    + model.geom_rbound[g])
    return root, float(reach) + REACH_MARGIN_M
