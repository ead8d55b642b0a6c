"""DAQP's C library called from compiled code: the DAQP backend's compiled entry.

The extension module of the ``daqp`` package exports DAQP's C API. Called through its Cython
wrapper (`daqp.solve`), a 2-arm equality QP costs several times DAQP's own work: a settings
struct built from keywords, a result dict, array conversions. Here the same C function,
``daqp_quadprog(DAQPResult*, DAQPProblem*, DAQPSettings*)``, is called with the structs laid
out in int64 buffers (`STRUCT_WORDS`, `SETTINGS_WORDS`):

- from numba's compiled kernels as an external symbol (`quadprog` compiled inline, so a kernel
  that builds a program solves it in the same call, with no Python in between);
- interpreted, through ctypes, from the same source (`quadprog` as plain Python): the same C
  call on the same bytes, so the same bits.

The struct layouts are written from the field lists of DAQP 0.11's ``types.h`` and ``api.h``
(`ctypes.Structure` gives C's alignment). A wrong layout would corrupt memory rather than
give a wrong number, so `available` first checks that ``daqp_default_settings`` written into
this layout reads back as the defaults `daqp.solve` states, and that a small QP with bounds,
inequalities and equalities gives `daqp.solve`'s x, λ, exit flag and iteration count bit for
bit; if either fails the backend keeps `daqp.solve` (said once in the log).

`quadprog_kept` solves the same QP in a workspace kept by the caller (one per thread,
`KeptWorkspace`): ``daqp_quadprog`` sets up (allocates about twenty arrays and forms the LDP)
and frees a workspace on every call; here it is set up once per size, and each later call
puts back the state a set-up leaves and forms the LDP by DAQP's own ``daqp_update_ldp`` with
the set-up's mask, so the bits are a fresh solve's (tested against `daqp.solve` on seeded
sequences of programs). Its layout (`_Workspace`, DAQP 0.11's ``types.h``) joins the guard.

`equality_batch_cross_check` is the cross-check of a gathered group in one compiled call:
every request's equality QP built and scaled, solved by DAQP, its certificate measured and its
answer compared with the closed form (`allocsvc.kernels.program_rows`' layout and kernels).
"""

from __future__ import annotations

import ctypes
import importlib.metadata
import inspect
import logging
import threading
import weakref
from collections.abc import Callable
from typing import Any

import daqp
import numpy as np
from numpy.typing import NDArray

from ..kernels import program_rows, programs, request_rows
from ..kernels.batched import HAVE_NUMBA
from ..kernels.compiled_set import CompiledSet, quiet
from ..kernels.program_rows import (
    SECTION_A,
    SECTION_ANSWERED,
    SECTION_B,
    SECTION_DEFINITE,
    SECTION_EXITFLAG,
    SECTION_HAS_Y,
    SECTION_P,
    SECTION_Q,
    SECTION_X,
    SECTION_Y,
    SECTIONS,
    equality_batch_decisions,
    equality_batch_programs,
    equality_batch_verdicts,
)
from ..kernels.programs import compile_entry
from ..kernels.request_rows import OUT_STATUS, SOLVED, solve_requests

LOG = logging.getLogger("allocsvc")

Array = NDArray[np.float64]
Words = NDArray[np.int64]
Kernel = Callable[..., Any]

SUPPORTED_VERSIONS = ("0.11.",)
"""The daqp releases whose struct layout this module writes (pinned in pyproject.toml)."""


class _Problem(ctypes.Structure):
    """DAQPProblem (types.h): min ½xᵀHx + fᵀx s.t. blower ≤ [x_bounds; A x] ≤ bupper."""

    _fields_ = (
        ("n", ctypes.c_int),
        ("m", ctypes.c_int),
        ("ms", ctypes.c_int),
        ("H", ctypes.c_void_p),
        ("f", ctypes.c_void_p),
        ("A", ctypes.c_void_p),
        ("bupper", ctypes.c_void_p),
        ("blower", ctypes.c_void_p),
        ("sense", ctypes.c_void_p),
        ("break_points", ctypes.c_void_p),
        ("nh", ctypes.c_int),
        ("problem_type", ctypes.c_int),
    )


class _Settings(ctypes.Structure):
    """DAQPSettings (types.h; c_float is double)."""

    _fields_ = (
        ("primal_tol", ctypes.c_double),
        ("dual_tol", ctypes.c_double),
        ("zero_tol", ctypes.c_double),
        ("pivot_tol", ctypes.c_double),
        ("progress_tol", ctypes.c_double),
        ("cycle_tol", ctypes.c_int),
        ("iter_limit", ctypes.c_int),
        ("fval_bound", ctypes.c_double),
        ("eps_prox", ctypes.c_double),
        ("eta_prox", ctypes.c_double),
        ("rho_soft", ctypes.c_double),
        ("rel_subopt", ctypes.c_double),
        ("abs_subopt", ctypes.c_double),
        ("sing_tol", ctypes.c_double),
        ("refactor_tol", ctypes.c_double),
        ("time_limit", ctypes.c_double),
        ("w_soft", ctypes.c_double),
        ("eq_reduction", ctypes.c_int),
        ("presolve", ctypes.c_int),
    )


class _Result(ctypes.Structure):
    """DAQPResult (api.h): x and λ point into the caller's arrays."""

    _fields_ = (
        ("x", ctypes.c_void_p),
        ("lam", ctypes.c_void_p),
        ("fval", ctypes.c_double),
        ("soft_slack", ctypes.c_double),
        ("exitflag", ctypes.c_int),
        ("iter", ctypes.c_int),
        ("nodes", ctypes.c_int),
        ("solve_time", ctypes.c_double),
        ("setup_time", ctypes.c_double),
    )


class _Workspace(ctypes.Structure):
    """DAQPWorkspace (types.h), the fields up to `state`: the kept workspace's C struct lives
    in an int64 buffer of ours (`KEPT_WORDS`), its arrays are DAQP's (set up once)."""

    _fields_ = (
        ("qp", ctypes.c_void_p),
        ("n", ctypes.c_int),
        ("m", ctypes.c_int),
        ("ms", ctypes.c_int),
        ("M", ctypes.c_void_p),
        ("dupper", ctypes.c_void_p),
        ("dlower", ctypes.c_void_p),
        ("Rinv", ctypes.c_void_p),
        ("v", ctypes.c_void_p),
        ("sense", ctypes.c_void_p),
        ("scaling", ctypes.c_void_p),
        ("RinvD", ctypes.c_void_p),
        ("x", ctypes.c_void_p),
        ("xold", ctypes.c_void_p),
        ("lam", ctypes.c_void_p),
        ("lam_star", ctypes.c_void_p),
        ("u", ctypes.c_void_p),
        ("fval", ctypes.c_double),
        ("L", ctypes.c_void_p),
        ("D", ctypes.c_void_p),
        ("xldl", ctypes.c_void_p),
        ("zldl", ctypes.c_void_p),
        ("reuse_ind", ctypes.c_int),
        ("WS", ctypes.c_void_p),
        ("n_active", ctypes.c_int),
        ("iterations", ctypes.c_int),
        ("sing_ind", ctypes.c_int),
        ("prox_mask", ctypes.c_void_p),
        ("n_prox", ctypes.c_int),
        ("soft_slack", ctypes.c_double),
        ("settings", ctypes.c_void_p),
        ("bnb", ctypes.c_void_p),
        ("nh", ctypes.c_int),
        ("break_points", ctypes.c_void_p),
        ("avi", ctypes.c_void_p),
        ("eq", ctypes.c_void_p),
        ("timer", ctypes.c_void_p),
        ("Mu", ctypes.c_void_p),
        ("rho_ls", ctypes.c_void_p),
        ("rho_us", ctypes.c_void_p),
        ("w_ls", ctypes.c_void_p),
        ("w_us", ctypes.c_void_p),
        ("state", ctypes.c_int),
    )


def _words(structure: type[ctypes.Structure]) -> int:
    return (ctypes.sizeof(structure) + 7) // 8


def _word(structure: type[ctypes.Structure], name: str) -> int:
    """The int64 word of an 8-byte field (pointer or double)."""
    offset: int = getattr(structure, name).offset
    assert offset % 8 == 0
    return offset // 8


def _half(structure: type[ctypes.Structure], name: str) -> int:
    """The int32 index of an int field."""
    offset: int = getattr(structure, name).offset
    assert offset % 4 == 0
    return offset // 4


PROBLEM_WORDS = _words(_Problem)
RESULT_WORDS = _words(_Result)
SETTINGS_WORDS = _words(_Settings)
STRUCT_WORDS = PROBLEM_WORDS + RESULT_WORDS
"""A `quadprog` struct buffer: the DAQPProblem, then the DAQPResult (int64 words)."""
RESULT_AT = PROBLEM_WORDS

# Field positions: PROBLEM_* / RESULT_* as int32 indices (ints) or int64 words (pointers,
# doubles) into a struct buffer; SETTING_* into a settings buffer.
PROBLEM_N = _half(_Problem, "n")
PROBLEM_M = _half(_Problem, "m")
PROBLEM_MS = _half(_Problem, "ms")
PROBLEM_H = _word(_Problem, "H")
PROBLEM_F = _word(_Problem, "f")
PROBLEM_A = _word(_Problem, "A")
PROBLEM_BUPPER = _word(_Problem, "bupper")
PROBLEM_BLOWER = _word(_Problem, "blower")
PROBLEM_SENSE = _word(_Problem, "sense")
PROBLEM_BREAK_POINTS = _word(_Problem, "break_points")
PROBLEM_NH = _half(_Problem, "nh")
PROBLEM_TYPE = _half(_Problem, "problem_type")
RESULT_X = RESULT_AT + _word(_Result, "x")
RESULT_LAM = RESULT_AT + _word(_Result, "lam")
RESULT_FVAL = RESULT_AT + _word(_Result, "fval")
RESULT_SOFT_SLACK = RESULT_AT + _word(_Result, "soft_slack")
RESULT_EXITFLAG = 2 * RESULT_AT + _half(_Result, "exitflag")
RESULT_ITERATIONS = 2 * RESULT_AT + _half(_Result, "iter")
RESULT_NODES = 2 * RESULT_AT + _half(_Result, "nodes")
RESULT_SOLVE_TIME = RESULT_AT + _word(_Result, "solve_time")
RESULT_SETUP_TIME = RESULT_AT + _word(_Result, "setup_time")

# A kept workspace (`quadprog_kept`), int64 words: a header (KEPT_READY: 1 once set up, for
# KEPT_N variables, KEPT_M constraints), then the DAQPWorkspace (WORK_* index it: ints as
# int32 indices, pointers and doubles as int64 words, both counted from the buffer's start).
KEPT_READY = 0
KEPT_N = 1
KEPT_M = 2
KEPT_AT = 4
KEPT_WORDS = KEPT_AT + _words(_Workspace) + 2
"""Words of a kept workspace (`kept_buffer`); a shorter buffer means "no workspace"."""
WORK_N = 2 * KEPT_AT + _half(_Workspace, "n")
WORK_M = 2 * KEPT_AT + _half(_Workspace, "m")
WORK_MS = 2 * KEPT_AT + _half(_Workspace, "ms")
WORK_RINV = KEPT_AT + _word(_Workspace, "Rinv")
WORK_RINVD = KEPT_AT + _word(_Workspace, "RinvD")
WORK_X = KEPT_AT + _word(_Workspace, "x")
WORK_U = KEPT_AT + _word(_Workspace, "u")
WORK_PROX_MASK = KEPT_AT + _word(_Workspace, "prox_mask")
WORK_N_PROX = 2 * KEPT_AT + _half(_Workspace, "n_prox")
WORK_SOFT_SLACK = KEPT_AT + _word(_Workspace, "soft_slack")
WORK_SETTINGS = KEPT_AT + _word(_Workspace, "settings")
WORK_BNB = KEPT_AT + _word(_Workspace, "bnb")
WORK_NH = 2 * KEPT_AT + _half(_Workspace, "nh")
WORK_BREAK_POINTS = KEPT_AT + _word(_Workspace, "break_points")
WORK_AVI = KEPT_AT + _word(_Workspace, "avi")
WORK_EQ = KEPT_AT + _word(_Workspace, "eq")
WORK_TIMER = KEPT_AT + _word(_Workspace, "timer")
WORK_STATE = 2 * KEPT_AT + _half(_Workspace, "state")

SETUP_MASK = 64 | 128
"""``daqp_quadprog``'s init mask of ``setup_daqp_main``: DAQP_UPDATE_unconstrained and
DAQP_UPDATE_eliminate (a solve from scratch)."""
UPDATE_MASK = SETUP_MASK | 1 | 2 | 4 | 8 | 16
"""The mask ``setup_daqp_ldp`` hands ``daqp_update_ldp`` for a QP with H and f: the init mask
and Rinv, M, v, d and sense (everything formed again)."""

DEFINITE_SETTINGS = 0
"""Row of an `equality_settings` buffer: DAQP's settings for a positive definite P."""
SINGULAR_SETTINGS = 1
"""Its row for a P that is positive semidefinite only (proximal iterations)."""

EQUALITY_SENSE = 5
"""DAQP's sense flag for an equality row."""
FRESH_ONLY_SENSES = 8 | 16
"""DAQP's soft (8) and binary (16) sense flags: a program with such a row is solved fresh
(`quadprog`), never in a kept workspace — DAQP sizes its arrays by the soft rows and sets up
its branch and bound at the set-up only, so the restore of `quadprog_kept` does not cover them."""
EQUALITY_ROWS = 6
"""Rows of the cross-check's program (Σ B_i φ_i = h)."""

# The cross-check's native buffer (int64 words): a struct buffer, then the sense flags and the
# lower bounds of its 6 equality rows (DAQP gets its own copies each call).
NATIVE_SENSE = STRUCT_WORDS
NATIVE_LOWER = NATIVE_SENSE + EQUALITY_ROWS // 2
NATIVE_WORDS = NATIVE_LOWER + EQUALITY_ROWS

_library_problem: str | None = None
"""Why DAQP's C API cannot be reached through ``daqp``'s extension module (another build of
daqp: the layout guard then refuses and `daqp.solve` serves); None when it can."""
_VOID = ctypes.c_void_p
_SIGNATURES: dict[str, tuple[Any, tuple[Any, ...]]] = {
    "daqp_quadprog": (None, (_VOID, _VOID, _VOID)),
    "setup_daqp_main": (ctypes.c_int, (_VOID, _VOID, _VOID, ctypes.c_int)),
    "daqp_update_ldp": (ctypes.c_int, (ctypes.c_int, _VOID, _VOID)),
    "daqp_solve": (None, (_VOID, _VOID)),
    "reset_daqp_workspace": (None, (_VOID,)),
    "free_daqp_workspace": (None, (_VOID,)),
    "free_daqp_ldp": (None, (_VOID,)),
    "free_daqp_eq": (None, (_VOID,)),
}
"""The C functions the kernels call, each by its own name (result type, argument types)."""
try:
    _library = ctypes.CDLL(daqp.__file__)
    _functions = {name: getattr(_library, name) for name in _SIGNATURES}
    _default_settings: Any = _library.daqp_default_settings
except (OSError, AttributeError, TypeError) as _error:  # another build: daqp.solve serves
    _library_problem = f"daqp's C API is not reachable ({type(_error).__name__}: {_error})"
    _functions = {}
    _default_settings = None
else:
    for _name, (_result, _arguments) in _SIGNATURES.items():
        _functions[_name].restype = _result
        _functions[_name].argtypes = _arguments
    _default_settings.argtypes = (ctypes.c_void_p,)
    _default_settings.restype = None
# Through ctypes here; in the compiled kernels the same symbols, linked by name.
daqp_quadprog: Any = _functions.get("daqp_quadprog")
setup_daqp_main: Any = _functions.get("setup_daqp_main")
daqp_update_ldp: Any = _functions.get("daqp_update_ldp")
daqp_solve: Any = _functions.get("daqp_solve")
reset_daqp_workspace: Any = _functions.get("reset_daqp_workspace")
free_daqp_workspace: Any = _functions.get("free_daqp_workspace")
free_daqp_ldp: Any = _functions.get("free_daqp_ldp")
free_daqp_eq: Any = _functions.get("free_daqp_eq")


def quadprog(
    h: Array,
    f: Array,
    a: Array,
    bupper: Array,
    blower: Array,
    sense: NDArray[np.int32],
    settings: Words,
    x: Array,
    lam: Array,
    structs: Words,
) -> int:
    """min ½xᵀHx + fᵀx s.t. blower ≤ [x[:ms]; A x] ≤ bupper by ``daqp_quadprog``; its exit flag.

    Parameters
    ----------
    h, f
        n × n and n, C-contiguous float64.
    a
        (m − ms) × n, C-contiguous (zero rows: no general constraints).
    bupper, blower, sense
        m each (ms simple bounds first, then A's rows); sense int32 (0 inequality, 5
        equality, ...). DAQP may write sense: pass a copy you can refill.
    settings
        `SETTINGS_WORDS` int64 words holding a DAQPSettings (`settings_buffer`). DAQP only
        reads them for continuous QPs (it copies sense, and writes settings only while it
        branches on binary constraints or solves an AVI), so threads may share one for those.
    x, lam
        Out: x (n) and DAQP's λ (m; > 0 on an upper side, < 0 on a lower one).
    structs
        `STRUCT_WORDS` int64 words of scratch; DAQP's iteration count is left at
        `RESULT_ITERATIONS` of its int32 view.

    Returns
    -------
    int
        DAQP's exit flag (1 optimal, 2 soft optimal, −1 infeasible, ...).

    Raises
    ------
    ValueError
        When a size, an item size or the contiguity does not fit n = len(x), m = len(bupper):
        C would read or write past an array's end (memory corruption, not a wrong number).
    """
    if not arrays_fit(h, f, a, bupper, blower, sense, settings, x, lam, structs):
        raise ValueError("daqp_native.quadprog: the arrays do not fit n = len(x), m = len(bupper)")
    fill_structs(h, f, a, bupper, blower, sense, x, lam, structs)
    address = structs.ctypes.data
    daqp_quadprog(address + 8 * RESULT_AT, address, settings.ctypes.data)
    return int(structs.view(np.int32)[RESULT_EXITFLAG])


def arrays_fit(
    h: Array,
    f: Array,
    a: Array,
    bupper: Array,
    blower: Array,
    sense: NDArray[np.int32],
    settings: Words,
    x: Array,
    lam: Array,
    structs: Words,
) -> bool:
    """True if `quadprog`'s arguments fit n = len(x), m = len(bupper) in size, item size and
    contiguity (`quadprog`'s parameters): C reads and writes them without bounds checks."""
    n = x.shape[0]
    m = bupper.shape[0]
    rows = a.shape[0]
    return not (
        h.shape[0] != n or h.shape[1] != n or f.shape[0] != n
        or (rows > 0 and a.shape[1] != n) or rows > m or m - rows > n
        or blower.shape[0] != m or sense.shape[0] != m or lam.shape[0] < m
        or settings.shape[0] < SETTINGS_WORDS or structs.shape[0] < STRUCT_WORDS
        or h.itemsize != 8 or f.itemsize != 8 or a.itemsize != 8 or bupper.itemsize != 8
        or blower.itemsize != 8 or x.itemsize != 8 or lam.itemsize != 8
        or sense.itemsize != 4 or settings.itemsize != 8 or structs.itemsize != 8
        or not (h.flags.c_contiguous and f.flags.c_contiguous and a.flags.c_contiguous)
        or not (bupper.flags.c_contiguous and blower.flags.c_contiguous)
        or not (sense.flags.c_contiguous and x.flags.c_contiguous and lam.flags.c_contiguous)
        or not (settings.flags.c_contiguous and structs.flags.c_contiguous)
    )  # fmt: skip


def fill_structs(
    h: Array,
    f: Array,
    a: Array,
    bupper: Array,
    blower: Array,
    sense: NDArray[np.int32],
    x: Array,
    lam: Array,
    structs: Words,
) -> None:
    """The DAQPProblem and DAQPResult of `quadprog`'s arguments into `structs` (checked there)."""
    m = bupper.shape[0]
    halves = structs.view(np.int32)
    reals = structs.view(np.float64)
    null = np.int64(0)  # NULL where `daqp.solve` passes it: no rows of A, no constraints
    halves[PROBLEM_N] = x.shape[0]
    halves[PROBLEM_M] = m
    halves[PROBLEM_MS] = m - a.shape[0]
    structs[PROBLEM_H] = np.int64(h.ctypes.data)
    structs[PROBLEM_F] = np.int64(f.ctypes.data)
    structs[PROBLEM_A] = np.int64(a.ctypes.data) if a.shape[0] > 0 else null
    structs[PROBLEM_BUPPER] = np.int64(bupper.ctypes.data) if m > 0 else null
    structs[PROBLEM_BLOWER] = np.int64(blower.ctypes.data) if m > 0 else null
    structs[PROBLEM_SENSE] = np.int64(sense.ctypes.data) if m > 0 else null
    structs[PROBLEM_BREAK_POINTS] = null
    halves[PROBLEM_NH] = 0
    halves[PROBLEM_TYPE] = 0
    structs[RESULT_X] = np.int64(x.ctypes.data)
    structs[RESULT_LAM] = np.int64(lam.ctypes.data) if m > 0 else null
    reals[RESULT_FVAL] = 0.0
    reals[RESULT_SOFT_SLACK] = 0.0
    halves[RESULT_EXITFLAG] = 0
    halves[RESULT_ITERATIONS] = 0
    halves[RESULT_NODES] = 0
    reals[RESULT_SOLVE_TIME] = 0.0
    reals[RESULT_SETUP_TIME] = 0.0


def quadprog_kept(
    h: Array,
    f: Array,
    a: Array,
    bupper: Array,
    blower: Array,
    sense: NDArray[np.int32],
    settings: Words,
    x: Array,
    lam: Array,
    structs: Words,
    kept: Words,
) -> int:
    """`quadprog` in a kept workspace (`kept_buffer`): the same QP, the same bits, without
    DAQP's set-up and freeing of its ~20 arrays on every call.

    ``daqp_quadprog`` is ``setup_daqp_main`` (allocate the workspace, then form the LDP by
    ``daqp_update_ldp``), ``daqp_solve``, free. Here the workspace is set up once for the
    problem's size; each later call puts back the state ``allocate_daqp_workspace`` leaves (x
    = u = 0, no proximal directions, state 0, Rinv where the set-up put it, the working set
    reset, an earlier call's equality elimination freed) and forms the LDP by the same
    ``daqp_update_ldp`` with the mask the set-up uses, so nothing of an earlier solve is read
    (no warm start). A workspace of another size is freed and set up again, as is one left in
    a state this restore does not cover.

    Parameters
    ----------
    kept
        `KEPT_WORDS` int64 words, this caller's alone (one per thread: DAQP writes its
        arrays), or fewer: no workspace, `quadprog` itself. Programs with simple bounds
        (``ms > 0``) take `quadprog` too.

    Raises
    ------
    ValueError
        As `quadprog`.
    """
    if kept.shape[0] < KEPT_WORDS or a.shape[0] != bupper.shape[0]:
        return quadprog(h, f, a, bupper, blower, sense, settings, x, lam, structs)
    for row in range(sense.shape[0]):
        if sense[row] & FRESH_ONLY_SENSES:  # DAQP sizes and sets up those at its set-up only
            return quadprog(h, f, a, bupper, blower, sense, settings, x, lam, structs)
    n = x.shape[0]
    m = bupper.shape[0]
    # Here A holds every row (no simple bounds), so `arrays_fit`'s row counts hold already.
    fits = arrays_fit(h, f, a, bupper, blower, sense, settings, x, lam, structs)
    if not fits or n == 0 or kept.itemsize != 8 or not kept.flags.c_contiguous:
        raise ValueError("daqp_native.quadprog_kept: the arrays do not fit n = len(x), m = len(b)")
    fill_structs(h, f, a, bupper, blower, sense, x, lam, structs)
    address = structs.ctypes.data
    result = address + 8 * RESULT_AT
    work = kept.ctypes.data + 8 * KEPT_AT
    halves = kept.view(np.int32)
    if kept[KEPT_READY] == 1 and (kept[KEPT_N] != n or kept[KEPT_M] != m):
        release_kept(kept)
    if kept[KEPT_READY] == 1:
        if kept[WORK_RINV] == 0:  # a diagonal H moved Rinv's array to RinvD
            kept[WORK_RINV] = kept[WORK_RINVD]
            kept[WORK_RINVD] = 0
        if kept[WORK_RINVD] != 0 or kept[WORK_RINV] == 0:
            release_kept(kept)  # not the state a set-up leaves: set up again
    kept[WORK_SETTINGS] = settings.ctypes.data  # DAQP reads them; not its to free
    if kept[KEPT_READY] == 1:
        if kept[WORK_EQ] != 0:  # equalities eliminated last time: as a set-up leaves it
            free_daqp_eq(work)
        memset(kept[WORK_U], 0, 8 * n)
        kept[WORK_X] = kept[WORK_U]
        memset(kept[WORK_PROX_MASK], 0, 4 * n)
        halves[WORK_N_PROX] = 0
        halves[WORK_STATE] = 0
        kept.view(np.float64)[WORK_SOFT_SLACK] = 0.0
        reset_daqp_workspace(work)
        flag = daqp_update_ldp(UPDATE_MASK, work, address)
    else:
        flag = setup_daqp_main(address, work, 0, SETUP_MASK)
        if flag >= 0:
            kept[KEPT_READY] = 1
            kept[KEPT_N] = n
            kept[KEPT_M] = m
        else:  # the set-up freed what it allocated
            kept[WORK_SETTINGS] = 0
    if flag < 0:
        release_kept(kept)
        structs.view(np.int32)[RESULT_EXITFLAG] = flag
        return int(flag)
    daqp_solve(result, work)
    if kept[WORK_AVI] != 0 or kept[WORK_BNB] != 0 or kept[WORK_TIMER] != 0:
        release_kept(kept)  # never for a continuous QP; a state not restored above
    return int(structs.view(np.int32)[RESULT_EXITFLAG])


def release_kept(kept: Words) -> None:
    """Free a kept workspace's DAQP arrays (as ``daqp_quadprog`` frees its own) and mark it
    not set up; nothing when it is not set up."""
    if kept.shape[0] < KEPT_WORDS or kept[KEPT_READY] != 1:
        return
    work = kept.ctypes.data + 8 * KEPT_AT
    kept[WORK_SETTINGS] = 0  # the settings are the caller's
    free_daqp_workspace(work)
    free_daqp_ldp(work)
    kept[KEPT_READY] = 0


def equality_batch_cross_check(
    arms: Array,
    arm_out: Array,
    loads: Array,
    summary: Array,
    arm_start: NDArray[np.int64],
    positions: NDArray[np.int64],
    layout: NDArray[np.int64],
    work: Array,
    settings: Words,
    native: Words,
    tolerance: float,
) -> None:
    """The cross-check of the requests `positions` of one request-kernel run in one call.

    `program_rows.equality_batch_programs` (each request's equality QP built, scaled and
    Cholesky-checked into `work`), then DAQP on each (`quadprog`, with ``settings`` row
    `DEFINITE_SETTINGS` or `SINGULAR_SETTINGS` by the Cholesky verdict, as `daqp_.DaqpBackend`
    chooses), its x̃ and λ written where the caller of the two kernels writes them and its exit
    flag at SECTION_EXITFLAG, then `program_rows.equality_batch_verdicts` (the certificate
    measures and max|s·x̃ − φ|). An answer counts when DAQP's flag is 1 or 2.

    Parameters
    ----------
    settings
        (2, `SETTINGS_WORDS`) int64: the two DAQPSettings (`equality_settings`).
    native
        `NATIVE_WORDS` int64 words of scratch, then optionally a kept workspace's
        `KEPT_WORDS` (`quadprog_kept`; `KeptWorkspace`), this thread's alone.
    """
    equality_batch_programs(arms, arm_out, loads, summary, arm_start, positions, layout, work)
    structs = native[:STRUCT_WORDS]
    kept = native[NATIVE_WORDS:]  # a kept workspace when `native` has room for one
    sense = native[NATIVE_SENSE:NATIVE_LOWER].view(np.int32)
    lower = native[NATIVE_LOWER:NATIVE_WORDS].view(np.float64)
    for r in range(positions.shape[0]):
        k = positions[r]
        n = 6 * (arm_start[k + 1] - arm_start[k])
        v0 = layout[SECTIONS + 2 * r]
        m0 = layout[SECTIONS + 2 * r + 1]
        b = work[layout[SECTION_B] + 6 * r : layout[SECTION_B] + 6 * r + 6]
        for i in range(EQUALITY_ROWS):
            sense[i] = EQUALITY_SENSE
            lower[i] = b[i]
        row = DEFINITE_SETTINGS if work[layout[SECTION_DEFINITE] + r] == 1.0 else SINGULAR_SETTINGS
        flag = quadprog_kept(
            work[layout[SECTION_P] + m0 : layout[SECTION_P] + m0 + n * n].reshape((n, n)),
            work[layout[SECTION_Q] + v0 : layout[SECTION_Q] + v0 + n],
            work[layout[SECTION_A] + 6 * v0 : layout[SECTION_A] + 6 * v0 + 6 * n].reshape((6, n)),
            b, lower, sense, settings[row],
            work[layout[SECTION_X] + v0 : layout[SECTION_X] + v0 + n],
            work[layout[SECTION_Y] + 6 * r : layout[SECTION_Y] + 6 * r + 6],
            structs, kept,
        )  # fmt: skip
        work[layout[SECTION_EXITFLAG] + r] = flag
        if 1 <= flag <= 2:  # optimal, or soft optimal
            work[layout[SECTION_ANSWERED] + r] = 1.0
            work[layout[SECTION_HAS_Y] + r] = 1.0
    equality_batch_verdicts(arm_out, arm_start, positions, layout, work, tolerance)


def solve_and_cross_check(
    loads: Array,
    arms: Array,
    arm_start: NDArray[np.int64],
    parameters: Array,
    arm_out: Array,
    summary: Array,
    positions: NDArray[np.int64],
    layout: NDArray[np.int64],
    work: Array,
    settings: Words,
    native: Words,
    certificate_tolerance: float,
    relative_tolerance: float,
    verdicts: Array,
) -> bool:
    """The request kernel's run and the cross-check of its requests `positions`, in one call.

    `request_rows.solve_requests` fills `arm_out` and `summary`; when every request of
    `positions` is solved, `equality_batch_cross_check` re-solves their equality QPs with DAQP
    and `program_rows.equality_batch_decisions` writes each one's verdict into `verdicts`
    (count, `program_rows.VERDICTS`). Returns False, the requests solved and nothing
    cross-checked, when one of `positions` is refused: the caller cross-checks the solved ones
    as it would after `solve_requests` alone. The same arithmetic as the three calls apart, so
    the same bits.
    """
    solve_requests(loads, arms, arm_start, parameters, arm_out, summary)
    for r in range(positions.shape[0]):
        if summary[positions[r], OUT_STATUS] != SOLVED:
            return False
    equality_batch_cross_check(
        arms, arm_out, loads, summary, arm_start, positions, layout, work, settings, native,
        certificate_tolerance,
    )  # fmt: skip
    equality_batch_decisions(
        layout, work, positions.shape[0], certificate_tolerance, relative_tolerance, verdicts
    )
    return True


ENTRIES = ("quadprog", "quadprog_kept", "equality_batch_cross_check", "solve_and_cross_check")
"""The functions compiled here, each with `HELPERS` (and the program kernels' helpers) inline."""

QUADPROG_HELPERS = ("quadprog", "arrays_fit", "fill_structs", "quadprog_kept", "release_kept")
"""`quadprog` and `quadprog_kept` with every function they call: a module that compiles either
(`allocsvc.allocation.limits.row_program`) lists these among its ``HELPERS``, since a call to a
function left out does not compile and leaves that module's interpreted entries serving."""

HELPERS = (
    *QUADPROG_HELPERS,
    "equality_batch_cross_check",
    "equality_batch_programs",
    "equality_batch_verdicts",
    "solve_requests",
    *program_rows.HELPERS,
    *request_rows.HELPERS,
)
"""The functions the entries call."""


class KeptWorkspace:
    """A kept DAQP workspace (`quadprog_kept`) in `words`, after `prefix` words of the
    caller's: DAQP's arrays are freed when this object goes (its thread's local storage
    cleared; at the interpreter's exit they are left to the process's end). One per thread,
    never shared: DAQP writes them."""

    __slots__ = ("__weakref__", "words")

    def __init__(self, prefix: int = 0) -> None:
        self.words = np.zeros(prefix + KEPT_WORDS, dtype=np.int64)
        # Not at the interpreter's exit: a daemon thread may still be inside a solve (without
        # the GIL) in this workspace; the process's end returns the memory anyway.
        weakref.finalize(self, release_kept, self.words[prefix:]).atexit = False


def settings_buffer(**overrides: float) -> Words:
    """DAQPSettings in `SETTINGS_WORDS` int64 words: DAQP's defaults, then `overrides`."""
    words = np.zeros(SETTINGS_WORDS, dtype=np.int64)
    _default_settings(words.ctypes.data)
    settings = _Settings.from_address(words.ctypes.data)  # `words` outlives it
    for name, value in overrides.items():
        if name not in _SETTING_NAMES:
            raise KeyError(f"DAQP has no setting {name!r}")
        setattr(settings, name, value)
    return words


def equality_settings(definite: dict[str, float], singular: dict[str, float]) -> Words:
    """The (2, `SETTINGS_WORDS`) settings of `equality_batch_cross_check`: rows
    `DEFINITE_SETTINGS` and `SINGULAR_SETTINGS`."""
    return np.stack([settings_buffer(**definite), settings_buffer(**singular)])


def result_iterations(structs: Words) -> int:
    """DAQP's iteration count of the last `quadprog` on `structs`."""
    return int(structs.view(np.int32)[RESULT_ITERATIONS])


_SETTING_NAMES = tuple(name for name, _ in _Settings._fields_)

_guard = threading.Lock()
_verdict: list[bool] = []


def available() -> bool:
    """True when the layout guard passed (checked once per process): DAQP's defaults read back
    through this layout, and a canary QP gives `daqp.solve`'s answer bit for bit. Without it
    the DAQP backend calls `daqp.solve`."""
    if not _verdict:
        with _guard:
            if not _verdict:
                try:
                    problem = layout_problem()
                except Exception as error:  # noqa: BLE001 — a guard that fails refuses
                    problem = f"the layout guard raised {type(error).__name__}"
                if problem is not None:
                    LOG.warning("DAQP's C API is not used (%s); daqp.solve serves", problem)
                _verdict.append(problem is None)
    return _verdict[0]


def layout_problem() -> str | None:
    """Why this module's struct layout cannot be trusted for the daqp installed; None if it can.

    Checks the version, then that the defaults ``daqp_default_settings`` writes read back as
    `daqp.solve`'s keyword defaults, then the canary QP (run interpreted: no compile needed).
    """
    version = importlib.metadata.version("daqp")
    if not version.startswith(SUPPORTED_VERSIONS):
        return f"daqp {version} is not a release whose layout is written here"
    if _library_problem is not None:
        return _library_problem
    defaults = _python_defaults()
    words = settings_buffer()
    settings = _Settings.from_address(words.ctypes.data)  # `words` outlives it
    for name in _SETTING_NAMES:
        expected = defaults.get(name)
        if expected is None or float(getattr(settings, name)) != float(expected):
            return f"DAQPSettings.{name} reads {getattr(settings, name)!r}, not {expected!r}"
    return _canary_problem()


def _python_defaults() -> dict[str, Any]:
    """`daqp.solve`'s keyword defaults (the settings it passes when given none)."""
    try:
        parameters = inspect.signature(daqp.solve).parameters
    except (TypeError, ValueError):
        return {}
    return {name: parameters[name].default for name in _SETTING_NAMES if name in parameters}


def _canary_problem() -> str | None:
    """The canary: 3 variables, one bound, one inequality and one equality row."""
    h = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.25], [0.5, 0.25, 2.0]])
    f = np.array([1.0, -2.0, 0.5])
    a = np.array([[1.0, 1.0, 1.0], [1.0, -1.0, 0.0]])
    upper = np.array([0.1, 1.0, 0.3])
    lower = np.array([-1e30, 1.0, -1e30])
    sense = np.array([0, 5, 0], dtype=np.int32)
    expected_x, _, expected_flag, info = daqp.solve(h, f, a, upper, lower, sense.copy())
    x, lam = np.full(3, np.nan), np.full(3, np.nan)
    structs = np.zeros(STRUCT_WORDS, dtype=np.int64)
    flag = quadprog(h, f, a, upper, lower, sense.copy(), settings_buffer(), x, lam, structs)
    same = (
        flag == expected_flag
        and x.tobytes() == np.asarray(expected_x).tobytes()
        and lam.tobytes() == np.asarray(info["lam"]).tobytes()
        and result_iterations(structs) == info["iterations"]
    )
    if not same:
        return "a canary QP's answer differs from daqp.solve's"
    return _kept_problem(h, f, a, upper, lower, sense)


def _kept_problem(
    h: Array, f: Array, a: Array, upper: Array, lower: Array, sense: NDArray[np.int32]
) -> str | None:
    """The kept workspace's check: set up by DAQP, its struct reads back where `_Workspace`
    puts the fields (sizes, our settings, x = u, one level, no branch or AVI state); then the
    canary without its bound, solved twice more in it (so once by the restore and update),
    gives `daqp.solve`'s answer bit for bit each time; the workspace is freed after."""
    a, upper, lower, sense = a[:, :], upper[1:].copy(), lower[1:].copy(), sense[1:].copy()
    expected_x, _, expected_flag, info = daqp.solve(h, f, a, upper, lower, sense.copy())
    settings = settings_buffer()
    kept = KeptWorkspace().words
    try:
        for turn in range(3):
            x, lam = np.full(3, np.nan), np.full(2, np.nan)
            structs = np.zeros(STRUCT_WORDS, dtype=np.int64)
            flag = quadprog_kept(
                h, f, a, upper, lower, sense.copy(), settings, x, lam, structs, kept
            )
            halves = kept.view(np.int32)
            if turn == 0 and not (
                kept[KEPT_READY] == 1 and halves[WORK_N] == 3 and halves[WORK_M] == 2
                and halves[WORK_MS] == 0 and kept[WORK_SETTINGS] == settings.ctypes.data
                and kept[WORK_X] == kept[WORK_U] and kept[WORK_U] != 0 and halves[WORK_NH] == 1
                and kept[WORK_BNB] == 0 and kept[WORK_AVI] == 0 and kept[WORK_TIMER] == 0
            ):  # fmt: skip
                return "a kept DAQP workspace does not read back as its layout states"
            if not (
                flag == expected_flag
                and x.tobytes() == np.asarray(expected_x).tobytes()
                and lam.tobytes() == np.asarray(info["lam"]).tobytes()
                and result_iterations(structs) == info["iterations"]
            ):
                return "a canary QP solved in a kept workspace differs from daqp.solve's"
    finally:
        release_kept(kept)
    return None


def kernel(name: str, *, compiled: bool | None = None, variables: int = 0) -> Kernel:
    """The entry `name` (one of `ENTRIES`): compiled when installed and `compiled` is not
    False, else the interpreted source (the same ctypes call, the same bits).

    The entries are installed with the program kernels (`allocsvc.kernels.programs.install`,
    which the request kernel's warm-up runs), and, as those, waited for by a program of
    `programs.COMPILE_MIN_VARIABLES` or more.
    """
    if compiled is not False:
        found = _kernels.find(name)
        if found is None and HAVE_NUMBA and not _kernels.failed():
            if variables >= programs.COMPILE_MIN_VARIABLES:
                programs.install()
            if programs.installed():
                install()
            found = _kernels.find(name)
        if found is not None:
            return found
    return _kernels.interpreted[name]


def installed() -> bool:
    """True once the compiled entries serve."""
    return _kernels.installed()


def install() -> None:
    """Compile (or load from numba's cache) the entries and run each once on the canary; once
    per process, after the layout guard. A failure is logged and leaves the interpreted
    entries serving."""
    _kernels.install()


def daqp_quadprog_external() -> Any:
    """``daqp_quadprog`` as numba's external function, linked by name (`native_externals`)."""
    return native_externals()["daqp_quadprog"]


def native_externals() -> dict[str, Any]:
    """The C functions `quadprog` and `quadprog_kept` call, as numba's external functions
    linked by name (cacheable, unlike ctypes function objects): DAQP's shared object loaded
    for the compiled code first; ``memset`` is the C library's."""
    import llvmlite.binding
    from numba import types

    llvmlite.binding.load_library_permanently(daqp.__file__)
    pointer, integer = types.voidptr, types.intc
    return {
        "daqp_quadprog": types.ExternalFunction(
            "daqp_quadprog", types.void(pointer, pointer, pointer)
        ),
        "setup_daqp_main": types.ExternalFunction(
            "setup_daqp_main", integer(pointer, pointer, pointer, integer)
        ),
        "daqp_update_ldp": types.ExternalFunction(
            "daqp_update_ldp", integer(integer, pointer, pointer)
        ),
        "daqp_solve": types.ExternalFunction("daqp_solve", types.void(pointer, pointer)),
        "reset_daqp_workspace": types.ExternalFunction(
            "reset_daqp_workspace", types.void(pointer)
        ),
        "free_daqp_workspace": types.ExternalFunction("free_daqp_workspace", types.void(pointer)),
        "free_daqp_ldp": types.ExternalFunction("free_daqp_ldp", types.void(pointer)),
        "free_daqp_eq": types.ExternalFunction("free_daqp_eq", types.void(pointer)),
        "memset": types.ExternalFunction("memset", pointer(pointer, integer, types.intp)),
    }


def memset(address: int, value: int, count: int) -> None:
    """C's memset (interpreted: ctypes'; compiled: the C library's, `native_externals`)."""
    ctypes.memset(int(address), int(value), int(count))


def _compile() -> dict[str, Kernel]:
    """The entries compiled with ``daqp_quadprog`` linked by name, and run once."""
    externals = native_externals()
    compiled = {
        name: compile_entry(
            _this_module(),
            name,
            base=(request_rows, program_rows),
            extra=externals,
        )
        for name in ENTRIES
    }
    _trivial_calls(compiled)
    return compiled


def _this_module() -> Any:
    import sys

    return sys.modules[__name__]


def _trivial_calls(compiled: dict[str, Kernel]) -> None:
    """Each entry once on a trivial program (numba compiles or loads on the first call)."""
    structs = np.zeros(STRUCT_WORDS, dtype=np.int64)
    one, sense = np.ones(1), np.array([5], dtype=np.int32)
    compiled["quadprog"](
        np.eye(1), one.copy(), np.ones((1, 1)), one.copy(), one.copy(), sense,
        settings_buffer(), np.empty(1), np.empty(1), structs,
    )  # fmt: skip
    kept = KeptWorkspace().words
    for _ in range(2):  # set up, then restored and updated
        compiled["quadprog_kept"](
            np.eye(1), one.copy(), np.ones((1, 1)), one.copy(), one.copy(), sense.copy(),
            settings_buffer(), np.empty(1), np.empty(1), structs, kept,
        )  # fmt: skip
    release_kept(kept)
    from ..kernels.programs import equality_batch_layout
    from ..kernels.request_rows import ARM_FIELDS, ARM_OUT_FIELDS, LOAD_FIELDS, OUT_FIELDS

    layout, work = equality_batch_layout([6])
    index = np.zeros(2, dtype=np.int64)
    index[1] = 1
    compiled["equality_batch_cross_check"](
        np.zeros((1, ARM_FIELDS)), np.zeros((1, ARM_OUT_FIELDS)), np.zeros((1, LOAD_FIELDS)),
        np.zeros((1, OUT_FIELDS)), index, index[:1], layout, work,
        equality_settings({}, {}), np.zeros(NATIVE_WORDS, dtype=np.int64), 1.0,
    )  # fmt: skip
    from ..kernels.requests import PARAMETERS

    loads, arms = np.zeros((1, LOAD_FIELDS)), np.zeros((1, ARM_FIELDS))
    loads[0, request_rows.LOAD_QUATERNION + 3] = 1.0
    loads[0, request_rows.LOAD_GIVEN_H] = 1.0
    arms[0, request_rows.ARM_QUATERNION + 3] = 1.0
    arms[0, request_rows.ARM_COST : request_rows.ARM_COST + 36 : 7] = 1.0
    compiled["solve_and_cross_check"](
        loads, arms, index, PARAMETERS, np.zeros((1, ARM_OUT_FIELDS)), np.zeros((1, OUT_FIELDS)),
        index[:1], layout, work, equality_settings({}, {}),
        np.zeros(NATIVE_WORDS, dtype=np.int64), 1.0, 1.0, np.zeros((1, program_rows.VERDICTS)),
    )  # fmt: skip


_kernels = CompiledSet(
    "DAQP's compiled entries",
    {
        "quadprog": quiet(quadprog),
        "quadprog_kept": quiet(quadprog_kept),
        "equality_batch_cross_check": quiet(equality_batch_cross_check),
        "solve_and_cross_check": quiet(solve_and_cross_check),
    },
    _compile,
    ready=available,
)

programs.also_install(install)
