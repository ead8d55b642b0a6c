"""A torque-controlled arm behind the virtual robot interface (the MuJoCo world's robots).

The arm takes the same `EffectorCommand` as an ideal effector, in compliance mode: a reference
hand pose and twist in its base frame, a wrench w the hand should apply to the load, and a
Cartesian impedance (stiffness K, damping D per base-axis direction). Every tick (1 kHz) it
turns them into joint torques from its encoders (q, q̇) and its own model (Pinocchio, the same
URDF MuJoCo simulates):

    τ = RNEA(q, q̇, q̈_ref) + J(q)ᵀ [w + K ∘ e + D ∘ (v_ref − J q̇)]
    q̈_ref = J⁺ (a_ref − J̇ q̇) + (I − J⁺ J) (ω_n² (q_home − q) − 2 ζ ω_n q̇)

with e = (p_ref − p, log(R_ref Rᵀ)) the hand's pose error (base axes), J the hand Jacobian
([linear; angular], base axes, at the hand origin), J⁺ = Jᵀ (J Jᵀ)⁻¹, and a_ref the command's
acceleration (the plan's). RNEA(q, q̇, q̈) = M q̈ + C q̇ + g(q) is the arm's own inverse
dynamics (gravity in the *modelled* base axes): without the acceleration feed-forward the arms'
own inertia makes every hand lag its reference differently while the load accelerates, which
squeezes the load. The last term of q̈_ref is a posture behaviour in the null space of J (it
acts only on a redundant arm, the Panda's elbow), stated as an *acceleration* and executed
through RNEA: with an exact model the closed loop then obeys M (q̈ − q̈_ref) = Jᵀ (hand force
error), so the elbow's own motion puts no force on the hand. (A posture *torque* projected with
I − Jᵀ J⁺ᵀ holds statically but not in motion: M⁻¹ couples it into the hand's acceleration,
and the two Pandas squeezed the load by 2–3.5 N while it moved.) The torques are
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
    """The null-space posture behaviour of a redundant arm (a joint-space acceleration).

    Attributes
    ----------
    natural_frequency_rad_s
        ω_n [rad/s].
    damping_ratio
        ζ [-].
    """

    natural_frequency_rad_s: float = 6.0
    damping_ratio: float = 1.0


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
        self._bias_acceleration = np.zeros(6)
        self._effort_floor = -model.effort_limit

    def state(
        self, time_s: float, q: FloatArray, dq: FloatArray, sensor: FloatArray
    ) -> EffectorState:
        """The robot state from the encoders and the wrist sensor (load on hand, hand axes)."""
        self._pose, self._jacobian, self._bias_acceleration = self.model.motion(q, dq)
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
        """The unlimited torque demand [N m] for the last command (uses `state`'s kinematics and
        J̇ q̇: call it with the q, q̇ `state` had)."""
        command = self.command
        if command is None:
            return self.model.gravity_torque(q, self.gravity_in_base)
        pose, jacobian = self._pose, self._jacobian
        # J⁺ = Jᵀ (J Jᵀ)⁻¹ (J has full row rank away from singularities)
        pseudo_inverse = np.linalg.solve(jacobian @ jacobian.T, jacobian).T
        ddq_ref = pseudo_inverse @ (command.acceleration_in_base - self._bias_acceleration)
        if self.redundant:
            gains = self.posture
            omega = gains.natural_frequency_rad_s
            posture = omega * omega * (self.q_home - q) - 2.0 * gains.damping_ratio * omega * dq
            ddq_ref = ddq_ref + posture - pseudo_inverse @ (jacobian @ posture)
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
        return np.asarray(tau + jacobian.T @ wrench)

    def apply(self, command: EffectorCommand) -> None:
        """Take `command` (it stays in force until the next one)."""
        if command.robot != self.name:
            raise ValueError(f"command for robot {command.robot!r} sent to {self.name!r}")
        self.command = command

    def limited(self, tau: FloatArray) -> FloatArray:
        """`tau` clipped to the effort limits (the drives saturate)."""
        return np.minimum(np.maximum(tau, self._effort_floor), self.model.effort_limit)
