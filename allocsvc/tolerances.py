"""Every tolerance of allocsvc, in one place, each with the reason for its value.

The model's (quaternions, symmetry, conditioning, residuals), the solvers' (cross-checks, KKT
certificates, scale invariance) and the limits' (violations, active limits, the closed-form
fast path). Nothing here imports the rest of the package: every layer may read it. The request
kernel receives the ones it needs as an argument (`allocsvc.kernels.requests.PARAMETERS`), so a
changed value never leaves stale compiled code behind.

Cross-check tolerances: a cross-check agrees when max|φ_solver − φ_closed_form| ≤ tol ·
max|φ_closed_form| (tol alone when φ = 0): relative at every size, with no absolute floor
(docs/numerics.md; tests/properties/test_tolerances.py checks it at 1e-6 … 1e6). The figures are
what the solver *meets* with the settings in `SOLVER_SETTINGS`, measured by
`tests/solvers/test_against_closed_form.py` on seeded random problems with 1–16 arms (all cost
frames, full and diagonal costs), with margin.
"""

from __future__ import annotations

from typing import Any

# The model: inputs, conditioning and residuals of the closed form.

QUATERNION_NORM_TOLERANCE = 1e-6
"""A quaternion whose norm is off by more than this is rejected (docs/design.md §3)."""

SYMMETRY_TOLERANCE = 1e-9
"""Relative asymmetry |C − Cᵀ| / |C| above which a cost matrix is rejected."""

ILL_CONDITIONED_THRESHOLD = 1e10
"""Condition number of the Jacobi-scaled M = B C⁻¹ Bᵀ above which a reply carries a warning.

Jacobi scaling (M → S M S with S = diag(M)^-½) makes the figure independent of units and of the
size of lever arms, so it measures the geometry and the cost ratios, not the choice of metres.
"""

RELATIVE_RESIDUAL_THRESHOLD = 1e-9
"""max|B·φ − h| / max|h| (1 when h = 0; no absolute floor) above which the answer is flagged as
inaccurate; the kernel refines while max|B·φ − h| exceeds it times max(max|h|, max|φ|)."""

REFINEMENT_STEPS = 2
"""Iterative-refinement steps applied when the first residual is too large."""

# Allocation by a solver without limits.

FEASIBILITY_TOLERANCE = 1e-6
"""A solver's φ is accepted only if max|B·φ − h| ≤ this · max|h|: garbage is caught."""

# Limits: violations, active limits, the closed-form fast path.

LIMIT_TOLERANCE = 1e-7
"""Largest limit violation an answer may have, relative to s.

Active-set solvers (daqp, quadprog) meet limits to ≈ 1e-14 s; Clarabel at tol 1e-10 to ≈ 1e-11 s
(measured on the random problems of tests/limits). 1e-7 leaves three decades of margin and is
what the tests check cone and bound margins against.
"""

RESIDUAL_TOLERANCE = 1e-7
"""Largest max|Bφ − h| an answer may have, relative to max(1, max|h|) — also the infeasibility
threshold: when the closest achievable net wrench misses h by more than this, the problem is
infeasible. The same number on both sides, so "feasible" and "answerable" coincide."""

ACTIVE_TOLERANCE = 1e-6
"""A limit whose slack is at most this (relative to s) is reported active.

Interior-point answers leave active slacks at ≈ 1e-9 s; inactive limits that close are rare and
harmless to report (they are active to within a micro-newton per newton).
"""

FAST_PATH_TOLERANCE = 1e-10
"""The closed form φ* is taken as the constrained optimum when no limit is violated by more than
this (relative to s): φ* is exact to round-off, so a violation below any solver's accuracy is
round-off of a limit that φ* touches, and φ* is then more accurate than a solver's answer."""

POLISH_THRESHOLD = 1e-12
"""Residuals above this (relative) are polished by φ ← φ + D(h − Bφ) before the check."""

# Solvers: cross-checks, certificates, scale invariance.


CROSS_CHECK_TOLERANCE: dict[str, float] = {
    # Active-set / direct KKT solvers: exact up to the factorisation's round-off.
    "daqp": 1e-8,
    "quadprog": 1e-8,
    # HiGHS's QP solver: measured up to 1.5e-7 relative at n = 10 (diagonal costs); setting its
    # primal/dual feasibility tolerances to 1e-10 did not change that.
    "highs": 1e-6,
    # Interior-point solvers stop at their (tightened) duality-gap tolerance.
    "clarabel": 1e-6,  # default tol_gap 1e-8; measured ≤ 1e-8 relative
    # Clarabel direct at tol 1e-10 (SOLVER_SETTINGS): on the equality QP it solves one KKT
    # system; measured ≤ 3e-13 relative (200 random problems, 1–16 arms).
    "clarabel_socp": 1e-8,
    "piqp": 1e-6,  # eps_abs/eps_rel 1e-9 set below
    "proxqp": 1e-6,  # eps_abs 1e-10 set below; the ALM converges to ≈ 1e-9
    # First-order splitting methods: accurate only with polishing / tight eps (docs/design.md §5:
    # OSQP's defaults miss by 1e-3 … 1e-2).
    "osqp": 1e-6,
    "scs": 1e-4,  # SCS 3 converges slowly past 1e-6 even at eps 1e-9; its honest accuracy
    # cvxpy re-states the problem and hands it to its default conic solver (Clarabel).
    "cvxpy": 1e-6,
}

DEFAULT_TOLERANCE = 1e-6
"""For a backend that is not in the table."""

SOLVER_SETTINGS: dict[str, dict[str, Any]] = {
    "osqp": {"eps_abs": 1e-10, "eps_rel": 1e-10, "polishing": True, "max_iter": 200_000},
    "scs": {"eps_abs": 1e-9, "eps_rel": 1e-9, "max_iters": 200_000},
    # ProxQP direct (solvers/proxqp_.py): its infeasibility tests at 1e-4 (absolute) fired on
    # feasible normalised programs; 1e-12 leaves them to programs that are infeasible.
    "proxqp": {"eps_abs": 1e-10, "eps_rel": 0.0, "eps_primal_inf": 1e-12, "eps_dual_inf": 1e-12},
    "piqp": {"eps_abs": 1e-9, "eps_rel": 1e-9},
    # HiGHS prints a banner on stdout otherwise, which would corrupt the CLI's JSON output.
    "highs": {"output_flag": False},
    # Direct Clarabel (limits, cones): at the default 1e-8 the friction-cone/pyramid optima
    # were off by up to 2e-6 relative (measured, n = 2..8); 1e-10 brings them to ≤ 1e-8 for
    # ≈ 1–2 more iterations.
    "clarabel_socp": {"tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10, "tol_feas": 1e-10},
}


LIMITS_CROSS_CHECK_TOLERANCE: dict[str, float] = {
    # Problems with limits (allocsvc.allocation.limits): the optimum sits on a face, an edge or a
    # cone boundary. Same rule, relative to s = max(max|h|, max|φ|): max|φ − φ_check| ≤ tol · s,
    # tol the looser of the two solvers'. Measured by tests/limits/test_limits_solvers.py (48
    # seeded problems, 12 limit families, 2–8 arms) against cvxpy at tol 1e-10, whose own error
    # is ≈ 5e-8 on linear limits and ≈ 1e-6 on cones; figures below are the worst case seen,
    # then the margin.
    "daqp": 1e-8,  # active set: ≤ 1e-12 against quadprog/proxqp
    "quadprog": 1e-8,  # ditto
    "proxqp": 1e-8,  # eps_abs 1e-10: ≤ 1e-12 against daqp
    "highs": 1e-6,  # ≤ 4e-8 against the reference
    "osqp": 1e-6,  # polished, eps 1e-10: ≤ 5e-8
    "piqp": 1e-6,  # ≤ 1.6e-7
    "clarabel": 3e-5,  # qpsolvers route at Clarabel's default 1e-8: ≤ 3e-6
    "clarabel_socp": 2e-5,  # tol 1e-10: ≤ 1e-9 on linear limits, ≤ 2e-6 on cones
    "cvxpy": 1e-4,  # default 1e-8 gap: ≤ 2.5e-5 on cones; may even break a limit by 1e-5 N
    "scs": 1e-4,  # as for the equality QP
}


REMAINDER_CROSS_CHECK_TOLERANCE = 1e-3
"""An infeasible answer's cross-check compares the unallocated remainder u = h − Bφ (unique):
max|u − u_check| ≤ this · max(1, max|h|). Why so loose: along the boundary of the achievable
set a wrench at distance d from the optimum is only ≈ d²/(2‖u‖) worse, so an interior-point
answer with objective error ε may sit √(2‖u‖ε) away — ≈ 1.4e-4 relative for cvxpy's default
gap 1e-8. DAQP's QP form (linear limits) is exact; its cross-check partner is not."""


def limits_cross_check_tolerance(solver: str) -> float:
    """Relative tolerance the named backend meets on problems with active limits."""
    return LIMITS_CROSS_CHECK_TOLERANCE.get(solver, max(cross_check_tolerance(solver), 1e-6))


def cross_check_tolerance(solver: str) -> float:
    """Relative tolerance (see module doc) the named backend meets."""
    return CROSS_CHECK_TOLERANCE.get(solver, DEFAULT_TOLERANCE)


CERTIFICATE_TOLERANCE: dict[str, float] = {
    # The optimality certificate (solvers/certificate.py), measured on the scaled program: primal
    # infeasibility, stationarity and gap, each relative. Active-set solvers return exact
    # multipliers; interior-point and splitting methods stop at their own tolerances.
    "daqp": 1e-9,
    "quadprog": 1e-9,
    "proxqp": 1e-7,
    "piqp": 1e-7,
    "clarabel": 1e-6,
    "clarabel_socp": 1e-8,
    "osqp": 1e-6,
    "highs": 1e-6,
    "cvxpy": 1e-6,
    "scs": 1e-4,
}

DEFAULT_CERTIFICATE_TOLERANCE = 1e-6
"""For a backend that is not in the table."""


def certificate_tolerance(solver: str) -> float:
    """Relative KKT tolerance the named backend's certified answers meet."""
    return CERTIFICATE_TOLERANCE.get(solver, DEFAULT_CERTIFICATE_TOLERANCE)


CLOSED_FORM_SCALE_TOLERANCE = 1e-12
"""The closed form under a change of scale (uniform cost factor, or h and the limits scaled
together): φ moves by at most this, relative to max|φ| — round-off of the 6 × 6 solves."""


def scale_invariance_tolerance(method: str) -> float:
    """How far two answers of one method to the same problem stated at two scales may differ,
    relative to max|φ|: each is within the method's tolerance of the optimum, hence twice it.

    The property tests (tests/solvers/test_scale_invariance.py) check this over cost factors
    1e-12 … 1e12 and load factors 1e-6 … 1e6 for the closed form and every backend.
    """
    if method == "closed_form":
        return CLOSED_FORM_SCALE_TOLERANCE
    return 2.0 * limits_cross_check_tolerance(method)


GRASP_MISMATCH_POSITION_THRESHOLD = 1e-3
"""[m] A robot's held frame (base · FK(q) · frame) farther than this from where the grasp puts
it (L · G_i · frame_in_grapple) earns a ``grasp_mismatch`` warning: a millimetre is above any
URDF's kinematic round-off and below what a hand can be off and still hold a rigid grasp."""

GRASP_MISMATCH_ANGLE_THRESHOLD = 1e-2
"""[rad] The rotational counterpart of `GRASP_MISMATCH_POSITION_THRESHOLD` (≈ 0.57°)."""

IK_CONVERGENCE_TOLERANCE = 1e-10
"""[m or rad] Differential IK stops when the held frame's pose error ‖log6(FK⁻¹ T)‖ is this
small: far below the 1 mm / 0.01 rad that count as a tracking failure, and reached in one or two
Gauss–Newton steps from the previous sample."""

EFFORT_RATIO_TOLERANCE = 1e-6
"""[-] A plan's joint counts as beyond its velocity or effort limit when |value| / limit exceeds
1 by more than this: an enforced effort limit holds to the limits' own tolerance (1e-7 of the
problem's scale), which this covers."""
