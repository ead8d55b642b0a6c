"""allocsvc-compliance: simulated ideal effectors driven through allocsvc over Zenoh.

A separate program: it speaks allocsvc's wire contract over Zenoh and never imports allocsvc.
See `controller` for the control law, `simulation` for the world, `effector` for the virtual
robot interface, `cli` for the command line.
"""

__version__ = "0.1.0"
