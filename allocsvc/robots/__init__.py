"""Robot models of the arms (Pinocchio): the registry, URDF text, joint torques, kinematics.

A layer of its own between the model (`allocsvc.core`) and the kernels: it knows rigid bodies
and joints, never JSON. Modules:

- `models`: `RobotModel`, the named registry (example-robot-data) and URDF text, cached.
- `arm_robot`: an arm's robot in a request and the affine map φ_i ↦ τ_i (RNEA, Jacobian).
- `ik`: differential inverse kinematics along a hand trajectory.
"""

from .arm_robot import (
    ArmRobot,
    PoseError,
    TorqueMap,
    TorqueMaps,
    arm_kinematics,
    base_holding,
    effort_ratio,
    effort_ratios,
    pose_error,
    task_point_jacobian,
    torque_map,
    torque_maps,
)
from .models import REGISTRY, RobotModel, named_model, registry_models, urdf_model

__all__ = [
    "REGISTRY",
    "ArmRobot",
    "PoseError",
    "RobotModel",
    "TorqueMap",
    "TorqueMaps",
    "arm_kinematics",
    "base_holding",
    "effort_ratio",
    "effort_ratios",
    "named_model",
    "pose_error",
    "registry_models",
    "task_point_jacobian",
    "torque_map",
    "torque_maps",
    "urdf_model",
]
