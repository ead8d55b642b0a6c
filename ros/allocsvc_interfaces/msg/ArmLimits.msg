# Limits on the wrench an arm applies to the load at its grapple origin. An empty array
# imposes nothing; component bounds hold along the axes of `frame`.

string FRAME_GRAPPLE="grapple"
string FRAME_LOAD="load"
string FRAME_TASK="task"

# Axes of the component bounds: grapple (also when empty), load or task.
string frame

# Empty, or 3 bounds [x, y, z] on the force [N]; an infinite entry is unbounded.
float64[] force_min
float64[] force_max

# Empty, or 3 bounds [x, y, z] on the torque about the grapple origin [N m]; infinite: unbounded.
float64[] torque_min
float64[] torque_max

# Bounds on the Euclidean norms, |f| <= force_norm_max [N], |t| <= torque_norm_max [N m];
# empty: none.
float64[<=1] force_norm_max
float64[<=1] torque_norm_max

# The contact model; empty: none.
Friction[<=1] friction
