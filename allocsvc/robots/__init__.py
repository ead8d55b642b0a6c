"""Robot models of the arms (Pinocchio): the registry, URDF text, joint torques, kinematics.

A layer of its own above the kernels (its joint torques are the robot kernel's): it knows rigid
bodies and joints, never JSON. Modules:

- `models`: `RobotModel`, the named registry (example-robot-data) and URDF text, cached.
- `arm_robot`: an arm's robot in a request and the affine map φ_i ↦ τ_i (the robot kernel).
- `tree`: a model's kinematic tree packed for the robot kernel.
- `ik`: differential inverse kinematics along a hand trajectory.
"""

from .arm_robot import (
    ArmRobot,
    TorqueMap,
    TorqueMaps,
    base_holding,
    effort_ratio,
    effort_ratios,
    joint_torques,
    placement_rows,
    robot_maps,
    torque_map,
    torque_maps,
)
from .models import (
    REGISTRY,
    RobotModel,
    loaded_model,
    named_model,
    parsed_urdf_model,
    registry_models,
    urdf_model,
)

__all__ = [
    "REGISTRY",
    "ArmRobot",
    "RobotModel",
    "TorqueMap",
    "TorqueMaps",
    "base_holding",
    "effort_ratio",
    "effort_ratios",
    "joint_torques",
    "loaded_model",
    "named_model",
    "parsed_urdf_model",
    "placement_rows",
    "registry_models",
    "robot_maps",
    "torque_map",
    "torque_maps",
    "urdf_model",
]
