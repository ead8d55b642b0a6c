"""allocsvc-compliance: simulated arms driven through allocsvc over Zenoh.

A separate program: it speaks allocsvc's wire contract over Zenoh and never imports allocsvc.
See `controller` for the control law, `simulation` for the fast world of ideal effectors,
`mujoco_world` for real arm models in MuJoCo (`torque_arm` their joint-torque control,
`robot_models` the URDFs), `effector` for the virtual robot interface, `cli` for the command
line.
"""

__version__ = "0.1.0"
