"""What the allocation layer takes and gives: `SolveOptions` in, `Allocation` out."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from ..core.distribution import Diagnostic
from ..solvers.cross_check import CrossCheck

Array = NDArray[np.float64]

Method = Literal["auto", "closed_form", "qp"]


@dataclass(frozen=True)
class SolveOptions:
    """How to solve (wire: ``options``).

    Attributes
    ----------
    method
        ``auto`` (closed form without limits, fast path then solver with them), ``closed_form``,
        or ``qp`` (always the solver).
    solver
        Backend for ``qp`` and for limits; None picks the fastest exact one installed.
    cross_check
        Re-solve with an independent solver and compare.
    cross_check_solver
        Backend for the cross-check; None picks the default (not the primary solver).
    strict
        Infeasible problems raise instead of returning status ``infeasible``.
    return_distribution
        Return D (6n × 6).
    on_infeasible
        ``report`` or ``least_squares`` (closest achievable wrench, with the remainder).
    """

    method: Method = "auto"
    solver: str | None = None
    cross_check: bool = False
    cross_check_solver: str | None = None
    strict: bool = False
    return_distribution: bool = False
    on_infeasible: Literal["report", "least_squares"] = "report"


@dataclass(frozen=True)
class Allocation:
    """The answer to one problem (wire: a ``solve`` reply without its envelope).

    Attributes
    ----------
    status
        ``optimal``, ``infeasible`` or ``cross_check_failed``.
    method
        ``closed_form`` or the backend's name.
    wrenches
        φ_i per arm, arm on load at grapple origin, task axes, shape (n, 6); NaN-free, or
        None when infeasible.
    """

    status: str
    method: str
    wrenches: Array | None
    required_wrench: Array
    cost: float | None
    residual: float | None
    cross_check: CrossCheck | None = None
    distribution: Array | None = None
    diagnostics: tuple[Diagnostic, ...] = field(default=())
    active_limits: tuple[tuple[str, ...], ...] | None = None
    unallocated_wrench: Array | None = None
