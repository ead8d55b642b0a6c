# One arm's wrench on the load, at its grapple origin, task-frame axes [N], [N m].

string name
geometry_msgs/Wrench wrench

# Replies only: the limits this arm's wrench is at (with limits), its joint torques [N m or N]
# and max |tau_j| / limit_j (with a robot model; NaN without limits). Requests leave them empty.
string[] active_limits
float64[] joint_torques
float64 effort_ratio
