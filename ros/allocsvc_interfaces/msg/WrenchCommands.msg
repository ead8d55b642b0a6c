# The answer to one LoadTask message: every arm's wrench on the load, in one message.

# Copied from the LoadTask message this answers.
std_msgs/Header header

# optimal, infeasible or cross_check_failed; empty with an error.
string status

# closed_form or the solver's name.
string method

# The wrench each arm applies to the load at its grapple origin, task-frame axes.
ArmWrench[] arms

# The net wrench h the arms apply, at the centre of mass, task axes.
geometry_msgs/Wrench required_wrench

# phi^T C phi and max |B phi - h|; NaN when there is none (infeasible).
float64 cost
float64 residual

# "code: message" per warning (e.g. ill_conditioned).
string[] warnings

# Empty on success; else one of invalid_request, infeasible, solver_failed, too_large,
# unsupported_version, internal, and what went wrong (with the field to blame).
string error_code
string error_message
