"""The sagittal model: a multibody copy of the MuJoCo robot, pitching and rolling, that predicts
its leaps.

The paper's three-leg R-SLIP model cannot predict the MuJoCo robot's take-offs (errors of
0.5-1.6 m/s in the take-off velocities). This model can: the body's four degrees
of freedom (x, z, pitch and a small-angle roll, ``[sagittal] roll``) and six separate hips
(each leg in its vertical plane at its hip's lateral offset, so that the legs' loads balance
in roll as on the robot), each leg the robot's own flexible rim (its pieces with mass, on its
hinges), MuJoCo's soft contacts on every rim piece's tread edges and on the shell's corners
(and an optional obstacle box), eq. (8) with the
driver's current clip, the robot's 500 Hz PD-to-voltage leap control, MuJoCo's
``implicitfast`` step at the robot's 0.25 ms. Every number comes from the robot's parameter set
and ``[model]`` settings; what only this model has is :class:`SagittalSettings`.

Modules, one job each:

* :mod:`~.settings` -- :class:`SagittalSettings` (``[sagittal]``: effective friction per
  stance, variants, contact solver);
* :mod:`~.structure` -- :func:`build_model`: the packed tree (:class:`SagittalModel`);
* :mod:`~.dynamics` -- compiled kinematics, mass matrix, bias forces, tree factorisation;
* :mod:`~.contact` -- compiled contact geometry, soft constraints and the contact solve;
* :mod:`~.control` -- the leap control's references (:class:`HipReferences`) and the PD law;
* :mod:`~.integrator` -- the compiled step and run loop;
* :mod:`~.state` -- :class:`SagittalState` and its named :func:`outputs`;
* :mod:`~.simulate` -- :func:`simulate`, the public run;
* :mod:`~.from_mujoco` -- :func:`state_from_mujoco`: the MuJoCo robot's state as a sagittal one;
* :mod:`~.bench` -- :func:`~.bench.run_benchmark`: speed beside a bare ``mj_step`` loop.
"""

from hexleap.model.kernel_cache import invalidate_stale_cache

KERNEL_MODULES = ("contact.py", "control.py", "dynamics.py", "integrator.py", "structure.py",
                  "../flight.py")
"""The modules with numba-cached kernels (the cache is dropped when any of them changes:
hexleap.model.kernel_cache says why)."""


def _invalidate() -> None:
    from pathlib import Path
    invalidate_stale_cache(Path(__file__).parent, KERNEL_MODULES)


_invalidate()

from hexleap.model.sagittal.control import (Control, HipReferences, constant_voltage,  # noqa: E402
                                            leap_control, motors_off, table_control)
from hexleap.model.sagittal.from_mujoco import (  # noqa: E402
    robot_outputs, sagittal_kinetic_energy, state_from_mujoco, state_from_reading,
    state_from_sim)
from hexleap.model.sagittal.settings import SagittalSettings  # noqa: E402
from hexleap.model.sagittal.simulate import (Flight, Obstacle, SagittalRun, Stop,  # noqa: E402
                                             Trajectory, simulate)
from hexleap.model.sagittal.state import SagittalState, outputs  # noqa: E402
from hexleap.model.sagittal.structure import SagittalModel, build_model  # noqa: E402

__all__ = ["SagittalSettings", "SagittalModel", "build_model", "SagittalState", "outputs",
           "Control", "HipReferences", "leap_control", "table_control", "constant_voltage",
           "motors_off", "simulate", "Stop", "Obstacle", "Flight", "Trajectory", "SagittalRun",
           "state_from_mujoco", "state_from_sim", "state_from_reading", "robot_outputs",
           "sagittal_kinetic_energy"]
