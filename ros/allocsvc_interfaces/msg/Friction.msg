# A unilateral frictional contact at the grapple origin, in the grapple frame: the contact
# normal is +z of the grapple frame and the arm pushes into the load (normal force f_n > 0).

string MODEL_CONE="cone"
string MODEL_PYRAMID="pyramid"
string MODEL_PYRAMID_OUTER="pyramid_outer"
string MODEL_SURFACE="surface"

# Coulomb friction coefficient: |f_t| <= mu f_n [-], >= 0.
float64 mu

# Lower bound on the normal force [N], >= 0 (0: the arm may not pull).
float64 normal_min

# Upper bound on the normal force [N]; empty: none.
float64[<=1] normal_max

# cone (also when empty): the exact second-order cone; pyramid: the inscribed pyramid with
# `facets` faces (the true cone always holds); pyramid_outer: the circumscribed one;
# surface: a rectangular contact patch (patch_half_length, patch_half_width).
string model

# Faces of a pyramid model; 0: the default (4).
uint32 facets

# Torsional friction: |tau_n| <= torsion_mu f_n [m]; empty: no torsional limit.
float64[<=1] torsion_mu

# Model surface only: half extents of the patch along x and y of the grapple frame [m].
float64 patch_half_length
float64 patch_half_width
