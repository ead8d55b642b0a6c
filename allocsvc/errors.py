"""One exception root for allocsvc; each subclass maps to exactly one wire error code.

The wire's closed list of codes (docs/design.md §4) is `ERROR_CODES`. Exceptions carry the data that
explains them (a JSON Pointer `path` to the offending field, the batch `index`), so the codec can
turn them into ``{"error": {...}}`` without a traceback ever leaving the process.
"""

from __future__ import annotations

from typing import Any

ERROR_CODES: tuple[str, ...] = (
    "invalid_json",
    "invalid_request",
    "infeasible",
    "solver_failed",
    "too_large",
    "unsupported_version",
    "overloaded",
    "internal",
)


class AllocError(Exception):
    """Root of every error allocsvc raises on purpose.

    Parameters
    ----------
    message
        Human-readable explanation, safe to send over the wire (no payload echo, no traceback).
    path
        JSON Pointer (RFC 6901) to the offending field of the request, if one is to blame.
    """

    code: str = "internal"
    index: int | None = None
    """Index of the batch item the error belongs to, when read back by `error_from_wire`."""

    def __init__(self, message: str, path: str | None = None) -> None:
        super().__init__(message)
        self.message = message
        self.path = path

    def to_wire(self, index: int | None = None) -> dict[str, Any]:
        """Return the ``{"error": {...}}`` object of the wire contract."""
        body: dict[str, Any] = {"code": self.code, "message": self.message}
        if self.path is not None:
            body["path"] = self.path
        if index is not None:
            body["index"] = index
        return {"error": body}

    def at(self, prefix: str) -> AllocError:
        """Return this error with `prefix` (a JSON Pointer) prepended to its path."""
        self.path = prefix + (self.path or "")
        return self


class InvalidJson(AllocError):
    """The payload is not JSON at all."""

    code = "invalid_json"


class InvalidRequest(AllocError):
    """The payload is JSON but breaks the contract (schema or semantics such as SPD costs)."""

    code = "invalid_request"


class SolverNotFound(InvalidRequest):
    """A solver was named that is not installed or not known."""


class Infeasible(AllocError):
    """No wrench distribution satisfies B·φ = h together with the limits (strict mode only)."""

    code = "infeasible"


class OutOfRange(InvalidRequest):
    """A request valid by the schema whose numbers take the answer out of float64's range.

    Raised by the core without a path; the codec points it at the input to blame (`quantity`
    says which intermediate left the range: ``required_wrench``, ``wrenches``, ``cost``
    — the load's dynamics or the given h — or ``distribution`` — the arms' lever arms and
    costs, through M = B C⁻¹ Bᵀ).
    """

    def __init__(self, message: str, quantity: str, path: str | None = None) -> None:
        super().__init__(message, path)
        self.quantity = quantity


class SolverFailed(AllocError):
    """A numerical solver raised, returned no solution, or returned one that fails its checks."""

    code = "solver_failed"


class TooLarge(AllocError):
    """The payload exceeds a configured cap (bytes, arms, batch items, nesting depth)."""

    code = "too_large"


class UnsupportedVersion(AllocError):
    """The request's ``schema_version`` is newer than this service knows."""

    code = "unsupported_version"


class Overloaded(AllocError):
    """The service has as many queries waiting as it holds: it refuses this one at once instead of
    queueing it without bound. Nothing was computed; the same query may be sent again later."""

    code = "overloaded"


class InternalError(AllocError):
    """A bug: something raised that should not have. Logged in full, reported without detail."""

    code = "internal"


ERROR_CLASSES: dict[str, type[AllocError]] = {
    cls.code: cls
    for cls in (
        InvalidJson,
        InvalidRequest,
        Infeasible,
        SolverFailed,
        TooLarge,
        UnsupportedVersion,
        Overloaded,
        InternalError,
    )
}
"""Wire code → the exception class that stands for it (one class per code of `ERROR_CODES`)."""


def error_from_wire(obj: Any) -> AllocError:
    """The exception a wire error object stands for (the inverse of `AllocError.to_wire`).

    Parameters
    ----------
    obj
        ``{"error": {"code", "message", "path"?, "index"?}}`` or the inner object.

    Returns
    -------
    AllocError
        An instance of the class of its code (`ERROR_CLASSES`), carrying ``message``, ``path``
        and ``index``. A code outside the closed list (a newer service) gives a plain
        `AllocError` whose ``code`` is that code.
    """
    body = obj.get("error", obj) if isinstance(obj, dict) else {}
    if not isinstance(body, dict):
        body = {}
    code = str(body.get("code", "internal"))
    message = str(body.get("message", "error reply without a message"))
    path = body.get("path")
    cls = ERROR_CLASSES.get(code, AllocError)
    error = cls(message, path if isinstance(path, str) else None)
    if cls is AllocError:
        error.code = code
    index = body.get("index")
    if isinstance(index, int) and not isinstance(index, bool):
        error.index = index
    return error
