"""Two arms hold a 12 kg box and accelerate it upwards: the library, no service needed."""

import numpy as np

from allocsvc.allocation import allocate
from allocsvc.core import AllocationProblem, RigidLoad, grasp_blocks, required_wrench


def main() -> None:
    load = RigidLoad(
        mass=12.0,
        inertia_in_load=np.diag([0.2, 0.3, 0.4]),
        com_acceleration_in_task=np.array([0.0, 0.0, 0.5]),
    )
    h = required_wrench(load)  # [m (a_c - g); ...] at the CoM, task axes
    problem = AllocationProblem(
        grasp_blocks=grasp_blocks([[0.3, 0, 0], [-0.3, 0, 0]], load.com_in_task),
        cost_blocks=np.stack([np.eye(6), 2.0 * np.eye(6)]),  # the right arm is twice as costly
        required_wrench=h,
        arm_names=("left", "right"),
    )
    answer = allocate(problem)
    for name, wrench in zip(problem.arm_names, answer.wrenches, strict=True):
        print(name, "force [N]", wrench[:3].round(3), "torque [N m]", wrench[3:].round(3))
    print("residual", answer.residual)


if __name__ == "__main__":
    main()
