# One arm's grasp of the payload, its cost and, optionally, its limits and robot model.

# Unique among the arms of a request.
string name

# The grapple frame in the load frame [m]; its origin is where this arm's wrench acts.
geometry_msgs/Pose grapple

# The cost C of this arm's wrench [force; torque], in the axes of cost_frame: empty: identity;
# 1 number: a weight w (C = w I); 6: the diagonal; 36: a symmetric positive definite 6 x 6
# matrix, row-major.
float64[] cost

# Axes the cost is stated in: task (also when empty), load or grapple.
string cost_frame

# Limits on this arm's wrench; empty: none.
ArmLimits[<=1] limits

# The robot that holds this grapple; empty: none.
RobotModel[<=1] robot
