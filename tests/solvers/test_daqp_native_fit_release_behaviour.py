"""DAQP's native call refuses arrays that do not fit, each check on its own, and a kept
workspace's DAQP arrays are freed when its owner goes.

C reads the arrays without bounds checks, so each misfit below must be refused by the size,
item-size and contiguity check (`daqp_native.arrays_fit`) before C is called: x stays untouched.
"""

from __future__ import annotations

import gc
from typing import Any

import numpy as np
import pytest

from allocsvc.solvers import daqp_native


def _bounds_program() -> dict[str, Any]:
    """3 variables with simple bounds on all (m = n = 3, no rows of A)."""
    n = 3
    return {
        "h": np.diag([2.0, 3.0, 4.0]), "f": np.array([-1.0, 2.0, -3.0]), "a": np.ones((0, n)),
        "upper": np.full(n, 0.5), "lower": np.full(n, -0.25),
        "sense": np.zeros(n, dtype=np.int32), "settings": daqp_native.settings_buffer(),
        "x": np.full(n, np.nan), "lam": np.full(n, np.nan),
        "structs": np.zeros(daqp_native.STRUCT_WORDS, dtype=np.int64),
    }  # fmt: skip


FORTRAN_H = np.asfortranarray(np.diag([2.0, 3.0, 4.0]) + np.triu(np.ones((3, 3)), 1))
MISFITS = {
    "H of n + 1 rows": ("h", lambda h: np.vstack([h, np.zeros((1, 3))])),
    "H of n + 1 columns": ("h", lambda h: np.hstack([h, np.zeros((3, 1))])),
    "upper bounds in float32": ("upper", lambda upper: upper.astype(np.float32)),
    "f in float32": ("f", lambda f: f.astype(np.float32)),
    "x in float32": ("x", lambda x: x.astype(np.float32)),
    "senses in int64": ("sense", lambda sense: sense.astype(np.int64)),
    "H not C-contiguous": ("h", lambda h: FORTRAN_H),
}


@pytest.mark.parametrize("misfit", sorted(MISFITS))
def test_each_misfit_alone_is_refused_before_c_is_called(misfit: str) -> None:
    part, change = MISFITS[misfit]
    program = _bounds_program()
    program[part] = change(program[part])
    with pytest.raises(ValueError, match=r"^daqp_native\.quadprog: the arrays do not fit"):
        daqp_native.quadprog(*program.values())
    assert np.isnan(np.asarray(program["x"], dtype=float)).all()


def test_the_same_arrays_fit() -> None:
    """The program the misfits start from is solved: x = clip(−H⁻¹f, −0.25, 0.5)."""
    program = _bounds_program()
    assert daqp_native.arrays_fit(*program.values()) is True
    assert daqp_native.quadprog(*program.values()) == 1
    np.testing.assert_allclose(program["x"], [0.5, -0.25, 0.5], rtol=0, atol=1e-12)


def _set_up(words: np.ndarray) -> None:
    """One equality-only program solved in the kept workspace `words` (so it is set up)."""
    h, f = np.diag([2.0, 3.0]), np.array([1.0, -1.0])
    a, b = np.array([[1.0, 1.0]]), np.array([1.0])
    flag = daqp_native.quadprog_kept(
        h, f, a, b, b.copy(), np.array([daqp_native.EQUALITY_SENSE], dtype=np.int32),
        daqp_native.settings_buffer(), np.empty(2), np.empty(1),
        np.zeros(daqp_native.STRUCT_WORDS, dtype=np.int64), words,
    )  # fmt: skip
    assert flag == 1


@pytest.mark.parametrize("prefix", [0, daqp_native.STRUCT_WORDS])
def test_a_kept_workspace_is_released_when_its_owner_goes(prefix: int) -> None:
    """The owner's words outlive it here (a view held by the test): its finalizer frees DAQP's
    arrays and marks the workspace not set up (`release_kept`) when the owner is collected."""
    owner = daqp_native.KeptWorkspace(prefix)
    words = owner.words
    kept = words[prefix:]
    _set_up(kept)
    assert kept[daqp_native.KEPT_READY] == 1 and kept[daqp_native.WORK_U] != 0
    del owner
    gc.collect()
    assert kept[daqp_native.KEPT_READY] == 0
    assert not words[:prefix].any()  # the caller's words before it are not touched
