"""A DAQP workspace kept between solves (`daqp_native.quadprog_kept`).

Set up once, then restored and updated for each new program, it must give what a fresh
``daqp_quadprog`` (and so `daqp.solve`) gives, bit for bit: x, λ, exit flag and iteration
count, whatever the workspace solved before — programs of one size in a row (the restore and
update route), of changing sizes (freed and set up again), positive definite, diagonal and
singular P, equalities alone or with inequalities, compiled and interpreted. One per thread:
threads solving at once in their own workspaces give the same bits. The cross-check and the
limits' rows route solve in this thread's kept workspace and give the same verdicts and answers
as a fresh solve.
"""

from __future__ import annotations

import threading
from typing import Any

import daqp
import numpy as np
import pytest

from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.solvers import daqp_, daqp_native
from allocsvc.solvers.daqp_ import SETTINGS, SINGULAR_SETTINGS

KINDS = ("dense", "diagonal", "singular")


def _program(rng: np.random.Generator, n: int, inequalities: int) -> dict[str, Any]:
    """6 equality rows and `inequalities` rows in `daqp.solve`'s form (no simple bounds)."""
    kind = KINDS[int(rng.integers(len(KINDS)))]
    if kind == "dense":
        root = rng.normal(size=(n, n))
        h = root @ root.T + 0.1 * np.eye(n)
    elif kind == "diagonal":
        h = np.diag(rng.uniform(0.5, 3.0, n))
    else:  # rank n/2: proximal iterations
        root = rng.normal(size=(n // 2, n))
        h = root.T @ root
    equality_rhs = rng.normal(size=6)
    a = np.vstack([rng.normal(size=(6, n)), rng.normal(size=(inequalities, n))])
    upper = np.concatenate([equality_rhs, rng.uniform(-0.5, 1.0, inequalities)])
    lower = np.concatenate([equality_rhs, np.full(inequalities, -daqp_.DAQP_INFINITY)])
    sense = np.zeros(6 + inequalities, dtype=np.int32)
    sense[:6] = daqp_native.EQUALITY_SENSE
    return {
        "h": np.ascontiguousarray(h), "f": rng.normal(size=n), "a": a, "upper": upper,
        "lower": lower, "sense": sense,
        "settings": SINGULAR_SETTINGS if kind == "singular" else SETTINGS,
    }  # fmt: skip


def _fresh(program: dict[str, Any]) -> tuple[Any, ...]:
    x, _, flag, info = daqp.solve(
        program["h"], program["f"], program["a"], program["upper"], program["lower"],
        program["sense"].copy(), **program["settings"],
    )  # fmt: skip
    return int(flag), int(info["iterations"]), np.asarray(x), np.asarray(info["lam"])


def _kept_entry(compiled: bool) -> Any:
    if not compiled:
        return daqp_native.quadprog_kept
    daqp_native.install()
    return daqp_native._kernels.compiled["quadprog_kept"]


def _kept(program: dict[str, Any], kept: np.ndarray, compiled: bool) -> tuple[Any, ...]:
    n, m = program["h"].shape[0], program["upper"].shape[0]
    x, lam = np.full(n, np.nan), np.full(m, np.nan)
    structs = np.zeros(daqp_native.STRUCT_WORDS, dtype=np.int64)
    flag = _kept_entry(compiled)(
        program["h"], program["f"], program["a"], program["upper"], program["lower"],
        program["sense"].copy(), daqp_native.settings_buffer(**program["settings"]), x, lam,
        structs, kept,
    )  # fmt: skip
    return int(flag), daqp_native.result_iterations(structs), x, lam


def _same(got: tuple[Any, ...], expected: tuple[Any, ...]) -> bool:
    if got[:2] != expected[:2]:
        return False
    if got[0] not in (1, 2):  # nothing found: DAQP leaves x and λ unwritten
        return True
    return got[2].tobytes() == expected[2].tobytes() and got[3].tobytes() == expected[3].tobytes()


ROUTES = (True, False) if HAVE_NUMBA else (False,)


@pytest.mark.parametrize("compiled", ROUTES)
@pytest.mark.parametrize(("sizes", "inequalities"), [((12,), 0), ((12,), 24), ((6, 12, 18), -1)])
def test_a_kept_workspace_gives_a_fresh_solves_bits(
    compiled: bool, sizes: tuple[int, ...], inequalities: int
) -> None:
    """Programs one after another in one workspace (of one size: restored and updated; of
    changing sizes, inequalities -1 = a random count: set up again when the size changes)."""
    rng = np.random.default_rng(11 + len(sizes) + inequalities)
    kept = daqp_native.KeptWorkspace().words
    reused = 0
    for _ in range(60):
        n = int(rng.choice(sizes))
        rows = inequalities if inequalities >= 0 else int(rng.integers(0, 2 * n))
        program = _program(rng, n, rows)
        reused += int(kept[daqp_native.KEPT_READY] == 1)
        assert _same(_kept(program, kept, compiled), _fresh(program))
    assert reused >= (59 if len(sizes) == 1 else 5)  # the restore route ran
    daqp_native.release_kept(kept)
    assert kept[daqp_native.KEPT_READY] == 0


@pytest.mark.parametrize("compiled", ROUTES)
def test_a_refused_program_frees_the_workspace_and_the_next_one_is_fresh(compiled: bool) -> None:
    """A P DAQP cannot factor (indefinite, no proximal term): the same exit flag as a fresh
    solve, the workspace freed; the next program is solved as fresh."""
    rng = np.random.default_rng(3)
    kept = daqp_native.KeptWorkspace().words
    good = _program(rng, 12, 6)
    assert _same(_kept(good, kept, compiled), _fresh(good))
    bad = {**good, "h": -np.eye(12), "settings": SETTINGS}
    got, expected = _kept(bad, kept, compiled), _fresh(bad)
    assert got[0] == expected[0] < 0
    assert kept[daqp_native.KEPT_READY] == 0
    assert _same(_kept(good, kept, compiled), _fresh(good))


def test_a_buffer_without_room_is_a_fresh_solve_and_bounds_take_one_too() -> None:
    """Fewer than KEPT_WORDS words, or a program with simple bounds: `quadprog` itself (the
    buffer untouched)."""
    rng = np.random.default_rng(5)
    program = _program(rng, 12, 6)
    short = np.zeros(daqp_native.KEPT_WORDS - 1, dtype=np.int64)
    assert _same(_kept(program, short, False), _fresh(program))
    assert not short.any()
    bounded = {
        **program,
        "upper": np.concatenate([np.full(12, 5.0), program["upper"]]),
        "lower": np.concatenate([np.full(12, -5.0), program["lower"]]),
        "sense": np.concatenate([np.zeros(12, dtype=np.int32), program["sense"]]),
    }
    kept = daqp_native.KeptWorkspace().words
    assert _same(_kept(bounded, kept, False), _fresh(bounded))
    assert kept[daqp_native.KEPT_READY] == 0


@pytest.mark.parametrize("compiled", ROUTES)
def test_a_soft_row_is_solved_fresh_and_leaves_the_kept_workspace_as_it_was(
    compiled: bool,
) -> None:
    """DAQP sizes its arrays by the soft rows at its set-up: a program of the kept size with a
    soft row is a fresh solve (the bits of `daqp.solve`), the kept workspace untouched."""
    rng = np.random.default_rng(8)
    kept = daqp_native.KeptWorkspace().words
    plain = _program(rng, 12, 6)
    assert _same(_kept(plain, kept, compiled), _fresh(plain))
    before = kept.copy()
    soft = {**plain, "sense": plain["sense"].copy()}
    soft["sense"][-3:] = 8  # three soft inequality rows
    assert _same(_kept(soft, kept, compiled), _fresh(soft))
    assert np.array_equal(kept, before)
    assert _same(_kept(plain, kept, compiled), _fresh(plain))


def test_a_kept_workspace_is_not_freed_under_a_thread_at_the_interpreters_exit() -> None:
    """Its finalizer runs when the owner goes, not at exit (a daemon thread may be solving)."""
    import weakref

    owner = daqp_native.KeptWorkspace()
    finalizers = [
        finalize
        for finalize in list(weakref.finalize._registry)  # type: ignore[attr-defined]
        if (finalize.peek() or (None,))[0] is owner
    ]
    assert len(finalizers) == 1 and finalizers[0].atexit is False


def test_misfit_arrays_are_refused_before_the_kept_workspace_is_touched() -> None:
    rng = np.random.default_rng(6)
    program = _program(rng, 12, 6)
    kept = daqp_native.KeptWorkspace().words
    x, lam = np.zeros(12), np.zeros(11)  # λ shorter than m = 12
    with pytest.raises(ValueError, match="do not fit"):
        daqp_native.quadprog_kept(
            program["h"], program["f"], program["a"], program["upper"], program["lower"],
            program["sense"].copy(), daqp_native.settings_buffer(), x, lam,
            np.zeros(daqp_native.STRUCT_WORDS, dtype=np.int64), kept,
        )  # fmt: skip
    assert not kept.any()


@pytest.mark.parametrize("compiled", ROUTES)
def test_threads_in_their_own_workspaces_give_the_same_bits(compiled: bool) -> None:
    """Four threads, each with its own kept workspace, solving at once."""
    programs = [_program(np.random.default_rng(40 + k), 12, 12) for k in range(24)]
    expected = [_fresh(program) for program in programs]
    failures: list[str] = []
    _kept_entry(compiled)  # installed before the threads start

    def work(offset: int) -> None:
        kept = daqp_native.KeptWorkspace().words
        try:
            for turn in range(48):
                k = (turn + offset) % len(programs)
                if not _same(_kept(programs[k], kept, compiled), expected[k]):
                    failures.append(f"thread {offset}, program {k}")
        except Exception as error:  # noqa: BLE001 - reported below
            failures.append(repr(error))

    threads = [threading.Thread(target=work, args=(offset,)) for offset in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert failures == []


def test_each_thread_has_its_own_cross_check_workspace() -> None:
    """`daqp_._native_buffers` gives each thread its own words, with room for a kept
    workspace after the cross-check's scratch."""
    found: dict[int, int] = {}
    together = threading.Barrier(3)  # all alive at once: no buffer freed and handed on

    def look(wait: bool = True) -> None:
        _, native = daqp_._native_buffers()
        assert native.shape[0] == daqp_native.NATIVE_WORDS + daqp_native.KEPT_WORDS
        found[threading.get_ident()] = native.ctypes.data
        if wait:
            together.wait(timeout=30)

    look(wait=False)
    threads = [threading.Thread(target=look) for _ in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert len(found) == 4 and len(set(found.values())) == 4
