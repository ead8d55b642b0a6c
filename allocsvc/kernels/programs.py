"""The program kernels (`allocsvc.kernels.program_rows`): compiled beside the request kernel.

`allocsvc.kernels.requests.warm_up` compiles them (numba, cached on disk) together with the
request kernel, and a program of `COMPILE_MIN_VARIABLES` or more compiles them on first use;
until then, and without numba, the same source runs interpreted — the same operations in the
same order, so the same bits (a test checks).
Callers pass C-contiguous float64 arrays only: each kernel is compiled for that one signature.
"""

from __future__ import annotations

import hashlib
import sys
import types
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from . import program_rows
from .batched import HAVE_NUMBA
from .compiled_set import CompiledSet, quiet

Array = NDArray[np.float64]
Kernel = Callable[..., Any]

COMPILE_MIN_VARIABLES = 36
"""A program this large (6 arms) waits for the compiled kernels when they are not loaded yet.

Interpreted, the kernels' loops cost ≈ n² Python steps per call: on a box-limited problem
(`method: qp`, several solves and certificates) the interpreted kernels cost about twice the
compiled ones at 2 arms and tens of times more from 8 arms on, while loading the compiled
kernels from numba's cache is paid once per process (figures in docs/performance.md). Smaller
programs do not wait, as the request kernel's small batches do not."""


def kernel(name: str, *, compiled: bool | None = None, variables: int = 0) -> Kernel:
    """The program kernel `name` (one of `program_rows.ENTRIES`).

    Parameters
    ----------
    compiled
        True or None: the compiled kernel once installed (the interpreted one before); False:
        the interpreted one.
    variables
        The program's number of variables: from `COMPILE_MIN_VARIABLES` on, a None `compiled`
        waits for the compiled kernels (`install`).
    """
    if compiled is not False:
        found = _kernels.find(name)
        if found is None and variables >= COMPILE_MIN_VARIABLES and HAVE_NUMBA:
            install()
            found = _kernels.find(name)
        if found is not None:
            return found
    return _kernels.interpreted[name]


def compile_entry(
    module: types.ModuleType,
    entry: str,
    *,
    base: types.ModuleType | tuple[types.ModuleType, ...] | None = None,
    extra: dict[str, Any] | None = None,
) -> Kernel:
    """numba's compiled `module.entry`, calling the module's ``HELPERS`` compiled beside it.

    The helpers are compiled in a copy of the source module's namespace, so the module itself
    stays plain Python (the interpreted kernel) and nothing is patched. A helper that is an
    entry of its own module (a *stage*: the request kernel, DAQP's call, the limits' packing,
    a robot's terms), or that its module lists in ``CALLED`` (`_is_stage`), is compiled once
    per process as a function of its own and called, shared by every entry whose namespace
    binds the same values to the names it reads (`_shared_helpers`); the other helpers are
    inlined into the stage or entry that calls them.
    Inlining every stage into every entry in numba's own IR instead made each fused entry
    compile its whole pipeline again.

    Parameters
    ----------
    base
        A module (or modules, in order) whose namespace comes first (its helpers and
        constants), for an entry written in another layer on top of its kernels
        (`allocsvc.solvers.daqp_native`).
    extra
        Names bound only in the compiled namespace (an external C function, say).
    """
    import numba

    bases = () if base is None else base if isinstance(base, tuple) else (base,)
    namespace: dict[str, Any] = {}
    for below in bases:
        namespace.update(vars(below))
    namespace.update(vars(module))
    namespace.update(extra or {})
    sources = {module.__file__}
    sources.update(namespace[name].__code__.co_filename for name in module.HELPERS)
    namespace.update(_shared_helpers(namespace, module.HELPERS))
    compiled = types.FunctionType(getattr(module, entry).__code__, namespace, entry)
    sources.update(below.__file__ for below in bases)
    compiled.__qualname__ = f"{entry}_{_sources_digest(sources - {module.__file__})}"
    return numba.njit(cache=True, nogil=True)(compiled)  # type: ignore[no-any-return]


_SHARED_HELPERS: dict[tuple[Any, ...], Kernel] = {}
"""Every helper compiled in this process, by what it compiles to (`_helper_key`)."""


def _shared_helpers(namespace: dict[str, Any], helpers: tuple[str, ...]) -> dict[str, Kernel]:
    """Each of `helpers` (plain functions in `namespace`) as a compiled function, the one
    already made for the same code reading the same values when there is one.

    numba freezes a compiled function's globals as constants, so two helpers with the same
    code and the same values behind every name they read compile to the same machine code.
    A stage (`_is_stage`) is called, so it is typed and lowered once per process however many
    entries call it; the others are inlined (numba's ``inline="always"``) into each caller.
    They are compiled lazily, in memory only: an entry loaded from numba's cache holds their
    code linked in."""
    import numba

    keys: dict[str, tuple[Any, ...]] = {}
    for name in helpers:
        _helper_key(name, namespace, frozenset(helpers), keys, ())
    bound = {}
    for name in helpers:
        key = keys[name]
        if key not in _SHARED_HELPERS:
            original = namespace[name]
            function = types.FunctionType(original.__code__, namespace, name)
            inline: Literal["never", "always"] = "never" if _is_stage(original) else "always"
            _SHARED_HELPERS[key] = numba.njit(inline=inline, nogil=True)(function)
        bound[name] = _SHARED_HELPERS[key]
    return bound


def _is_stage(function: Any) -> bool:
    """True if `function` is compiled once and called rather than inlined into each caller: a
    compiled entry of its own module (its ``ENTRIES``: a stage of a pipeline that other entries
    call) or a helper its module lists in ``CALLED`` (branchy code used at many call sites,
    where every inlined copy is typed, lowered and optimised again). Other helpers are inlined
    (that keeps the hot loops' small helpers free of call overhead)."""
    module = sys.modules.get(getattr(function, "__module__", ""), None)
    name = getattr(function, "__name__", "")
    return name in getattr(module, "ENTRIES", ()) or name in getattr(module, "CALLED", ())


def _helper_key(
    name: str,
    namespace: dict[str, Any],
    helpers: frozenset[str],
    keys: dict[str, tuple[Any, ...]],
    calling: tuple[str, ...],
) -> tuple[Any, ...]:
    """What helper `name` compiles to: its code and, for every global name it reads, the
    helper's own key or the value's (`_value_key`). A helper reached again while its own key
    is being made (recursion) is keyed by this namespace alone, so never shared."""
    if name in keys:
        return keys[name]
    if name in calling:
        return ("recursive", id(namespace), name)
    code = namespace[name].__code__
    parts: list[Any] = [code]
    for read in sorted(_names_read(code)):
        if read in helpers:
            parts.append((read, _helper_key(read, namespace, helpers, keys, (*calling, name))))
        elif read in namespace:
            parts.append((read, _value_key(namespace[read])))
    keys[name] = tuple(parts)
    return keys[name]


def _names_read(code: types.CodeType) -> set[str]:
    """The global (and attribute) names `code` and the code nested in it read."""
    names = set(code.co_names)
    for constant in code.co_consts:
        if isinstance(constant, types.CodeType):
            names |= _names_read(constant)
    return names


def _value_key(value: Any) -> Any:
    """A value as a compiled function freezes it: numbers, strings and tuples of them by
    value, arrays by their bytes, anything else (a module, a function, a type) by identity —
    the namespaces keep those alive, so no other object takes the identity."""
    if value is None or isinstance(value, (bool, int, float, complex, str, bytes)):
        return (type(value).__name__, repr(value))
    if isinstance(value, tuple):
        return ("tuple", tuple(_value_key(item) for item in value))
    if isinstance(value, np.ndarray):
        return ("array", value.dtype.str, value.shape, value.tobytes())
    return ("object", id(value))


def _sources_digest(paths: set[str | None]) -> str:
    """A short digest of the source files an entry inlines besides its own.

    numba's on-disk cache is keyed by the entry's own source file (its hash) and qualified
    name: a helper or a constant inlined from another file would not invalidate it, and a
    stale kernel with an old layout writes out of bounds. The digest in the qualified name
    makes a change in any of those files a cache miss (a recompile).
    """
    digest = hashlib.sha256()
    for path in sorted(path for path in paths if path):
        digest.update(Path(path).read_bytes())
    return digest.hexdigest()[:16]


def install() -> None:
    """Compile (or load from numba's cache) every entry, run each once on a trivial program
    (numba compiles or loads on the first call), then install them; once per process. A
    failure is logged and leaves the interpreted kernels serving. Then the kernels built on
    these in higher layers (`also_install`) install theirs."""
    _kernels.install()
    if _kernels.installed():
        for callback in list(_also_installed):
            callback()


_also_installed: list[Callable[[], None]] = []


def also_install(callback: Callable[[], None]) -> None:
    """Have `install` call `callback` (which must be idempotent and never raise) after it:
    kernels written in a higher layer on top of these (`compile_entry`'s ``base``) are then
    compiled by the same warm-up."""
    if callback not in _also_installed:
        _also_installed.append(callback)


def installed() -> bool:
    """True once the compiled program kernels serve (`install`)."""
    return _kernels.installed()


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


def _compile() -> dict[str, Kernel]:
    """Every entry compiled and run once on a trivial program."""
    compiled = {name: compile_entry(program_rows, name) for name in program_rows.ENTRIES}
    for name, function in compiled.items():
        _TRIVIAL_CALLS[name](function)
    return compiled


_kernels = CompiledSet(
    "the program kernels",
    {name: quiet(getattr(program_rows, name)) for name in program_rows.ENTRIES},
    _compile,
)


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


def _trivial_scaled_equality_program(function: Kernel) -> None:
    from .request_rows import ARM_FIELDS, ARM_OUT_FIELDS

    arms, arm_out = np.zeros((1, ARM_FIELDS)), np.zeros((1, ARM_OUT_FIELDS))
    six, six_by_six = np.zeros(6), np.empty((6, 6))
    function(
        arms, arm_out, 0, 1, False, six, 1.0, six_by_six, np.empty(6), np.empty((6, 6)),
        np.empty((6, 6)), np.empty(6), np.empty((6, 6)), np.empty(6),
    )  # fmt: skip


def _trivial_equality_batch(function: Kernel) -> None:
    from .request_rows import ARM_FIELDS, ARM_OUT_FIELDS, LOAD_FIELDS, OUT_FIELDS

    layout, work = equality_batch_layout([6])
    index = np.zeros(2, dtype=np.int64)
    index[1] = 1
    function(
        np.zeros((1, ARM_FIELDS)), np.zeros((1, ARM_OUT_FIELDS)), np.zeros((1, LOAD_FIELDS)),
        np.zeros((1, OUT_FIELDS)), index, index[:1], layout, work,
    )  # fmt: skip


def _trivial_equality_verdicts(function: Kernel) -> None:
    from .request_rows import ARM_OUT_FIELDS

    layout, work = equality_batch_layout([6])
    work[:] = 0.0
    index = np.zeros(2, dtype=np.int64)
    index[1] = 1
    function(np.zeros((1, ARM_OUT_FIELDS)), index, index[:1], layout, work, 1.0)


def equality_batch_layout(sizes: list[int]) -> tuple[NDArray[np.int64], Array]:
    """The layout vector and a workspace of `program_rows.equality_batch_programs` for
    requests of `sizes` variables (6 per arm), in order."""
    count = len(sizes)
    layout = np.empty(program_rows.SECTIONS + 2 * count, dtype=np.int64)
    vectors = matrices = 0
    for r, n in enumerate(sizes):
        layout[program_rows.SECTIONS + 2 * r] = vectors
        layout[program_rows.SECTIONS + 2 * r + 1] = matrices
        vectors += n
        matrices += n * n
    lengths = {
        program_rows.SECTION_P: matrices,
        program_rows.SECTION_P_SCRATCH: matrices,
        program_rows.SECTION_A: 6 * vectors,
        program_rows.SECTION_A_SCRATCH: 6 * vectors,
        program_rows.SECTION_Q: vectors,
        program_rows.SECTION_Q_SCRATCH: vectors,
        program_rows.SECTION_B: 6 * count,
        program_rows.SECTION_UNIT: count,
        program_rows.SECTION_SCALE: count,
        program_rows.SECTION_DEFINITE: count,
        program_rows.SECTION_X: vectors,
        program_rows.SECTION_Y: 6 * count,
        program_rows.SECTION_HAS_Y: count,
        program_rows.SECTION_ANSWERED: count,
        program_rows.SECTION_GRADIENT: vectors,
        program_rows.SECTION_MEASURES: program_rows.MEASURES * count,
        program_rows.SECTION_DIFFERENCE: count,
        program_rows.SECTION_EXITFLAG: count,
    }
    offset = 0
    for section in range(program_rows.SECTIONS):
        layout[section] = offset
        offset += lengths[section]
    return layout, np.empty(offset)


def _trivial_limit_slacks(function: Kernel) -> None:
    none = np.zeros(0, dtype=np.int64)
    function(
        np.zeros((1, 6)), np.zeros(1), np.zeros(1, dtype=np.int64), np.zeros((0, 3, 3)), none,
        np.zeros((0, 3)), np.zeros(0), none, np.zeros(6), np.empty(1),
    )  # fmt: skip


def positive_definite(p: Array) -> bool:
    """True if the symmetric matrix p (C-contiguous float64) has a Cholesky factor."""
    return bool(kernel("positive_definite", variables=p.shape[0])(p, np.empty_like(p)))


_TRIVIAL_CALLS: dict[str, Callable[[Kernel], None]] = {
    "scale_program_arrays": _trivial_scale,
    "certificate_measures": _trivial_certificate,
    "equality_program_of_rows": _trivial_equality_program,
    "positive_definite": lambda function: function(np.eye(1), np.empty((1, 1))),
    "limit_slacks": _trivial_limit_slacks,
    "scaled_equality_program_of_rows": _trivial_scaled_equality_program,
    "equality_batch_programs": _trivial_equality_batch,
    "equality_batch_verdicts": _trivial_equality_verdicts,
}
