"""A torque-controlled arm behind the virtual robot interface (the MuJoCo world's robots).

The arm takes the same `EffectorCommand` as an ideal effector, in compliance mode: a reference
hand pose and twist in its base frame, a wrench w the hand should apply to the load, and a
Cartesian impedance (stiffness K, damping D per base-axis direction). Every tick (1 kHz) it
turns them into joint torques from its encoders (q, q̇) and its own model (Pinocchio, the same
URDF MuJoCo simulates):

    τ = RNEA(q, q̇, q̈_ref) + J(q)ᵀ [w + K ∘ e + D ∘ (v_ref − J q̇)]
        + (I − Jᵀ J⁺ᵀ) (k_n (q_home − q) − d_n q̇)

with e = (p_ref − p, log(R_ref Rᵀ)) the hand's pose error (base axes), J the hand Jacobian
([linear; angular], base axes, at the hand origin), and the last term a joint-space posture
impedance in the null space of J (it acts only on a redundant arm, the Panda's elbow).
RNEA(q, q̇, q̈_ref) = M q̈_ref + C q̇ + g(q) is the arm's own inverse dynamics (gravity in the
*modelled* base axes), q̈_ref = J⁺ (a_ref − J̇ q̇) with a_ref the command's acceleration (the
plan's, eq. 2 differentiated twice): without it the arms' own inertia makes every hand lag its
reference differently while the load accelerates, which squeezes the load. The torques are
limited to the URDF's effort limits (a drive saturates); the unlimited demand is kept for the
report's effort ratio.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .effector import EffectorCommand, EffectorState
from .robot_models import ArmModel
from .spatial import FloatArray, Pose, rotvec_from_rotation


@dataclass(frozen=True)
class PostureGains:
    """The null-space posture impedance of a redundant arm.

    Attributes
    ----------
    stiffness_nm_per_rad
        k_n [N m/rad].
    damping_nms_per_rad
        d_n [N m s/rad].
    """

    stiffness_nm_per_rad: float = 20.0
    damping_nms_per_rad: float = 2.0


class TorqueArm:
    """One arm's joint-torque controller (see the module docstring).

    Parameters
    ----------
    name
        Robot name (commands must carry it).
    model
        The controller's Pinocchio model of the arm.
    gravity_in_base
        Gravity in the arm's modelled base axes [m/s²].
    q_home
        Posture the null-space term pulls towards [rad].
    """

    def __init__(
        self,
        name: str,
        model: ArmModel,
        gravity_in_base: FloatArray,
        q_home: FloatArray,
        posture: PostureGains | None = None,
    ) -> None:
        self.name = name
        self.model = model
        self.gravity_in_base = np.asarray(gravity_in_base, dtype=float)
        self.q_home = np.asarray(q_home, dtype=float)
        self.posture = posture or PostureGains()
        self.command: EffectorCommand | None = None
        self.redundant = model.nq > 6
        self._pose = Pose.identity()
        self._jacobian = np.zeros((6, model.nq))

    def state(
        self, time_s: float, q: FloatArray, dq: FloatArray, sensor: FloatArray
    ) -> EffectorState:
        """The robot state from the encoders and the wrist sensor (load on hand, hand axes)."""
        self._pose, self._jacobian = self.model.kinematics(q)
        command = self.command
        return EffectorState(
            robot=self.name,
            seq=command.seq if command else -1,
            time_s=time_s,
            modes=command.modes if command else ("compliance",) * 6,
            hand_in_base=self._pose,
            twist_in_base=self._jacobian @ dq,
            sensor_in_hand=np.asarray(sensor, dtype=float),
            offset_in_base=np.zeros(6),
        )

    def torque(self, q: FloatArray, dq: FloatArray) -> FloatArray:
        """The unlimited torque demand [N m] for the last command (uses `state`'s kinematics)."""
        command = self.command
        if command is None:
            return self.model.gravity_torque(q, self.gravity_in_base)
        pose, jacobian = self._pose, self._jacobian
        # J⁺ = Jᵀ (J Jᵀ)⁻¹ (J has full row rank away from singularities)
        pseudo_inverse = np.linalg.solve(jacobian @ jacobian.T, jacobian).T
        ddq_ref = pseudo_inverse @ (
            command.acceleration_in_base - self.model.hand_bias_acceleration(q, dq)
        )
        tau = self.model.inverse_dynamics(q, dq, ddq_ref, self.gravity_in_base)
        error = np.concatenate(
            [
                command.hand_in_base.position - pose.position,
                rotvec_from_rotation(command.hand_in_base.rotation @ pose.rotation.T),
            ]
        )
        wrench = (
            command.wrench_in_base
            + command.stiffness * error
            + command.damping * (command.twist_in_base - jacobian @ dq)
        )
        tau = tau + jacobian.T @ wrench
        if self.redundant:
            null = np.eye(self.model.nq) - jacobian.T @ pseudo_inverse.T
            gains = self.posture
            tau = tau + null @ (
                gains.stiffness_nm_per_rad * (self.q_home - q) - gains.damping_nms_per_rad * dq
            )
        return tau

    def apply(self, command: EffectorCommand) -> None:
        """Take `command` (it stays in force until the next one)."""
        if command.robot != self.name:
            raise ValueError(f"command for robot {command.robot!r} sent to {self.name!r}")
        self.command = command

    def limited(self, tau: FloatArray) -> FloatArray:
        """`tau` clipped to the effort limits (the drives saturate)."""
        limit = self.model.effort_limit
        return np.asarray(np.clip(tau, -limit, limit))
