"""The interface every solver backend implements."""

from __future__ import annotations

import importlib
from dataclasses import dataclass, field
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


@dataclass
class ImportedOnFirstSolve:
    """A backend whose module is imported on its first solve: for libraries whose import is
    slow (ProxQP's), so that a process that never calls them never pays for it.

    `name` and `supports_cones` are known without the import; the backend proper is
    ``getattr(importlib.import_module(module), attribute)()``. An import that fails is a
    solution with ``found=False`` (a backend never raises), tried again at the next solve.
    """

    name: str
    supports_cones: bool
    module: str
    attribute: str
    _backend: Backend | None = field(default=None, init=False, repr=False)

    def solve(self, program: QuadraticProgram) -> QPSolution:
        """Import the backend (the first time), then solve with it."""
        backend = self._backend
        if backend is None:
            try:
                backend = getattr(importlib.import_module(self.module), self.attribute)()
            except Exception as exc:  # noqa: BLE001 - found by find_spec, but does not import
                return QPSolution(self.name, None, False, f"raised {type(exc).__name__}", 0.0)
            self._backend = backend
        return backend.solve(program)
