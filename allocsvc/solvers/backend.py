"""The interface every solver backend implements."""

from __future__ import annotations

from typing import Protocol

from .quadratic_program import QuadraticProgram
from .solution import QPSolution


class Backend(Protocol):
    """A solver backend: a registry name, what it can take, and a solve call."""

    name: str
    supports_cones: bool

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Solve `program`; never raise for a numerical failure, report it in the solution."""
        ...
