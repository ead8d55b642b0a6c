"""The ctypes mirror of DAQP's structs against the C layout itself.

`allocsvc.solvers.daqp_native` derives every field position from its ctypes declarations, so a
test that compares those positions with ctypes' offsets checks the arithmetic, not the
declaration: a field missing, swapped or of the wrong C type would move both alike. The oracle
here is DAQP 0.11's own headers (``csrc/include/types.h`` and ``api.h``), as a C compiler lays
them out on a 64-bit target (``offsetof`` and ``sizeof`` printed by gcc for x86-64): written
down from the C side, independently of the Python declarations.
"""

from __future__ import annotations

import ctypes

import pytest

from allocsvc.solvers import daqp_native

C_OFFSETS = {
    daqp_native._Problem: {
        "n": 0, "m": 4, "ms": 8, "H": 16, "f": 24, "A": 32, "bupper": 40, "blower": 48,
        "sense": 56, "break_points": 64, "nh": 72, "problem_type": 76,
    },
    daqp_native._Result: {
        "x": 0, "lam": 8, "fval": 16, "soft_slack": 24, "exitflag": 32, "iter": 36,
        "nodes": 40, "solve_time": 48, "setup_time": 56,
    },
    daqp_native._Settings: {
        "primal_tol": 0, "dual_tol": 8, "zero_tol": 16, "pivot_tol": 24, "progress_tol": 32,
        "cycle_tol": 40, "iter_limit": 44, "fval_bound": 48, "eps_prox": 56, "eta_prox": 64,
        "rho_soft": 72, "rel_subopt": 80, "abs_subopt": 88, "sing_tol": 96,
        "refactor_tol": 104, "time_limit": 112, "w_soft": 120, "eq_reduction": 128,
        "presolve": 132,
    },
}  # fmt: skip
"""Byte offset of every field of DAQPProblem, DAQPResult and DAQPSettings (daqp 0.11.0)."""

C_SIZES = {daqp_native._Problem: 80, daqp_native._Result: 64, daqp_native._Settings: 136}
"""sizeof of each struct [bytes] (daqp 0.11.0, x86-64)."""


@pytest.mark.skipif(ctypes.sizeof(ctypes.c_void_p) != 8, reason="the C layout is x86-64's")
@pytest.mark.parametrize("structure", list(C_OFFSETS), ids=lambda s: s.__name__)
def test_the_ctypes_structs_lay_out_as_daqp_s_headers(structure: type[ctypes.Structure]) -> None:
    declared = {name: getattr(structure, name).offset for name, _ in structure._fields_}  # type: ignore[misc]
    assert declared == C_OFFSETS[structure]
    assert ctypes.sizeof(structure) == C_SIZES[structure]


def test_the_words_the_kernel_writes_are_the_c_fields() -> None:
    """The int32 / int64 positions the compiled call writes land on the C fields' bytes."""
    problem, result = C_OFFSETS[daqp_native._Problem], C_OFFSETS[daqp_native._Result]
    assert daqp_native.PROBLEM_N * 4 == problem["n"]
    assert daqp_native.PROBLEM_M * 4 == problem["m"]
    assert daqp_native.PROBLEM_MS * 4 == problem["ms"]
    for constant, name in (("PROBLEM_H", "H"), ("PROBLEM_F", "f"), ("PROBLEM_A", "A"),
                           ("PROBLEM_BUPPER", "bupper"), ("PROBLEM_BLOWER", "blower"),
                           ("PROBLEM_SENSE", "sense")):  # fmt: skip
        assert getattr(daqp_native, constant) * 8 == problem[name], constant
    result_at = C_SIZES[daqp_native._Problem]  # the result struct follows the problem's words
    assert daqp_native.RESULT_X * 8 == result_at + result["x"]
    assert daqp_native.RESULT_LAM * 8 == result_at + result["lam"]
    assert daqp_native.RESULT_EXITFLAG * 4 == result_at + result["exitflag"]
    assert daqp_native.RESULT_ITERATIONS * 4 == result_at + result["iter"]
