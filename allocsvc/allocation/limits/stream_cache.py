"""The stream cache: what depends only on geometry, costs and limits, kept across requests.

A control loop sends the same grasp geometry, costs and limits again and again with a new h
(and perhaps a new commanded squeeze). Everything but h and φ_int is then the same, so it is
prepared once and looked up by the exact bytes of B_i, C_i and the limits:

- the closed form's D_i (eq. 24b) and the condition number of M — the fast path is one
  (n, 6, 6) × (6,) product and a slack check;
- the limit rows and cones, and the programs' matrices (P = 2C, B, G);
- solver setups: a Clarabel solver whose b and q are updated in place (symbolic analysis and
  equilibration kept), and a DAQP constraint stack.

Nothing on the wire changes: a hit answers exactly what a miss would (same program, same
solver). The cache is a bounded LRU, safe to share between the service's worker threads: the
table is guarded by one lock, and each solver session by its own, taken without waiting — a
thread that finds a session busy solves with a fresh solver instead of queueing.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from ...core.distribution import distribution_blocks, scaled_condition_number
from ...core.problem import AllocationProblem
from ...solvers.quadratic_program import QuadraticProgram
from ...solvers.solution import QPSolution
from .arm_limits import ArmLimits
from .constraints import LimitConstraints, limit_constraints
from .formulation import allocation_program

Array = NDArray[np.float64]

DEFAULT_CAPACITY = 256
"""Entries kept (one per distinct geometry + costs + limits). An n = 8 entry with its solver
sessions holds ≈ 100 kB, so the default bounds the cache at a few tens of MB."""


class Session(Protocol):
    """A solver prepared for one program structure."""

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Solve a program of the prepared structure."""
        ...


def _session_factory(solver: str) -> Callable[[QuadraticProgram], Session] | None:
    """The session class for `solver`, if it has one and it is installed."""
    try:
        if solver == "clarabel_socp":
            from ...solvers.clarabel_ import ClarabelSession

            return ClarabelSession
        if solver == "daqp":
            from ...solvers.daqp_ import DaqpSession

            return DaqpSession
    except ImportError:  # pragma: no cover — both are dependencies
        return None
    return None


@dataclass
class _Slot:
    session: Session
    lock: threading.Lock = field(default_factory=threading.Lock)


@dataclass
class PreparedProblem:
    """Everything about one problem that does not depend on h or φ_int.

    Attributes
    ----------
    grasp_blocks
        B_i, shape (n, 6, 6).
    cost_blocks
        C_i in task axes, shape (n, 6, 6).
    grasp
        B, shape (6, 6n).
    cost
        C, shape (6n, 6n).
    distribution_blocks
        D_i = C_i⁻¹ B_iᵀ M⁻¹, shape (n, 6, 6) (eq. 24b).
    condition_number
        Condition number of the Jacobi-scaled M.
    constraints
        The limits as rows and cones.
    template
        The allocation program with h = 0, φ_int = 0.
    """

    grasp_blocks: Array
    cost_blocks: Array
    grasp: Array
    cost: Array
    distribution_blocks: Array
    condition_number: float
    constraints: LimitConstraints
    template: QuadraticProgram
    _slots: dict[tuple[str, str], _Slot] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def needs_cones(self) -> bool:
        """True if the exact program has second-order cones."""
        return self.constraints.has_cones

    def closed_form(self, h: Array, internal_wrench: Array | None) -> Array:
        """φ* = D h + (I − D B) φ_int, shape (n, 6) [N, N m] (eq. 19b/24b, squeeze of §4)."""
        if internal_wrench is None:
            return np.asarray(self.distribution_blocks @ h, dtype=float)
        squeeze = internal_wrench.reshape(-1, 6)
        net = np.einsum("nij,nj->i", self.grasp_blocks, squeeze)
        return np.asarray(squeeze + self.distribution_blocks @ (h - net), dtype=float)

    def solve(self, kind: str, solver: str, program: QuadraticProgram) -> QPSolution | None:
        """Solve `program` (of structure `kind`) with the cached session of `solver`.

        Returns None when `solver` has no session type: the caller then uses the registry's
        backend. A session busy with another thread is not waited for: a private one answers.
        """
        key = (kind, solver)
        with self._lock:
            slot = self._slots.get(key)
        if slot is None:
            factory = _session_factory(solver)
            if factory is None:
                return None
            try:
                session = factory(program)
            except Exception:  # noqa: BLE001 — no session: solve uncached
                return None
            with self._lock:
                slot = self._slots.setdefault(key, _Slot(session))
        if not slot.lock.acquire(blocking=False):
            # Busy with another thread: a private session answers the same, just slower.
            factory = _session_factory(solver)
            return None if factory is None else factory(program).solve(program)
        try:
            return slot.session.solve(program)
        finally:
            slot.lock.release()


def prepare(problem: AllocationProblem) -> PreparedProblem:
    """Build the geometry-only part of a limited problem (what the cache stores)."""
    limits = problem.limits or ()
    grasp_blocks = np.asarray(problem.grasp_blocks, dtype=float)
    cost_blocks = np.asarray(problem.cost_blocks, dtype=float)
    d_blocks = distribution_blocks(grasp_blocks, cost_blocks)
    # M = Σ B_i C_i⁻¹ B_iᵀ (eq. 24a), for the ill-conditioning warning only.
    m = np.einsum(
        "nij,njk->ik", grasp_blocks, np.linalg.solve(cost_blocks, np.swapaxes(grasp_blocks, 1, 2))
    )
    constraints = limit_constraints(list(limits))
    grasp = problem.grasp
    cost = problem.cost
    return PreparedProblem(
        grasp_blocks=grasp_blocks,
        cost_blocks=cost_blocks,
        grasp=grasp,
        cost=cost,
        distribution_blocks=d_blocks,
        condition_number=scaled_condition_number(m),
        constraints=constraints,
        template=allocation_program(grasp, cost, constraints),
    )


def cache_key(problem: AllocationProblem) -> tuple[Any, ...]:
    """The exact bytes of everything `prepare` reads: B_i, C_i and every arm's limits."""
    limits = problem.limits or ()
    return (
        problem.grasp_blocks.shape,
        np.ascontiguousarray(problem.grasp_blocks, dtype=float).tobytes(),
        np.ascontiguousarray(problem.cost_blocks, dtype=float).tobytes(),
        tuple(b"" if lim is None else _fingerprint(lim) for lim in limits),
    )


def _fingerprint(limits: ArmLimits) -> bytes:
    return limits.fingerprint()


class StreamCache:
    """A bounded, thread-safe LRU of `PreparedProblem`s keyed by `cache_key`.

    Parameters
    ----------
    capacity
        Entries kept; 0 disables the cache (every call prepares afresh).
    """

    def __init__(self, capacity: int = DEFAULT_CAPACITY) -> None:
        self.capacity = capacity
        self._entries: OrderedDict[tuple[Any, ...], PreparedProblem] = OrderedDict()
        self._lock = threading.Lock()
        self.hits = 0
        self.misses = 0

    def get(self, problem: AllocationProblem) -> PreparedProblem:
        """The prepared problem for `problem`'s geometry, costs and limits (built on a miss)."""
        if self.capacity <= 0:
            with self._lock:
                self.misses += 1
            return prepare(problem)
        key = cache_key(problem)
        with self._lock:
            entry = self._entries.get(key)
            if entry is not None:
                self._entries.move_to_end(key)
                self.hits += 1
                return entry
            self.misses += 1
        entry = prepare(problem)  # outside the lock: other threads keep being served
        with self._lock:
            entry = self._entries.setdefault(key, entry)
            self._entries.move_to_end(key)
            while len(self._entries) > self.capacity:
                self._entries.popitem(last=False)
        return entry

    def clear(self) -> None:
        """Forget every entry and reset the counters."""
        with self._lock:
            self._entries.clear()
            self.hits = 0
            self.misses = 0

    def __len__(self) -> int:
        """Number of entries held."""
        with self._lock:
            return len(self._entries)


STREAM_CACHE = StreamCache()
"""The process-wide cache that `allocate_with_limits` uses by default."""
