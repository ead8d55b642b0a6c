"""DAQP's C library called from compiled code (`allocsvc.solvers.daqp_native`).

The struct layout is this project's own reading of DAQP's headers; a wrong one corrupts memory.
So: on many programs (equalities only, bounds, inequalities, infeasible, singular P with
proximal iterations) the native call gives `daqp.solve`'s x, λ, exit flag and iteration count
bit for bit, compiled and interpreted; the layout guard refuses a layout it cannot confirm,
and the backend then keeps `daqp.solve`; and the cross-check in one compiled call gives the
same verdicts, to the bit, as the route around `daqp.solve`.
"""

from __future__ import annotations

import json
import logging
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import daqp
import numpy as np
import pytest

from allocsvc.kernels.batched import HAVE_NUMBA
from allocsvc.solvers import SOLVERS, daqp_, daqp_native
from allocsvc.solvers.cross_check import cross_check_batch
from allocsvc.solvers.daqp_ import SETTINGS, SINGULAR_SETTINGS, DaqpBackend
from allocsvc.solvers.solve import solve_equality_batch

from .test_cross_check_batch import _batch, _requests, _run

ROOT = Path(__file__).resolve().parents[2]
KINDS = ("equalities", "bounds", "inequalities", "infeasible", "singular")


def _program(rng: np.random.Generator, kind: str) -> dict[str, Any]:
    """A random program of `kind` in `daqp.solve`'s form (bounds first, then A's rows)."""
    n = int(rng.integers(1, 9))
    root = rng.normal(size=(n, n))
    h = root @ root.T + (0.0 if kind == "singular" else 0.5) * np.eye(n)
    if kind == "singular":
        h[:, -1] = h[-1, :] = 0.0  # one free direction: proximal iterations
    rows = int(rng.integers(1, 5))
    a = rng.normal(size=(rows, n))
    bounds = n if kind in ("bounds", "infeasible") else 0
    upper = rng.normal(size=bounds + rows) + 1.0
    lower = upper - rng.uniform(0.1, 2.0, size=bounds + rows)
    sense = np.zeros(bounds + rows, dtype=np.int32)
    if kind == "equalities":
        sense[:] = daqp_native.EQUALITY_SENSE
    elif kind != "inequalities":
        sense[bounds] = daqp_native.EQUALITY_SENSE
    if kind == "infeasible":  # x_0 ≤ −1 and x_0 ≥ +1
        upper[0], lower[0] = -1.0, -2.0
        a = np.vstack([a, np.eye(1, n)])
        upper, lower = np.append(upper, 2.0), np.append(lower, 1.0)
        sense = np.append(sense, np.int32(0)).astype(np.int32)
    lower[sense == daqp_native.EQUALITY_SENSE] = upper[sense == daqp_native.EQUALITY_SENSE]
    settings = SINGULAR_SETTINGS if kind == "singular" else SETTINGS
    return {
        "h": h, "f": rng.normal(size=n), "a": np.ascontiguousarray(a), "upper": upper,
        "lower": lower, "sense": sense, "settings": settings,
    }  # fmt: skip


def _quadprog(compiled: bool) -> Any:
    """The compiled entry itself (installed here: `kernel` would hand out the interpreted one
    until something installs the compiled ones), or the interpreted one."""
    if not compiled:
        return daqp_native.kernel("quadprog", compiled=False)
    daqp_native.install()
    return daqp_native._kernels.compiled["quadprog"]


def _native(program: dict[str, Any], compiled: bool) -> tuple[Any, ...]:
    n, m = program["h"].shape[0], program["upper"].shape[0]
    x, lam = np.full(n, np.nan), np.full(m, np.nan)
    structs = np.zeros(daqp_native.STRUCT_WORDS, dtype=np.int64)
    flag = _quadprog(compiled)(
        program["h"], program["f"], program["a"], program["upper"], program["lower"],
        program["sense"].copy(), daqp_native.settings_buffer(**program["settings"]), x, lam,
        structs,
    )  # fmt: skip
    return flag, daqp_native.result_iterations(structs), x, lam


def _wrapped(program: dict[str, Any]) -> tuple[Any, ...]:
    x, _, flag, info = daqp.solve(
        program["h"], program["f"], program["a"], program["upper"], program["lower"],
        program["sense"].copy(), **program["settings"],
    )  # fmt: skip
    return flag, info["iterations"], np.asarray(x), np.asarray(info["lam"])


@pytest.mark.parametrize("kind", KINDS)
def test_the_native_call_gives_daqp_solves_bits(kind: str) -> None:
    """x, λ, exit flag and iterations equal `daqp.solve`'s exactly (x and λ where DAQP found
    an answer: otherwise DAQP leaves them unwritten and `daqp.solve` returns uninitialised
    memory), compiled and interpreted, on 40 programs of each kind."""
    rng = np.random.default_rng(KINDS.index(kind))
    flags = set()
    for _ in range(40):
        program = _program(rng, kind)
        expected = _wrapped(program)
        flags.add(int(expected[0]))
        for compiled in (True, False) if HAVE_NUMBA else (False,):
            flag, iterations, x, lam = _native(program, compiled)
            assert (flag, iterations) == expected[:2]
            if flag in (1, 2):
                assert x.tobytes() == expected[2].tobytes()
                assert lam.tobytes() == expected[3].tobytes()
    if kind == "infeasible":
        assert flags == {-1}
    else:
        assert 1 in flags


_MISFITS = {
    "λ shorter than m": lambda p: {**p, "lam": p["lam"][:-1]},
    "H of another size": lambda p: {**p, "h": np.eye(p["h"].shape[0] + 1)},
    "A of other columns": lambda p: {**p, "a": np.ones((p["a"].shape[0], p["h"].shape[0] + 1))},
    "more rows of A than m": lambda p: {
        **p,
        "a": np.ones((p["upper"].shape[0] + 1, p["x"].shape[0])),
    },
    "more simple bounds than n": lambda p: {  # the program has n bounds: one more
        **p,
        "upper": np.append(p["upper"], 1.0),
        "lower": np.append(p["lower"], 0.0),
        "sense": np.append(p["sense"], np.int32(0)),
        "lam": np.append(p["lam"], np.nan),
    },
    "senses shorter than m": lambda p: {**p, "sense": p["sense"][:-1]},
    "a short struct buffer": lambda p: {**p, "structs": p["structs"][:-1]},
}
_INTERPRETED_MISFITS = {  # another dtype or order: a separate numba specialisation
    "H in float32": lambda p: {**p, "h": p["h"].astype(np.float32)},
    "H in Fortran order": lambda p: {**p, "h": np.asfortranarray(p["h"])},
    "senses in int64": lambda p: {**p, "sense": p["sense"].astype(np.int64)},
    "a strided x": lambda p: {**p, "x": np.zeros(2 * p["x"].shape[0])[::2]},
}


@pytest.mark.parametrize("misfit", [*_MISFITS, *_INTERPRETED_MISFITS])
def test_arrays_that_do_not_fit_are_refused_before_c_touches_them(misfit: str) -> None:
    """A size, item size or order C would read or write past: ValueError, compiled and
    interpreted, and the caller's arrays are left as they were."""
    program = _program(np.random.default_rng(5), "bounds")
    n, m = program["h"].shape[0], program["upper"].shape[0]
    assert n >= 2  # so that a Fortran-ordered H or a strided x is not contiguous
    arguments = {
        "h": program["h"], "f": program["f"], "a": program["a"], "upper": program["upper"],
        "lower": program["lower"], "sense": program["sense"].copy(),
        "settings": daqp_native.settings_buffer(), "x": np.full(n, np.nan),
        "lam": np.full(m, np.nan), "structs": np.zeros(daqp_native.STRUCT_WORDS, np.int64),
    }  # fmt: skip
    broken = {**_MISFITS, **_INTERPRETED_MISFITS}[misfit](arguments)
    before = (broken["x"].copy(), broken["lam"].copy())
    routes = (True, False) if HAVE_NUMBA and misfit in _MISFITS else (False,)
    for compiled in routes:
        with pytest.raises(ValueError, match="do not fit"):
            _quadprog(compiled)(*broken.values())
        assert broken["x"].tobytes() == before[0].tobytes()
        assert broken["lam"].tobytes() == before[1].tobytes()


def test_the_layout_guard_passes_for_the_installed_daqp() -> None:
    assert daqp_native.layout_problem() is None
    assert daqp_native.available()


@pytest.mark.parametrize("break_it", ["version", "defaults"])
def test_a_layout_the_guard_cannot_confirm_keeps_daqp_solve(
    break_it: str, monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    """Another daqp release, or defaults that do not read back as `daqp.solve`'s: the guard
    names the problem, the log says so once, and the backend's batch route declines (the
    cross-check then goes through `daqp.solve`, with the same verdicts)."""
    solved, arm_start = _run(_requests(3, 4))
    batch = _batch(solved, arm_start, [0, 1, 2, 3])
    native = cross_check_batch(batch, "daqp")
    if break_it == "version":
        monkeypatch.setattr(daqp_native, "SUPPORTED_VERSIONS", ("0.10.",))
    else:
        defaults = daqp_native._python_defaults()
        monkeypatch.setattr(daqp_native, "_python_defaults", lambda: {**defaults, "iter_limit": 99})
    problem = daqp_native.layout_problem()
    assert problem is not None and ("0.11" in problem or "iter_limit" in problem)
    monkeypatch.setattr(daqp_native, "_verdict", [])
    backend = DaqpBackend()
    monkeypatch.setitem(SOLVERS, "daqp", backend)
    with caplog.at_level(logging.WARNING, logger="allocsvc"):
        assert not daqp_native.available() and not daqp_native.available()
    assert sum("daqp.solve serves" in record.getMessage() for record in caplog.records) == 1
    layout, work = np.zeros(1, dtype=np.int64), np.zeros(1)
    assert not backend.solve_equality_batch(batch, layout, work, 1e-9, 6)
    assert cross_check_batch(batch, "daqp") == native


@pytest.mark.parametrize("seed", range(3))
def test_the_one_call_cross_check_is_the_route_around_daqp_solve(
    seed: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The same found flags, statuses, units and differences, to the bit, as building the
    programs, calling `daqp.solve` on each and measuring them in two further calls."""
    solved, arm_start = _run(_requests(20 + seed, 6))
    batch = _batch(solved, arm_start, [5, 0, 3, 1] if seed else list(range(6)))
    one_call = solve_equality_batch(batch, "daqp")
    assert all(one_call.found) and all(s == "exitflag 1" for s in one_call.statuses)
    monkeypatch.setattr(SOLVERS["daqp"], "_native_route", False)
    around = solve_equality_batch(batch, "daqp")
    assert one_call == around


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
def test_the_interpreted_one_call_cross_check_gives_the_same_bits(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    solved, arm_start = _run(_requests(31, 5))
    batch = _batch(solved, arm_start, list(range(5)))
    daqp_native.install()
    assert daqp_native._kernels.compiled
    compiled = solve_equality_batch(batch, "daqp")
    monkeypatch.setattr(daqp_native._kernels, "compiled", {})
    monkeypatch.setattr(daqp_native, "install", lambda: None)
    monkeypatch.setattr(daqp_, "_native_kernel", [])
    assert (
        daqp_native.kernel("equality_batch_cross_check")
        is daqp_native._kernels.interpreted["equality_batch_cross_check"]
    )
    interpreted = solve_equality_batch(batch, "daqp")
    assert compiled == interpreted


def test_an_uncertified_answer_of_the_one_call_route_is_no_agreement(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """The certificate decides in the one-call route too: with a tolerance no answer meets,
    nothing is found, each status says why, and no check agrees."""
    solved, arm_start = _run(_requests(7, 3))
    batch = _batch(solved, arm_start, [0, 1, 2])
    monkeypatch.setattr("allocsvc.solvers.solve.certificate_tolerance", lambda _: 1e-300)
    answers = solve_equality_batch(batch, "daqp")
    assert answers.found == [False] * 3
    assert all("not certified" in status for status in answers.statuses)
    assert all(np.isnan(d) for d in answers.differences)


def test_without_numba_the_one_call_cross_check_runs_interpreted() -> None:
    """``ALLOCSVC_NO_NUMBA=1``: the same source through ctypes, in a fresh process."""
    script = (
        "import json\n"
        "from allocsvc.codec.dispatch import handle_payload\n"
        "from allocsvc.codec.operations import OperationContext\n"
        "from allocsvc.solvers import daqp_native\n"
        "from tests.random_problems import random_request\n"
        "import numpy as np\n"
        "request = random_request(np.random.default_rng(2), 3, 'matrix', 'load')\n"
        "context = OperationContext(single=True, cross_check_single=True)\n"
        "reply = json.loads(handle_payload('solve', json.dumps(request).encode(), context).body)\n"
        "print(json.dumps([reply['status'], reply['cross_check']['agrees'],\n"
        "                  daqp_native.available(), daqp_native.installed()]))\n"
    )
    environment = {**os.environ, "ALLOCSVC_NO_NUMBA": "1"}
    environment["PYTHONPATH"] = os.pathsep.join(
        [str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]
    )
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, env=environment, capture_output=True,
        text=True, timeout=120, check=True,
    )  # fmt: skip
    assert json.loads(done.stdout.strip().splitlines()[-1]) == ["optimal", True, True, False]


def test_a_daqp_without_its_c_api_leaves_daqp_solve_serving(tmp_path: Path) -> None:
    """A ``daqp`` whose module is no shared library (another build): allocsvc still imports,
    the guard names the reason once, and the cross-check goes through ``daqp.solve``."""
    (tmp_path / "daqp.py").write_text(
        "import importlib.machinery, importlib.util, sys\n"
        f"path = [p for p in sys.path if p != {str(tmp_path)!r}]\n"
        "spec = importlib.machinery.PathFinder.find_spec('daqp', path)\n"
        "real = importlib.util.module_from_spec(spec)\n"
        "spec.loader.exec_module(real)\n"
        "solve = real.solve  # the real solver, from a module that is no shared library\n"
    )
    script = (
        "import json, logging\n"
        "logging.basicConfig(level=logging.WARNING)\n"
        "from allocsvc.codec.dispatch import handle_payload\n"
        "from allocsvc.codec.operations import OperationContext\n"
        "from allocsvc.solvers import daqp_native\n"
        "request = json.load(open('examples/box.json'))\n"
        "request.setdefault('options', {})['cross_check'] = True\n"
        "reply = json.loads(handle_payload('solve', json.dumps(request).encode(),\n"
        "                                  OperationContext()).body)\n"
        "print(json.dumps([reply['status'], reply['cross_check']['agrees'],\n"
        "                  daqp_native.available(), daqp_native.layout_problem()]))\n"
    )
    environment = {**os.environ, "ALLOCSVC_NO_NUMBA": "1"}
    environment["PYTHONPATH"] = os.pathsep.join(
        [str(tmp_path), str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])]
    )
    done = subprocess.run(
        [sys.executable, "-c", script], cwd=ROOT, env=environment, capture_output=True,
        text=True, timeout=120, check=True,
    )  # fmt: skip
    status, agrees, available, problem = json.loads(done.stdout.strip().splitlines()[-1])
    assert (status, agrees, available) == ("optimal", True, False)
    assert problem.startswith("daqp's C API is not reachable (OSError")
    assert done.stderr.count("daqp.solve serves") == 1
