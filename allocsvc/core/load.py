"""The rigid load and the wrench h its motion requires from the arms (eq. 6).

All vectors are in task axes R; torques are about the centre of mass c.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from numpy.typing import NDArray

Array = NDArray[np.float64]

STANDARD_GRAVITY_IN_TASK: Array = np.array([0.0, 0.0, -9.81])
"""Default gravity [m/s²] in task axes (docs/design.md §4)."""


def _zeros3() -> Array:
    return np.zeros(3)


@dataclass(frozen=True)
class RigidLoad:
    """A rigid payload held by the arms.

    Attributes
    ----------
    mass
        m [kg], > 0.
    inertia_in_load
        Inertia tensor about the CoM in load-frame axes [kg m²], symmetric positive definite.
    com_in_load
        Centre of mass in the load frame [m].
    transform_load_to_task
        Pose L of the load frame in the task frame.
    com_velocity_in_task, angular_velocity_in_task
        Twist of the CoM, task axes [m/s], [rad/s].
    com_acceleration_in_task, angular_acceleration_in_task
        Desired (ordinary) acceleration of the CoM a_c and ω̇, task axes [m/s²], [rad/s²].
    """

    mass: float
    inertia_in_load: Array
    com_in_load: Array = field(default_factory=_zeros3)
    transform_load_to_task: pin.SE3 = field(default_factory=pin.SE3.Identity)
    com_velocity_in_task: Array = field(default_factory=_zeros3)
    angular_velocity_in_task: Array = field(default_factory=_zeros3)
    com_acceleration_in_task: Array = field(default_factory=_zeros3)
    angular_acceleration_in_task: Array = field(default_factory=_zeros3)

    @property
    def com_in_task(self) -> Array:
        """Position r_c of the CoM in the task frame [m]."""
        return np.asarray(self.transform_load_to_task.act(self.com_in_load), dtype=float)

    @property
    def inertia_in_task(self) -> Array:
        """I_w = R_L · I · R_Lᵀ, the inertia about the CoM in task axes [kg m²]."""
        rotation = self.transform_load_to_task.rotation
        return np.asarray(rotation @ self.inertia_in_load @ rotation.T, dtype=float)


def momentum_rate(load: RigidLoad) -> Array:
    """Rate of change of the load's momentum at the CoM, task axes: [m·a_c; I_w·ω̇ + ω×(I_w·ω)].

    The direct formula, equal to Pinocchio's ``I*α + I.vxiv(ν)`` with the spatial acceleration
    α = (a_c − ω × v_c, ω̇) (docs/design.md §5): at the CoM the linear terms
    m·(a_c − ω×v_c) + m·ω×v_c collapse to m·a_c. Computed on Python floats: this runs once per
    solve request, where three pin object round trips cost more than the whole closed form.
    """
    w0, w1, w2 = np.asarray(load.angular_velocity_in_task, dtype=float).tolist()
    inertia = load.inertia_in_task
    l0, l1, l2 = (inertia @ np.asarray(load.angular_velocity_in_task, dtype=float)).tolist()
    t0, t1, t2 = (inertia @ np.asarray(load.angular_acceleration_in_task, dtype=float)).tolist()
    out = np.empty(6)
    out[:3] = load.mass * np.asarray(load.com_acceleration_in_task, dtype=float)
    out[3] = t0 + w1 * l2 - w2 * l1
    out[4] = t1 + w2 * l0 - w0 * l2
    out[5] = t2 + w0 * l1 - w1 * l0
    return out


def required_wrench(
    load: RigidLoad,
    gravity_in_task: Array = STANDARD_GRAVITY_IN_TASK,
    task_wrench_in_task: Array | None = None,
) -> Array:
    """Wrench h = B·φ the arms must apply together, at the CoM, task axes (eq. 6, 11).

    h = [m·(a_c − g) + f_task; I_w·ω̇ + ω×(I_w·ω) + t_task], where the task wrench is what the
    load must exert ON the environment (so f_ext = m·g − f_task).

    Parameters
    ----------
    load
        The load and its motion.
    gravity_in_task
        g [m/s²], task axes.
    task_wrench_in_task
        [force [N]; torque [N m]] the load exerts on the environment, at the CoM, task axes.
    """
    h = momentum_rate(load)
    h[:3] -= load.mass * np.asarray(gravity_in_task, dtype=float)
    if task_wrench_in_task is not None:
        h += np.asarray(task_wrench_in_task, dtype=float)
    return h
