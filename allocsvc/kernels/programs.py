"""The program kernels (`allocsvc.kernels.program_rows`): compiled beside the request kernel.

`allocsvc.kernels.requests.warm_up` compiles them (numba, cached on disk) together with the
request kernel and installs them here; until then, and without numba, the same source runs
interpreted — the same operations in the same order, so the same bits (a test checks).
Callers pass C-contiguous float64 arrays only: each kernel is compiled for that one signature.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import program_rows

Array = NDArray[np.float64]
Kernel = Callable[..., Any]

_compiled: dict[str, Kernel] = {}


def kernel(name: str, *, compiled: bool | None = None) -> Kernel:
    """The program kernel `name` (one of `program_rows.ENTRIES`).

    Parameters
    ----------
    compiled
        True or None: the compiled kernel once installed (the interpreted one before); False:
        the interpreted one.
    """
    if compiled is not False:
        found = _compiled.get(name)
        if found is not None:
            return found
    return _interpreted[name]


def rows_of(matrix: Array | None, rhs: Array | None, n: int) -> tuple[Array, Array]:
    """Constraint rows and right-hand side as the program kernels take them (no rows: empty)."""
    if matrix is None or rhs is None:
        return np.zeros((0, n)), np.zeros(0)
    return np.ascontiguousarray(matrix, dtype=float), np.ascontiguousarray(rhs, dtype=float)


def bounds_of(lb: Array | None, ub: Array | None, n: int) -> tuple[Array, Array]:
    """lb and ub as the program kernels take them: both given, ±inf where absent; none when
    neither is."""
    if lb is None and ub is None:
        return np.zeros(0), np.zeros(0)
    lower = np.full(n, -np.inf) if lb is None else np.ascontiguousarray(lb, dtype=float)
    upper = np.full(n, np.inf) if ub is None else np.ascontiguousarray(ub, dtype=float)
    return lower, upper


def _quiet(function: Kernel) -> Kernel:
    """`function` with numpy's floating-point warnings off: overflow is a measured value, as in
    the compiled kernel, not a warning."""

    def run(*arguments: object) -> Any:
        with np.errstate(all="ignore"):
            return function(*arguments)

    return run


_interpreted: dict[str, Kernel] = {
    name: _quiet(getattr(program_rows, name)) for name in program_rows.ENTRIES
}


def install(compile_entry: Callable[[types.ModuleType, str], Kernel]) -> None:
    """Compile every entry with `compile_entry` (the request kernel's compiler), run each once
    on a trivial program (numba compiles or loads on the first call), then install them."""
    compiled = {name: compile_entry(program_rows, name) for name in program_rows.ENTRIES}
    for name, function in compiled.items():
        _TRIVIAL_CALLS[name](function)
    _compiled.update(compiled)


def _trivial_scale(function: Kernel) -> None:
    n = 1
    eye, one, none = np.eye(n), np.ones(n), np.zeros((0, n))
    function(
        eye, one, none, np.zeros(0), none, np.zeros(0), one, one, 1.0,
        np.empty((n, n)), np.empty(n), np.empty((0, n)), np.empty(0), np.empty((0, n)),
        np.empty(0), np.empty(n), np.empty(n),
    )  # fmt: skip


def _trivial_certificate(function: Kernel) -> None:
    n = 1
    eye, one, none, empty = np.eye(n), np.ones(n), np.zeros((0, n)), np.zeros(0)
    function(
        eye, one, none, empty, none, empty, one, one, one, empty, empty, one,
        np.zeros(n + 2), 1.0, np.empty(n), np.empty(program_rows.MEASURES),
    )  # fmt: skip


def _trivial_equality_program(function: Kernel) -> None:
    from .request_rows import ARM_FIELDS, ARM_OUT_FIELDS

    arms, arm_out = np.zeros((1, ARM_FIELDS)), np.zeros((1, ARM_OUT_FIELDS))
    function(arms, arm_out, 0, 1, False, np.empty((6, 6)), np.empty(6), np.empty((6, 6)))


def positive_definite(p: Array) -> bool:
    """True if the symmetric matrix p (C-contiguous float64) has a Cholesky factor."""
    return bool(kernel("positive_definite")(p, np.empty_like(p)))


_TRIVIAL_CALLS: dict[str, Callable[[Kernel], None]] = {
    "scale_program_arrays": _trivial_scale,
    "certificate_measures": _trivial_certificate,
    "equality_program_of_rows": _trivial_equality_program,
    "positive_definite": lambda function: function(np.eye(1), np.empty((1, 1))),
}
