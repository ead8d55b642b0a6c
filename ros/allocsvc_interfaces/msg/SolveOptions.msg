# How to solve. Every field at its zero value means the service's default.

uint8 CROSS_CHECK_DEFAULT=0
uint8 CROSS_CHECK_ON=1
uint8 CROSS_CHECK_OFF=2

# auto (also when empty): the closed form when it satisfies every limit, else a solver;
# closed_form; qp: always a solver.
string method

# A solver named by allocsvc's info; empty: the default.
string solver

# The solver of the cross-check; empty: the default.
string cross_check_solver

# Re-solve with a second solver and compare: CROSS_CHECK_DEFAULT (the service's default, on
# for a lone request), CROSS_CHECK_ON or CROSS_CHECK_OFF.
uint8 cross_check

# true: an infeasible problem is an error (error_code infeasible), not a status.
bool strict

# true: the response carries the distribution matrix D.
bool return_distribution

# With limits: report (also when empty) or least_squares.
string on_infeasible

# Time budget [ms] counted from the request's arrival; 0: none.
float64 deadline_ms
