# The robot that holds a grapple: its model, configuration and effort limits, so that the
# reply carries its joint torques (and, when asked, keeps them within the limits).

# A model name listed by allocsvc's info (e.g. ur5); empty when `urdf` is given.
string model

# URDF text (kinematics and dynamics); empty when `model` is given.
string urdf

# The model frame held rigidly at the grapple; empty: the named model's tool frame.
string frame

# That frame in the grapple frame [m]; the default pose is the identity.
geometry_msgs/Pose frame_in_grapple

# The model's root frame in the task frame [m]; the default pose is the identity.
geometry_msgs/Pose base

# Joint positions (model order, nq), velocities and accelerations (nv); empty dq, ddq: zero.
float64[] q
float64[] dq
float64[] ddq

# Joint effort limits (nv) [N m or N], +inf for a joint without one; empty: the model's own.
float64[] effort_limit

# Keep every joint torque within its limit (a limit of the allocation).
bool enforce_effort_limit true
