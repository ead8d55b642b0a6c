"""The planned load motion: one rest-to-rest segment with a quintic (C2) time law.

    s(τ) = 10τ³ − 15τ⁴ + 6τ⁵,  τ = (t − t_start) / T ∈ [0, 1]
    p(t) = p_0 + s Δp,   R(t) = exp(s θ) R_0      (θ a rotation vector in task axes)

so v = ṡ Δp, ω = ṡ θ, a = s̈ Δp, ω̇ = s̈ θ — all of the load-frame origin, task axes.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .spatial import FloatArray, Pose, cross3, rotation_from_rotvec


@dataclass(frozen=True)
class LoadSample:
    """The planned load state at one instant.

    Attributes
    ----------
    load_in_task
        Load frame in the task frame.
    velocity_in_task, angular_velocity_in_task
        Of the load-frame origin, task axes [m/s], [rad/s].
    acceleration_in_task, angular_acceleration_in_task
        Of the load-frame origin, task axes [m/s²], [rad/s²].
    """

    load_in_task: Pose
    velocity_in_task: FloatArray
    angular_velocity_in_task: FloatArray
    acceleration_in_task: FloatArray
    angular_acceleration_in_task: FloatArray

    def com_motion(self, com_in_load: FloatArray) -> tuple[FloatArray, FloatArray]:
        """CoM velocity [m/s] and classical acceleration [m/s²], task axes (rigid transfer)."""
        r = self.load_in_task.rotation @ com_in_load
        w, dw = self.angular_velocity_in_task, self.angular_acceleration_in_task
        velocity = self.velocity_in_task + cross3(w, r)
        acceleration = self.acceleration_in_task + cross3(dw, r) + cross3(w, cross3(w, r))
        return velocity, acceleration

    def shifted(self, offset_in_task: FloatArray) -> LoadSample:
        """The same sample with the load frame translated by `offset_in_task` [m]."""
        pose = Pose(self.load_in_task.position + offset_in_task, self.load_in_task.rotation)
        return LoadSample(
            pose,
            self.velocity_in_task,
            self.angular_velocity_in_task,
            self.acceleration_in_task,
            self.angular_acceleration_in_task,
        )


def quintic(tau: float) -> tuple[float, float, float]:
    """s(τ), ds/dτ, d²s/dτ² of the rest-to-rest quintic, clamped outside [0, 1]."""
    if tau <= 0.0:
        return 0.0, 0.0, 0.0
    if tau >= 1.0:
        return 1.0, 0.0, 0.0
    t2, t3 = tau * tau, tau * tau * tau
    return (
        10 * t3 - 15 * t3 * tau + 6 * t3 * t2,
        30 * t2 - 60 * t3 + 30 * t3 * tau,
        60 * tau - 180 * t2 + 120 * t3,
    )


@dataclass(frozen=True)
class LoadTrajectory:
    """Rest, one quintic segment from `start` by (`displacement`, `rotation`), rest.

    Attributes
    ----------
    start_in_task
        Load frame at the start.
    displacement_in_task
        Δp [m].
    rotation_in_task_rad
        θ, rotation vector in task axes [rad].
    start_time_s
        When the segment starts [s].
    duration_s
        Its length T [s] (> 0).
    """

    start_in_task: Pose
    displacement_in_task: FloatArray = field(default_factory=lambda: np.zeros(3))
    rotation_in_task_rad: FloatArray = field(default_factory=lambda: np.zeros(3))
    start_time_s: float = 0.0
    duration_s: float = 1.0

    def sample(self, time_s: float) -> LoadSample:
        """The planned state at `time_s` [s]."""
        period = self.duration_s
        s, ds, dds = quintic((time_s - self.start_time_s) / period)
        ds, dds = ds / period, dds / period**2
        dp, theta = self.displacement_in_task, self.rotation_in_task_rad
        pose = Pose(
            self.start_in_task.position + s * dp,
            rotation_from_rotvec(s * theta) @ self.start_in_task.rotation,
        )
        return LoadSample(pose, ds * dp, ds * theta, dds * dp, dds * theta)
