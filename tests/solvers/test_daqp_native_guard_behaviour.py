"""The native DAQP call's safety: its struct layout, the guard that confirms it, the size checks.

A wrong layout corrupts memory rather than giving a wrong number, so three things stand
between a caller and ``daqp_quadprog``: the field positions, computed from ctypes' own layout
of DAQP's structs; the guard (`available`), which must refuse the native call whenever the
canary QP's answer differs from `daqp.solve`'s in any part, and say why in the log; and the
size, item-size and order checks of `quadprog`, which must refuse exactly the arrays C would
read or write past, and accept the rest.
"""

from __future__ import annotations

import ctypes
import logging
from typing import Any

import numpy as np
import pytest

from allocsvc.solvers import daqp_native

CANARY_DIFFERS = "a canary QP's answer differs from daqp.solve's"


@pytest.mark.parametrize("structure", [daqp_native._Problem, daqp_native._Result])
def test_every_field_position_is_its_ctypes_offset(structure: type[ctypes.Structure]) -> None:
    """An int field's index is its byte offset / 4 (an int32 view); a pointer's or double's
    word is its offset / 8 (an int64 view)."""
    for name, kind in structure._fields_:  # type: ignore[misc]
        offset = getattr(structure, name).offset
        if kind is ctypes.c_int:
            assert daqp_native._half(structure, name) * 4 == offset, name
        else:
            assert daqp_native._word(structure, name) * 8 == offset, name
    fields = {
        "PROBLEM_N": ("n", 4), "PROBLEM_M": ("m", 4), "PROBLEM_MS": ("ms", 4),
        "PROBLEM_H": ("H", 8), "PROBLEM_A": ("A", 8), "PROBLEM_SENSE": ("sense", 8),
    }  # fmt: skip
    for constant, (name, size) in fields.items():
        assert getattr(daqp_native, constant) * size == getattr(daqp_native._Problem, name).offset
    result = daqp_native.RESULT_AT * 8
    assert daqp_native.RESULT_X * 8 == result + daqp_native._Result.x.offset
    assert daqp_native.RESULT_EXITFLAG * 4 == result + daqp_native._Result.exitflag.offset


def _tampered(part: str) -> Any:
    """`quadprog` with one part of its answer moved: x or λ by one ulp, the exit flag or the
    iteration count by one."""
    original = daqp_native.quadprog

    def quadprog(*arguments: Any) -> int:
        flag = original(*arguments)
        x, lam, structs = arguments[7], arguments[8], arguments[9]
        if part == "x":
            x[0] = np.nextafter(x[0], np.inf)
        elif part == "lam":
            lam[1] = np.nextafter(lam[1], np.inf)
        elif part == "iterations":
            structs.view(np.int32)[daqp_native.RESULT_ITERATIONS] += 1
        else:
            flag += 1
        return flag

    return quadprog


def test_the_canary_agrees_with_daqp_solve_as_installed() -> None:
    assert daqp_native._canary_problem() is None


@pytest.mark.parametrize("part", ["x", "lam", "iterations", "flag"])
def test_the_canary_refuses_an_answer_that_differs_in_any_part(
    monkeypatch: pytest.MonkeyPatch, part: str
) -> None:
    monkeypatch.setattr(daqp_native, "quadprog", _tampered(part))
    assert daqp_native._canary_problem() == CANARY_DIFFERS


@pytest.mark.parametrize(
    ("problem", "available", "logged"),
    [
        (None, True, []),
        ("a reason", False, ["DAQP's C API is not used (a reason); daqp.solve serves"]),
        (
            RuntimeError("broken"),
            False,
            ["DAQP's C API is not used (the layout guard raised RuntimeError); daqp.solve serves"],
        ),
    ],
)
def test_the_guard_s_verdict_and_what_it_logs(
    monkeypatch: pytest.MonkeyPatch,
    caplog: pytest.LogCaptureFixture,
    problem: str | Exception | None,
    available: bool,
    logged: list[str],
) -> None:
    """Checked once per process (a fresh verdict here): a layout problem, or a guard that
    raises, refuses the native call and says why once; no problem allows it, silently."""

    def layout_problem() -> str | None:
        if isinstance(problem, Exception):
            raise problem
        return problem

    monkeypatch.setattr(daqp_native, "_verdict", [])
    monkeypatch.setattr(daqp_native, "layout_problem", layout_problem)
    with caplog.at_level(logging.WARNING, logger="allocsvc"):
        assert daqp_native.available() is available
        assert daqp_native.available() is available
    assert [r.getMessage() for r in caplog.records if r.name == "allocsvc"] == logged


def _bounds_program(a_columns: int | None = None, a_rows: int = 0) -> dict[str, Any]:
    """3 variables with simple bounds on all, and `a_rows` inequality rows of A."""
    n = 3
    a = np.ones((a_rows, n if a_columns is None else a_columns))
    m = n + a_rows
    return {
        "h": np.diag([2.0, 3.0, 4.0]), "f": np.array([-1.0, 2.0, -3.0]), "a": a,
        "upper": np.full(m, 0.5), "lower": np.full(m, -0.25),
        "sense": np.zeros(m, dtype=np.int32), "settings": daqp_native.settings_buffer(),
        "x": np.full(n, np.nan), "lam": np.full(m, np.nan),
        "structs": np.zeros(daqp_native.STRUCT_WORDS, dtype=np.int64),
    }  # fmt: skip


@pytest.mark.parametrize(
    "misfit",
    [
        lambda p: {**_bounds_program(a_columns=4, a_rows=1)},  # one row of A, other columns
        lambda p: {**p, "lower": p["lower"].astype(np.float32)},
        lambda p: {**p, "f": p["f"][:2]},
        lambda p: {**p, "settings": p["settings"][:-1]},
    ],
    ids=["one row of A of other columns", "lower bounds in float32", "f shorter than n",
         "a short settings buffer"],
)  # fmt: skip
def test_more_arrays_that_do_not_fit_are_refused(misfit: Any) -> None:
    broken = misfit(_bounds_program())
    with pytest.raises(ValueError, match="do not fit"):
        daqp_native.quadprog(*broken.values())
    assert np.isnan(broken["x"]).all()


def test_an_empty_a_of_any_width_is_no_rows() -> None:
    """A with no rows is never read (NULL is passed): its width does not matter, and the
    answer is the bounds-only program's, x = clip(−H⁻¹f, −0.25, 0.5)."""
    answers = []
    for columns in (3, 5):
        program = _bounds_program(a_columns=columns)
        assert daqp_native.quadprog(*program.values()) == 1
        answers.append(program["x"])
    np.testing.assert_array_equal(answers[0], answers[1])
    np.testing.assert_allclose(answers[0], [0.5, -0.25, 0.5], rtol=0, atol=1e-12)
