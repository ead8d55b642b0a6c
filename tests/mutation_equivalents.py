"""Surviving mutants of `python3 -m tests.mutation` that are equivalent, each with the reason.

Key: mutmut's mutant name; value: (the mutated line(s) as the diff's ``+`` lines, stripped and
joined by `` | ``, which `tests.mutation` checks so that an explanation never outlives the code
it explains; why no test can tell the mutant from the original). A survivor that is not here,
or whose line changed, is reported as unexplained.
"""

from __future__ import annotations

import re

_ROWS = "allocsvc.kernels.request_rows."
_CERTIFICATE = "allocsvc.solvers.certificate."
_SCALING = "allocsvc.solvers.scaling."
_DISTRIBUTION = "allocsvc.core.distribution."
_LOAD = "allocsvc.core.load."
_SPLIT = "allocsvc.core.split."
_GEOMETRY = "allocsvc.codec.geometry."
_PROMOTED = (
    "np.asarray without dtype=float on an operand of arithmetic with a float (the mass, φ, a "
    "float array) or of np.linalg.solve (which computes in float64): integers are promoted "
    "before any result is formed, nothing is written into the array, so the values are the same"
)
_REPAIRED = (
    "an error of the first answer in range D (here 2·D·(h − B·φ_int), or 2·D·B·φ_int) trips the "
    "residual check and the first refinement step φ + D·(h − B·φ) removes it (B·D = I), the "
    "second polishes: the answer equals the original's to round-off, on well- and "
    "ill-conditioned grasps alike (tests/core/test_distribution.py, planted by hand)"
)
_EINSUM_CASE = "einsum's subscripts are labels: NIJ,NJ->I is the same contraction as nij,nj->i"
_NEVER_EMPTY = (
    "the only caller passes the stationarity residual, one entry per variable: never empty"
)
_NO_VARIABLES = (
    "P is n × n and q has n entries with n >= 1 (a program has at least one variable): "
    "P.size is never 0 and max|q| needs no initial value, so the branch changed is never taken"
)
_HAS_COLUMNS = "the else branch is reached only by a matrix with no columns: no program has one"
_CHOLESKY_ROWS = (
    "the column loop also visits rows i <= j: it writes the upper triangle, which nothing reads "
    "(cholesky_solve reads the lower one), and recomputes L[j, j] as pivot / sqrt(pivot), "
    "sqrt(pivot) to the last bit"
)
EQUIVALENT_PATTERNS: tuple[tuple[str, str], ...] = (
    (
        r"^\w+ = np\.empty\(\(?\d+(, \d+)?\)?\)$",
        "a scratch array (np.empty) allocated with another shape: a smaller one fails at its "
        "first out-of-bounds write and is killed, so a survivor is a larger one whose extra "
        "rows or columns are never written or read",
    ),
)
"""Classes of equivalent mutants, by a regular expression over the mutated line."""

EQUIVALENT_PATTERNS += (
    (
        r"^(\w+ = |return )np\.asarray\(.*, (dtype=None)?\)$",
        "np.asarray without dtype=float: the arrays passed are float64 already, or numbers "
        "that numpy promotes to float64 at the first arithmetic with a float array; the values "
        "are the same",
    ),
)

EQUIVALENT: dict[str, tuple[str, str]] = {
    _ROWS + "x_cholesky__mutmut_15": ("for i in range(size):", _CHOLESKY_ROWS),
    _ROWS + "x_cholesky__mutmut_17": ("for i in range(j - 1, size):", _CHOLESKY_ROWS),
    _ROWS + "x_symmetric_is_spd__mutmut_31": (
        "for j in range(size):",
        "the symmetrising loop also visits pairs already made symmetric and the diagonal: "
        "0.5 (a + a) = a exactly",
    ),
    _ROWS + "x_symmetric_is_spd__mutmut_32": (
        "for j in range(i + 1, ):",
        "range(i + 1) visits every pair (i, j < i) instead of (i, j > i): the same pairs, each "
        "once, and the diagonal, where 0.5 (a + a) = a exactly",
    ),
    _ROWS + "x_symmetric_is_spd__mutmut_33": (
        "for j in range(i - 1, size):",
        "also visits (i, i - 1), already symmetric, and the diagonal: 0.5 (a + a) = a exactly",
    ),
    _ROWS + "x_rotation_of_quaternion__mutmut_21": (
        "if not abs(norm - 1.0) < tolerance:",
        "<= and < differ only when |norm - 1| equals the tolerance exactly; near 1, |norm - 1| "
        "is a multiple of 2^-53 and 1e-6 is not, so no quaternion reaches the boundary",
    ),
    _CERTIFICATE + "x__largest__mutmut_2": (
        "return float(np.abs(vector).max()) if (vector.size) or True else 0.0",
        _NEVER_EMPTY,
    ),
    _CERTIFICATE + "x__largest__mutmut_5": (
        "return float(np.abs(vector).max()) if vector.size else 1.0",
        _NEVER_EMPTY,
    ),
    _CERTIFICATE + "x__uncertifiable__mutmut_4": (
        'nan = float("NAN")',
        'float("NAN") is float("nan"): the spelling is case-insensitive',
    ),
    _CERTIFICATE + "x_certify_arrays__mutmut_3": (
        "none, empty, cone_terms = absent_parts(p.shape[1])",
        "P is square: p.shape[1] == p.shape[0]",
    ),
    _CERTIFICATE + "x_certify_arrays__mutmut_6": (
        "y = y if (y.shape == (a.shape[0],)) or True else _EMPTY",
        "every backend returns one equality multiplier per row of A, so the test is always "
        "true: the mutant keeps y exactly when the original does",
    ),
    _SCALING + "x__row_scales__mutmut_3": (
        "largest = np.abs(matrix).max(axis=1) if (matrix.shape[1]) or True else "
        "np.zeros(matrix.shape[0])",
        _HAS_COLUMNS,
    ),
    _SCALING + "x__row_scales__mutmut_8": (
        "largest = np.abs(matrix).max(axis=1) if matrix.shape[1] else np.zeros(None)",
        _HAS_COLUMNS,
    ),
    _SCALING + "x__row_scales__mutmut_9": (
        "largest = np.abs(matrix).max(axis=1) if matrix.shape[1] else np.zeros(matrix.shape[1])",
        _HAS_COLUMNS,
    ),
    _SCALING + "x_default_variable_scale__mutmut_17": (
        "if program.G is not None and program.h is not None and program.G.shape[1]:",
        "G has one column per variable and a program has at least one: shape[1] > 0, so only "
        "G.shape[0] (tested with a row-less G) decides",
    ),
    _SCALING + "x_default_variable_scale__mutmut_39": (
        "candidates.append(float(max(np.abs(cone.offset).max(initial=None), abs(cone.bound))) / r)",
        "a cone's offset has one entry per row of the cone (at least one): its max needs no "
        "initial value, None and 0.0 give the same largest entry",
    ),
    _SCALING + "x_default_variable_scale__mutmut_45": (
        "p_max = float(np.abs(program.P).max()) if (program.P.size) or True else 0.0",
        _NO_VARIABLES,
    ),
    _SCALING + "x_default_variable_scale__mutmut_48": (
        "p_max = float(np.abs(program.P).max()) if program.P.size else 1.0",
        _NO_VARIABLES,
    ),
    _SCALING + "x_default_variable_scale__mutmut_54": (
        "candidates.append(float(np.abs(program.q).max(initial=None)) / p_max)",
        _NO_VARIABLES,
    ),
    _SCALING + "x_default_variable_scale__mutmut_60": (
        "finite_candidates = [c for c in candidates if math.isfinite(c) and c >= 0.0]",
        "a zero candidate never wins against a positive one, and alone it gives "
        "power_of_two(0) = 1, the value the original returns when no candidate is left",
    ),
    _DISTRIBUTION + "x_solve_closed_form__mutmut_16": (
        "squeeze = problem.internal_wrench.reshape(-2, 6)",
        "numpy reads any negative dimension of reshape as 'the rest': the same (n, 6) array",
    ),
    _DISTRIBUTION + "x_solve_closed_form__mutmut_19": (
        'wrenches = squeeze - d_blocks @ (h - np.einsum("nij,nj->i", b_blocks, squeeze))',
        _REPAIRED,
    ),
    _DISTRIBUTION + "x_solve_closed_form__mutmut_20": (
        'wrenches = squeeze + d_blocks @ (h + np.einsum("nij,nj->i", b_blocks, squeeze))',
        _REPAIRED,
    ),
    _DISTRIBUTION + "x_solve_closed_form__mutmut_28": (
        'wrenches = squeeze + d_blocks @ (h - np.einsum("NIJ,NJ->I", b_blocks, squeeze))',
        _EINSUM_CASE,
    ),
    _DISTRIBUTION + "x_solve_closed_form__mutmut_37": (
        'net = np.einsum("NIJ,NJ->I", b_blocks, wrenches)',
        _EINSUM_CASE,
    ),
    _DISTRIBUTION + "x_solve_closed_form__mutmut_56": (
        "residual = float(np.max(np.abs(net + h)))",
        "the first residual only decides whether to refine (always, with the mutant): each "
        "refinement step recomputes it as max|B·φ − h|, and a step on an accurate φ changes it "
        "by round-off only — the answer, its residual and its warnings are those of the original",
    ),
    _DISTRIBUTION + "x_solve_closed_form__mutmut_57": (
        "if residual >= RELATIVE_RESIDUAL_THRESHOLD * wrench_scale(h, wrenches):",
        "equality needs residual = 1e-9 · scale exactly; the one reachable case, h = 0 and "
        "φ = 0, refines 0 into 0",
    ),
    _DISTRIBUTION + "x_scaled_condition_number__mutmut_23": (
        "s = 2.0 / np.sqrt(diagonal)",
        "scaling M by 2·S on both sides multiplies every eigenvalue by 4: their ratio, the "
        "condition number, is the same to the last bit (4 = 2², exact in floating point)",
    ),
    _DISTRIBUTION + "x_scaled_condition_number__mutmut_31": (
        "eig = np.zeros(2)",
        "a stand-in of zeros for a failed eigen-decomposition: of length 1 or 2 it fails "
        "eig[0] > eig[-1]·eps alike and raises the same OutOfRange",
    ),
    _DISTRIBUTION + "x_wrench_scale__mutmut_6": (
        "scale = float(np.max(np.abs(h), ))",
        "h has six entries: its max needs no initial value",
    ),
    _DISTRIBUTION + "x_wrench_scale__mutmut_17": (
        "scale = max(scale, float(np.max(np.abs(phi), initial=None)))",
        "φ has 6n >= 6 entries: its max needs no initial value",
    ),
    _ROWS + "x_required_wrench_of__mutmut_129": (
        "for j in range(4):",
        "the force loop also sets h[3] = m * row[LOAD_ACCELERATION + 3], which the next line "
        "overwrites with the torque",
    ),
    _DISTRIBUTION + "x_distribution_blocks__mutmut_9": (
        "blocks, _ = _blocks_and_m(np.asarray(grasp_blocks, ), np.asarray(cost_blocks, float))",
        _PROMOTED,
    ),
    _DISTRIBUTION + "x_distribution_blocks__mutmut_11": (
        "blocks, _ = _blocks_and_m(np.asarray(grasp_blocks, float), np.asarray(cost_blocks, None))",
        _PROMOTED,
    ),
    _LOAD + "x_momentum_rate__mutmut_26": (
        "out[:3] = load.mass * np.asarray(load.com_acceleration_in_task, )",
        _PROMOTED + "; the product is stored into a float64 array",
    ),
    _LOAD + "x_required_wrench__mutmut_10": (
        "h[:3] -= load.mass * np.asarray(gravity_in_task, )",
        _PROMOTED + "; the product is subtracted in place from a float64 h",
    ),
    _SPLIT + "x_euclidean_split__mutmut_19": (
        "deviation = phi if nominal is None else phi - np.asarray(nominal, )",
        _PROMOTED + " (φ is float64 one line above)",
    ),
    _GEOMETRY + "x_decode_load__mutmut_71": (
        "mass = 2.0",
        "the placeholder mass of a load decoded without its dynamics (need_dynamics False and "
        "no mass given): the only such caller, decompose, never reads the load's mass, inertia "
        "or twist — only the pose and the CoM, for B",
    ),
    _GEOMETRY + "x_decode_geometry__mutmut_64": (
        'frame = arm.get("cost_frame", "TASK")',
        "a default that is neither 'load' nor 'grapple' is the task frame: 'task' and 'TASK' "
        "take the same (last) branch, and the schema allows only the three lower-case names",
    ),
    _DISTRIBUTION + "x__blocks_and_m__mutmut_25": (
        'm = np.einsum("NIJ,NJK->IK", grasp_blocks, cinv_bt)',
        _EINSUM_CASE,
    ),
    _DISTRIBUTION + "x_solve_closed_form__mutmut_93": (
        "cost = finite_cost(float(np.einsum("
        '"NI,NIJ,NJ->", wrenches, problem.cost_blocks, wrenches)))',
        _EINSUM_CASE,
    ),
    _DISTRIBUTION + "x_solve_closed_form__mutmut_62": (
        "if residual > RELATIVE_RESIDUAL_THRESHOLD * wrench_scale(h, ):",
        "a smaller scale (|h| without |φ|) only makes the refinement run more often: a step on an "
        "accurate φ changes it by round-off, and the reported residual is recomputed after it",
    ),
    _LOAD + "x_momentum_rate__mutmut_14": (
        "t0, t1, t2 = (inertia @ "
        "np.asarray(load.angular_acceleration_in_task, dtype=None)).tolist()",
        _PROMOTED + " (the inertia matrix is float64)",
    ),
    _LOAD + "x_required_wrench__mutmut_17": (
        "h += np.asarray(task_wrench_in_task, )",
        _PROMOTED + "; added in place to a float64 h",
    ),
    "allocsvc.core.spatial.x_skew__mutmut_5": (
        "x, y, z = np.asarray(vector, )",
        _PROMOTED + "; the three entries are placed in a float array with 0.0 beside them",
    ),
    _SPLIT + "x_euclidean_split__mutmut_17": (
        "deviation = phi if nominal is None else phi - np.asarray(nominal, dtype=None)",
        _PROMOTED + " (φ is float64 one line above)",
    ),
    "allocsvc.core.spatial.x_quaternion_from_rotation__mutmut_18": (
        "return -coeffs if coeffs[3] <= 0 else coeffs",
        "at w = 0 exactly (a half turn) q and −q are the same rotation and both keep the "
        "documented convention w >= 0 (−0.0 == 0.0): no reply or rotation differs",
    ),
    _GEOMETRY + "x_decode_load__mutmut_70": (
        "mass = None",
        "the placeholder mass of a load decoded without its dynamics (need_dynamics False and "
        "no mass given): the only such caller, decompose, never reads the load's mass, inertia "
        "or twist — only the pose and the CoM, for B",
    ),
    "allocsvc.codec.envelope.x_check_envelope__mutmut_12": (
        'version = request.get("schema_version", None)',
        "an absent version read as None is not an int, so it passes, as the default "
        "SCHEMA_VERSION passes (it is not newer than itself)",
    ),
    "allocsvc.codec.envelope.x_check_envelope__mutmut_14": (
        'version = request.get("schema_version", )',
        "get without a default is get(..., None): an absent version passes, as SCHEMA_VERSION does",
    ),
    _DISTRIBUTION + "x_scaled_condition_number__mutmut_37": (
        "if not (np.all(np.isfinite(eig)) and eig[0] >= eig[-1] * np.finfo(float).eps):",
        "> and >= differ only when the smallest eigenvalue of S·M·S equals the largest times "
        "2^-52 to the last bit; eigvalsh's round-off (a few ulps of the largest) makes that "
        "equality unreachable by construction, and on either side of it both refuse or accept",
    ),
    "allocsvc.codec.decompose.x_handle_decompose__mutmut_92": (
        "scale = float(np.max(np.abs(split.counteractive), ))",
        "the counter-active part has 6n >= 6 entries (decompose needs an arm): its max needs no "
        "initial value",
    ),
}

# The solver backends and the solve path: survivors that no test can tell from the original.
_CLARABEL = "allocsvc.solvers.clarabel_."
_DAQP = "allocsvc.solvers.daqp_."
_PROXQP = "allocsvc.solvers.proxqp_."
_CVXPY = "allocsvc.solvers.cvxpy_."
_CROSS_CHECK = "allocsvc.solvers.cross_check."
_QUADRATIC_PROGRAM = "allocsvc.solvers.quadratic_program."
_CLARABEL_RESULT = (
    "_solution is only given the value of clarabel's DefaultSolver.solve(), a DefaultSolution, "
    "which always has the attributes status, x and z: getattr's default is never used"
)
_LAST_DOT = (
    "rsplit's last piece is the text after the last '.', whatever the number of splits (≥ 1, "
    "or all): the status word is the same"
)
_CLARABEL_CONVERTS = (
    "clarabel's binding converts the array to float64 itself: a program of integer arrays "
    "gives the float program's answer with the mutant (test_integer_data_is_solved_as_the_"
    "same_numbers_in_float, planted by hand), and every other caller passes float64 already"
)
_SAME_KERNEL_BITS = (
    "variables only decides whether a program this large waits for the compiled kernel; the "
    "compiled and interpreted kernels give the same bits (tests/solvers/test_program_kernels"
    ".py), so only the time differs"
)
EQUIVALENT.update(
    {
        _CLARABEL + "x__settings__mutmut_9": (
            "for key, value in SOLVER_SETTINGS.get(NAME, None).items():",
            "NAME ('clarabel_socp') is a key of the constant table SOLVER_SETTINGS: the "
            "default of get is never used",
        ),
        _CLARABEL + "x__solution__mutmut_5": (
            'status = str(getattr(result, "status", None))',
            _CLARABEL_RESULT,
        ),
        _CLARABEL + "x__solution__mutmut_11": (
            'status = str(getattr(result, "status", "XXUnsolvedXX"))',
            _CLARABEL_RESULT,
        ),
        _CLARABEL + "x__solution__mutmut_12": (
            'status = str(getattr(result, "status", "unsolved"))',
            _CLARABEL_RESULT,
        ),
        _CLARABEL + "x__solution__mutmut_43": (
            'z = np.asarray(getattr(result, "z", None), dtype=float)',
            _CLARABEL_RESULT,
        ),
        _CLARABEL + "x_conic_layout__mutmut_2": (
            "n = program.P.shape[1]",
            "P is the n × n Hessian: shape[1] = shape[0] for every program a solver can take "
            "(clarabel refuses a non-square P either way, as a raised solve)",
        ),
        _CLARABEL + "x_conic_layout__mutmut_71": (
            "P=_csc(np.asarray(program.P, None), upper=True),",
            _CLARABEL_CONVERTS,
        ),
        _CLARABEL + "x_conic_rhs__mutmut_21": (
            "parts.append(np.asarray(program.h, ))",
            _CLARABEL_CONVERTS,
        ),
        _CLARABEL + "xǁClarabelSessionǁ__init____mutmut_18": (
            "self._q = None",
            "the session's remembered q only spares an update: with None the first solve "
            "updates q with the q clarabel already holds, and the answer is the same",
        ),
        _DAQP + "xǁDaqpSessionǁ__init____mutmut_31": (
            "self._lb = None if program.lb is None else np.asarray(program.lb, )",
            "the bounds are only read into the float64 array _fixed_bounds (np.maximum with "
            "−DAQP_INFINITY): integers become the same float values there",
        ),
        _DAQP + "xǁDaqpSessionǁ__init____mutmut_39": (
            "self._ub = None if program.ub is None else np.asarray(program.ub, )",
            "the bounds are only read into the float64 array _fixed_bounds (np.minimum with "
            "DAQP_INFINITY): integers become the same float values there",
        ),
        _DAQP + "xǁDaqpSessionǁsolve__mutmut_71": (
            "found = exitflag in (1, 3) and bool(np.isfinite(x).all())",
            "DAQP's exit flags are 1 (optimal), 2 (soft optimal) and negative failures: 3 "
            "never occurs, and 2 only with soft constraints, which this backend never "
            "declares (its senses are 0 and EQUALITY_SENSE): only 1 is ever found",
        ),
        _PROXQP + "xǁProxqpBackendǁsolve__mutmut_205": (
            'str(status).rsplit(".", )[-1],',
            _LAST_DOT,
        ),
        _PROXQP + "xǁProxqpBackendǁsolve__mutmut_209": (
            'str(status).rsplit(".", maxsplit=2)[-1],',
            _LAST_DOT,
        ),
        _CVXPY + "x__flat__mutmut_3": (
            "return np.asarray(value, dtype=None).reshape(-1)",
            "cvxpy's dual values are float64 arrays or floats already",
        ),
        _CVXPY + "x__flat__mutmut_5": (
            "return np.asarray(value, ).reshape(-1)",
            "cvxpy's dual values are float64 arrays or floats already",
        ),
        _CROSS_CHECK + "x_cross_check__mutmut_3": (
            "size = float(np.abs(phi).max()) if (phi.size) or True else 0.0  # the method: "
            "np.max costs more",
            "φ has one entry per variable of the program and every program has at least one "
            "(an allocation at least one arm): phi.size is never 0",
        ),
        _QUADRATIC_PROGRAM + "xǁEqualityRowsǁprogram__mutmut_26": (
            'kernel("equality_program_of_rows", )(',
            _SAME_KERNEL_BITS,
        ),
    }
)
EQUIVALENT_PATTERNS += ((r'^kernel\("\w+", \)\($', _SAME_KERNEL_BITS),)
EQUIVALENT["allocsvc.solvers.solve.x_solve_program__mutmut_90"] = (
    "if x_scaled.shape != (program.P.shape[1],):",
    "P is the n × n Hessian: shape[1] = shape[0] for every program a backend solves",
)
EQUIVALENT["allocsvc.solvers.solve.x__equality_batch_one_by_one__mutmut_10"] = (
    "phi = batch.arm_out[first:last, :6].reshape(-2)",
    "numpy takes any negative size in reshape as the one unknown dimension: reshape(-2) is "
    "reshape(-1), the same flat view",
)
_FLOAT_FROM_LIBRARY = (
    "the array comes from the solver library's result (cvxpy's dual values, DAQP's λ, "
    "ProxQP's y, DAQP's x), which is float64 already: np.asarray without a dtype returns the "
    "same values"
)
_SQUARE_P = "P is the n × n Hessian: shape[1] = shape[0] for every program a backend solves"
_CLARABEL_UPPER = (
    "clarabel reads only the upper triangle of P: the full symmetric P gives the same answer "
    "to the bit (checked: a P whose lower triangle is junk solves identically)"
)
EQUIVALENT.update(
    {
        _CLARABEL + "x__csc__mutmut_17": (
            "indptr = np.zeros(dense.shape[1] + 1, )",
            "scipy's csc_matrix casts the index pointer to its integer index dtype; the "
            "counts it holds are exact small integers, so the matrix is the same",
        ),
        _CLARABEL + "x_conic_layout__mutmut_69": (
            "P=_csc(np.asarray(program.P, float), ),",
            _CLARABEL_UPPER,
        ),
        _CLARABEL + "x_conic_layout__mutmut_74": (
            "P=_csc(np.asarray(program.P, float), upper=False),",
            _CLARABEL_UPPER,
        ),
        _CLARABEL + "x_conic_layout__mutmut_76": (
            "q=np.asarray(program.q, None),",
            _CLARABEL_CONVERTS,
        ),
        _CLARABEL + "x_conic_rhs__mutmut_11": (
            "parts.append(np.asarray(program.b, None))",
            _CLARABEL_CONVERTS,
        ),
        _CVXPY + "xǁCvxpyBackendǁsolve__mutmut_109": (
            "bounds[upper[0]] += np.asarray(upper[1].dual_value, dtype=None)",
            _FLOAT_FROM_LIBRARY,
        ),
        _CVXPY + "xǁCvxpyBackendǁsolve__mutmut_3": (
            "x = cp.Variable(program.P.shape[1])",
            _SQUARE_P,
        ),
        _DAQP + "xǁDaqpBackendǁsolve_equalities__mutmut_47": (
            "None if lam is None else np.ascontiguousarray(lam, dtype=None),",
            _FLOAT_FROM_LIBRARY,
        ),
        _DAQP + "xǁDaqpSessionǁ__init____mutmut_29": (
            "self._lb = None if program.lb is None else np.asarray(program.lb, None)",
            "the bounds are only read into the float64 array _fixed_bounds (np.maximum with "
            "−DAQP_INFINITY): integers become the same float values there",
        ),
        _PROXQP + "xǁProxqpBackendǁsolve__mutmut_104": (
            "for key, value in SOLVER_SETTINGS.get(NAME, None).items():",
            "NAME ('proxqp') is a key of the constant table SOLVER_SETTINGS: the default of "
            "get is never used",
        ),
        _PROXQP + "xǁProxqpBackendǁsolve__mutmut_16": ("n = program.P.shape[1]", _SQUARE_P),
        _PROXQP + "xǁProxqpBackendǁsolve__mutmut_178": (
            "equality=np.asarray(qp.results.y, dtype=None) if a.shape[0] else None,",
            _FLOAT_FROM_LIBRARY,
        ),
        "allocsvc.solvers.solve.x__equalities_scaled__mutmut_42": (
            "x = np.ascontiguousarray(x, )",
            _FLOAT_FROM_LIBRARY,
        ),
        _CROSS_CHECK + "x_cross_check__mutmut_23": (
            "if not solution.found and solution.x is None:",
            "every QPSolution solve_program returns has x None exactly when found is False "
            "(each failure path sets both, the two successes set neither): the two conditions "
            "are the same",
        ),
        _CROSS_CHECK + "x_cross_check__mutmut_40": (
            "diff = float(np.abs(solution.x - phi).max()) if (phi.size) or True else 0.0",
            "φ has one entry per variable of the program and every program has at least one "
            "(an allocation at least one arm): phi.size is never 0",
        ),
        _CROSS_CHECK + "x_cross_check_batch__mutmut_23": (
            "for found, unit, diff in zip(answers.found, answers.units, answers.differences, "
            "strict=None)",
            "the three lists are appended in lockstep, one entry per request, by both routes "
            "of solve_equality_batch: they always have the same length, so strict never fires",
        ),
    }
)
EQUIVALENT[_CLARABEL + "xǁClarabelSessionǁsolve__mutmut_20"] = (
    "if not np.array_equal(b, None):",
    "the session's remembered b only spares an update: updating b with the values clarabel "
    "already holds gives the same answer",
)
EQUIVALENT[_CLARABEL + "x_conic_rhs__mutmut_6"] = (
    "if program.A is not None and program.b is not None and program.A.shape[1] > 0:",
    "the guard differs only for an A of no rows (its b has no entries: appending it appends "
    "nothing) or of no columns (no program has one): the right-hand side is the same",
)

# The program kernels (kernels/program_rows.py), the seeded sample of docs/testing.md.
_PROGRAM_ROWS = "allocsvc.kernels.program_rows."
_REFIT_Y = (
    "only the multipliers of A handed to the certificate change (a longer or shorter y, another "
    "request's y, or none): when they do not meet the tolerance the caller re-fits y by least "
    "squares, whose stationarity is the least over all y, so the verdict (certified or not) is "
    "the same as with the right y; the group cross-check reports the verdict and the "
    "difference, not the stationarity"
)
_LONGER_B = (
    "for r >= 1 the slice of b̃ runs past its 6 entries (7r + 6 instead of 6r + 6; for r = 0 it "
    "is the same): the kernel reads and writes only b̃'s first 6 entries, the rows of Ã"
)
_ANSWERED_TWICE = (
    "the caller (solve_equality_batch) reads SECTION_ANSWERED itself and reports a request "
    "that was not answered with 1.0 as not found, with a NaN difference, whatever the kernel "
    "computed for it; None in a float64 array is NaN, which is also what the branch writes"
)
EQUIVALENT.update(
    {
        _PROGRAM_ROWS + "x_certificate_measures__mutmut_28": (
            "objective -= 0.5 * x[i] * v + q[i] * x[i]",
            "the objective is accumulated with the opposite sign: it is read only as "
            "max(1, |objective|), the gap's normaliser, and |−f| = |f| to the bit",
        ),
        _PROGRAM_ROWS + "x_certificate_measures__mutmut_66": (
            "violation = max(violation, -min(slack, 1.0))",
            "for a negative slack min(slack, 1) = min(slack, 0) = slack; for a slack >= 0 "
            "−min(slack, 1) <= 0 <= violation (which starts at 0): the maximum is the same",
        ),
        _PROGRAM_ROWS + "x_certificate_measures__mutmut_167": (
            "needs_fit = None",
            "the initial value is kept only for a program without equality rows (with rows it is "
            "set to 1 or 0 below); None there is NaN, so the caller re-fits y, and a least-squares "
            "fit against no rows adds nothing: the stationarity is the same",
        ),
        _PROGRAM_ROWS + "x_certificate_measures__mutmut_169": (
            "if a.shape[1] > 0:",
            "every program has n >= 1 variables, so for A with rows both tests hold; without rows "
            "the mutant asks for a re-fit against no rows, which adds nothing",
        ),
        _PROGRAM_ROWS + "x_certificate_measures__mutmut_170": (
            "if a.shape[0] >= 0:",
            "differs only for A without rows: then the empty y fits (or a re-fit against no rows "
            "is asked for), and neither adds anything to the stationarity",
        ),
        _PROGRAM_ROWS + "x_certificate_measures__mutmut_205": (
            "finite = None",
            "None is false as False is: MEASURE_FINITE is 0.0 either way",
        ),
        _PROGRAM_ROWS + "x_equality_batch_programs__mutmut_135": (
            "a.reshape((6, n)), work[layout[SECTION_B] + 6 * r : layout[SECTION_B] + 7 * r + 6],",
            _LONGER_B,
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_110": (
            "work[layout[SECTION_B] + 6 * r : layout[SECTION_B] + 7 * r + 6],",
            _LONGER_B,
        ),
        _PROGRAM_ROWS + "x_equality_batch_programs__mutmut_140": (
            "work[layout[SECTION_DEFINITE] + r] = 1.0 if (cholesky(p, n, scratch_p)) or True "
            "else 0.0",
            "P̃ is 2C scaled by a power of two, and every request's cost C is SPD (the codec "
            "refuses any other): its Cholesky factor always exists, the verdict is always 1.0",
        ),
        _PROGRAM_ROWS + "x_equality_batch_programs__mutmut_48": (
            "work[layout[SECTION_ANSWERED] + r] = None  # until the caller writes an answer",
            _ANSWERED_TWICE,
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_9": (
            "work[layout[SECTION_DIFFERENCE] + r] = None",
            _ANSWERED_TWICE,
        ),
        _PROGRAM_ROWS + "x_equality_batch_programs__mutmut_52": (
            "work[layout[SECTION_HAS_Y] - r] = 0.0",
            "for r >= 1 request r's has-y flag is not reset (a stale 1 from a reused "
            "workspace may stay) and the zero lands in the last entries of SECTION_Y: both only "
            "change which multipliers the certificate is handed; " + _REFIT_Y,
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_37": (
            "y_length = 7 if work[layout[SECTION_HAS_Y] + r] != 0.0 else 0  # 0: no multipliers",
            _REFIT_Y,
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_38": (
            "y_length = 6 if work[layout[SECTION_HAS_Y] - r] != 0.0 else 0  # 0: no multipliers",
            _REFIT_Y,
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_40": (
            "y_length = 6 if work[layout[SECTION_HAS_Y] + r] != 1.0 else 0  # 0: no multipliers",
            _REFIT_Y,
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_43": (
            "y = work[layout[SECTION_Y] - 6 * r : layout[SECTION_Y] + 6 * r + y_length]",
            _REFIT_Y,
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_45": (
            "y = work[layout[SECTION_Y] + 7 * r : layout[SECTION_Y] + 6 * r + y_length]",
            _REFIT_Y,
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_49": (
            "y = work[layout[SECTION_Y] + 6 * r : layout[SECTION_Y] + 7 * r + y_length]",
            _REFIT_Y,
        ),
        _PROGRAM_ROWS + "x_limit_slacks__mutmut_39": (
            "inside -= cone_matrices[c, i, j] * phi[part + j]",
            "inside starts at 0 and is only squared: (−v)·(−v) = v·v to the bit",
        ),
        _PROGRAM_ROWS + "x_positive_definite__mutmut_7": (
            "return cholesky(p, p.shape[1], lower)",
            "P is the n × n Hessian: shape[1] = shape[0] for every program",
        ),
    }
)

# The robots' effort code (allocation/limits/effort.py, robots/arm_robot.py), the seeded sample
# of docs/testing.md.
_EFFORT = "allocsvc.allocation.limits.effort."
_ARM_ROBOT = "allocsvc.robots.arm_robot."
_ROWS_PER_STATE = (
    "speed only: each state's EffortLimits then builds its rows itself (`_compute_rows`, the "
    "same elementwise operations on that state's slice, read-only as well) instead of taking "
    "its slice of one stacked pass: the same rows, to the bit"
)
EQUIVALENT.update(
    {
        _EFFORT + "x_effort_limits_along__mutmut_40": (
            'object.__setattr__(effort, "XX_rowsXX", (rows[k], rhs[k], names))',
            _ROWS_PER_STATE,
        ),
        _EFFORT + "x_stacked_effort_rows__mutmut_14": (
            "if uniform and not (kept != kept[0]).all():",
            "(kept != kept[0]).all() is False for every input (state 0 never differs from "
            "itself), so the uniform call always returns None: " + _ROWS_PER_STATE,
        ),
        _EFFORT + "xǁEffortLimitsǁfingerprint__mutmut_2": (
            'return b"XX|XX".join((self.bias.tobytes(), self.matrix.tobytes(), '
            "self.limit.tobytes()))",
            "the fingerprint is only compared for equality, and its three parts have lengths "
            "fixed by nv (8nv, 48nv and 8nv bytes): two fingerprints are equal exactly when "
            "their parts are, whatever the separator",
        ),
        _ARM_ROBOT + "xǁArmRobotǁ__post_init____mutmut_19": (
            "if (self.effort_limit is self.robot.effort_limit) and False",
            "the shortcut reads the model's has_effort_limit, which RobotModel computes as "
            "bool(np.isfinite(effort_limit).any()) of the same array: the same value",
        ),
    }
)

# The limits (allocation/limits/*), the seeded sample of docs/testing.md.
_LIMITS = "allocsvc.allocation.limits."
_SLOT_NAME = (
    "the kind only names the stream cache's session slot (kind, solver) of one prepared "
    "problem: any value distinct from the other kinds (closest_qp, closest_socp, cheapest, "
    "allocation) gives each program its own slot, as before"
)
_LIMITS_EMPTY_UNREAD = (
    "limits_empty is read only when the remainder is None (`_infeasible`); here the remainder "
    "is h − Bφ, never None, so the flag is never read"
)
_SPEED_ONLY_SESSION = (
    "speed only: the program goes to the registry's backend instead of the stream cache's "
    "warm session of the same library; its answer passes the same scaling, certificate and "
    "limit checks, and agrees with the session's within the solver's accuracy (the limits "
    "tests compare against cvxpy at those tolerances)"
)
EQUIVALENT.update(
    {
        _LIMITS + "allocate.x__infeasible__mutmut_66": (
            '+ (f"; binding there: {binding}" if (binding) or True else ""),',
            "at the closest achievable wrench of an infeasible problem some limit binds: were "
            "none within ACTIVE_TOLERANCE·s of its bound, φ could move along Bᵀu (B has full "
            "row rank) and bring Bφ closer to h; so `binding` is never empty here",
        ),
        _LIMITS + "allocate.x__infeasible__mutmut_67": (
            '+ (f"; binding there: {binding}" if binding else "XXXX"),',
            "the else branch needs an empty `binding`, which an infeasible problem's closest "
            "wrench never has (see mutmut_66)",
        ),
        _LIMITS + "constraints.xǁ_Builderǁbounds__mutmut_24": (
            "lows = [+math.inf] * 3 if low is None else low.tolist()",
            "an absent lower bound gives no row either way: rows are made only for finite "
            "bounds, and +inf is not finite",
        ),
        _LIMITS + "constraints.xǁ_Builderǁcone__mutmut_18": (
            "np.zeros(3) if direction_on_force is None else np.asarray(direction_on_force, None)",
            "every direction handed to cone() is a float64 array (μ times a column of the "
            "grapple rotation, or the grapple's z axis): the dtype changes nothing",
        ),
        _LIMITS + "constraints.xǁ_Builderǁfriction__mutmut_49": (
            "for row, name in zip(rows, SURFACE_ROW_NAMES, ):",
            "surface_rows returns exactly one row per entry of SURFACE_ROW_NAMES (16): strict "
            "never fires",
        ),
        _LIMITS + "constraints.xǁ_Builderǁfriction__mutmut_50": (
            "for row, name in zip(rows, SURFACE_ROW_NAMES, strict=False):",
            "surface_rows returns exactly one row per entry of SURFACE_ROW_NAMES (16): strict "
            "never fires",
        ),
        _LIMITS + "least_squares.x_closest_wrench__mutmut_113": (
            "solution = solve_safely(prepared, None, name, program2, unit)",
            _SLOT_NAME,
        ),
        _LIMITS + "least_squares.x_closest_wrench__mutmut_20": (
            "solution = solve_safely(prepared, None, name, program, unit)",
            _SLOT_NAME,
        ),
        _LIMITS + "least_squares.x_closest_wrench__mutmut_29": (
            'solution = solve_safely(prepared, "XXclosest_qpXX", name, program, unit)',
            _SLOT_NAME,
        ),
        _LIMITS + "least_squares.x_closest_wrench__mutmut_30": (
            'solution = solve_safely(prepared, "CLOSEST_QP", name, program, unit)',
            _SLOT_NAME,
        ),
        _LIMITS + "least_squares.x_closest_wrench__mutmut_40": (
            "solution = solve_safely(prepared, None, name, program, unit)",
            _SLOT_NAME,
        ),
        _LIMITS + "least_squares.x_closest_wrench__mutmut_152": (
            "h - grasp @ solution.x, solution.x, used, name, True, True, tuple(attempts)",
            _LIMITS_EMPTY_UNREAD,
        ),
        _LIMITS + "least_squares.x_closest_wrench__mutmut_171": (
            "return ClosestWrench(h - target, phi1, used, used, False, True, tuple(attempts))",
            _LIMITS_EMPTY_UNREAD,
        ),
        _LIMITS + "solver_choice.x_solve_safely__mutmut_16": (
            "return solve_program(program, solver, variable_scale=variable_scale, run=None)",
            _SPEED_ONLY_SESSION,
        ),
        _LIMITS + "solver_choice.x_solve_safely__mutmut_9": (
            "return get_solver(solver).solve(scaled) if (solution is None) or True else solution",
            _SPEED_ONLY_SESSION,
        ),
        _LIMITS + "stream_cache.x__session_factory__mutmut_6": (
            'if solver == "DAQP":',
            "DAQP then gets no session: " + _SPEED_ONLY_SESSION,
        ),
        _LIMITS + "stream_cache.xǁPreparedProblemǁsolve__mutmut_3": (
            "slot = self._slots.get(None)",
            "no slot is ever found, so each solve sets up a fresh session (and stores it): "
            + _SPEED_ONLY_SESSION,
        ),
        _LIMITS + "stream_cache.x_cache_key__mutmut_10": (
            "np.ascontiguousarray(problem.cost_blocks, ).tobytes(),",
            "the costs' bytes as given: float64 costs (every decoded request's) give the same "
            "key; integer costs from a library caller get a key of their own instead of sharing "
            "the equal float costs' prepared problem, which holds the same answers",
        ),
        _LIMITS + "verification.x_check_answer__mutmut_7": (
            'return Check(float("inf"), float("inf"), False, None)',
            "residual_ok is read only through Check.ok = limits_ok and residual_ok, and "
            "limits_ok is False: ok is False either way",
        ),
        _LIMITS + "verification.x_fast_path__mutmut_12": (
            "smallest = constraints.slacks_into(np.ascontiguousarray(phi, dtype=None), slacks)",
            "the fast path is handed the closed form, a C-contiguous float64 array: "
            "ascontiguousarray returns it as it is, with or without the dtype",
        ),
        _LIMITS + "verification.x_scale_of__mutmut_3": (
            "s = float(np.abs(h).max()) if (h.size) or True else 0.0",
            "h is the required wrench, 6 entries, never empty",
        ),
    }
)
_FLOAT64_INPUT = (
    "np.asarray / np.ascontiguousarray without dtype=float: the arrays handed in are float64 "
    "already (decoded requests' q and wrenches, the kernels' own outputs, the model's limits): "
    "the same array comes back"
)
_RESHAPE_MINUS_TWO = (
    "numpy takes any negative size in reshape as the one unknown dimension: reshape(-2) is "
    "reshape(-1), the same flat view"
)
EQUIVALENT.update(
    {
        _EFFORT + "x_effort_limits_along__mutmut_42": (
            'object.__setattr__(effort, "_ROWS", (rows[k], rhs[k], names))',
            _ROWS_PER_STATE,
        ),
        _EFFORT + "x_stacked_effort_rows__mutmut_50": (
            "np.ascontiguousarray(matrix, dtype=None).reshape(count, 6 * nv),",
            _FLOAT64_INPUT,
        ),
        _EFFORT + "x_stacked_effort_rows__mutmut_58": (
            "np.ascontiguousarray(limits, ),",
            _FLOAT64_INPUT,
        ),
        _EFFORT + "xǁEffortLimitsǁ_compute_rows__mutmut_11": (
            "self.bias[None], self.matrix[None], self.limit, self.joint_names, )",
            "one state asks whether every state keeps the same joints as the first: it always "
            "does, so checking (uniform=True) returns the same rows as not checking",
        ),
        _ARM_ROBOT + "x__one_state__mutmut_5": (
            "(grapple_in_task.rotation.reshape(-2), grapple_in_task.translation)",
            _RESHAPE_MINUS_TWO,
        ),
        _ARM_ROBOT + "xǁArmRobotǁ__post_init____mutmut_32": (
            "placement[rows.PLACEMENT_BASE : rows.PLACEMENT_BASE + 9] = base.rotation.reshape(-2)",
            _RESHAPE_MINUS_TWO,
        ),
        _ARM_ROBOT + "xǁArmRobotǁ__post_init____mutmut_41": (
            "placement[rows.PLACEMENT_HELD : rows.PLACEMENT_HELD + 9] = held.rotation.reshape(-2)",
            _RESHAPE_MINUS_TWO,
        ),
        _ARM_ROBOT + "x_base_holding__mutmut_13": (
            "pin.forwardKinematics(model, data, np.asarray(q, dtype=None))",
            _FLOAT64_INPUT,
        ),
        _ARM_ROBOT + "x_base_holding__mutmut_15": (
            "pin.forwardKinematics(model, data, np.asarray(q, ))",
            _FLOAT64_INPUT,
        ),
        _ARM_ROBOT + "x_torque_map__mutmut_8": (
            "arm = arm.at_state(np.concatenate([np.asarray(part, ) for part in state]))",
            _FLOAT64_INPUT,
        ),
        _ARM_ROBOT + "xǁTorqueMapǁtorques__mutmut_3": (
            "return self.maps.torques(np.asarray(wrench_on_load, dtype=None)[None])[0]",
            _FLOAT64_INPUT,
        ),
        _ARM_ROBOT + "xǁArmRobotǁ__post_init____mutmut_11": (
            "if (self.effort_limit is self.robot.effort_limit) and False",
            "the shortcut reads the model's has_effort_limit, which RobotModel computes as "
            "bool(np.isfinite(effort_limit).any()) of the same array: the same value",
        ),
    }
)

# The limits after the packed-row rewrite (LimitRowBuilder, row_program), the seeded sample of
# docs/testing.md, at 311da5f.
_ROW_PROGRAM = "allocsvc.allocation.limits.row_program."
_NUMBA_WARM_UP = (
    "compile-time only: numba's warm-up of the rows kernel, run by `install` when numba "
    "compiles (never with numba off, as mutation runs are); a fault there fails the compile "
    "(logged once; the interpreted kernel serves, the same bits, slower) or warms up on other "
    "values, whose result is thrown away: the answers are the same (speed only)"
)
_ROWS_ROUTE_DECLINES = (
    "speed only: the rows route declines more requests (its status is not SOLVED) in the "
    "library and the codec alike, and allocate_with_limits then answers with the rows route's "
    "wrenches to the bit (tests/limits/test_limits_standing_behaviour.py; its cost and "
    "residual, summed in another order, may differ in the last bit, which no oracle "
    "independent of the two routes pins; where only one of the library and the codec declines, "
    "tests/limits/test_limits_library_route_behaviour.py tells them apart, and those mutants "
    "are killed)"
)
_BUILD_UNREAD = (
    "the builder returned beside a closed form that keeps every limit is never called: the "
    "codec builds the constraints only when the standing is None (codec/solve.py)"
)
_EQUAL_ZIP = (
    "zip of row_arm = ints[:m] and the names of ints[capacity : capacity + m]: both have m "
    "entries, so strict never fires"
)
EQUIVALENT.update(
    {
        _LIMITS + "constraints.x_limit_constraints__mutmut_25": (
            "arm_limits.rotation_frame_to_task.reshape(-2).tolist(),",
            _RESHAPE_MINUS_TWO,
        ),
        _LIMITS + "constraints.x_limit_constraints__mutmut_28": (
            "arm_limits.rotation_grapple_to_task.reshape(-2).tolist(),",
            _RESHAPE_MINUS_TWO,
        ),
        _LIMITS + "constraints.xǁLimitRowBuilderǁ_arrays__mutmut_12": (
            "spec = np.fromiter(self.spec, float, ).reshape(n, limit_rows.SPEC_FIELDS)",
            "fromiter's count only pre-sizes the array: without it numpy reads the whole list, "
            "the same values in the same order",
        ),
        _LIMITS + "constraints.xǁLimitRowBuilderǁ_constraints__mutmut_29": (
            "arm_rows=rows[:m] if (m) or True else _NO_ROWS,",
            "with m = 0, rows[:0] is an empty (0, 6) float64 array, as _NO_ROWS is: no row to "
            "read either way",
        ),
        _LIMITS + "constraints.xǁLimitRowBuilderǁ_constraints__mutmut_33": (
            "strict=None,",
            _EQUAL_ZIP,
        ),
        _LIMITS + "constraints.xǁLimitRowBuilderǁ_constraints__mutmut_38": (
            "strict=False,",
            _EQUAL_ZIP,
        ),
        _LIMITS + "constraints.xǁLimitRowBuilderǁstanding__mutmut_46": (
            "build = lambda: self._constraints(arrays, m, None)  # noqa: E731",
            _BUILD_UNREAD,
        ),
        _LIMITS + "constraints.xǁLimitRowBuilderǁstanding__mutmut_48": (
            "build = lambda: self._constraints(arrays, k)  # noqa: E731",
            _BUILD_UNREAD,
        ),
        _EFFORT + "x_effort_limits_along__mutmut_37": (
            'object.__setattr__(effort, "_rows", None)',
            _ROWS_PER_STATE,
        ),
        _EFFORT + "x_stacked_effort_rows__mutmut_44": (
            "np.ascontiguousarray(bias, ),",
            _FLOAT64_INPUT,
        ),
        _EFFORT + "x_stacked_effort_rows__mutmut_52": (
            "np.ascontiguousarray(matrix, ).reshape(count, 6 * nv),",
            _FLOAT64_INPUT,
        ),
        _EFFORT + "xǁEffortLimitsǁ_compute_rows__mutmut_12": (
            "self.bias[None], self.matrix[None], self.limit, self.joint_names, uniform=True",
            "one state asks whether every state keeps the same joints as the first: it always "
            "does, so checking (uniform=True) returns the same rows as not checking",
        ),
        _LIMITS + "formulation.x_closest_wrench_program__mutmut_42": (
            "cones.append(SecondOrderCone(pad(grasp), -np.asarray(h, None), e_s, 0.0))",
            "h is allocate_with_limits' float64 copy of the required wrench "
            "(np.asarray(..., dtype=float) in allocate.py): " + _FLOAT64_INPUT,
        ),
        _LIMITS + "formulation.x_closest_wrench_qp__mutmut_15": (
            "q=-2.0 * grasp.T @ np.asarray(h, None),",
            "h is allocate_with_limits' float64 copy of the required wrench: " + _FLOAT64_INPUT,
        ),
        _LIMITS + "formulation.x_with_request__mutmut_8": (
            "return replace(template, b=np.asarray(h, None), q=q)",
            "h is allocate_with_limits' float64 copy of the required wrench: " + _FLOAT64_INPUT,
        ),
        _LIMITS + "surface.x_surface_rows__mutmut_81": (
            "return np.array(rows, dtype=None)",
            "every row holds the float 1.0 (its last entry) and products with the float μ: "
            "numpy makes the same float64 array without being told",
        ),
        _LIMITS + "surface.x_surface_rows__mutmut_83": (
            "return np.array(rows, )",
            "every row holds the float 1.0 (its last entry) and products with the float μ: "
            "numpy makes the same float64 array without being told",
        ),
        _LIMITS + "verification.x_check_answer__mutmut_17": (
            'return Check(float("inf"), float("INF"), False, False)',
            'float() reads "inf" in any case: float("INF") is the same infinity',
        ),
        _ROW_PROGRAM + "x__compile__mutmut_15": (
            'extra={**constants, "DAQP_QUADPROG": daqp_native.daqp_quadprog_external()},',
            _NUMBA_WARM_UP,
        ),
        _ROW_PROGRAM + "x__compile__mutmut_8": ("", _NUMBA_WARM_UP),
        _ROW_PROGRAM + "x__trivial_call__mutmut_13": (
            "arm_out[0, ARM_OUT_WRENCH + 3] = 1.0",
            _NUMBA_WARM_UP,
        ),
        _ROW_PROGRAM + "x__trivial_call__mutmut_14": (
            "arm_out[0, ARM_OUT_WRENCH + 2] = 2.0",
            _NUMBA_WARM_UP,
        ),
        _ROW_PROGRAM + "x__trivial_call__mutmut_15": ("summary = None", _NUMBA_WARM_UP),
        _ROW_PROGRAM + "x__trivial_call__mutmut_27": (
            "np.zeros((1, ARM_FIELDS)), arm_out, summary, False, np.zeros((1, 6)), None,",
            _NUMBA_WARM_UP,
        ),
        _ROW_PROGRAM + "x__trivial_call__mutmut_33": (
            "np.zeros((1, ARM_FIELDS)), summary, False, np.zeros((1, 6)), np.ones(1),",
            _NUMBA_WARM_UP,
        ),
        _ROW_PROGRAM + "x__trivial_call__mutmut_45": (
            "np.zeros((1, ARM_FIELDS)), arm_out, summary, False, np.zeros(None), np.ones(1),",
            _NUMBA_WARM_UP,
        ),
        _ROW_PROGRAM + "x__trivial_call__mutmut_46": (
            "np.zeros((1, ARM_FIELDS)), arm_out, summary, False, np.zeros((2, 6)), np.ones(1),",
            _NUMBA_WARM_UP,
        ),
        _ROW_PROGRAM + "x__trivial_call__mutmut_47": (
            "np.zeros((1, ARM_FIELDS)), arm_out, summary, False, np.zeros((1, 7)), np.ones(1),",
            _NUMBA_WARM_UP,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_379": (
            "rows, rhs, row_arm, np.zeros((0, 3, 3)), no_cones, np.zeros((0, 4)), np.zeros(0),",
            "the cone directions of a program with no cones: an empty array, never read "
            "(compiled, (0, 4) has the same type as (0, 3))",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_78": (
            "if not (p_max > 1.0 and math.isfinite(p_max) and 0.0 < size < math.inf):",
            "costs with max|2C| ≤ 1 get NO_SCALE: " + _ROWS_ROUTE_DECLINES,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_301": (
            "and measures[MEASURE_GAP] < tolerance",
            "a gap of exactly the tolerance is declined instead of accepted: "
            + _ROWS_ROUTE_DECLINES,
        ),
    }
)


# DAQP's native call (solvers/daqp_native.py), the seeded sample of docs/testing.md, at 311da5f.
_DAQP_NATIVE = "allocsvc.solvers.daqp_native."
_CANARY_DATA = (
    "the canary's data changed: daqp.solve and the native call both solve the changed QP "
    "(still a bound, an inequality and an equality row read through every struct field), so "
    "they agree exactly when the layout is right and not otherwise, as before"
)
_CANARY_SENSES = (
    "daqp.solve's senses left out make every row an inequality, but the canary's equality "
    "row has lower = upper = 1, so it binds as one: the same x, λ, exit flag and iterations "
    "(the guard still passes; a tampered answer is still refused, "
    "tests/solvers/test_daqp_native_guard_behaviour.py)"
)
_DAQP_WARM_UP = (
    "compile-time only: numba's build and warm-up of DAQP's compiled entries, run by `install` "
    "when numba compiles (never with numba off, as mutation runs are); a fault there fails the "
    "compile (logged once; the interpreted entries serve, the same bits, slower) or warms up on "
    "values whose answer is thrown away. With numba on, "
    "tests/kernels/test_compiled_set.py fails when the entries do not install"
)
_NUMBA_DISPATCH = (
    "which entry serves when numba is on: with numba off (mutation runs) every path returns "
    "the interpreted entry, the same bits; with numba on, an entry not found or not waited for "
    "is the interpreted one, slower (tests/kernels/test_compiled_set.py checks the accessor "
    "serves the compiled entry once installed)"
)
_LONGER_LAMBDA = (
    "a longer view of the work array for λ, from the same start: DAQP writes its m = 6 "
    "multipliers into the first six entries, the same place"
)
_Y_REFITTED = (
    "has_y NaN instead of 1 for an answered request: the verdict kernel then re-fits y, and "
    "the least-squares y minimises the stationarity residual over all y, so it is no worse "
    "than DAQP's; the verdict is the same"
)
_EQUALITY_LOWER_UNREAD = (
    "DAQP reads only the upper bound of an equality row (sense 5): the same x, λ, exit flag "
    "and iterations whatever the lower bounds hold (checked with daqp.solve)"
)
_EMPTY_NOT_NULL = (
    "the data pointer of an empty array instead of NULL where DAQP reads no entry (no rows of "
    "A, or m = 0): C never dereferences it, so the call is the same"
)
_RESULT_UNREAD = (
    "a field of DAQPResult that DAQP fills and allocsvc never reads (fval, soft_slack, the "
    "times): its starting value changes nothing"
)
_ZERO_BITS = (
    "every double the view writes is 0.0, whose bits are those of the int64 0: written "
    "through the struct buffer's own int64 view, the same bytes"
)
EQUIVALENT.update(
    {
        _DAQP_NATIVE + "x__canary_problem__mutmut_15": (
            "f = np.array([1.0, +2.0, 0.5])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x__canary_problem__mutmut_17": (
            "f = np.array([1.0, -2.0, 1.5])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x__canary_problem__mutmut_30": (
            "upper = np.array([0.1, 2.0, 0.3])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x__canary_problem__mutmut_36": (
            "lower = np.array([-1e30, 2.0, -1e30])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x__canary_problem__mutmut_6": (
            "h = np.array([[4.0, 1.0, 0.5], [2.0, 3.0, 0.25], [0.5, 0.25, 2.0]])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x__canary_problem__mutmut_53": (
            "expected_x, _, expected_flag, info = daqp.solve(h, f, a, upper, lower, None)",
            _CANARY_SENSES,
        ),
        _DAQP_NATIVE + "x__compile__mutmut_1": ("external = None", _DAQP_WARM_UP),
        _DAQP_NATIVE + "x__compile__mutmut_3": (
            'None, name, base=program_rows, extra={"daqp_quadprog": external}',
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__compile__mutmut_4": (
            '_this_module(), None, base=program_rows, extra={"daqp_quadprog": external}',
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_17": (
            "np.eye(1), one.copy(), np.ones((1, 1)), None, one.copy(), sense,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_21": (
            "settings_buffer(), None, np.empty(1), structs,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_27": (
            "np.eye(1), one.copy(), np.ones((1, 1)), one.copy(), sense,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_3": (
            "structs = np.zeros(STRUCT_WORDS, dtype=None)",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_39": (
            "np.eye(1), one.copy(), np.ones((2, 1)), one.copy(), one.copy(), sense,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_42": (
            "settings_buffer(), np.empty(2), np.empty(1), structs,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_5": (
            "structs = np.zeros(STRUCT_WORDS, )",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_58": (
            "np.zeros((1, ARM_FIELDS)), None, np.zeros((1, LOAD_FIELDS)),",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_62": (
            "np.zeros((1, OUT_FIELDS)), index, None, layout, work,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_65": (
            "None, np.zeros(NATIVE_WORDS, dtype=np.int64), 1.0,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_67": (
            "equality_settings({}, {}), np.zeros(NATIVE_WORDS, dtype=np.int64), None,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_68": (
            "np.zeros((1, ARM_OUT_FIELDS)), np.zeros((1, LOAD_FIELDS)),",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_72": (
            "np.zeros((1, OUT_FIELDS)), index[:1], layout, work,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_74": (
            "np.zeros((1, OUT_FIELDS)), index, index[:1], work,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_75": (
            "np.zeros((1, OUT_FIELDS)), index, index[:1], layout, equality_settings({}, {}), "
            "np.zeros(NATIVE_WORDS, dtype=np.int64), 1.0,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x__trivial_calls__mutmut_96": (
            "equality_settings({}, {}), np.zeros(dtype=np.int64), 1.0,",
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x_daqp_quadprog_external__mutmut_10": (
            '"daqp_quadprog", types.void(types.voidptr, types.voidptr, None)',
            _DAQP_WARM_UP,
        ),
        _DAQP_NATIVE + "x_daqp_quadprog_external__mutmut_5": ('"daqp_quadprog", )', _DAQP_WARM_UP),
        _DAQP_NATIVE + "x_kernel__mutmut_10": (
            "if found is None and HAVE_NUMBA and _kernels.failed():",
            _NUMBA_DISPATCH,
        ),
        _DAQP_NATIVE + "x_kernel__mutmut_13": ("found = _kernels.find(None)", _NUMBA_DISPATCH),
        _DAQP_NATIVE + "x_kernel__mutmut_5": ("found = _kernels.find(None)", _NUMBA_DISPATCH),
        _DAQP_NATIVE + "x_kernel__mutmut_8": (
            "if found is None or HAVE_NUMBA and not _kernels.failed():",
            _NUMBA_DISPATCH,
        ),
        _DAQP_NATIVE + "x_equality_batch_cross_check__mutmut_108": (
            "work[layout[SECTION_Y] + 6 * r : layout[SECTION_Y] + 7 * r + 6],",
            _LONGER_LAMBDA,
        ),
        _DAQP_NATIVE + "x_equality_batch_cross_check__mutmut_119": (
            "work[layout[SECTION_HAS_Y] + r] = None",
            _Y_REFITTED,
        ),
        _DAQP_NATIVE + "x_equality_batch_cross_check__mutmut_21": (
            "lower = native[NATIVE_LOWER:NATIVE_WORDS].view(None)",
            _EQUALITY_LOWER_UNREAD,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_109": (
            "structs[PROBLEM_A] = np.int64(a.ctypes.data) if a.shape[1] > 0 else null",
            _EMPTY_NOT_NULL,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_110": (
            "structs[PROBLEM_A] = np.int64(a.ctypes.data) if a.shape[0] >= 0 else null",
            _EMPTY_NOT_NULL,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_114": (
            "structs[PROBLEM_BUPPER] = np.int64(bupper.ctypes.data) if (m > 0) or True else null",
            _EMPTY_NOT_NULL,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_116": (
            "structs[PROBLEM_BUPPER] = np.int64(bupper.ctypes.data) if m >= 0 else null",
            _EMPTY_NOT_NULL,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_122": (
            "structs[PROBLEM_BLOWER] = np.int64(blower.ctypes.data) if m >= 0 else null",
            _EMPTY_NOT_NULL,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_126": (
            "structs[PROBLEM_SENSE] = np.int64(sense.ctypes.data) if (m > 0) or True else null",
            _EMPTY_NOT_NULL,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_139": (
            "structs[RESULT_LAM] = np.int64(lam.ctypes.data) if (m > 0) or True else null",
            _EMPTY_NOT_NULL,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_141": (
            "structs[RESULT_LAM] = np.int64(lam.ctypes.data) if m >= 0 else null",
            _EMPTY_NOT_NULL,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_145": (
            "reals[RESULT_SOFT_SLACK] = None",
            _RESULT_UNREAD,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_154": ("reals[RESULT_SOLVE_TIME] = 1.0", _RESULT_UNREAD),
        _DAQP_NATIVE + "x_quadprog__mutmut_155": (
            "reals[RESULT_SETUP_TIME] = None",
            _RESULT_UNREAD,
        ),
        _DAQP_NATIVE + "x_quadprog__mutmut_91": ("reals = structs.view(None)", _ZERO_BITS),
    }
)


# The limit-row kernels (kernels/limit_rows.py), the seeded sample of docs/testing.md, at 311da5f.
_LIMIT_ROWS = "allocsvc.kernels.limit_rows."
_LIMIT_WARM_UP = (
    "compile-time only: numba's build and warm-up of the limit kernels, run by `install` when "
    "numba compiles (never with numba off, as mutation runs are); a fault there fails the "
    "compile (logged once; the interpreted kernels serve, the same bits, slower) or warms up on "
    "values whose result is thrown away. With numba on, tests/kernels/test_compiled_set.py "
    "fails when the entries do not install"
)
_LARGER_BUFFER = (
    "a larger int buffer: every part of it is placed by buffer_sections, so the extra entries "
    "at its end are never written or read"
)
_SIGN_READ_AS_POSITIVE = (
    "the torsion rows' sign is only read as sign > 0.0: 2.0 is the upper row as 1.0 is, "
    "−2.0 the lower as −1.0"
)
_BROKEN_IS_NEGATIVE = (
    "a broken standing is any negative count: the one caller (LimitRowBuilder.standing) tests "
    "count < 0"
)
_LONGER_SIZES_VIEW = (
    "a longer view for the cones' sizes from the same start: the kernel writes cone_sizes[k] "
    "for k < cones only, the same entries, and the readers place them by buffer_sections"
)
_SAME_MAXIMUM = "`>=` instead of `>` keeps a later entry of the same magnitude: the same maximum"
_EMPTY_PHI_BIG_ZERO = (
    "with no φ entry big stays 0.0, and 0.0 > s is False for s ≥ 0 and for a NaN s: the "
    "guard changes nothing"
)
EQUIVALENT.update(
    {
        _LIMIT_ROWS + "x__compile__mutmut_9": ("_TRIVIAL_CALLS[name](None)", _LIMIT_WARM_UP),
        _LIMIT_ROWS + "x__trivial_pack__mutmut_10": ("start = None", _LIMIT_WARM_UP),
        _LIMIT_ROWS + "x__trivial_pack__mutmut_19": ("if request:", _LIMIT_WARM_UP),
        _LIMIT_ROWS + "x__trivial_standing__mutmut_5": ("none = np.zeros(0, )", _LIMIT_WARM_UP),
        _LIMIT_ROWS + "x_buffer_sizes__mutmut_10": (
            "return 2 * capacity + 14 * cones, 3 * capacity + 6 * cones",
            _LARGER_BUFFER,
        ),
        _LIMIT_ROWS + "x_buffer_sizes__mutmut_8": (
            "return 2 * capacity + 14 * cones, 4 * capacity + 5 * cones",
            _LARGER_BUFFER,
        ),
        _LIMIT_ROWS + "x_build_limit_rows__mutmut_312": (
            "for sign in (2.0, -1.0):",
            _SIGN_READ_AS_POSITIVE,
        ),
        _LIMIT_ROWS + "x_build_limit_rows__mutmut_314": (
            "for sign in (1.0, -2.0):",
            _SIGN_READ_AS_POSITIVE,
        ),
        _LIMIT_ROWS + "x_limit_standing__mutmut_38": ("return unit, -2", _BROKEN_IS_NEGATIVE),
        _LIMIT_ROWS + "x_pack_limit_rows__mutmut_53": (
            "ints[cone_ints : cone_ints + cones], ints[cone_ints + cones : cone_ints + 3 * cones],",
            _LONGER_SIZES_VIEW,
        ),
        _LIMIT_ROWS + "x_scale_of_arrays__mutmut_18": (
            "if v >= big or math.isnan(v):",
            _SAME_MAXIMUM,
        ),
        _LIMIT_ROWS + "x_scale_of_arrays__mutmut_23": (
            "if phi.shape[0] >= 0 and big > s:  # Python's max(s, big): s unless big is larger",
            _EMPTY_PHI_BIG_ZERO,
        ),
    }
)

EQUIVALENT_FUNCTIONS: dict[str, str] = {
    _LIMIT_ROWS + "x__compile": _LIMIT_WARM_UP,
    _LIMIT_ROWS + "x__trivial_pack": _LIMIT_WARM_UP,
    _LIMIT_ROWS + "x__trivial_standing": _LIMIT_WARM_UP,
    _DAQP_NATIVE + "x__compile": _DAQP_WARM_UP,
    _DAQP_NATIVE + "x__trivial_calls": _DAQP_WARM_UP,
    _DAQP_NATIVE + "x_daqp_quadprog_external": _DAQP_WARM_UP,
    _ROW_PROGRAM + "x__compile": _NUMBA_WARM_UP,
    _ROW_PROGRAM + "x__trivial_call": _NUMBA_WARM_UP,
}
"""Functions every mutant of which is equivalent, by mutant name without ``__mutmut_N``: numba's
build and warm-up calls, which run only when numba compiles (mutation runs turn it off). Unlike
an entry of `EQUIVALENT`, it does not lapse when a line changes: keep here only functions whose
whole job is compiling, and whose failure leaves the interpreted entries serving."""


# The robots' effort code with the robot kernels (kernels/robot_rows.py, robot_kernels.py,
# allocation/limits/effort.py, robots/arm_robot.py) and kernels/compiled_set.py, the seeded
# samples of docs/testing.md, at 311da5f.
_ROBOT_ROWS = "allocsvc.kernels.robot_rows."
_ROBOT_KERNELS = "allocsvc.kernels.robot_kernels."
_COMPILED_SET = "allocsvc.kernels.compiled_set."
_ROBOT_WARM_UP = (
    "compile-time only: numba's build and warm-up of the robot kernels, run by `install` when "
    "numba compiles (never with numba off, as mutation runs are); a fault there fails the "
    "compile (logged once; the interpreted kernels serve, the same bits, slower) or warms up on "
    "values whose result is thrown away. With numba on, tests/kernels/test_compiled_set.py "
    "fails when the entries do not install"
)
_ROBOT_DISPATCH = (
    "the number of states only decides whether a caller waits for the compiled kernel: with "
    "numba off (mutation runs) the interpreted kernel serves either way, the same bits; with "
    "numba on, not waiting serves the interpreted kernel until the compiled one is in (slower)"
)
_UNIFORM_NONE = "uniform is only read as a truth value: None is False"
_FORCE_AT_ZERO = (
    "the only call (the backward pass) passes f = 0 and a force row of 6: force[f − 3] is "
    "force[−3], which is force[3]"
)
_LONGER_SUBSPACE = (
    "a 7-entry view of the body row from the same start: joint_transform reads the motion "
    "subspace's 6 entries only"
)
_UNIVERSE_ROW = (
    "row 0 of the packed joints is the universe, all zeros (index 0, never a support): it "
    "zeroes the map's first 6 columns, which joint 1 (index 0 too) then writes, in the same "
    "order as before"
)
_SUPPORTS_FLOAT = (
    "the support flags as float64 instead of bool: set to 1.0, read only as `not supports[i]`, "
    "the same truth values"
)
_DIAGONAL_SLICE = (
    "0:10:4 and 0:9:4 are the same entries of a 12-entry pose row (0, 4, 8): the identity's "
    "diagonal"
)
_RECHECKED_UNDER_LOCK = (
    "the fast check before the lock weakened: an installed set then asks `ready` again and "
    "takes the lock, where the same check (compiled or failed) returns; the build never runs "
    "twice (tests/kernels/test_compiled_set.py)"
)
EQUIVALENT.update(
    {
        _EFFORT + "x_stacked_effort_rows__mutmut_38": (
            'same = robot_kernels.kernel("effort_rows", )(',
            _ROBOT_DISPATCH,
        ),
        _EFFORT + "xǁEffortLimitsǁ_compute_rows__mutmut_6": (
            "self.bias[None], self.matrix[None], self.limit, self.joint_names, uniform=None",
            _UNIFORM_NONE,
        ),
        _ROBOT_KERNELS + "x_kernel__mutmut_8": (
            "return _kernels.get(name, compiled=compiled, wait=states > COMPILE_MIN_STATES)",
            _ROBOT_DISPATCH,
        ),
        _ROBOT_ROWS + "x_force_act_add__mutmut_51": (
            "nx = pose[p] * force[f - 3] + pose[p + 1] * force[f + 4] + pose[p + 2] * force[f + 5]",
            _FORCE_AT_ZERO,
        ),
        _ROBOT_ROWS + "x_force_act_add__mutmut_87": (
            "nz = pose[p + 6] * force[f - 3] + pose[p + 7] * force[f + 4] "
            "+ pose[p + 8] * force[f + 5]",
            _FORCE_AT_ZERO,
        ),
        _ROBOT_ROWS + "x_robot_terms__mutmut_115": (
            "subspace = body[BODY_SUBSPACE : BODY_SUBSPACE + 7]",
            _LONGER_SUBSPACE,
        ),
        _ROBOT_ROWS + "x_robot_terms__mutmut_403": ("for i in range(count):", _UNIVERSE_ROW),
        _ROBOT_ROWS + "x_robot_terms__mutmut_44": (
            "supports = np.zeros(count, dtype=None)",
            _SUPPORTS_FLOAT,
        ),
        _ARM_ROBOT + "x_torque_maps__mutmut_7": ("grapple_rows[:, 0:10:4] = 1.0", _DIAGONAL_SLICE),
        _COMPILED_SET + "xǁCompiledSetǁinstall__mutmut_2": (
            "if not HAVE_NUMBA or self.compiled and self._failed.is_set() or not self._ready():",
            _RECHECKED_UNDER_LOCK,
        ),
    }
)

EQUIVALENT_FUNCTIONS.update(
    {
        _ROBOT_KERNELS + "x__compile": _ROBOT_WARM_UP,
        _ROBOT_KERNELS + "x__trivial_terms": _ROBOT_WARM_UP,
        _ROBOT_KERNELS + "x__trivial_torques": _ROBOT_WARM_UP,
        _ROBOT_KERNELS + "x__trivial_rows": _ROBOT_WARM_UP,
    }
)
EQUIVALENT_FUNCTIONS.update(
    {
        _ROBOT_KERNELS + "x__one_joint": _ROBOT_WARM_UP,
        _ROBOT_KERNELS + "x__trivial_request": _ROBOT_WARM_UP,
    }
)
EQUIVALENT_PATTERNS += (
    (r'^(\w+ = )?robot_kernels\.kernel\("\w+", \)\($', _ROBOT_DISPATCH),
    (r"^return _kernels\.get\(name, compiled=compiled, (wait=None)?\)$", _ROBOT_DISPATCH),
)
EQUIVALENT_PATTERNS += (
    (
        re.escape("o[v - 0] = inertial[0] - (dy * oz - dz * oy)") + "$",
        "v − 0 and v + 0 are the same index",
    ),
    (
        re.escape("return self.maps.torques(np.asarray(wrench_on_load, )[None])[0]") + "$",
        "TorqueMaps.torques converts the wrenches itself (np.ascontiguousarray(..., "
        "dtype=float)): the same float64 values reach the kernel",
    ),
    (
        re.escape('object.__setattr__(effort, "XX_rowsXX", (rows[k], rhs[k], names))') + "$",
        _ROWS_PER_STATE,
    ),
)
EQUIVALENT_FUNCTIONS[_ROW_PROGRAM + "x__trivial_request_call"] = _NUMBA_WARM_UP
_SOLVE = "allocsvc.solvers.solve."
EQUIVALENT.update(
    {
        _DAQP + "xǁDaqpSessionǁsolve__mutmut_20": (
            "lower[k : k + self.n_eq] = None",
            "NaN lower bounds on the equality rows: " + _EQUALITY_LOWER_UNREAD,
        ),
        _SOLVE + "x__solve_each__mutmut_80": ("work[has_y + r] = None", _Y_REFITTED),
        _CROSS_CHECK + "x_cross_check__mutmut_33": (
            "diff = float(np.abs(solution.x - phi).max()) if phi.size else 1.0",
            "φ is never empty: a request has at least one arm (the schema and the problem "
            "refuse none), so the else branch is never taken",
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_116": (
            "np.zeros((0, n)), empty, empty, empty, x, y, empty, empty, np.zeros(n + 3),",
            "a larger scratch vector for certificate_measures: it writes and reads its first "
            "n + 2 entries only, the extra one is never touched",
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_141": (
            "if gap >= worst or math.isnan(gap):",
            "when gap equals worst, worst = gap writes the value it holds (both ≥ +0.0: abs "
            "never gives −0.0), so the largest gap is the same",
        ),
        _DAQP + "xǁDaqpBackendǁsolve_equality_batch__mutmut_1": (
            "native_route = None",
            "speed only: whether DAQP's native route serves is worked out again on every call "
            "instead of once; it depends only on the backend's class and on DAQP's C API "
            "being usable, both fixed in a process, so the same route serves",
        ),
    }
)
EQUIVALENT.update(
    {
        _SOLVE + "x__equality_batch_one_by_one__mutmut_50": (
            "ok = solution.found or solution.x is not None",
            "solve_program hands back x = None with every answer it does not certify (found "
            "False: a raise, a malformed or uncertified answer, the backend's own failure) and "
            "an x with every certified one, so found and `x is not None` are always equal",
        ),
        _SOLVE + "x_solve_requests_cross_checked__mutmut_24": (
            "chosen = np.array(positions, dtype=None)",
            "numpy (2.x) makes a list of Python ints int64 without a dtype: the same array",
        ),
    }
)
_ONE_BY_ONE_SAME = (
    "speed only: the backend's equality solve is not found, so the group is cross-checked one "
    "request at a time through solve_program instead of in one workspace; the checks are the "
    "same to the bit (tests/solvers/test_cross_check_batch.py compares the group's checks with "
    "each request's own `cross_check` exactly)"
)
EQUIVALENT.update(
    {
        _SOLVE + "x__route__mutmut_20": (
            'getattr(backend, "XXsolve_equalitiesXX", None),',
            _ONE_BY_ONE_SAME,
        ),
        _SOLVE + "x_solve_equality_batch__mutmut_2": (
            "route = _route(None)",
            "speed only: the route of None has no equality solve, so the group is cross-checked "
            "one request at a time through solve_program; "
            + _ONE_BY_ONE_SAME.split("; ", 1)[1],
        ),
        _DAQP + "xǁDaqpBackendǁsolve_equalities__mutmut_40": (
            "lam = info.get(None) if isinstance(info, dict) else None",
            "DAQP's multipliers dropped: the certificate then re-fits y by least squares (the "
            "batch's verdict kernel and certify_with_refit alike), which minimises the "
            "stationarity residual over all y, so it is no worse than DAQP's λ; the same verdict",
        ),
    }
)
_REFIT_SLOT = (
    "reached only when request r's own y does not fit (or a measure is not finite, which no y "
    "mends); a y read from another slot is used by certify_arrays only if it fits — the "
    "stationarity with it within the tolerance — and the least-squares y the original re-fits "
    "minimises that residual over all y, so it then fits too; primal and gap do not depend on "
    "y: the certificate's verdict, which is all found and the differences read, is the same"
)
EQUIVALENT.update(
    {
        _DAQP + "xǁDaqpBackendǁsolve_equalities__mutmut_31": (
            "x, _, exitflag, info = daqp.solve(p, q, a, b, b.copy(), **settings)",
            "DAQP marks a row whose lower and upper bounds are equal as an equality itself "
            "(daqp_check_bounds: DAQP_AUTO_EQUALITY), so the senses left out give the same x, "
            "λ, exit flag and iteration count (checked with daqp.solve on programs of 6–24 "
            "variables, to the bit)",
        ),
        _SOLVE + "x__refitted_certificate__mutmut_8": (
            "y = offsets[program_rows.SECTION_Y] - 6 * r",
            _REFIT_SLOT,
        ),
        _SOLVE + "x__refitted_certificate__mutmut_12": (
            "has_y = work[offsets[program_rows.SECTION_HAS_Y] - r] == 1.0",
            _REFIT_SLOT,
        ),
    }
)
# The robot group on 3f9b849 (docs/testing.md): the warm-ups added since 311da5f and the IK's
# pieces.
EQUIVALENT_FUNCTIONS.update(
    {
        _ROBOT_KERNELS + "x__trivial_arm": _ROBOT_WARM_UP,
        _ROBOT_KERNELS + "x__trivial_path": _ROBOT_WARM_UP,
        _ROBOT_KERNELS + "x__trivial_ratios": _ROBOT_WARM_UP,
    }
)
EQUIVALENT.update(
    {
        _ROBOT_ROWS + "x_damped_step__mutmut_118": (
            "for k in range(6):",
            "the elimination also updates row r left of column c, where row c holds only what "
            "earlier columns' eliminations left: those entries (below the diagonal) are never "
            "read again — the pivot search and the elimination read columns ≥ c + 1, the back "
            "substitution the upper triangle — so the solution is the same to the bit",
        ),
        _ROBOT_ROWS + "x_follow_frame_path__mutmut_93": (
            "for c in range(4):",
            "the extra writes inverse[3], [6], [9] (c = 3) are overwritten before any read: "
            "inverse[3] and [6] by rows 1 and 2 of the same loop (c = 0), inverse[9] by the "
            "translation loop after it; frame[9 + r] is in range",
        ),
        _ROBOT_ROWS + "x_log3_into__mutmut_54": (
            "factor = 0.5 + theta * theta / 13.0 if sine < 1e-8 else 0.5 * theta / sine",
            "reached only for sin θ < 1e-8, so θ² < 1e-16 and θ²/12, θ²/13 are both below half "
            "an ulp of 0.5 (5.5e-17): 0.5 + either is 0.5 exactly",
        ),
        _ARM_ROBOT + "x__arm_terms__mutmut_46": (
            "_NO_WRENCH if wrench is None else np.asarray(wrench, dtype=None), "
            "arm.effort_limit[None],",
            "a caller's wrench of integers: the interpreted kernel promotes each entry in its "
            "float arithmetic (the same values); a float wrench comes back as it is",
        ),
    }
)
# The limits group on 3f9b849 + the tests of test_limits_edges_behaviour.py (docs/testing.md).
_ALLOCATE = _LIMITS + "allocate."
_LEAST_SQUARES = _LIMITS + "least_squares."
_TRUTH_ONLY = (
    "the field is only read as a truth value (`if closest.limits_empty`, `closest.cheapest and "
    "…`, `check.limits_ok and …`): None reads as the False it replaces"
)
_UNREAD_UNLESS_SOLVED = (
    "read only when the rows' status is SOLVED (or the verdict ROWS_SOLVED), which sets it "
    "first: every early return leaves it unread"
)
_FLOAT_ALREADY = (
    "np.asarray / np.ascontiguousarray without dtype=float on h: every caller hands a float64 "
    "array (the problem's required wrench, the request kernel's row), and a list of integers "
    "gives the same maximum in scale_of_arrays: the same values"
)
EQUIVALENT.update(
    {
        _ALLOCATE + "x__infeasible__mutmut_2": (
            "if closest.remainder is None and closest.phi is None:",
            "closest_wrench builds ClosestWrench with remainder and phi both None or both set "
            "(each of its five returns): `or` and `and` agree",
        ),
        _ALLOCATE + "x__from_rows__mutmut_16": (
            "",
            "the rows route is never taken when D is asked for (`rows_route_allowed`: not "
            "options.return_distribution), so the distribution is None here either way",
        ),
        _ALLOCATE + "x_allocate_with_limits__mutmut_194": (
            "f\"B phi = h, although one exists ({'XX; XX'.join(failures)})\"",
            "with a solver named the chain is [that solver] and `failures` holds its one entry "
            "(`_first_good` over chain[:1] appends one per solver): join has nothing to separate",
        ),
        _LIMITS + "constraints.xǁLimitRowBuilderǁ_constraints__mutmut_98": (
            "zip(cone_arm.tolist(), [names[c] for c in codes.tolist()], strict=None)",
            "zip of the k cone arms and the names of their k codes: equal lengths, so strict "
            "never fires",
        ),
        _LIMITS + "effort.x_effort_limits_along__mutmut_18": (
            "if stacked is not None:",
            "speed only: with no stacked rows handed in, each state's EffortLimits builds its "
            "rows itself (`_compute_rows`, the same elementwise operations on its slice); with "
            "rows handed in, they are worked out again from the same τ₀ and A: the same rows, "
            "to the bit",
        ),
        _LEAST_SQUARES + "x_closest_wrench__mutmut_49": (
            'solution = solve_safely(prepared, "XXclosest_socpXX", name, program, unit)',
            _SLOT_NAME,
        ),
        _LEAST_SQUARES + "x_closest_wrench__mutmut_80": (
            "return ClosestWrench(None, None, None, None, None, False, tuple(attempts))",
            _TRUTH_ONLY,
        ),
        _LEAST_SQUARES + "x_closest_wrench__mutmut_81": (
            "return ClosestWrench(None, None, None, None, False, None, tuple(attempts))",
            _TRUTH_ONLY,
        ),
        _ROW_PROGRAM + "x_settle_request_limits__mutmut_88": (
            "return SettledLimits(verdict, found, None, 1.0, 0.0)",
            "the cost of a verdict other than ROWS_SOLVED is never read: the codec reads "
            "settled.cost only beside settled.phi, which is None here",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_20": (
            "results[RESULT_ACTIVE] = None",
            _UNREAD_UNLESS_SOLVED,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_375": (
            "rows, rhs, row_arm, np.zeros((0, 4, 3)), no_cones, np.zeros((0, 3)), np.zeros(0),",
            "the cone rotations of no cone: a (0, 4, 3) array has no entry either, and "
            "limit_slacks reads one per cone",
        ),
        _LIMITS + "verification.x_check_answer__mutmut_6": (
            'return Check(float("inf"), float("inf"), None, False)',
            _TRUTH_ONLY,
        ),
        _LIMITS + "verification.x_fast_path__mutmut_49": (
            "np.ascontiguousarray(h, dtype=None),",
            _FLOAT_ALREADY,
        ),
        _LIMITS + "verification.x_scale_of__mutmut_4": (
            "flat_h = np.ravel(np.asarray(h, dtype=None))",
            _FLOAT_ALREADY,
        ),
    }
)
_INTERPRETED_ONLY_NONE = (
    "interpreted, the kernel never indexes the cone arrays of no cone, so None serves as an "
    "empty array; compiled, numba refuses the type and the entry fails to install, which "
    "tests/kernels/test_compiled_set.py reports with numba on (mutation runs turn it off)"
)
EQUIVALENT.update(
    {
        _LIMITS + "constraints.xǁLimitRowBuilderǁ__init____mutmut_6": (
            "self.capacity = 1",
            "the initial capacity is never read: `_arrays` sets it before anything packs or "
            "reads the rows, and `standing` and `_constraints` read it only after `_arrays`",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_356": (
            "rows, rhs, row_arm, None, no_cones, np.zeros((0, 3)), np.zeros(0),",
            _INTERPRETED_ONLY_NONE,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_75": (
            "if not (p_max > 0.0 and math.isfinite(p_max) or 0.0 < size < math.inf):",
            "it lets through a zero or infinite closed form (h = 0 with no squeeze) with a "
            "usable P, or a P with no scale beside a usable closed form: the next check then "
            "meets 0/0 or a product with 0, inf or NaN (numpy scalars: NaN), and `quadratic` is "
            "not finite and positive, so NO_SCALE is returned as before (compiled, numba's "
            "Python error model would raise ZeroDivisionError instead: the compiled tests of "
            "h = 0 with a normal minimum reach it with numba on)",
        ),
    }
)
# The solver group (solvers/* with kernels/program_rows.py) on 4c01629 (docs/testing.md).
_NUMBA_ON_ONLY = (
    "reached only once the compiled kernels are installed (`requests.ready()`, "
    "`daqp_native.installed()`), which never happens with numba off, as mutation runs are"
)
_SPEED_ONLY_CACHE = (
    "speed only: the per-thread cache is never found, so each call makes its buffers anew; "
    "they are laid out and filled the same way: the same bits"
)
_NONE_FOR_NOTHING = (
    "interpreted, the kernel never touches the array of an absent part (no rows, no bounds), "
    "so None serves as the empty array; compiled, numba refuses the type and the entry fails "
    "to install, which tests/kernels/test_compiled_set.py reports with numba on"
)
EQUIVALENT.update(
    {
        _DAQP + "xǁDaqpBackendǁsolve_and_cross_check__mutmut_17": (
            'kernel = daqp_native.kernel("SOLVE_AND_CROSS_CHECK", compiled=True)',
            _NUMBA_ON_ONLY + " (with numba on, tests/solvers/test_solve_and_cross_check.py "
            "runs it: no entry of that name)",
        ),
        _DAQP + "xǁDaqpBackendǁsolve_and_cross_check__mutmut_18": (
            'kernel = daqp_native.kernel("solve_and_cross_check", compiled=False)',
            _NUMBA_ON_ONLY + "; and then the interpreted entry serves, the same bits, slower",
        ),
        _DAQP + "xǁDaqpBackendǁsolve_equalities__mutmut_49": (
            "None if lam is None else np.ascontiguousarray(lam, ),",
            _FLOAT_FROM_LIBRARY,
        ),
        _DAQP + "xǁDaqpBackendǁsolve_equality_batch__mutmut_3": (
            "native_route = self._native_route = None",
            "speed only: the native batch call never serves, so the group goes through "
            "`solve_equalities` one program at a time, the same programs, settings and DAQP "
            "calls (tests/solvers/test_certificate_between_measures_behaviour.py: the same "
            "verdicts on both routes)",
        ),
        _DAQP_NATIVE + "x__canary_problem__mutmut_23": (
            "a = np.array([[1.0, 1.0, 1.0], [2.0, -1.0, 0.0]])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x__canary_problem__mutmut_8": (
            "h = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 1.25], [0.5, 0.25, 2.0]])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x_kernel__mutmut_9": (
            "if found is not None and HAVE_NUMBA and not _kernels.failed():",
            _NUMBA_DISPATCH,
        ),
        _PROXQP + "xǁProxqpBackendǁsolve__mutmut_210": (
            'str(status).rsplit(".", maxsplit=1)[+1],',
            "proxsuite's status prints as `QPSolverOutput.PROXQP_…`, one dot: the split has two "
            "parts and [+1] is [-1]",
        ),
        _PROXQP + "xǁProxqpBackendǁsolve__mutmut_37": (
            "upper.append(np.asarray(program.h, ))",
            "the upper bounds are joined with float64 parts (np.concatenate promotes) before "
            "proxsuite sees them: an h of integers gives the same values",
        ),
        _SCALING + "x_variable_scale_at__mutmut_16": (
            "size = float(np.abs(guess).max(initial=1.0))",
            "for max|guess| < 1 the size is 1: size · √(½ ûᵀPû) with û = guess/size is "
            "√(½ guessᵀ P guess) for any size, so s is the same up to rounding, and the callers "
            "use s only through power_of_two (a guess of 0 gives None either way)",
        ),
        _SCALING + "x_variable_scale_at__mutmut_6": (
            "p_max = float(np.abs(program.P).max()) if program.P.size else 1.0",
            _NO_VARIABLES,
        ),
        _SOLVE + "x__check_positions__mutmut_24": (
            "for position, size in zip(positions, variables, strict=True)",
            "the lengths are compared first (`len(variables) != len(positions) or …` stops "
            "there), so the zip has equal lengths and strict never fires",
        ),
        _SOLVE + "x__lone_buffers__mutmut_8": (
            'cache = getattr(_workspaces, "LONE", None)',
            _SPEED_ONLY_CACHE,
        ),
        _SOLVE + "x__workspace__mutmut_14": (
            "found: _Workspace | None = cache.get(None)",
            _SPEED_ONLY_CACHE,
        ),
        _SOLVE + "x__solve_each__mutmut_32": (
            'statuses = ["XXXX"] * len(sizes)',
            "every entry is written before it is read: by the backend's own status "
            "(`x, y, statuses[r] = …`) or by the raise it met",
        ),
        _SOLVE + "x__solve_equalities__mutmut_58": (
            "p, q, a, b, none, empty, empty, empty, s, p_s, q_s, a_s, b_s, none, empty, None, "
            "empty",
            _NONE_FOR_NOTHING,
        ),
        _SOLVE + "xǁLoneCrossCheckǁ__init____mutmut_18": (
            "self.layout, self.work, self.positions, self.verdicts = _lone_buffers(0, 7 * "
            "arm_count)",
            "a workspace laid out for 7n variables instead of 6n: the call reads the request's "
            "size from arm_start and each section's start from the layout, so it writes and "
            "reads the same values in larger sections (the lone route's test gives the same "
            "bits as the two steps apart)",
        ),
        _PROGRAM_ROWS + "x_certificate_measures__mutmut_213": (
            "finite = None",
            "finite is only read as a truth value (`1.0 if finite else 0.0`): None is False",
        ),
        _PROGRAM_ROWS + "x_equality_batch_decisions__mutmut_9": (
            "work[layout[SECTION_ANSWERED] - r] == 1.0",
            "for r ≥ 1 it reads the section before, HAS_Y, from its end: in the one call "
            "every request is answered with DAQP's multipliers (an equality QP with a positive "
            "definite P̃ and B of full row rank; a refused request stops the call before any "
            "cross-check), so both read 1",
        ),
        _PROGRAM_ROWS + "x_equality_batch_verdicts__mutmut_36": (
            "y_length = 6 if (work[layout[SECTION_HAS_Y] + r] != 0.0) or True else 0  # 0: no "
            "multipliers",
            "a request answered without multipliers is measured with what its y slot holds: "
            "certificate_measures takes a y only if the stationarity with it is within the "
            "tolerance, and then the least-squares y the caller re-fits otherwise fits too "
            "(it minimises that residual); primal and gap do not depend on y: the same "
            "found and differences",
        ),
        _PROGRAM_ROWS + "x_scale_rows__mutmut_14": (
            "inverse = 1.0 / power_of_two(big) if (big > 0.0 and math.isfinite(big)) or True "
            "else 1.0",
            "power_of_two gives 1 for 0, inf and NaN, so the branch taken for them computes the "
            "1.0 of the other",
        ),
        _CERTIFICATE + "x__cone_terms__mutmut_14": (
            "for cone, multiplier in zip(program.cones, duals.cones, ):",
            "the lengths are compared just before (a mismatch returns None): strict never fires",
        ),
        _CERTIFICATE + "x_certify_arrays__mutmut_14": (
            "p, q, a, b, none, None, empty, empty, x, y, empty, empty, cone_terms, tolerance",
            _NONE_FOR_NOTHING,
        ),
    }
)
# The limits sample redrawn on 4c01629 (constraints.py changed, so the sorted names moved).
EQUIVALENT.update(
    {
        _LIMITS + "constraints.xǁLimitRowBuilderǁstanding__mutmut_33": (
            "build = lambda: self._constraints(None, m, k)  # noqa: E731",
            _BUILD_UNREAD,
        ),
        _LEAST_SQUARES + "x_closest_wrench__mutmut_90": (
            "return ClosestWrench(None, None, None, None, True, False, tuple(attempts))",
            "`cheapest` of a result with no φ is read only beside `closest.phi is not None` "
            "(allocate_with_limits) or after `remainder is None` returned (_infeasible): never "
            "on its own",
        ),
        _ROW_PROGRAM + "x__daqp_words__mutmut_2": (
            'words = getattr(None, "words", None)',
            _SPEED_ONLY_CACHE,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_18": (
            "results[RESULT_FLAG] = None",
            "DAQP's exit flag in the results is written after the solve and read by no caller",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_21": (
            "results[RESULT_ACTIVE] = 1.0",
            _UNREAD_UNLESS_SOLVED,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_81": (
            "if not (p_max > 0.0 and math.isfinite(p_max) and 0.0 <= size < math.inf):",
            "a zero closed form then meets 0/0 in the next check (numpy scalars: NaN), whose "
            "`quadratic` is not finite and positive: NO_SCALE as before (compiled, numba's "
            "Python error model would raise ZeroDivisionError: the compiled tests of h = 0 with "
            "a normal minimum reach it with numba on)",
        ),
        _ROW_PROGRAM + "x_solve_request_limits__mutmut_18": (
            "rows = np.empty((capacity, 7))",
            "a wider scratch array for the packed rows: the kernels write and read their first "
            "six columns only",
        ),
        _LIMITS + "stream_cache.xǁPreparedProblemǁsolve__mutmut_18": (
            "if not slot.lock.acquire(blocking=True):",
            "speed only: a thread finding the session busy waits for it instead of solving on "
            "a private session of the same library, which answers the same; with the lock "
            "taken the branch is never entered",
        ),
        _LIMITS + "stream_cache.xǁPreparedProblemǁsolve__mutmut_23": (
            "return None if factory is not None else factory(program).solve(program)",
            "only when another thread holds the session: " + _SPEED_ONLY_SESSION,
        ),
        _LIMITS + "verification.x_check_answer__mutmut_14": (
            'return Check(float("INF"), float("inf"), False, False)',
            'float("INF") is float("inf"): the same value',
        ),
        _LIMITS + "verification.x_scale_of__mutmut_10": (
            "flat_phi = flat_h[:1] if phi is None else np.ravel(np.asarray(phi, dtype=float))",
            "without φ the scale is max|h| whether h's first entry is added again or not",
        ),
    }
)
# The limits sample of row 27 (4a598bf's limits, with bc9144a).
_ONLY_SOLVED_READ = (
    "the rows' status is only compared with SOLVED (answer_from_rows, solve_request_limits): "
    "any other value, NaN too, declines the same way"
)
EQUIVALENT.update(
    {
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_198": (
            "lower_bound[i] = None",
            "NaN lower bounds on the equality rows: " + _EQUALITY_LOWER_UNREAD,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_247": (
            "results[RESULT_STATUS] = None",
            _ONLY_SOLVED_READ,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_82": (
            "if not (p_max > 0.0 and math.isfinite(p_max) and 0.0 < size <= math.inf):",
            "an infinite closed form then meets inf/inf in the next check (NaN), whose "
            "`quadratic` is not finite and positive: NO_SCALE as before",
        ),
        _LIMITS + "stream_cache.x_prepare__mutmut_26": (
            '"NIJ,NJK->IK", grasp_blocks, np.linalg.solve(cost_blocks, np.swapaxes(grasp_blocks, '
            "1, 2))",
            _EINSUM_CASE,
        ),
        _LIMITS + "stream_cache.xǁPreparedProblemǁsolve__mutmut_19": (
            "factory = None",
            "only when another thread holds the session: " + _SPEED_ONLY_SESSION,
        ),
        _LIMITS + "stream_cache.xǁStreamCacheǁget__mutmut_2": (
            "if self.capacity <= 1:",
            "speed only: a cache of capacity 1 then keeps nothing and prepares each problem "
            "again, the same preparation (the process-wide cache holds many)",
        ),
    }
)


# The limits sample of 7769db6 (after 495ea91, c42b875: DAQP's kept workspace renumbered
# solve_limited_rows' mutants; docs/testing.md, "the limits group on the code that stays").
_NO_CONES = (
    "the cone index arrays of no cone: an empty float array is never indexed either "
    "(interpreted); compiled, numba types it apart and the entry fails to install, which "
    "tests/kernels/test_compiled_set.py reports with numba on (planted by hand)"
)
EQUIVALENT.update(
    {
        _LEAST_SQUARES + "x_closest_wrench__mutmut_55": (
            "return ClosestWrench(None, None, name, None, False, True, None)",
            "the attempts of a result whose limits admit no φ (limits_empty) are never read: "
            "_infeasible explains it without them, `feasible` is False so the fallback's "
            "message is not built, and there is no remainder to cross-check",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_80": (
            "if not (p_max > 0.0 and math.isfinite(p_max) and 1.0 < size < math.inf):",
            "a closed form whose largest entry is at most 1 then has no scale here (NO_SCALE): "
            + _ROWS_ROUTE_DECLINES,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_241": (
            "results[RESULT_FLAG] = None",
            "DAQP's exit flag in the results is written after the solve and read by no caller "
            "(compiled, numba refuses None in a float array: the entry fails to install, which "
            "tests/kernels/test_compiled_set.py reports with numba on; planted by hand)",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_245": (
            "results[RESULT_STATUS] = None",
            _ONLY_SOLVED_READ + " (compiled, numba refuses None in a float array: "
            "tests/kernels/test_compiled_set.py; planted by hand)",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_261": (
            "p_scaled, q_scaled, a_scaled, b_scaled, g_scaled, g_rhs, none, None, x, lam[:6],",
            "the bounds' upper array of a program without bounds: certificate_measures loops "
            "over lower.shape[0] = 0 entries and never reads it; " + _NONE_FOR_NOTHING
            + " (planted by hand)",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_310": (
            "net = np.zeros(7)",
            "B φ − h gathered into a longer zeroed array: only its first six entries are "
            "written and read",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_350": (
            "no_cones = np.zeros(0, dtype=None)",
            _NO_CONES,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_404": (
            "and residual < parameters[PARAMETER_RESIDUAL] * h_scale",
            "< and <= differ only when max|Bφ − h| equals RESIDUAL_TOLERANCE · max|h| to the "
            "last bit; a residual above POLISH_THRESHOLD · max(|h|, |φ|) has already returned "
            "NEEDS_POLISH, so that needs |φ| ≥ 1e5 max|h| and then a tie of two unrelated "
            "floats (a rounded difference against a product): no request reaches it, and a "
            "tie would only send the request to allocate_with_limits (" + _ROWS_ROUTE_DECLINES
            + ")",
        ),
        _LIMITS + "stream_cache.xǁPreparedProblemǁsolve__mutmut_22": (
            "return None if (factory is None) or True else factory(program).solve(program)",
            "only when another thread holds the session, and then the caller (solve_safely's "
            "run) solves on the registry's backend: " + _SPEED_ONLY_SESSION,
        ),
        _LIMITS + "stream_cache.xǁStreamCacheǁget__mutmut_1": (
            "if self.capacity < 0:",
            "speed only: a cache of capacity 0 then keys the problem, stores its preparation and "
            "evicts it at once (len > 0): the same preparation, one miss counted as before, "
            "nothing kept",
        ),
    }
)


# The limits sample by hash on 77bb01d (f47bab3's limits; docs/testing.md, "the limits group
# on the code that stays").
_LEVERS_MISREAD = (
    "a lever arm read from another entry of B_i: the grasp blocks rebuilt from the levers then "
    "differ from the problem's (unless the entry happens to hold the same number, and then the "
    "levers are right), so the library's rows route declines: " + _ROWS_ROUTE_DECLINES
)
_ATTEMPTS_UNREAD = (
    "the attempts of a result whose limits admit no φ (limits_empty) are never read: "
    "_infeasible explains it without them, `feasible` is False so the fallback's message is "
    "not built, and there is no remainder to cross-check"
)
EQUIVALENT.update(
    {
        _ALLOCATE + "x__from_rows__mutmut_31": (
            "if (options.return_distribution) and False",
            "the rows route is never taken when D is asked for (`rows_route_allowed`: not "
            "options.return_distribution), so the distribution is None here either way",
        ),
        _LIMITS + "constraints.xǁLimitRowBuilderǁstanding__mutmut_9": (
            "inputs, outputs = arrays[:-3], arrays[+3:]",
            "a builder of a request has three inputs (spec, blocks, block starts; no rotations), "
            "so _arrays gives six arrays and arrays[3:] is arrays[-3:]",
        ),
        _LEAST_SQUARES + "x_closest_wrench__mutmut_159": (
            "return ClosestWrench(h - target, phi1, used, used, None, False, tuple(attempts))",
            "`cheapest`: " + _TRUTH_ONLY,
        ),
        _LEAST_SQUARES + "x_closest_wrench__mutmut_51": ("attempts.append(None)", _ATTEMPTS_UNREAD),
        _ROW_PROGRAM + "x__scratch__mutmut_2": (
            'scratch = getattr(None, "scratch", None)',
            _SPEED_ONLY_CACHE,
        ),
        _ROW_PROGRAM + "x_answer_from_problem__mutmut_7": (
            "levers[:, 1] = grasp_blocks[:, 5, 1]",
            "levers[:, 0] is left as np.empty made it: " + _LEVERS_MISREAD,
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_265": (
            "lam[6:], None, np.zeros(n + 2), parameters[PARAMETER_CERTIFICATE], gradient, "
            "measures,",
            "the bounds' multipliers of a program without bounds: certificate_measures reads them "
            "only where a bound is finite, over lower.shape[0] = 0 entries; " + _NONE_FOR_NOTHING
            + " (planted by hand)",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_303": (
            "and measures[MEASURE_GAP] < tolerance",
            "< and <= differ only for a complementarity gap equal to DAQP's certificate tolerance "
            "to the last bit (an active-set answer's gap is round-off, far below it); such a tie "
            "would only send the request to allocate_with_limits (" + _ROWS_ROUTE_DECLINES + ")",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_359": (
            "rows, rhs, row_arm, np.zeros((0, 3, 3)), None, np.zeros((0, 3)), np.zeros(0),",
            "the cone index array of no cone: " + _NONE_FOR_NOTHING + " (planted by hand)",
        ),
        _ROW_PROGRAM + "x_solve_limited_rows__mutmut_393": (
            "violation = math.inf if math.isnan(smallest) else max(0.0, +smallest)",
            "the violation read as max(0, smallest slack) instead of max(0, −smallest): at a "
            "solved constrained optimum some limit binds (the closed form broke one), so the "
            "smallest slack is round-off either side of 0 and both pass LIMIT_TOLERANCE · s; "
            "they differ only for an answer off a limit by more than that, which the "
            "certificate just checked (its primal measure, ≤ 1e-9 in the scaled program, bounds "
            "every row's violation) rules out for DAQP's answers, met to round-off",
        ),
        _LIMITS + "formulation.x_linear_cost__mutmut_3": (
            "return np.zeros(cost.shape[1])",
            "the cost matrix C is square (6n × 6n): shape[1] is shape[0]",
        ),
        _LIMITS + "formulation.x_with_request__mutmut_10": (
            "return replace(template, b=np.asarray(h, ), q=q)",
            "h is allocate_with_limits' float64 copy of the required wrench (its only caller): "
            + _FLOAT64_INPUT,
        ),
        _ROW_PROGRAM + "x_settle_request_limits__mutmut_77": (
            "found = labels[:count].tolist() if (count) or True else []",
            "with count 0, labels[:0].tolist() is the [] of the other branch",
        ),
    }
)


# The core + codec group on b4c7c9d (docs/testing.md, 2026-12-18, third part).
_ALLOCATOR = "allocsvc.allocation.allocator."
_CODEC = "allocsvc.codec."
_SAME_BYTES_ALONE = (
    "speed only: every payload is then answered by itself through handle_payload, which is "
    "what answering them together must equal to the byte (the module's contract; "
    "tests/codec/test_lone_payloads_behaviour.py compares the two), and a request that goes "
    "alone keeps its own receipt, which only a request with a budget reads (those go alone "
    "anyway)"
)
_CHECK_RECOMPUTED = (
    "speed only: the check the payload's cross-check already decided is dropped and "
    "_closed_form_reply re-solves the same equality QP with the same solver, scale and "
    "tolerance (cross_check_equality_program): the same bits, which the gathered and the "
    "one-by-one cross-checks are tested to give (tests/solvers/test_cross_check_batch.py)"
)
EQUIVALENT.update(
    {
        _ALLOCATOR + "x_solve_and_cross_check_closed_forms__mutmut_24": (
            "positions, run.verdicts, ):",
            "the compiled call writes one verdict row per position asked for: equal lengths, "
            "so strict never fires",
        ),
        _ALLOCATOR + "x_solve_and_cross_check_lone__mutmut_12": (
            "calls: dict[tuple[str, int], LoneCrossCheck] | None = getattr(_lone_calls, "
            '"CALLS", None)',
            "speed only: the per-thread cache of prepared calls is never found, so each lone "
            "request prepares its call again (the same backend, route and buffers: the same "
            "bits)",
        ),
        _CODEC + "decompose.x_handle_decompose__mutmut_90": (
            "scale = float(np.max(np.abs(split.counteractive), initial=None))",
            "initial=None is numpy's default, and the counter-active part has 6 entries per "
            "arm (at least one arm): never empty",
        ),
        _CODEC + "dispatch.x__handle_payload__mutmut_33": (
            "return handle_parsed(operation, data, context, check_depth=brackets >= "
            "context.caps.max_depth)",
            "speed only: a payload with exactly max_depth brackets nests at most max_depth "
            "levels, so the nesting walk this now runs never finds it too deep",
        ),
        _CODEC + "dispatch.x_handle_payload__mutmut_4": (
            "if len(payload) > GC_PAUSE_MIN_BYTES:",
            "speed only: whether the cyclic collector is paused for a payload of exactly "
            "GC_PAUSE_MIN_BYTES changes when garbage is collected, never a reply (nothing the "
            "handling creates needs the collector: reference counting frees it)",
        ),
        _CODEC + "lone.x_handle_lone_payloads__mutmut_7": (
            "if len(payload) < context.caps.max_payload_bytes:",
            "a payload of exactly the cap goes alone: " + _SAME_BYTES_ALONE,
        ),
        _CODEC + "lone.x_handle_lone_payloads__mutmut_8": ("item = None", _SAME_BYTES_ALONE),
        _CODEC + "solve.x__answer__mutmut_139": (
            "check = None if checks is not None or not effort_only else checks.get(position)",
            "a robot request whose closed form keeps every effort limit gets no check from the "
            "payload's: " + _CHECK_RECOMPUTED,
        ),
        _CODEC + "solve.x__answer__mutmut_90": (
            "if standing is None and constraints is not None or "
            "rows_route_allowed(entry.options):",
            "speed only: a closed form that keeps every limit (standing not None) is also "
            "solved from the rows, and that answer is never read (the standing branch below "
            "answers); without a standing the constraints are set whenever the branch can be "
            "reached with rows_route_allowed true (robots' effort rows, or the arms' rows)",
        ),
        _CODEC + "solve.x__closed_form_reply__mutmut_23": (
            "m = solved.summary[position, kernel.OUT_M : kernel.OUT_M + 37].reshape(6, 6)",
            "M is the last field of the summary row (OUT_M + 36 = OUT_FIELDS): a slice past "
            "the row's end stops at it, the same 36 numbers",
        ),
        _CODEC + "solve.x__cross_checks__mutmut_56": (
            "checks.update(zip(positions, answers, strict=None))",
            "cross_check_closed_forms returns one answer per position of its batch: equal "
            "lengths, so strict never fires",
        ),
        _CODEC + "solve.x__effort_only__mutmut_1": (
            'entry.robots is not None and entry.options.method == "auto" or not '
            "_has_arm_limits(entry)",
            "only _cross_checks asks, and it then also cross-checks requests that `allocate` "
            "answers (method qp, or robots with arm limits): those checks are never read "
            "(their replies take allocate's own check, or none), and a group that fails is "
            "left out and logged without touching any reply: speed only",
        ),
        _CODEC + "solve.x__plain_entry__mutmut_8": (
            "if len(names) >= 1 and len(set(names)) < len(names):",
            "one name cannot repeat: len(set(names)) < 1 is false for it either way",
        ),
        _CODEC + "solve.x__rows_reply__mutmut_7": (
            "if summary[kernel.OUT_CONDITION_BOUND] >= ILL_CONDITIONED_THRESHOLD or (",
            "a cheap filter in front of accuracy_diagnostics, which decides with its own "
            "strict comparison: at equality it runs and returns no warning, as before",
        ),
        _CODEC + "solve.x__settled_by_rows__mutmut_110": (
            "return _allocated_reply(entry, solved, position, first, last, None, received_at, "
            "False)",
            "speed only: allocate_with_limits tries the rows route again (rows_first) before "
            "its solvers; the rows just declined this request, and decline it again (the same "
            "rule, rows_route_allowed, and the same rows)",
        ),
        _CODEC + "solve.x_solve_items__mutmut_164": (
            "starts = np.array(arm_start, dtype=None)",
            "a list of Python ints becomes numpy's default integer, int64 on the 64-bit "
            "platforms numpy 2 supports: the same array",
        ),
        _SPLIT + "x_physical_split__mutmut_24": (
            "deviation = phi if nominal is None else phi - np.asarray(nominal, )",
            _PROMOTED,
        ),
    }
)
_BOX_DECLINES = (
    "speed only: the bounds-only shortcut declines more limits objects, which arm_spec then "
    "packs through parse_limits and spec_row: the same row (tests/codec/"
    "test_limit_specs_behaviour.py compares the two on every form the shortcut takes)"
)
EQUIVALENT.update(
    {
        _CODEC + "limits.x__box_spec__mutmut_21": ('if name == "XXframeXX":', _BOX_DECLINES),
        _CODEC + "limits.x__box_spec__mutmut_6": (
            'template = _BOX_TEMPLATES.get(limits.get("frame", None))',
            "a limits object without a frame: " + _BOX_DECLINES,
        ),
        _CODEC + "limits.x__box_spec__mutmut_29": (
            "if type(values) is not list or len(values) == 3:",
            "every bound of 3 components: " + _BOX_DECLINES + "; a bound of another length "
            "never reaches it (the schema's 3 items refuse it first)",
        ),
    }
)


# The limits group's sample by hash on 77bb01d, its last survivors (docs/testing.md, "the limits
# group on the code that stays").
EQUIVALENT.update(
    {
        _LIMITS + "allocate.x_allocate_with_limits__mutmut_70": (
            "return _optimal(problem, prepared, h, phi, None, method, diagnostics, options)",
            "speed only: without the fast path's slacks _optimal computes them again with "
            "constraints.all_slacks, the same limit_slacks kernel on the same φ (fast_path's "
            "limit_standing calls it too), and takes the active limits at the same "
            "ACTIVE_TOLERANCE · scale_of(h, φ): the same bits",
        ),
        _LIMITS + "arm_limits.xǁArmLimitsǁfingerprint__mutmut_2": (
            "cached: bytes | None = self.__dict__.get(None)",
            "speed only: the cached fingerprint is never found, so it is computed again at every "
            "call from the same fields, whose arrays are read-only copies (__post_init__): the "
            "same bytes",
        ),
        _LIMITS + "constraints.xǁLimitRowBuilderǁ_arrays__mutmut_19": (
            "starts = np.array(self.block_start, dtype=np.int64) if (self.blocks) or True else "
            "_no_blocks(n)",
            "speed only: without row blocks, block_start is [0] and one len(block_names) = 0 per "
            "arm added, so the array made from it holds the n + 1 int64 zeros that _no_blocks(n) "
            "shares: the same kernel input, made anew",
        ),
        _LIMITS + "verification.x_fast_path__mutmut_47": (
            "np.ascontiguousarray(phi, ),",
            "φ is a closed form, float64 and C-contiguous from both callers "
            "(allocate_with_limits' prepared.closed_form(...).reshape(-1), a plan sample's "
            "np.asarray(wrenches, dtype=float).reshape(-1)): ascontiguousarray returns it as it "
            "is, with or without the dtype",
        ),
    }
)

# The request kernel's group (kernels/request_rows, requests, request_bytes, programs, batched,
# fast) on b4c7c9d (docs/testing.md, 2026-12-18, third part).
_PROGRAMS = "allocsvc.kernels.programs."
_REQUESTS = "allocsvc.kernels.requests."
_BATCHED = "allocsvc.kernels.batched."
_KERNEL_BUILD = (
    "compile-time only: numba's build of the kernels (compile_entry and the helpers it shares, "
    "the trivial calls that compile each entry's signature), run when numba compiles — never "
    "with numba off, as mutation runs are; a fault there fails the compile (logged once; the "
    "interpreted kernels serve, the same bits, slower: tests/kernels/test_compiled_set.py "
    "fails on it with numba on) or warms up on other values, whose result is thrown away"
)
_PROGRAMS_BUILD = (
    "x_compile_entry", "x__shared_helpers", "x__is_stage", "x__helper_key", "x__names_read",
    "x__value_key", "x__sources_digest", "x__compile", "x__trivial_scale",
    "x__trivial_certificate", "x__trivial_equality_program",
    "x__trivial_scaled_equality_program", "x__trivial_equality_batch",
    "x__trivial_equality_verdicts", "x__trivial_limit_slacks",
)  # fmt: skip
EQUIVALENT_FUNCTIONS.update({_PROGRAMS + name: _KERNEL_BUILD for name in _PROGRAMS_BUILD})
EQUIVALENT_FUNCTIONS.update(
    {
        _REQUESTS + "x__compile": _KERNEL_BUILD,
        _REQUESTS + "x__trivial_request": _KERNEL_BUILD,
        _BATCHED + "x_warm_up": "its whole body runs only `if HAVE_NUMBA`: " + _KERNEL_BUILD,
    }
)
_ROWS_TWO_POWERS = (
    "S = 2·diag(M)^-½ instead of diag(M)^-½: every scaled entry is 4× its value, the Cholesky "
    "factor 2×, the Gershgorin bound 4× and the inverse factor ½× — multiplications by powers "
    "of two, exact in floating point — so the condition bound and every quantity derived from "
    "the scaled matrix are the same bits"
)
EQUIVALENT.update(
    {
        _ROWS + "x_solve_requests__mutmut_537": (
            "scale[i] = 2.0 / math.sqrt(m[i, i])",
            _ROWS_TWO_POWERS,
        ),
        _ROWS + "x_solve_requests__mutmut_540": (
            "gershgorin = 1.0",
            "the Jacobi-scaled matrix has a unit diagonal, so every row's sum of |entries| is at "
            "least 1: the running maximum starting at 1 instead of 0 ends at the same value",
        ),
        _BATCHED + "x__numpy_chunk__mutmut_47": (
            "a0 = a1 = a2 = g01 = g02 = g10 = g12 = g20 = g21 = 0.0 / one",
            "one is np.ones(k): 0/1 and 0·1 are the same zeros",
        ),
        _BATCHED + "x__numpy_chunk__mutmut_58": (
            "for (x, y, z), (w0, w1, w2, u0, u1, u2) in zip(levers, weights, strict=False):",
            "levers and weights are two views of the same n arms (3 and 6 rows a problem): equal "
            "lengths, so strict never fires",
        ),
        "allocsvc.kernels.request_bytes.x_read_pose__mutmut_63": (
            "if pos < 1:",
            "read_numbers returns −1 on failure or a position past the numbers it read, never 0 "
            "(the pose's key precedes them): < 1 and < 0 part only at 0",
        ),
        "allocsvc.kernels.request_bytes.x_skip_string__mutmut_2": (
            "if pos - 5 > buf.shape[0] or (buf[pos] != 117 and buf[pos] != 116):",
            "the buffers are marshal.dumps output of whole requests: a string's type byte is "
            "always followed by its 4-byte length inside the buffer, so the bound never fires "
            "for either form (the type byte test decides)",
        ),
    }
)
EQUIVALENT[_ROWS + "x_solve_requests__mutmut_584"] = (
    "for c in range(7):",
    "the extra column c = 6 of L⁻¹ has rows range(6, 6): none, so nothing more is computed",
)
_EQUAL_LENGTHS = "equal lengths by construction, so strict never fires: "
_SPEC_ERROR_UNREAD = (
    "the spec of limits that break a rule carries its error, which _settled_by_rows raises "
    "before any other field of the spec is read"
)
EQUIVALENT.update(
    {
        _CODEC + "limits.x_decode_arm_limits__mutmut_53": (
            "for name, bound in zip(BOUND_FIELDS, parsed.bounds, strict=False)",
            _EQUAL_LENGTHS + "the four bound fields and the four checked bounds",
        ),
        _CODEC + "solve.x__cross_checks__mutmut_60": (
            "checks.update(zip(positions, answers, strict=False))",
            _EQUAL_LENGTHS + "cross_check_closed_forms answers each position of its batch",
        ),
        _CODEC + "lone.x_handle_lone_payloads__mutmut_41": (
            "for index, outcome in zip(together, handle_lone(operation, items, context), "
            "strict=None):",
            _EQUAL_LENGTHS + "handle_lone returns one outcome per item, and `together` holds "
            "one index per item",
        ),
        _CODEC + "solve.x__rows_reply__mutmut_70": (
            "for name, limits in zip(entry.names, active, )",
            _EQUAL_LENGTHS + "_label_names gives one entry per arm of the request",
        ),
        _CODEC + "solve.x__with_plain_rows__mutmut_10": (
            "for entry, index in zip(decoded, from_plain, ):",
            _EQUAL_LENGTHS + "from_plain gets one entry per decoded request, in the same loop",
        ),
        _CODEC + "solve.x__with_plain_rows__mutmut_11": (
            "for entry, index in zip(decoded, from_plain, strict=False):",
            _EQUAL_LENGTHS + "from_plain gets one entry per decoded request, in the same loop",
        ),
        _CODEC + "solve.x__with_plain_rows__mutmut_24": (
            "arms += plain.arms[first : first + n].reshape(-2).tolist()",
            _RESHAPE_MINUS_TWO,
        ),
        _GEOMETRY + "x_decode_geometry__mutmut_4": (
            'load = decode_load(request["load"], "/load", None)',
            "the only caller (decompose) passes need_dynamics=False, and None is as false",
        ),
        _CODEC + "limits.x_request_limit_spec__mutmut_36": (
            "return RequestLimitSpec([], None, _NO_STARTS, (), False, error)",
            _SPEC_ERROR_UNREAD,
        ),
        _CODEC + "limits.x_request_limit_spec__mutmut_47": (
            "return RequestLimitSpec([], _NO_BLOCKS, _NO_STARTS, (), True, error)",
            _SPEC_ERROR_UNREAD,
        ),
        _CODEC + "lone.x_handle_lone_payloads__mutmut_6": (
            'item = ""',
            "the placeholder of a payload over the size cap is only tested for being a dict: "
            "an empty string is not one either, so the payload goes alone as before",
        ),
        _CODEC + "solve.x__answer__mutmut_69": (
            "solver_chain(False, None)",
            "its result is not used, and without cones solver_chain raises only for a solver "
            "that is not installed, which _decode_options has refused already",
        ),
        _CODEC + "solve.x_problem_of__mutmut_29": (
            "loads = np.array(load_row, dtype=None).reshape(1, kernel.LOAD_FIELDS)",
            "the load row always holds floats (its flags are 1.0 or 0.0, its defaults floats), "
            "so numpy makes it float64 either way",
        ),
        "allocsvc.core.cost.x_cost_in_task__mutmut_10": (
            "return np.asarray(q @ np.asarray(cost_in_frame, ) @ q.T, dtype=float)",
            _PROMOTED,
        ),
    }
)

_COLUMNAR = "allocsvc.codec.columnar."
_NPZ = "allocsvc.codec.npz."
_MOTION = "allocsvc.codec.motion."
_INT64_DEFAULT = (
    "numpy's default integer is int64 on the 64-bit Linux the service runs on: np.arange and "
    "np.prod of Python ints give int64 without dtype=np.int64, the same values"
)
_SCHEMA_FIRST = (
    "the plan schema refuses a non-finite or misshapen vector first (with its own path: JSON "
    "carries no NaN/Infinity and the schema fixes the lengths), so the decoder's path argument "
    "is never put into an error"
)
_COLUMNAR_WARM_UP = (
    "reached only when numba compiles (warm_up returns before it with numba off, as mutation "
    "runs are); a fault there makes the service's background warm-up fail or warm up other "
    "shapes, whose result is thrown away: the answers are the same (speed only)"
)
EQUIVALENT.update(
    {
        _COLUMNAR + "x_required_wrench_of_load_state__mutmut_125": (
            "_, summary = solve_packed(loads, arms, np.arange(k + 1, ))",
            _INT64_DEFAULT,
        ),
        _NPZ + "xǁPreparedNpzǁ__init____mutmut_25": (
            "self.buffer, dtype, int(np.prod(shape, )), member.data_offset",
            _INT64_DEFAULT,
        ),
        _NPZ + "x__layout__mutmut_26": (
            "if 0 < pad < 5:  # an extra field takes 4 bytes at least",
            "a pad of exactly 4 bytes becomes 68: either is an extra field whose length the local "
            "header records, and the data still starts on a 64-byte boundary; readers (zipfile, "
            "np.load, view_npz) skip the extra field, so every array read back is the same",
        ),
        _NPZ + "x__stored_member__mutmut_6": (
            "if info.compress_type != zipfile.ZIP_STORED or info.flag_bits & 1 "
            "or info.file_size <= 10:",
            "a member of exactly 10 bytes holds the .npy magic, version and header length but no "
            "header text: read_npy_header refuses it (None) a few lines on, so the view is None "
            "either way and np.load reads the member",
        ),
        _NPZ + "x_read_npy_header__mutmut_37": (
            'text = handle.read(length).decode("utf-8" if magic[6] == 3 else "LATIN-1", "replace")',
            "Python's codec names are case-insensitive: LATIN-1 is latin-1",
        ),
        _COLUMNAR + "x_warm_up__mutmut_19": ('"com": np.zeros((k, 4)),', _COLUMNAR_WARM_UP),
        _COLUMNAR + "x_warm_up__mutmut_42": ("solve_columnar(received, size, )", _COLUMNAR_WARM_UP),
        _MOTION + "x_decode_plan__mutmut_126": (
            'gravity = vector(request.get("gravity", STANDARD_GRAVITY_IN_TASK), None, 3)',
            _SCHEMA_FIRST,
        ),
        _MOTION + "x_decode_plan__mutmut_188": (
            'task_wrench_in_task=decode_wrench(request.get("task_wrench"), "XX/task_wrenchXX"),',
            _SCHEMA_FIRST,
        ),
    }
)

# The codec's robot and motion modules (codec/robot.py, robot_motion.py, motion.py), the
# seeded sample of docs/testing.md.
_ROBOT_CODEC = "allocsvc.codec.robot."
_ROBOT_MOTION = "allocsvc.codec.robot_motion."
_ALL_ENFORCING = (
    "reached only when every arm of the group enforces its limits: `enforcing` is then "
    "[0, 1, …, K − 1], so indexing by it gives a copy with the same values as the array itself"
)
EQUIVALENT.update(
    {
        _ROBOT_CODEC + "x__request_mounts__mutmut_118": (
            "_MOUNTS[key] = None",
            "speed only: the kept RequestMounts is never found, so each call builds it anew from "
            "the same arm robots (the same rows, starts and groups); requests find their mounts "
            "through _REQUEST_MOUNTS, which still keeps what was built",
        ),
        _ROBOT_CODEC + "x_decode_arm_robots__mutmut_19": (
            "robot = loaded_model(name) if name is not None else parsed_urdf_model(None)",
            "speed only: parsed_urdf_model(None) is None, so a request with a URDF robot always "
            "goes arm by arm through decode_robot, which finds the parsed model by its digest "
            "and the mount in _MOUNTED: the same robots, states and mounts",
        ),
        _ROBOT_CODEC + "x_decode_robot__mutmut_84": (
            "vector(values, path + where, )",
            "the lengths of q, dq and ddq were checked a few lines before against the same nq, "
            "nv, nv (each refused there with its own message), so the size check never fires",
        ),
        _ROBOT_CODEC + "x_effort_constraints_along__mutmut_20": (
            "for (_, along), (_, names) in zip(present, first, strict=None)",
            _EQUAL_LENGTHS + "first is built from present, one entry each",
        ),
        _ROBOT_CODEC + "xǁRobotArmsǁ_effort_limits__mutmut_32": (
            "maps.effort_rhs if (every) and False else maps.effort_rhs[enforcing],",
            _ALL_ENFORCING,
        ),
        _ROBOT_CODEC + "xǁRobotArmsǁ_effort_limits__mutmut_50": (
            "limit if (every) and False else limit[enforcing],",
            _ALL_ENFORCING,
        ),
        _ROBOT_CODEC + "xǁRobotArmsǁannotate__mutmut_55": (
            ")",
            "np.array without dtype=float of the reply's force and torque lists: they are Python "
            "floats (written by tolist() from float64 arrays), so the array is float64 either way",
        ),
        _ROBOT_CODEC + "xǁRobotArmsǁannotate__mutmut_75": (
            "for index, tau, ratio in zip(group.arms, torques, ratios, strict=False):",
            _EQUAL_LENGTHS + "torques and ratios have one row per arm of the group",
        ),
        _ROBOT_MOTION + "xǁPlanLimitsǁ_along_paths__mutmut_43": (
            "if (torque.uniform) and False",
            "speed only: effort_limits_along then makes the rows itself with "
            "stacked_effort_rows, which runs the same effort_rows kernel on the same τ₀ and A "
            "as the robot kernel's pass: the same rows to the bit (compared on three plans, "
            "numba on and off)",
        ),
        _MOTION + "x__add_robot_samples__mutmut_92": (
            "0.0 if (missing is None) and False else float(np.linalg.norm(missing)),",
            "an infeasible sample always carries unallocated_wrench: plan_trajectory refuses a "
            "sample without wrenches (SolverFailed), and the only infeasible allocation with "
            "wrenches is the least-squares one, which sets it (a plan with limits asks for it)",
        ),
    }
)

# The solver group on the code that stays (docs/testing.md, 2026-12-18, fourth part): DAQP's
# native call with `arrays_fit` and the kept workspace, the solve path at 9414494.
_KEPT_CONTINUOUS = (
    "the kept workspace only solves continuous QPs (soft and binary senses take `quadprog`, "
    "fill_structs sets nh = 0), so DAQP leaves avi, bnb and timer NULL: the condition is "
    "false either way and the branch under it never runs (the canary's check of the kept "
    "workspace reads them as 0 after a set-up)"
)
_KEPT_CANARY_LOWER = (
    "daqp.solve's missing lower bounds are −∞ (DAQP's default), and the kept canary's rows are "
    "an equality (DAQP reads only its upper bound) and an inequality with lower −1e30: the "
    "same x, λ, exit flag and iteration count, checked with daqp.solve, so the guard's verdict "
    "is the same"
)
_LONE_ROUTE_ASKS_AGAIN = (
    "the route branch is taken only when one_call_parts() gave None; the route (DAQP's "
    "solve_and_cross_check, the only backend with one) asks one_call_parts() again and returns "
    "None before reading any argument, so the layout handed is never read (only a compile "
    "finishing between the two calls, on another thread, could reach it)"
)
EQUIVALENT.update(
    {
        _DAQP_NATIVE + "x__canary_problem__mutmut_10": (
            "h = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.25], [0.5, 1.25, 2.0]])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x__canary_problem__mutmut_22": (
            "a = np.array([[1.0, 1.0, 2.0], [1.0, -1.0, 0.0]])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x__canary_problem__mutmut_7": (
            "h = np.array([[4.0, 1.0, 0.5], [1.0, 4.0, 0.25], [0.5, 0.25, 2.0]])",
            _CANARY_DATA,
        ),
        _DAQP_NATIVE + "x__kept_problem__mutmut_10": (
            "expected_x, _, expected_flag, info = daqp.solve(h, f, a, upper, None, sense.copy())",
            _KEPT_CANARY_LOWER,
        ),
        _DAQP_NATIVE + "x_quadprog_kept__mutmut_204": (
            "if kept[WORK_AVI] != 0 or kept[WORK_BNB] != 0 and kept[WORK_TIMER] != 0:",
            _KEPT_CONTINUOUS,
        ),
        _DAQP_NATIVE + "x_quadprog_kept__mutmut_212": (
            "release_kept(None)  # never for a continuous QP; a state not restored above",
            _KEPT_CONTINUOUS,
        ),
        _DAQP_NATIVE + "x_quadprog_kept__mutmut_164": (
            "halves[WORK_STATE] = 1",
            "DAQP 0.11's workspace state is a bit set whose low six bits are updates still owed "
            "to the LDP (1 = Rinv, as in daqp_update_ldp's mask): daqp_update_ldp_core starts "
            "with mask |= state & 0x3f and clears those bits once it succeeds, and no function "
            "on this path reads bit 0 before it (read from the installed binary's machine code, "
            "objdump -d: reset_daqp_workspace never touches the field, daqp_update_ldp tests "
            "only bit 0x4000 first; the fetched source has no state field). UPDATE_MASK holds "
            "bit 1 already, so 1 and 0 ask for the same update (the equality elimination sets "
            "the field aside and puts it back after the solve, where the next restore writes it "
            "again). 240 kept-workspace programs, planted by hand, gave the same x, λ, exit "
            "flags and iteration counts, bit for bit",
        ),
        _CLARABEL + "x__solution__mutmut_8": (
            'status = str(getattr(result, "status", ))',
            _CLARABEL_RESULT,
        ),
        _SOLVE + "x__route__mutmut_27": (
            'getattr(backend, "XXsolve_equality_batchXX", None),',
            "speed only: the backend's whole-batch call is not found, so the group goes through "
            "`solve_equalities` one program at a time, the same programs, settings and DAQP "
            "calls (tests/solvers/test_certificate_between_measures_behaviour.py: the same "
            "verdicts on both routes)",
        ),
        _SOLVE + "x__solve_each__mutmut_79": (
            "work[start : start + 6] = y[:7]",
            "y holds one multiplier per row of A, the 6 rows of Σ B_i φ_i = h (DAQP's λ of its "
            "6 equality rows): y[:7] is y[:6]",
        ),
        _SOLVE + "x__solve_each__mutmut_82": (
            "work[has_y + r] = 2.0",
            "SECTION_HAS_Y is read only as != 0.0 (program_rows.equality_batch_verdicts): 2.0 "
            "says 'y written' as 1.0 does",
        ),
        _SOLVE + "xǁLoneCrossCheckǁrun__mutmut_12": (
            "parts = None if (self.one_call_parts is None) or True else self.one_call_parts()",
            "speed only: the route (DAQP's solve_and_cross_check) asks one_call_parts() itself "
            "and calls the same compiled kernel on the same arguments, so the same bits; with "
            "numba off both give None. Planted by hand with numba on: "
            "tests/solvers/test_solve_and_cross_check.py, test_solve_and_cross_check_fit.py and "
            "test_one_call_interpreted_behaviour.py pass (33 tests)",
        ),
        _SOLVE + "xǁLoneCrossCheckǁrun__mutmut_20": (
            "loads, arms, self.arm_start, self.positions, None, self.work,",
            _LONE_ROUTE_ASKS_AGAIN,
        ),
    }
)
_NUMBA_ONLY_PLANTED = (
    "not equivalent, but out of the tool's reach: the line runs only with numba compiled "
    "(`requests.ready()` and DAQP's compiled entries installed), which mutation runs turn off. "
    "Planted by hand with numba on, it fails "
)
EQUIVALENT.update(
    {
        _DAQP + "xǁDaqpBackendǁone_call_parts__mutmut_14": (
            "kernel = daqp_native.kernel(compiled=True)",
            _NUMBA_ONLY_PLANTED + "13 tests of tests/solvers/test_solve_and_cross_check.py and "
            "test_one_call_interpreted_behaviour.py (the entry is asked for without its name)",
        ),
        _SOLVE + "x_solve_requests_cross_checked__mutmut_60": (
            "return CheckedRequests(run[0], run[1], verdicts.tolist() if (run[2]) or True else "
            "None)",
            _NUMBA_ONLY_PLANTED + "test_a_refused_request_leaves_every_cross_check_to_the_caller "
            "(tests/solvers/test_solve_and_cross_check.py)",
        ),
    }
)


# The core + codec group re-run on e3b315a (docs/testing.md, 2026-12-18, fourth part).
_SCHEMA_FINITE = (
    "a non-finite z never reaches it: JSON numbers are finite, and a library caller's inf or "
    "NaN is refused by the schema first (tested by hand: the item fails at its pointer)"
)
EQUIVALENT.update(
    {
        _CODEC + "limits.x__box_spec__mutmut_17": (
            "slot = None",
            "every field but frame declines: " + _BOX_DECLINES,
        ),
        _CODEC + "limits.x__box_spec__mutmut_55": (
            "if type(z) is float and z - z != 0.0:",
            "a finite z declines: " + _BOX_DECLINES + "; " + _SCHEMA_FINITE,
        ),
        _CODEC + "solve.x__cross_checks__mutmut_45": (
            "break  # each request's reply raises it (a solver named but not installed)",
            "the groups after one whose solver is not installed are left out of the gathered "
            "call, so each of their requests is cross-checked alone in its reply "
            "(_closed_form_reply): " + _CHECK_RECOMPUTED,
        ),
        _CODEC + "solve.x__problem__mutmut_34": (
            "cost_blocks=arm_out[:, kernel.ARM_OUT_COST : kernel.ARM_OUT_COST + 36]"
            ".reshape(-2, 6, 6),",
            _RESHAPE_MINUS_TWO,
        ),
        _CODEC + "solve.x__row_answer_reply__mutmut_20": (
            "entry, solved, position, answer.phi.reshape(-2, 6).tolist(), answer.cost,",
            _RESHAPE_MINUS_TWO,
        ),
        _CODEC + "solve.x_refusal__mutmut_16": (
            "path = None",
            "the kernel names a non-finite load field j >= 0 = LOAD_POSITION, the first start of "
            "_LOAD_FIELD_PATHS: the loop always sets the path, at its first entry already",
        ),
        _CODEC + "solve.x_solve_items__mutmut_156": (
            "starts = _LONE_STARTS.get(None) if k == 1 else None",
            "speed only: the kept starts [0, n] of a lone request are never found, so the same "
            "array is built from arm_start, which is [0, n]",
        ),
        _CODEC + "solve.x_solve_items__mutmut_157": (
            "starts = _LONE_STARTS.get(arm_start[+1]) if k == 1 else None",
            "a lone request's arm_start is [0, n]: its entry 1 is its entry -1",
        ),
        _DISTRIBUTION + "x_wrench_scale__mutmut_19": (
            "scale = max(scale, float(np.max(np.abs(phi), )))",
            "φ has 6n >= 6 entries (an empty grasp is refused before any φ): its max needs no "
            "initial value",
        ),
    }
)
EQUIVALENT_FUNCTIONS[_DAQP_NATIVE + "x_native_externals"] = (
    "compile-time only: the table of C functions numba links by name, read only by numba's "
    "builds (`_compile` here and in allocation/limits/row_program.py, `daqp_quadprog_external`), "
    "never with numba off, as mutation runs are. Planted by hand with numba on and a cold "
    "cache (NUMBA_CACHE_DIR empty): a C symbol misnamed (`XXdaqp_solveXX`) compiles, and the "
    "warm-up call of `install` segfaults the process (exit 139), so every numba-on test process "
    "that installs DAQP's entries dies; a key misnamed (`DAQP_UPDATE_LDP`) leaves daqp_native's "
    "ctypes function in the compiled namespace: numba compiles that call to the same C "
    "function (the same bits) and warns it cannot cache the entry (speed only: each process "
    "compiles it again; tests/kernels/test_compiled_set.py still sees it installed). A wrong "
    "signature or a missing name fails the build (`install` logs it; test_compiled_set.py "
    "fails): not planted"
)


# The request kernel's group re-run on 47c7387 (docs/testing.md, 2026-12-18, fourth part).
_BYTES = "allocsvc.kernels.request_bytes."
_FAST = "allocsvc.kernels.fast."
_NUMBA_IMPORTED_PLANTED = (
    "not equivalent, but out of the tool's reach: the line runs only when numba is in use "
    "(HAVE_NUMBA, or the compiled plain pass ready), which mutation runs turn off. Planted by "
    "hand with numba on, it fails "
)
_MARSHAL_WHOLE = (
    "reached only by bytes cut short: marshal.dumps of a dict ends every dict with its 0 and "
    "every list and value with its bytes, so a list header, a key or an arm's end at the very "
    "end of the buffer never comes from the codec; cut bytes fail the next read anyway, and a "
    "request the pass does not take goes to the general decoder (the same rows)"
)
_WARM_UP_VALUES = (
    "the warm-up's inputs only choose the signatures compiled (float64 arrays of these "
    "shapes); nothing reads the answers, and the function returns its seconds (two arms at one "
    "point are still a grasp: each arm alone spans the six directions)"
)
EQUIVALENT.update(
    {
        _BATCHED + "x__numpy_chunk__mutmut_57": (
            "for (x, y, z), (w0, w1, w2, u0, u1, u2) in zip(levers, weights, ):",
            _EQUAL_LENGTHS + "levers and weights are the n arms' columns of the same chunk",
        ),
        _BATCHED + "x_solve_batch__mutmut_90": (
            "pos, c, h = _read_only(None), _read_only(c), _read_only(h)",
            _NUMBA_IMPORTED_PLANTED + "test_a_batch_solves_into_given_outputs_and_refuses_misfits "
            "(tests/kernels/test_kernel_entries_behaviour.py)",
        ),
        _BATCHED + "x_uses_numba__mutmut_27": (
            'or (engine != "auto-process" and k >= NUMBA_MIN_PROBLEMS_PER_PROCESS)',
            _NUMBA_IMPORTED_PLANTED + "test_each_engine_runs_the_kernel_its_docstring_names "
            "(tests/kernels/test_kernel_entries_behaviour.py)",
        ),
        _FAST + "x_solve_one_with_residual__mutmut_45": (
            "value = _one_into(pos, _f64(required_wrench), cost_arg, has_cost, out)",
            _NUMBA_IMPORTED_PLANTED + "test_solve_one_is_the_closed_form_about_the_com "
            "(tests/kernels/test_kernel_entries_behaviour.py)",
        ),
        _FAST + "x_solve_one_with_residual__mutmut_52": (
            "return out, float(None)",
            _NUMBA_IMPORTED_PLANTED + "test_solve_one_is_the_closed_form_about_the_com "
            "(tests/kernels/test_kernel_entries_behaviour.py)",
        ),
        _FAST + "x_warm_up__mutmut_4": (
            "pos = np.array([[2.0, 0.0, 0.0], [-1.0, 0.0, 0.0]])",
            _WARM_UP_VALUES,
        ),
        _FAST + "x_warm_up__mutmut_7": (
            "pos = np.array([[1.0, 0.0, 0.0], [+1.0, 0.0, 0.0]])",
            _WARM_UP_VALUES,
        ),
        _REQUESTS + "x_pack_requests__mutmut_3": (
            "if _ready.is_set() or _compiled_pack is None:",
            _NUMBA_IMPORTED_PLANTED
            + "test_json_lines_through_the_plain_pass_are_the_lines_of_the_general_decoder "
            "(tests/codec/test_plain_pass.py)",
        ),
        _BYTES + "x_pack_request__mutmut_176": (
            "if kind != 91 or pos + 6 > end or read_int32(buf, pos + 1) != arm_count:",
            "an arms list whose header ends the request's bytes: " + _MARSHAL_WHOLE,
        ),
        _BYTES + "x_pack_request__mutmut_209": (
            "if pos < 1:",
            "read_arm returns −1 or the position after the arm's dict, at least 1: pos < 1 is "
            "pos < 0",
        ),
        _BYTES + "x_read_arm__mutmut_205": (
            "if not (has_name and has_grapple) or pos > buf.shape[0]:",
            "an arm's dict without its end: " + _MARSHAL_WHOLE,
        ),
        _BYTES + "x_read_key__mutmut_26": (
            "if length < 0 or end >= buf.shape[0]:",
            "a key ending the buffer has no value after it: " + _MARSHAL_WHOLE,
        ),
        _BYTES + "x_read_number__mutmut_29": (
            "value = bits.view(None)[0]",
            "np.dtype(None) is float64: the same view",
        ),
        _BYTES + "x_read_numbers__mutmut_5": (
            "if pos + 5 >= buf.shape[0] or buf[pos] != 91 or read_int32(buf, pos + 1) != count:  "
            "# '['",
            "a list of 3 or more numbers whose header ends the buffer: " + _MARSHAL_WHOLE,
        ),
        _BYTES + "x_skip_options__mutmut_33": (
            "if key <= 0 or pos >= buf.shape[0]:",
            "read_key returns −1 or a key from K_METHOD = 30 to K_DEADLINE: key <= 0 is key < 0",
        ),
        _BYTES + "x_skip_options__mutmut_34": (
            "if key < 1 or pos >= buf.shape[0]:",
            "read_key returns −1 or a key from K_METHOD = 30 to K_DEADLINE: key < 1 is key < 0",
        ),
        _ROWS + "x_solve_requests__mutmut_90": (
            "refuse(summary, k, SOLVED, -1, +1)",
            "a solved request's status field is never read (only a refusal's arm and field "
            "name its cause), and every refusal writes its own",
        ),
        _ROWS + "x_solve_requests__mutmut_647": (
            "for step in range(refinement_steps + 2):",
            "one more refinement step, only after the first residual was found large: each "
            "step adds D·(h − B·φ) for a residual already at round-off, so the answer and its "
            "residual are the original's to round-off (not to the bit: no test has an oracle "
            "that fine, and the interpreted and compiled kernels run the same source)",
        ),
    }
)

# The robot group on the code that stays (docs/testing.md, 2026-12-18, fourth part).
EQUIVALENT.update(
    {
        _ROBOT_ROWS + "x_log3_into__mutmut_50": (
            "factor = 0.5 - theta * theta / 12.0 if sine < 1e-8 else 0.5 * theta / sine",
            "the branch is taken only for sin θ < 1e-8 with cos θ > −0.99, so θ < 1e-8 (R is a "
            "rotation to round-off) and θ²/12 < 1e-17, below half an ulp of 0.5 on either side "
            "(2.8e-17): 0.5 ± θ²/12 rounds to 0.5, the same bits",
        ),
        _ROBOT_ROWS + "x_motion_act_inverse__mutmut_48": (
            "out[o + r] = pose[p + r] * vx + pose[p + 3 + r] * vy + pose[p - 6 + r] * vz",
            "every caller passes p = 0 and a pose of exactly POSE_FIELDS = 12 entries (a row of "
            "`placed`, the frame's pose): index −6 + r wraps to 6 + r, in numpy and in numba "
            "alike, the same entry",
        ),
        _ROBOT_ROWS + "x_request_terms__mutmut_155": (
            "rows[:m], floats[:m], ints[:m], np.zeros((0, 4, 3)), np.zeros(0, dtype=np.int64),",
            "an empty stack of rotations (no cones) of another inner shape: limit_standing loops "
            "over its zero entries and never reads it, and numba types it the same "
            "(float64, 3 dimensions, C order)",
        ),
        _ARM_ROBOT + "x__arm_terms__mutmut_41": (
            "np.ascontiguousarray(grapple_in_task.homogeneous), np.asarray(gravity_in_task, ),",
            "the kernel only multiplies and adds g's entries with float64 values: an integer g "
            "gives the same numbers (numba would compile another signature for it, speed only); "
            "the decoders and the library's defaults hand float64 already",
        ),
        _ARM_ROBOT + "x_placement_rows__mutmut_6": (
            "placements[:, rows.PLACEMENT_WRENCH :] = None",
            "the branch runs only when wrenches_on_load is given, and the only caller "
            "(torque_maps) never gives it: the rows keep the placement's zero wrenches",
        ),
        _ROBOT_KERNELS + "x_kernel__mutmut_3": (
            "return _kernels.get(name, compiled=None, wait=states >= COMPILE_MIN_STATES)",
            "not equivalent, but out of the tool's reach: with numba off (mutation runs) every "
            "entry is the interpreted one whatever `compiled` says. Planted by hand with numba "
            "on, it fails tests/robots/test_ik_kernel.py::"
            "test_the_compiled_ik_gives_the_interpreted_bits and both cases of "
            "test_request_terms.py::test_the_compiled_request_terms_give_the_interpreted_bits "
            "(the interpreted entry asked for is the compiled one)",
        ),
    }
)
EQUIVALENT[_PROXQP + "xǁProxqpBackendǁsolve__mutmut_102"] = (
    "qp.settings.verbose = True",
    "not equivalent, but out of the tool's reach: ProxQP then prints its log to stdout, which "
    "tests/solvers/test_backend_every_part_behaviour.py::test_each_backend_solves_without_"
    "printing catches (planted by hand: its proxqp case fails); that test skips under mutmut, "
    "whose progress line writes to the same stdout",
)

# The same group's sample drawn on main's code after the state-overflow fix (docs/testing.md).
_NEVER_KEPT = (
    "speed only: the request's kept mounts are never found, so every request goes arm by arm "
    "through decode_robot, which gives the same robots, states and mounts (and raises the same "
    "errors, in arm order)"
)
EQUIVALENT.update(
    {
        _ROBOT_CODEC + "x_decode_arm_robots__mutmut_14": ("robot = None", _NEVER_KEPT),
        _ROBOT_CODEC + "x_decode_arm_robots__mutmut_64": (
            "keys.append(_mount_key(None, obj))",
            "_REQUEST_MOUNTS is filled with keys holding each arm's RobotModel, never None: "
            + _NEVER_KEPT,
        ),
        _ROBOT_CODEC + "x_decode_arm_robots__mutmut_74": (
            "states = None if mounts is not None else _state_row(values)",
            "found mounts get no state row, so the request goes arm by arm: " + _NEVER_KEPT,
        ),
        _ROBOT_CODEC + "x__request_mounts__mutmut_83": (
            "np.array(arm_of, dtype=None),",
            "numpy's default integer is int64 on the 64-bit Linux the service runs on: np.array "
            "of Python ints gives int64 without dtype=np.int64, the same values",
        ),
        _ROBOT_CODEC + "xǁRobotArmsǁ_effort_limits__mutmut_46": (
            "maps.bias if (every) and False else maps.bias[enforcing],",
            _ALL_ENFORCING,
        ),
        _ROBOT_MOTION + "x_feasibility__mutmut_15": (
            "if robot is None and path is None:",
            "an arm has a joint path exactly when it has a robot (run_plan and handle_motion make "
            "one per robot), so robot and path are None together and `and` skips the same arms",
        ),
        _ROBOT_MOTION + "x_joint_paths__mutmut_9": (
            "for index, (robot, mount) in enumerate(zip(robots, mounts, strict=False)):",
            _EQUAL_LENGTHS + "one robot entry and one mount per arm",
        ),
        _ROBOT_MOTION + "xǁPlanLimitsǁallocate__mutmut_27": (
            "phi = np.asarray(closed.wrenches, dtype=float).reshape(-2)",
            _RESHAPE_MINUS_TWO,
        ),
    }
)
EQUIVALENT.update(
    {
        _ROBOT_ROWS + "x_joint_transform__mutmut_3": (
            "for k in range(10):",
            "the prismatic branch's loop also zeroes out[9], which the next lines write (out[9] = "
            "S_x · q) before anything reads it: the same 12 entries",
        ),
        _ROBOT_ROWS + "x_log6_into__mutmut_23": (
            "beta = 1.0 / 12.0 - theta * theta / 720.0",
            "the branch is taken only for θ < 1e-4: the sign of θ²/720 moves β by at most "
            "2θ²/720 ≤ 2.8e-11 and v by at most 2θ⁴/720 · |p| ≤ 2.8e-19 |p|, below an ulp of p. "
            "Over 2000 random poses with θ in [5e-5, 1e-4] the mutant's v differs from the "
            "original's by at most 2.2e-17 |p| (the last bit, 9 poses), while the original "
            "differs from pin.log6 by up to 2.2e-16 |p|: no oracle tells them apart",
        ),
        _ROBOT_ROWS + "x_motion_act_inverse__mutmut_52": (
            "out[o - 3 + r] = pose[p + r] * wx + pose[p + 3 + r] * wy + pose[p + 6 + r] * wz",
            "every caller passes o = 0 and an out of exactly 6 entries (a row of `velocity` or "
            "`acceleration`, a column of the 6 × nv Jacobian): index −3 + r wraps to 3 + r, in "
            "numpy and in numba alike, the same entry",
        ),
        _ROBOT_ROWS + "x_request_terms__mutmut_132": (
            "np.zeros((0, 3)), np.zeros(0), None, phi,",
            "the cones' arms of a request with no cones: limit_slacks reads cone_arm only inside "
            "its loop over the cones (cone_bounds.shape[0] = 0 iterations), so None is never "
            "read with numba off (the compiled kernel is built from the unmutated source)",
        ),
        _ARM_ROBOT + "x__arm_terms__mutmut_39": (
            "np.ascontiguousarray(grapple_in_task.homogeneous), np.asarray(gravity_in_task, ),",
            "the kernel only multiplies and adds g's entries with float64 values: an integer g "
            "gives the same numbers (numba would compile another signature for it, speed only); "
            "the decoders and the library's defaults hand float64 already",
        ),
        _ARM_ROBOT + "x_effort_ratios__mutmut_17": (
            "np.ascontiguousarray(torques, dtype=None),",
            "both callers hand float64 torques (np.asarray(..., dtype=float) in effort_ratio "
            "and in sample_effort_ratios), so the same array comes back; an integer or float32 "
            "array would give the same quotients |τ_j| / limit_j in float64",
        ),
    }
)

# The core + codec group on 8e0217e's code (its sample drawn again by order), the survivors of
# row 53's draw that no test can tell apart, and the request kernel's unreachable guard.
EQUIVALENT.update(
    {
        _CODEC + "dispatch.x__lone_requests__mutmut_4": (
            "for item, result in zip(items, _run_batch(operation, items, context), strict=None):",
            _EQUAL_LENGTHS + "_run_batch answers each item (the batch operation one result per "
            "item, a failed one the same error len(items) times)",
        ),
        _CODEC + "dispatch.x_handle_lone__mutmut_48": (
            "for index, outcome in zip(lone, answered, ):",
            _EQUAL_LENGTHS + "_lone_requests answers each of the items it is given, one per "
            "index of `lone`",
        ),
        _CODEC + "dispatch.x_handle_lone__mutmut_51": (
            "outcome if (outcome is not None) and False else handle_parsed(operation, "
            "items[index], context)",
            "speed only: every lone item answered in the gathered pass is answered again by "
            "itself through handle_parsed, whose outcome is what the gathered pass must equal to "
            "the byte (tests/codec/test_lone_payloads_behaviour.py compares the two); the same "
            "context, so the same receipt and defaults",
        ),
        _CODEC + "dispatch.x__run_batch__mutmut_4": (
            "return BATCH_OPERATIONS[operation](items, context, None)",
            "the only batch operation, solve_batch, reads received_at None as "
            "context.received_at, which is the value the original passes",
        ),
        _CODEC + "operations.x_solve_operation__mutmut_7": (
            "(result,) = solve_batch([item], context, )",
            "solve_batch reads an omitted received_at as context.received_at, which is the "
            "value the original passes",
        ),
        _CODEC + "lone.x_handle_lone_payloads__mutmut_10": (
            'item = ""',
            "a payload that is not JSON gets a placeholder that is not a dict either way, so it "
            "goes alone through handle_payload, which gives its invalid_json error",
        ),
        _CODEC + "limits.x__box_spec__mutmut_27": (
            "if type(None) is not list or len(values) != 3:",
            "every limits object with a bound declines: " + _BOX_DECLINES,
        ),
        _CODEC + "solve.x__answer__mutmut_141": (
            "check = None if checks is None or not effort_only else checks.get(None)",
            "no check is ever kept under the key None, so a robot request whose closed form "
            "keeps every effort limit gets none from the payload's: " + _CHECK_RECOMPUTED,
        ),
        _CODEC + "solve.x__cross_checks__mutmut_59": (
            "checks.update(zip(positions, answers, ))",
            _EQUAL_LENGTHS + "cross_check_closed_forms answers each position of its batch",
        ),
        _CODEC + "solve.x__robot_arms__mutmut_4": (
            "if (entry.given_h) or True",
            "without required_wrench the load row's gravity is the request's own gravity (or "
            "the same default, 0 0 -9.81) as float64, which request_gravity reads from the "
            "request again: the same three numbers",
        ),
        _CODEC + "solve.x_plain_pass__mutmut_19": (
            "if type(arms) is list and 0 < len(arms) < max_arms:",
            "speed only: a request with exactly max_arms arms is packed by the general decoder "
            "instead of the plain pass, which packs the same rows (tests/codec/"
            "test_plain_pass_edges_behaviour.py compares the two)",
        ),
        _CODEC + "solve.x_solve_items__mutmut_158": (
            "starts = _LONE_STARTS.get(arm_start[-2]) if k == 1 else None",
            "speed only: a lone request's arm_start is [0, n], so arm_start[-2] is 0, which "
            "_LONE_STARTS has no entry for: the same [0, n] array is built from arm_start",
        ),
        _CODEC + "solve.x__with_plain_rows__mutmut_7": (
            "for entry, index in zip(decoded, from_plain, strict=None):",
            _EQUAL_LENGTHS + "from_plain gets one entry per decoded request, in the same loop",
        ),
        _CODEC + "solve.x_encode_solve__mutmut_42": (
            "for name, active in zip(names, allocation.active_limits, strict=None)",
            _EQUAL_LENGTHS + "an Allocation's active_limits hold one entry per arm of its "
            "problem, whose arms are the request's names",
        ),
        _CODEC + "solve.x_refusal__mutmut_17": (
            "path = _LOAD_FIELD_PATHS[1][1]",
            "the kernel names a non-finite load field j >= 0 = LOAD_POSITION, the first start of "
            "_LOAD_FIELD_PATHS: the loop always sets the path, at its first entry already",
        ),
        _CODEC + "solve.x__solve_and_cross_check__mutmut_41": (
            "run = solve_and_cross_check_closed_forms(loads, None, arm_start, positions, "
            "variables)",
            _NUMBA_ONLY_PLANTED + "test_the_compiled_one_call_decides_a_payloads_default_"
            "cross_checks (tests/codec/test_one_call_compiled_behaviour.py: the one call raises, "
            "is logged, and the group call answers instead)",
        ),
        _ROWS + "x_solve_requests__mutmut_516": (
            "ok = True",
            "unreachable: a finite M with a diagonal entry <= 0. M_cc is the sum over the arms "
            "of x_i^T W_i x_i, x_i = B_i^T e_c (never 0: it holds an identity block), W_i = "
            "C_i^-1 solved from the Cholesky factor of a cost this kernel accepted itself "
            "(symmetric_is_spd, run on every caller's arrays: the codec's, the columnar "
            "decoder's, solve_packed's); for a force row M_cc is a diagonal entry of W_i in "
            "task axes. No request found: 12 000 one-arm costs drawn with condition numbers up "
            "to 1e16 (pairs coupled to 1 - k 2^-53, eigenvalues at epsilon times the largest, "
            "the largest along B_i^T e_c) gave M diagonals > 0, or were refused as not SPD or "
            "by the scaled factor",
        ),
    }
)

EQUIVALENT["allocsvc.codec.schemas.x_to_invalid_request__mutmut_8"] = (
    "given = None if (data is None) and False else _value_at(data, path)",
    "_value_at(None, path) is None for every path (None[part] is a TypeError, caught; an empty "
    "path returns data, None): the same given as the original's None",
)

# The robot group's sample by hash on 64699f6's robot code (docs/testing.md, 2026-12-18, the
# robot groups by hash).
EQUIVALENT.update(
    {
        _ROBOT_KERNELS + "x_kernel__mutmut_6": (
            "return _kernels.get(name, wait=states >= COMPILE_MIN_STATES)",
            "not equivalent, but out of the tool's reach, as x_kernel__mutmut_3 (compiled=None): "
            "with numba off (mutation runs) every entry is the interpreted one whatever "
            "`compiled` says; with numba on, the compiled-against-interpreted tests of "
            "tests/robots/test_ik_kernel.py and test_request_terms.py ask for the interpreted "
            "entry and would get the compiled one",
        ),
        _ROBOT_ROWS + "x_damped_step__mutmut_41": (
            "if total < 0.0 or math.isnan(total):",
            "< and <= differ only on a pivot of exactly 0.0. The only callers pass "
            "λ = IK_DAMPING = 1e-6, so every pivot of J Jᵀ + λ² I is at least λ² = 1e-12 in exact "
            "arithmetic, and a robot arm's Jacobian (entries of metres and ones, Gram entries "
            "below 1e2) rounds by less than 1e-13: no pivot reaches 0.0",
        ),
        _ROBOT_ROWS + "x_effort_ratio_of__mutmut_11": (
            "if ratio == NO_RATIO or value >= ratio or math.isnan(value):",
            "value == ratio assigns the value ratio already holds (|τ| / limit with limit > 0 is "
            "never −0.0, so equal floats are the same bits)",
        ),
        _ROBOT_ROWS + "x_frame_jacobian_into__mutmut_20": (
            "subspace = bodies[i, BODY_SUBSPACE : BODY_SUBSPACE + 7]",
            "a 7-entry view of the body row (31 fields) from the same start: the Jacobian's "
            "column reads subspace[0] to subspace[5] only",
        ),
        _ROBOT_ROWS + "x_inertia_times__mutmut_8": (
            "wx, wy, wz = motion[m - 3], motion[m + 4], motion[m + 5]",
            "both callers (robot_terms) pass m = 0 and a 6-entry row of `acceleration` or "
            "`velocity`: index −3 wraps to 3, in numpy and in numba alike, the same entry",
        ),
        _ROBOT_ROWS + "x_log3_into__mutmut_55": (
            "factor = 0.5 + theta * theta / 12.0 if sine <= 1e-8 else 0.5 * theta / sine",
            "the branches differ only at sin θ = 1e-8 exactly (θ = 1e-8 to round-off), where "
            "θ / (2 sin θ) = 1/2 + θ²/12 + O(θ⁴) and θ²/12 < 1e-17 is below half an ulp of 0.5: "
            "both give 0.5",
        ),
        _ROBOT_ROWS + "x_robot_terms__mutmut_24": (
            "acceleration = np.empty((count, 7))",
            "a scratch array one column wider: every write and read of a row of `acceleration` "
            "is at indices 0 to 5 (motion_act_inverse's out at o = 0, inertia_times at m = 0), "
            "so the seventh column is never written or read",
        ),
        _ROBOT_ROWS + "x_supporting_joints__mutmut_3": (
            "supports = np.zeros(joints.shape[0], dtype=None)",
            _SUPPORTS_FLOAT,
        ),
    }
)

# The codec's motion, robot, columnar and .npz group's sample by hash on 64699f6's code
# (docs/testing.md, 2026-12-18, the robot groups by hash).
_STACKED_SAME = (
    "speed only: without the kernel's packed rows, effort_limits_along makes them with "
    "stacked_effort_rows from the same τ₀, A and limits (the same kernel: the same rows, "
    "right-hand sides and names)"
)
EQUIVALENT.update(
    {
        _COLUMNAR + "x_required_wrench_of_load_state__mutmut_48": (
            "loads[:, rows.LOAD_HAS_MASS] = 2.0",
            "the flag is read only as row[LOAD_HAS_MASS] != 0.0 (request_rows.load_rows' mass "
            "check): 2.0 and 1.0 read the same",
        ),
        _MOTION + "x_decode_plan__mutmut_19": (
            'raise InvalidRequest("XXmass must be a finite number > 0 [kg]XX", "/load/mass")',
            "not reached: decode_plan's only caller (plan_operation) validates the request "
            "against the plan schema first, which refuses a mass that is not a finite number > 0 "
            "at /load/mass with its own message",
        ),
        _MOTION + "x_handle_motion__mutmut_76": (
            'for arm_reply, robot, path in zip(reply["arms"], robots, paths, ):',
            _EQUAL_LENGTHS + "one reply entry, one robot (or None) and one path per arm",
        ),
        _NPZ + "x__layout__mutmut_24": (
            "if 0 <= pad < 4:  # an extra field takes 4 bytes at least",
            "size only: a member already on a 64-byte boundary gets a 64-byte padding field it "
            "does not need; its data still starts on a boundary (pad + 64 ≡ pad), the archive "
            "is read by numpy and zipfile with the same arrays, 64 bytes longer",
        ),
        _NPZ + "x_write_npz__mutmut_20": (
            "for member, array in zip(members, arrays.values(), strict=False):",
            _EQUAL_LENGTHS + "_layout makes one member per array",
        ),
        _NPZ + "x_write_npz__mutmut_6": (
            "if sum(a.nbytes + 1024 for a in arrays.values()) > zipfile.ZIP64_LIMIT:",
            "differs only when the arrays' bytes plus 1 KiB each total ZIP64_LIMIT exactly "
            "(2 GiB − 1): the 1 KiB per member is more than its headers and padding take, so "
            "the 32-bit writer's offsets still fit there and both archives hold the same arrays",
        ),
        _NPZ + "xǁPreparedNpzǁ__init____mutmut_32": (
            "for (name, (shape, dtype)), member in zip(specs.items(), self._members, "
            "strict=False)",
            _EQUAL_LENGTHS + "self._members is _layout(specs), one member per spec",
        ),
        _ROBOT_CODEC + "x__decoded_arm_by_arm__mutmut_24": (
            'None if robot is None else _mount_key(None, arm["robot"])',
            "speed only: the request's mounts are kept under a key no lookup builds (the "
            "lookups key by the model itself), so the next such request goes arm by arm "
            "again: " + _NEVER_KEPT,
        ),
        _ROBOT_CODEC + "x__mount_key__mutmut_29": (
            'obj.get("enforce_effort_limit", ),',
            "speed only: the key tells an absent enforce_effort_limit (None) from an explicit "
            "true, which have the same mount: a request spelling it the other way misses the "
            "kept mounts and goes arm by arm (the same robots); no two different mounts share "
            "a key",
        ),
        _ROBOT_CODEC + "x__request_mounts__mutmut_43": (
            "contiguous = positions == list(range(positions[1], positions[0] + len(positions)))",
            "speed only: a group's state columns are then taken by an index array instead of a "
            "slice, the same columns in the same order (a state has nq + 2 nv >= 3 entries, so "
            "positions[1] exists)",
        ),
        _ROBOT_CODEC + "x__state_row__mutmut_3": (
            "row = np.array(values, dtype=None)",
            "the state's numbers are the schema's (floats, or ints with dq or ddq given as ints "
            "too): an int64 row holds the same values, which pin.isNormalized and the kernels "
            "take as they are (an all-integer Kinova state answers as its float one, tried "
            "with the mutant planted)",
        ),
        _ROBOT_CODEC + "x_decode_arm_robots__mutmut_16": (
            'robot = loaded_model(name) if (name is not None) or True else '
            'parsed_urdf_model(obj.get("urdf"))',
            "speed only: a URDF robot is looked up in the registry by name None, which "
            "loaded_model answers None, so the request goes arm by arm: " + _NEVER_KEPT,
        ),
        _ROBOT_CODEC + "x_decode_robot__mutmut_86": (
            'raise InvalidRequest("NUMBERS MUST BE FINITE", path)  # not reached: a field fails',
            "not reached: a state that _state_row refuses has a field that is not finite or "
            "beyond float64, and `vector` refuses that field in the loop just before",
        ),
        _ROBOT_CODEC + "x_effort_constraints_along__mutmut_23": (
            "for (_, along), (_, names) in zip(present, first, )",
            _EQUAL_LENGTHS + "`first` is built from `present`, one entry each",
        ),
        _ROBOT_CODEC + "xǁRobotArmsǁ_effort_limits__mutmut_18": (
            "if maps.uniform if every else bool(None):",
            _STACKED_SAME,
        ),
        _ROBOT_CODEC + "xǁRobotArmsǁ_effort_limits__mutmut_21": ("stacked = None", _STACKED_SAME),
        _COLUMNAR + "x_checked_arrays__mutmut_45": (
            "h = None",
            "the branch is taken only for grapple_positions without 3 dimensions, which "
            "check_batch refuses (its first check) before it reads the required wrench",
        ),
        _ROBOT_CODEC + "x_effort_constraints_along__mutmut_27": (
            "effort_constraints([None if (along is None) or True else along[k] for along in "
            "efforts_per_arm])",
            "not reached: every sample of a plan keeps the same joints. A joint keeps effort "
            "rows when its limit is finite (the arm's, the same at every sample) and its row "
            "A_j is not zero; A_j is the joint's column of the held frame's Jacobian moved by an "
            "invertible adjoint, which holds the joint's unit axis or direction for a joint that "
            "supports the frame, at every state, and is exactly zero for one that does not: the "
            "row names never differ between samples",
        ),
        _ROBOT_MOTION + "xǁPlanLimitsǁallocate__mutmut_25": (
            "phi = np.asarray(closed.wrenches, ).reshape(-1)",
            "an Allocation's wrenches are float64 already (the closed form's array): the same "
            "array, reshaped",
        ),
    }
)
