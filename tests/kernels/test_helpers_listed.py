"""Every plain function a compiled entry reaches is in its module's ``HELPERS``.

`allocsvc.kernels.programs.compile_entry` compiles a module's ``HELPERS`` beside its entries;
a function they call that the list leaves out stays plain Python, so the entry does not
compile and the module's interpreted entries serve (the same bits, far slower). This reads
which global names each entry and helper loads, in the namespace `compile_entry` builds for
it, without compiling anything. The lists matter only when numba compiles, so the tests skip
with numba off: mutation runs turn it off and replace each function by a trampoline, whose
code loads none of the original's names.
"""

from __future__ import annotations

import dis
import types
from typing import Any

import pytest

from allocsvc.allocation.limits import row_program
from allocsvc.kernels import limit_rows, program_rows, request_bytes, request_rows, robot_rows
from allocsvc.kernels.compiled_set import HAVE_NUMBA
from allocsvc.solvers import daqp_native

pytestmark = pytest.mark.skipif(not HAVE_NUMBA, reason="numba is off: nothing compiles")

# (module, its compiled entries, the bases its `_compile` hands `compile_entry`, names bound
# only in the compiled namespace: DAQP's C functions and memset, `daqp_native.native_externals`)
EXTERNALS = ("daqp_quadprog", "setup_daqp_main", "daqp_update_ldp", "daqp_solve",
             "reset_daqp_workspace", "free_daqp_workspace", "free_daqp_ldp", "free_daqp_eq",
             "memset")  # fmt: skip
Compiled = tuple[types.ModuleType, tuple[str, ...], tuple[types.ModuleType, ...], tuple[str, ...]]
COMPILED: tuple[Compiled, ...] = (
    (request_rows, request_rows.ENTRIES, (), ()),
    (request_bytes, ("pack_requests",), (request_rows,), ()),
    (program_rows, program_rows.ENTRIES, (), ()),
    (limit_rows, limit_rows.ENTRIES, (request_rows,), ()),
    (robot_rows, robot_rows.ENTRIES, (request_rows,), ()),
    (daqp_native, daqp_native.ENTRIES, (request_rows, program_rows), EXTERNALS),
    (row_program, row_program.ENTRIES, (daqp_native,), EXTERNALS),
)


def _unlisted(module: types.ModuleType, entries: tuple[str, ...],
              bases: tuple[types.ModuleType, ...], externals: tuple[str, ...],
              helpers: tuple[str, ...]) -> dict[str, list[str]]:  # fmt: skip
    """By caller (an entry or one of `helpers`), the plain functions it loads as globals in
    `compile_entry`'s namespace that `helpers` leaves out."""
    namespace: dict[str, Any] = {}
    for below in bases:
        namespace.update(vars(below))
    namespace.update(vars(module))
    unlisted: dict[str, list[str]] = {}
    for caller in sorted({*entries, *helpers}):
        names = {
            instruction.argval
            for instruction in dis.get_instructions(namespace[caller].__code__)
            if instruction.opname == "LOAD_GLOBAL" and instruction.argval not in externals
        }
        left = sorted(name for name in names - set(helpers)
                      if isinstance(namespace.get(name), types.FunctionType))  # fmt: skip
        if left:
            unlisted[caller] = left
    return unlisted


@pytest.mark.parametrize("compiled", COMPILED, ids=lambda compiled: compiled[0].__name__)
def test_every_function_an_entry_calls_is_listed_in_helpers(compiled: Compiled) -> None:
    module, entries, bases, externals = compiled
    assert _unlisted(module, entries, bases, externals, module.HELPERS) == {}


def test_a_helper_left_out_of_the_list_is_found() -> None:
    """The fault that once left row_program's entries interpreted: DAQP's call compiled with a
    list that lacks the helper `quadprog` and `quadprog_kept` call."""
    helpers = tuple(name for name in row_program.HELPERS if name != "arrays_fit")
    unlisted = _unlisted(row_program, row_program.ENTRIES, (daqp_native,), EXTERNALS, helpers)
    assert unlisted == {"quadprog": ["arrays_fit"], "quadprog_kept": ["arrays_fit"]}
