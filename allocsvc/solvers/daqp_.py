"""DAQP called directly: the registry's ``daqp`` backend and the stream cache's QP session.

Through qpsolvers most of a small solve's time was conversion and checks, not DAQP itself
(figures in docs/performance.md). `DaqpBackend` (the registry entry, hence the default cross-check
solver) builds the constraint stack per call; `DaqpSession` (the stream cache) builds it once
per structure and reuses it (see benchmarks/limits.py).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

import daqp
import numpy as np
from numpy.typing import NDArray

from ..kernels import requests
from ..kernels.programs import positive_definite
from ..kernels.request_rows import ARM_OUT_FIELDS, OUT_FIELDS
from . import daqp_native
from .quadratic_program import EqualityBatch, QuadraticProgram
from .solution import Duals, QPSolution

Array = NDArray[np.float64]

NAME = "daqp"

DAQP_INFINITY = 1e30
"""DAQP's stand-in for an absent lower bound."""

SETTINGS = {"primal_tol": 1e-10}
"""DAQP's default primal tolerance (1e-6) lets an inactive row be violated by up to 1e-6 before
it joins the working set; the limits path promises 1e-7 relative, so tighten it."""

SINGULAR_EPS_PROX = 1e-6
"""Proximal-point regularisation for a singular P (the least-squares stage, P = 2BᵀB): DAQP
then iterates to an exact minimiser of the singular problem. Measured on 20 random limited
problems: the closest wrench to ≤ 4e-9 relative in ≤ 2 outer iterations (1e-8 and 1e-4 were no
better; the automatic choice took up to 22 iterations)."""

SINGULAR_ETA_PROX = 1e-9
"""Stopping tolerance of those proximal-point iterations. DAQP's default (1e-6) stops them while
the multipliers are still ≈ 1e-7 off: the answer then misses the optimality certificate's 1e-9
stationarity, so the closest wrench fell back to Clarabel, and a cross-check by DAQP of a
least-squares answer came out ``cross_check_failed`` (docs/testing.md has the figures)."""

SINGULAR_SETTINGS = {**SETTINGS, "eps_prox": SINGULAR_EPS_PROX, "eta_prox": SINGULAR_ETA_PROX}
"""The settings for a P that is positive semidefinite only."""

EQUALITY_SENSE = 5
"""DAQP's sense flag for an equality row."""


_equality_settings: list[NDArray[np.int64]] = []
_native_scratch = threading.local()
_native_kernel: list[Callable[..., None]] = []
_solve_and_cross_check: list[Callable[..., bool]] = []
"""`daqp_native`'s compiled cross-check, once installed (looked up once)."""


def _native_buffers() -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """`SETTINGS` and `SINGULAR_SETTINGS` as DAQPSettings (built once) and this thread's
    scratch of `daqp_native.equality_batch_cross_check`, a kept DAQP workspace in it."""
    if not _equality_settings:
        _equality_settings.append(daqp_native.equality_settings(SETTINGS, SINGULAR_SETTINGS))
    native = getattr(_native_scratch, "words", None)
    if native is None:  # with this thread's kept workspace (freed with its local storage)
        _native_scratch.kept = daqp_native.KeptWorkspace(daqp_native.NATIVE_WORDS)
        native = _native_scratch.words = _native_scratch.kept.words
    return _equality_settings[0], native


_EQUALITY_SENSES = {m: np.full(m, EQUALITY_SENSE, dtype=np.int32) for m in range(1, 13)}
"""Sense arrays of m equality rows, shared (DAQP takes them as writable memory, never writes)."""


class DaqpSession:
    """DAQP with the stacked rows [A; G], their senses and bounds prepared once.

    Only q, b and h are read from later programs; P, A and G must be those of the first. A
    singular P (positive semidefinite only) is solved by proximal-point iterations.
    Holds no solver state between calls, so it is safe to share, but it is cheap enough that
    the cache keeps one per structure anyway.
    """

    def __init__(self, program: QuadraticProgram) -> None:
        if program.has_cones:
            raise ValueError("DAQP takes no second-order cones")
        n = program.P.shape[0]
        rows = []
        n_eq = 0
        if program.A is not None and program.A.shape[0]:
            rows.append(program.A)
            n_eq = program.A.shape[0]
        n_in = 0
        if program.G is not None and program.G.shape[0]:
            rows.append(program.G)
            n_in = program.G.shape[0]
        self._lb = None if program.lb is None else np.asarray(program.lb, float)
        self._ub = None if program.ub is None else np.asarray(program.ub, float)
        self.n_bounds = n if (self._lb is not None or self._ub is not None) else 0
        self._H = np.ascontiguousarray(program.P, dtype=float)
        stacked = rows[0] if len(rows) == 1 else np.vstack(rows) if rows else np.zeros((0, n))
        self._A = np.ascontiguousarray(stacked, dtype=float)
        self.n_eq, self.n_in = n_eq, n_in
        sense = np.zeros(self.n_bounds + n_eq + n_in, dtype=np.int32)
        sense[self.n_bounds : self.n_bounds + n_eq] = EQUALITY_SENSE
        self._sense = sense
        self._settings = SETTINGS if positive_definite(self._H) else SINGULAR_SETTINGS
        self._fixed_bounds: Array | None = None
        if self.n_bounds:
            self._fixed_bounds = np.empty((2, self.n_bounds))
            self._fixed_bounds[0] = (
                DAQP_INFINITY if self._ub is None else np.minimum(self._ub, DAQP_INFINITY)
            )
            self._fixed_bounds[1] = (
                -DAQP_INFINITY if self._lb is None else np.maximum(self._lb, -DAQP_INFINITY)
            )

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Solve with `program`'s q, b and h (the structure of the first program)."""
        start = time.perf_counter()
        if self.n_bounds or self.n_in:
            upper = np.empty(self.n_bounds + self.n_eq + self.n_in)
            lower = np.empty_like(upper)
            k = self.n_bounds
            if k and self._fixed_bounds is not None:
                upper[:k] = self._fixed_bounds[0]
                lower[:k] = self._fixed_bounds[1]
            if self.n_eq and program.b is not None:
                upper[k : k + self.n_eq] = program.b
                lower[k : k + self.n_eq] = program.b
            k += self.n_eq
            if self.n_in and program.h is not None:
                upper[k:] = program.h
                lower[k:] = -DAQP_INFINITY
        else:  # equalities only: both sides are b
            upper = np.ascontiguousarray(program.b, dtype=float)
            lower = upper.copy()
        try:
            x, _, exitflag, info = daqp.solve(
                self._H,
                np.ascontiguousarray(program.q, dtype=float),
                self._A,
                upper,
                lower,
                self._sense,
                **self._settings,
            )
        except Exception as exc:  # noqa: BLE001 — report, never raise
            return QPSolution(
                NAME, None, False, f"raised {type(exc).__name__}", time.perf_counter() - start
            )
        elapsed = time.perf_counter() - start
        found = exitflag in (1, 2) and bool(np.isfinite(x).all())
        return QPSolution(
            NAME,
            x if found else None,
            found,
            f"exitflag {exitflag}",
            elapsed,
            infeasible=exitflag == -1,
            duals=self._duals(info) if found else None,
        )

    def _duals(self, info: object) -> Duals | None:
        """DAQP's λ (bounds first, then the rows; > 0 on an upper, < 0 on a lower side)."""
        lam = info.get("lam") if isinstance(info, dict) else None
        if lam is None:
            return None
        lam = np.asarray(lam, dtype=float)
        k, n_eq = self.n_bounds, self.n_eq
        return Duals(
            equality=lam[k : k + n_eq] if n_eq else None,
            inequality=lam[k + n_eq :] if self.n_in else None,
            bounds=lam[:k] if k else None,
        )


class DaqpBackend:
    """The registry's ``daqp``: one `DaqpSession` per program (no cones)."""

    name = NAME
    supports_cones = False
    _native_route: bool | None = None
    """Whether `solve_equality_batch` calls DAQP's C library (decided on first use)."""

    def solve_equalities(
        self, p: Array, q: Array, a: Array, b: Array, definite: bool | None = None
    ) -> tuple[Array | None, Array | None, str]:
        """min ½xᵀPx + qᵀx s.t. Ax = b from C-contiguous arrays, no objects built (the route
        `solvers.solve_program` takes for programs with equalities only).

        Parameters
        ----------
        definite
            Whether P has a Cholesky factor, when the caller has factored it already (the
            batch kernel of the cross-check does); None: checked here.

        Returns
        -------
        x, y, status
            x and the multipliers of A (DAQP's λ), both None when DAQP found nothing.
        """
        if definite is None:
            definite = positive_definite(p)
        settings = SETTINGS if definite else SINGULAR_SETTINGS
        sense = _EQUALITY_SENSES.get(a.shape[0])
        if sense is None:
            sense = np.full(a.shape[0], EQUALITY_SENSE, dtype=np.int32)
        try:
            x, _, exitflag, info = daqp.solve(p, q, a, b, b.copy(), sense, **settings)
        except Exception as exc:  # noqa: BLE001 — report, never raise
            return None, None, f"raised {type(exc).__name__}"
        if exitflag not in (1, 2):
            return None, None, f"exitflag {exitflag}"
        lam = info.get("lam") if isinstance(info, dict) else None
        return (
            x,
            None if lam is None else np.ascontiguousarray(lam, dtype=float),
            f"exitflag {exitflag}",
        )

    def solve_equality_batch(
        self,
        batch: EqualityBatch,
        layout: NDArray[np.int64],
        work: Array,
        tolerance: float,
        variables: int,
    ) -> bool:
        """The cross-check of a gathered group in one compiled call, DAQP's C library called
        from it (`daqp_native.equality_batch_cross_check`): the same programs, settings and
        answers as `solve_equalities` on each, into `work` (`program_rows`' batch layout).

        Returns
        -------
        bool
            False when it did not run: DAQP's C API is not usable here (the layout guard), or
            a subclass changes `solve_equalities` (its answers must go through it); the
            caller then solves each program with `solve_equalities`.
        """
        native_route = self._native_route
        if native_route is None:
            native_route = self._native_route = (
                type(self).solve_equalities is DaqpBackend.solve_equalities
                and daqp_native.available()
            )
        if not native_route:
            return False
        settings, native = _native_buffers()
        kernel = _native_kernel[0] if _native_kernel else None
        if kernel is None:
            kernel = daqp_native.kernel("equality_batch_cross_check", variables=variables)
            if daqp_native.installed():
                _native_kernel.append(kernel)
        kernel(
            batch.arms, batch.arm_out, batch.loads, batch.summary, batch.arm_start,
            batch.positions, layout, work, settings, native, tolerance,
        )  # fmt: skip
        return True

    def solve_and_cross_check(
        self,
        loads: Array,
        arms: Array,
        arm_start: NDArray[np.int64],
        positions: NDArray[np.int64],
        layout: NDArray[np.int64],
        work: Array,
        tolerance: float,
        relative: float,
        verdicts: Array,
    ) -> tuple[Array, Array, bool] | None:
        """The request kernel's run and the cross-check of its requests `positions` in one
        compiled call (`daqp_native.solve_and_cross_check`): (arm outputs, summary, whether
        the cross-check ran, its verdicts then in `verdicts`).

        None when that call is not available — the compiled kernels not loaded yet in this
        process, DAQP's C API not usable, or a subclass that changes `solve_equalities` — and
        the caller runs the request kernel and `solve_equality_batch` apart.
        """
        parts = self.one_call_parts()
        if parts is None:
            return None
        kernel, settings, native = parts
        arm_out = np.empty((arms.shape[0], ARM_OUT_FIELDS))
        summary = np.empty((loads.shape[0], OUT_FIELDS))
        ran = kernel(
            loads, arms, arm_start, requests.PARAMETERS, arm_out, summary, positions, layout,
            work, settings, native, tolerance, relative, verdicts,
        )  # fmt: skip
        return arm_out, summary, ran

    def one_call_parts(
        self,
    ) -> tuple[Callable[..., bool], NDArray[np.int64], NDArray[np.int64]] | None:
        """What `solve_and_cross_check` calls: the compiled `daqp_native.solve_and_cross_check`,
        DAQP's settings and this thread's native scratch (a kept workspace in it), for a caller
        that calls it again and again on this thread (`solvers.solve.LoneCrossCheck`) with
        `solve_and_cross_check`'s arguments and ``requests.PARAMETERS``; None when
        `solve_and_cross_check` would return None now."""
        if type(self).solve_equalities is not DaqpBackend.solve_equalities:
            return None
        kernel = _solve_and_cross_check[0] if _solve_and_cross_check else None
        if kernel is None:
            if not (requests.ready() and daqp_native.installed() and daqp_native.available()):
                return None
            kernel = daqp_native.kernel("solve_and_cross_check", compiled=True)
            _solve_and_cross_check.append(kernel)
        settings, native = _native_buffers()
        return kernel, settings, native

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Solve the QP; a raised solver error becomes ``found=False``."""
        if program.has_cones:
            return QPSolution(NAME, None, False, "cones_unsupported", 0.0)
        return DaqpSession(program).solve(program)
