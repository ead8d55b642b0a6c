"""The load: a free rigid body, Newton–Euler equations, semi-implicit (symplectic) Euler.

The state is that of the CoM (position, velocity, task axes) plus the load frame's attitude as a
unit quaternion and the angular velocity in task axes. One step (paper eq. 6):

    v_c ← v_c + dt · (f / m + g)                        f: every force but gravity [N]
    ω   ← ω   + dt · I_w⁻¹ (τ_c − ω × I_w ω),  I_w = R I_C Rᵀ
    p_c ← p_c + dt · v_c                                (the *new* velocity: symplectic)
    q   ← exp(dt · ω) ⊗ q, then renormalised

Velocities are updated from the forces at the current configuration, positions from the updated
velocities — first order, but symplectic, so the stiff, lightly damped grasp springs neither gain
nor lose energy artificially at the step sizes used (ω_max · dt ≈ 0.3).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .spatial import (
    FloatArray,
    Pose,
    cross3,
    quat_from_rotation,
    quat_from_rotvec,
    quat_multiply,
    rotation_from_quat,
)


@dataclass(frozen=True)
class LoadParameters:
    """Inertial parameters of the load.

    Attributes
    ----------
    mass_kg
        Mass m [kg].
    inertia_in_load
        Inertia about the CoM, load-frame axes [kg m²] (3×3, SPD).
    com_in_load
        CoM position in the load frame [m].
    """

    mass_kg: float
    inertia_in_load: FloatArray
    com_in_load: FloatArray

    def to_wire(self) -> dict[str, object]:
        """The ``mass``, ``inertia`` and ``com`` members of a wire ``load`` object."""
        return {
            "mass": float(self.mass_kg),
            "inertia": [[float(v) for v in row] for row in self.inertia_in_load],
            "com": [float(v) for v in self.com_in_load],
        }


@dataclass
class RigidLoad:
    """A rigid body's state and its symplectic Euler integrator.

    Attributes
    ----------
    params
        Mass, inertia, CoM.
    com_in_task
        CoM position in the task frame [m].
    com_velocity_in_task
        CoM velocity, task axes [m/s].
    quat_task_load
        Attitude of the load frame in the task frame, [x, y, z, w].
    angular_velocity_in_task
        Angular velocity, task axes [rad/s].
    """

    params: LoadParameters
    com_in_task: FloatArray
    com_velocity_in_task: FloatArray = field(default_factory=lambda: np.zeros(3))
    quat_task_load: FloatArray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    angular_velocity_in_task: FloatArray = field(default_factory=lambda: np.zeros(3))

    @staticmethod
    def at_pose(params: LoadParameters, load_in_task: Pose) -> RigidLoad:
        """A load at rest with its load frame at `load_in_task`."""
        return RigidLoad(
            params=params,
            com_in_task=load_in_task.transform_point(params.com_in_load),
            quat_task_load=quat_from_rotation(load_in_task.rotation),
        )

    @property
    def rotation_task_load(self) -> FloatArray:
        """R_task_load, the load frame's rotation."""
        return rotation_from_quat(self.quat_task_load)

    def pose(self) -> Pose:
        """The load frame in the task frame."""
        rotation = self.rotation_task_load
        return Pose(self.com_in_task - rotation @ self.params.com_in_load, rotation)

    def step(
        self,
        force_in_task: FloatArray,
        torque_about_com_in_task: FloatArray,
        gravity_in_task: FloatArray,
        dt_s: float,
    ) -> None:
        """Advance by `dt_s` [s] under a wrench at the CoM (task axes [N], [N m]) plus gravity."""
        rotation = self.rotation_task_load
        inertia_in_task = rotation @ self.params.inertia_in_load @ rotation.T
        omega = self.angular_velocity_in_task
        momentum_rate = torque_about_com_in_task - cross3(omega, inertia_in_task @ omega)
        self.com_velocity_in_task = self.com_velocity_in_task + dt_s * (
            force_in_task / self.params.mass_kg + gravity_in_task
        )
        self.angular_velocity_in_task = omega + dt_s * np.linalg.solve(
            inertia_in_task, momentum_rate
        )
        self.com_in_task = self.com_in_task + dt_s * self.com_velocity_in_task
        quat = quat_multiply(
            quat_from_rotvec(dt_s * self.angular_velocity_in_task), self.quat_task_load
        )
        self.quat_task_load = quat / np.linalg.norm(quat)
