"""``allocsvc solve FILE.npz --out OUT.npz``: columnar batches (DESIGN.md §4) on the batched kernel.

Input arrays: ``grapple_positions`` (K, n, 3) and ``com`` (K, 3) in task coordinates [m],
``required_wrench`` (K, 6) at the CoM in task axes [N, N m], optional ``cost_diagonal``
(K, n, 6) in task axes (identity when absent). Output arrays: ``wrenches`` (K, n, 6) — arm on
load at grapple origin, task axes, in solve's convention — and ``residual`` (K,) = max|B·φ − h|.
Like the JSON CLI, no cross-check runs: the residual is reported instead.

Only numpy and the kernel are imported on this path (no solvers, no codec), so process start
stays a small part of the end-to-end time.
"""

from __future__ import annotations

import io
import sys
from typing import Any, BinaryIO

import numpy as np

NPZ_MAGIC = b"PK\x03\x04"
"""The first bytes of a zip archive, hence of every ``.npz``."""

INPUT_ARRAYS: tuple[str, ...] = ("grapple_positions", "com", "required_wrench", "cost_diagonal")
REQUIRED_ARRAYS: tuple[str, ...] = INPUT_ARRAYS[:3]

ENGINE = "auto-process"
"""One batch per process: the numpy fallback below ≈ 2·10⁶ problems, where numba's start-up
(import and cache load, ≈ 0.6 s) would cost more than it saves (`allocsvc.core.batched`)."""

PROGRESS_MIN_PROBLEMS = 1_000_000
"""Batches at least this large show a progress bar on stderr (when it is a terminal)."""


class ColumnarError(ValueError):
    """An input that cannot be served; `array` names the offending array (wire ``path``)."""

    def __init__(self, message: str, array: str | None = None) -> None:
        super().__init__(message)
        self.array = array

    def to_wire(self) -> dict[str, Any]:
        """The ``{"error": {...}}`` object written to stderr."""
        body: dict[str, Any] = {"code": "invalid_request", "message": str(self)}
        if self.array is not None:
            body["path"] = "/" + self.array
        return {"error": body}


def is_npz(path: str, head: bytes | None = None) -> bool:
    """True for a ``.npz`` name, or for content that starts with the zip magic."""
    if path.lower().endswith(".npz"):
        return True
    return head is not None and head.startswith(NPZ_MAGIC)


def load_arrays(source: str | bytes) -> dict[str, np.ndarray]:
    """The input arrays of a ``.npz`` file name or its bytes.

    Raises
    ------
    ColumnarError
        If it is not a readable ``.npz``, lacks a required array or has an unknown one.
    """
    try:
        archive = np.load(io.BytesIO(source) if isinstance(source, bytes) else source)
    except (OSError, ValueError) as exc:
        raise ColumnarError(f"cannot read the .npz input: {exc}") from None
    if not hasattr(archive, "files"):
        raise ColumnarError("the input is a single .npy array, not a .npz archive")
    with archive:
        unknown = sorted(set(archive.files) - set(INPUT_ARRAYS))
        if unknown:
            raise ColumnarError(
                f"unknown array(s) {', '.join(unknown)}; expected {', '.join(INPUT_ARRAYS)}",
                unknown[0],
            )
        missing = [name for name in REQUIRED_ARRAYS if name not in archive.files]
        if missing:
            raise ColumnarError(f"missing required array(s) {', '.join(missing)}", missing[0])
        return {name: archive[name] for name in archive.files}


def _array_named(message: str) -> str | None:
    return next((name for name in INPUT_ARRAYS if message.startswith(name)), None)


def solve_arrays(
    arrays: dict[str, np.ndarray], show_progress: bool | None = None, engine: str = "auto"
) -> tuple[np.ndarray, np.ndarray]:
    """Wrenches (K, n, 6) and residuals (K,) of the arrays of a columnar batch.

    Raises
    ------
    ColumnarError
        For a wrong shape or dtype, a non-positive cost, or a non-finite input (naming the array
        and the first bad problem).
    """
    from ..core.batched import DEFAULT_CHUNK, check_batch, solve_batch

    kernel_engine = ENGINE if engine == "auto" else engine

    for name, array in arrays.items():
        if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
            raise ColumnarError(f"{name} must hold real numbers, not {array.dtype}", name)
    try:
        pos, com, h, cost = check_batch(
            arrays["grapple_positions"],
            arrays["com"],
            arrays["required_wrench"],
            arrays.get("cost_diagonal"),
        )
    except ValueError as exc:
        raise ColumnarError(str(exc), _array_named(str(exc))) from None
    k = pos.shape[0]
    if show_progress is None:
        show_progress = k >= PROGRESS_MIN_PROBLEMS
    if show_progress:
        from tqdm import tqdm

        with tqdm(total=k, unit="problem", unit_scale=True, file=sys.stderr, disable=None) as bar:
            wrenches, residual = solve_batch(
                pos, com, h, cost, chunk=DEFAULT_CHUNK, progress=bar.update, engine=kernel_engine
            )
    else:
        wrenches, residual = solve_batch(pos, com, h, cost, engine=kernel_engine)
    # A non-finite input makes its residual non-finite: checking (K,) values, not every input.
    bad = np.flatnonzero(~np.isfinite(residual))
    if bad.size:
        index = int(bad[0])
        named = [("grapple_positions", pos), ("com", com), ("required_wrench", h)]
        if cost is not None:
            named.append(("cost_diagonal", cost))
        culprit = next((name for name, a in named if not np.all(np.isfinite(a[index]))), None)
        what = "is not finite" if culprit else "gives a singular system"
        raise ColumnarError(f"problem {index}: {culprit or 'the input'} {what}", culprit)
    return wrenches, residual


def run_npz(
    source: str | bytes, out_path: str | None, stdout: BinaryIO, engine: str = "auto"
) -> int:
    """Solve a columnar batch and write ``wrenches`` and ``residual`` to `out_path`.

    Returns the exit code: 0 served, 1 not served (a JSON error on stderr).
    """
    import orjson

    try:
        if out_path is None:
            raise ColumnarError("a .npz input needs --out FILE.npz (or --out - for stdout)")
        wrenches, residual = solve_arrays(load_arrays(source), engine=engine)
        if out_path == "-":
            buffer = io.BytesIO()
            np.savez(buffer, wrenches=wrenches, residual=residual)
            stdout.write(buffer.getvalue())
            stdout.flush()
        else:
            with open(out_path, "wb") as handle:  # a handle: savez would append ".npz"
                np.savez(handle, wrenches=wrenches, residual=residual)
    except ColumnarError as error:
        sys.stderr.write(orjson.dumps(error.to_wire()).decode() + "\n")
        return 1
    except ValueError as exc:  # e.g. --engine numba without numba
        message = {"error": {"code": "invalid_request", "message": str(exc)}}
        sys.stderr.write(orjson.dumps(message).decode() + "\n")
        return 1
    except OSError as exc:
        message = {"error": {"code": "invalid_request", "message": f"cannot write: {exc}"}}
        sys.stderr.write(orjson.dumps(message).decode() + "\n")
        return 1
    return 0


def main(argv: list[str] | None = None) -> int:
    """``python -m allocsvc.cli.columnar IN.npz OUT.npz``: the same path without the other CLI
    subcommands' imports (the full ``allocsvc`` parser imports every subcommand's module)."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        sys.stderr.write("usage: python -m allocsvc.cli.columnar IN.npz OUT.npz|-\n")
        return 1
    return run_npz(args[0], args[1], sys.stdout.buffer)


if __name__ == "__main__":
    sys.exit(main())
