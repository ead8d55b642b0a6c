"""One result type for every backend, with the dual multipliers its certificate is built from."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from ..kernels.program_rows import certificate_holds

Array = NDArray[np.float64]


@dataclass(frozen=True)
class Certificate:
    """What was measured, in the scaled program's units (each relative, see `certify`).

    Attributes
    ----------
    primal_infeasibility
        Largest constraint violation, relative to max(1, max|x|).
    stationarity
        max|∇ₓL|, relative to max(1, max|P x|, max|q|).
    gap
        |complementarity|, relative to max(1, |f(x)|).
    tolerance
        The bound each of the three must meet.
    """

    primal_infeasibility: float
    stationarity: float
    gap: float
    tolerance: float

    @property
    def ok(self) -> bool:
        """True if all three measures are within the tolerance (NaN fails)."""
        return Certificate.holds(
            self.primal_infeasibility, self.stationarity, self.gap, self.tolerance
        )

    @staticmethod
    def holds(
        primal_infeasibility: float, stationarity: float, gap: float, tolerance: float
    ) -> bool:
        """`ok` of the certificate these measures would make, without making it (the batch
        cross-check decides many before it builds one for a message)."""
        return bool(certificate_holds(primal_infeasibility, stationarity, gap, tolerance))

    def describe(self) -> str:
        """A short account for messages."""
        return (
            f"optimality not certified (primal {self.primal_infeasibility:.2g}, stationarity "
            f"{self.stationarity:.2g}, gap {self.gap:.2g}; tolerance {self.tolerance:.2g})"
        )


@dataclass(frozen=True)
class Duals:
    """Lagrange multipliers of a `QuadraticProgram`, in one convention for every backend.

    With them the stationarity condition of the program reads

        P x + q + Aᵀ y + Gᵀ z + z_bounds − Σ_k (a_k u_k,0 + M_kᵀ u_k,1:) = 0,

    where u_k is the multiplier of cone k, ‖M_k x + c_k‖ ≤ a_kᵀ x + d_k (the cone's slack is
    (a_kᵀx + d_k, M_k x + c_k) ∈ SOC; its multiplier lies in the same, self-dual, cone).

    Attributes
    ----------
    equality
        y, one per row of A (the certificate re-fits these: their sign convention differs).
    inequality
        z ≥ 0, one per row of G.
    bounds
        Signed box multipliers, one per variable: > 0 on an active upper bound, < 0 on an
        active lower bound (qpsolvers' ``z_box``).
    cones
        u_k per cone, each of length 1 + rows of M_k.
    """

    equality: Array | None = None
    inequality: Array | None = None
    bounds: Array | None = None
    cones: tuple[Array, ...] = field(default=())


@dataclass(frozen=True)
class QPSolution:
    """What a backend returns.

    Attributes
    ----------
    solver
        Registry name of the backend that produced it.
    x
        The primal solution, or None when none was found.
    found
        True only when the backend reports success *and* returned finite numbers (and, once
        through `solvers.solve_program`, when its optimality certificate holds).
    status
        The backend's own status word, for messages.
    solve_time_s
        Wall time of the backend call [s].
    infeasible
        The backend certified that no x satisfies the constraints.
    duals
        The multipliers, when the backend reports them (`solve_program` needs them to certify).
    certificate
        The optimality certificate `solve_program` measured, if it ran one.
    """

    solver: str
    x: Array | None
    found: bool
    status: str
    solve_time_s: float
    infeasible: bool = False
    duals: Duals | None = None
    certificate: Certificate | None = None
