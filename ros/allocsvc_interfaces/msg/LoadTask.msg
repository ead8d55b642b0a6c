# One tick of a control loop: the payload's state and the task (the fields of a Solve
# request). allocsvc answers every one with a WrenchCommands message.

# stamp: when the state holds; frame_id: the task frame. Both are copied into the answer.
std_msgs/Header header

LoadState load

# Gravitational acceleration, task-frame axes [m/s^2] (e.g. 0, 0, -9.81).
geometry_msgs/Vector3 gravity

# The wrench the load must exert on the environment, at the centre of mass, task axes.
geometry_msgs/Wrench task_wrench

# The net wrench the arms must apply (then the dynamics are not evaluated); empty: computed.
geometry_msgs/Wrench[<=1] required_wrench

Arm[] arms

# A commanded squeeze, 6 numbers per arm stacked like the wrenches; empty: none.
float64[] internal_wrench

SolveOptions options
