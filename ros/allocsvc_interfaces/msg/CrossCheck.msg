# The closed form re-solved by a second solver and compared.

string solver
float64 max_abs_diff
float64 tolerance
bool agrees
