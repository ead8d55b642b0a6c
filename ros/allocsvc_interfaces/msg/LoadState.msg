# The payload's mass properties and motion. SI units; frames as REP 103 (right-handed, z up).

# m: the mass [kg], > 0; com: the centre of mass in the load frame [m];
# ixx ... izz: the inertia about the centre of mass, load-frame axes [kg m^2], positive definite.
geometry_msgs/Inertia inertia

# The load frame in the task frame (position [m], unit quaternion).
geometry_msgs/Pose pose

# The twist of the centre of mass, task-frame axes [m/s], [rad/s].
geometry_msgs/Twist twist

# The desired acceleration of the centre of mass, task-frame axes [m/s^2], [rad/s^2].
geometry_msgs/Accel acceleration
