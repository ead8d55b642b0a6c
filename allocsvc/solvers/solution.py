"""One result type for every backend."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]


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
        True only when the backend reports success *and* returned finite numbers.
    status
        The backend's own status word, for messages.
    solve_time_s
        Wall time of the backend call [s].
    """

    solver: str
    x: Array | None
    found: bool
    status: str
    solve_time_s: float
    infeasible: bool = False
