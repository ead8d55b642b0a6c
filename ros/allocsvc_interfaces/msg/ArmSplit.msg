# One arm's measured wrench split into the part that moves the load and the part the arms
# only squeeze it with; at the grapple origin, task-frame axes [N], [N m].

string name
geometry_msgs/Wrench coactive
geometry_msgs/Wrench counteractive
