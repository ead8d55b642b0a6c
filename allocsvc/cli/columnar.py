"""``allocsvc solve FILE.npz --out OUT.npz``: columnar batches (docs/design.md §4).

Input arrays: ``grapple_positions`` (K, n, 3) and ``com`` (K, 3) in task coordinates [m],
``required_wrench`` (K, 6) at the CoM in task axes [N, N m], optional ``cost_diagonal``
(K, n, 6) in task axes (identity when absent). Output arrays: ``wrenches`` (K, n, 6) — arm on
load at grapple origin, task axes, in solve's convention — and ``residual`` (K,) = max|B·φ − h|.
Like the JSON CLI, no cross-check runs: the residual is reported instead.

Only numpy and the kernel are imported on this path (no solvers, no JSON codec, no orjson or
tqdm unless an error or a terminal needs them), and ``allocsvc solve IN.npz --out OUT`` comes
here before the full parser (`run_npz_argv`). Where the time goes (K = 10⁶, n = 2, diagonal
costs: 216 MB in, 104 MB out; `allocsvc bench` rows 15–18, figures in docs/performance.md):

- reading: the members are mapped, not copied (`allocsvc.codec.npz`);
- solving: the numpy fallback forked over every core (`allocsvc.cli.fork_pool`), numba for
  the largest batches;
- writing: an own zip writer, CRC-32 on every core (`allocsvc.codec.npz`). An existing output
  file is overwritten in place, then cut to length: truncating it to zero first makes ext4
  flush the new data on close (``auto_da_alloc``), a cost of its own;
- exiting: the lean entry (``python -m allocsvc.cli.columnar``) leaves through ``os._exit``;
  ``gc.freeze()`` before the fork spares the others the final collection.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Sequence
from typing import Any, BinaryIO

import numpy as np

from ..codec.columnar import blame_non_finite, checked_arrays, problem_status
from ..codec.npz import ColumnarError, array_named, is_npz, read_npz, write_npz
from .fork_pool import shared_empty, solve_numpy_forked

ENGINE = "auto-process"
"""One batch per process: the numpy fallback below `NUMBA_MIN_PROBLEMS_PER_PROCESS` problems,
where numba's start-up (import and cache load) would cost more than it saves
(`allocsvc.kernels.batched`)."""

ENGINES: tuple[str, ...] = ("auto", "numba", "numpy")
"""The ``--engine`` choices."""

PROGRESS_MIN_PROBLEMS = 1_000_000
"""Batches at least this large show a progress bar on stderr (when it is a terminal)."""


def _for_kernel(array: np.ndarray) -> np.ndarray:
    """`array`, copied if unaligned or read-only: numba compiles those as other signatures."""
    if array.flags.aligned and array.flags.writeable:
        return array
    copy = shared_empty(array.shape)
    copy[...] = array
    return copy


def solve_arrays(
    arrays: dict[str, np.ndarray], show_progress: bool | None = None, engine: str = "auto"
) -> tuple[np.ndarray, np.ndarray]:
    """Wrenches (K, n, 6) and residuals (K,) of the arrays of a columnar batch.

    Parameters
    ----------
    arrays
        The input arrays by name (see the module docstring; positions [m], wrenches [N, N m]).
    show_progress
        Progress bar on stderr; None: for at least `PROGRESS_MIN_PROBLEMS` problems when stderr
        is a terminal.
    engine
        ``auto`` (`ENGINE`: numpy on every core, numba for the largest batches), ``numba`` or
        ``numpy``.

    Returns
    -------
    wrenches, residual
        φ (K, n, 6), arm on load at grapple origin, task axes [N, N m]; max|B·φ − h| (K,).

    Raises
    ------
    ColumnarError
        For a wrong shape or dtype, a non-positive cost, or a non-finite input (naming the array
        and the first bad problem).
    ValueError
        For an unknown engine, or ``numba`` when numba is not available.
    """
    # Shapes here; the costs' signs in the solve, slice by slice (on every core, forked).
    pos, com, h, cost = checked_arrays(arrays, check_costs=False)
    return _solve_checked(pos, com, h, cost, show_progress, engine)


def _solve_checked(
    pos: np.ndarray,
    com: np.ndarray,
    h: np.ndarray,
    cost: np.ndarray | None,
    show_progress: bool | None,
    engine: str,
) -> tuple[np.ndarray, np.ndarray]:
    """`solve_arrays` on arrays `checked_arrays` has passed."""
    from ..kernels.batched import DEFAULT_CHUNK, solve_batch, uses_numba

    kernel_engine = ENGINE if engine == "auto" else engine
    k = pos.shape[0]
    numba = uses_numba(kernel_engine, k)
    if show_progress is None:
        show_progress = k >= PROGRESS_MIN_PROBLEMS and sys.stderr.isatty()
    bar = None
    if show_progress:
        from tqdm import tqdm

        bar = tqdm(total=k, unit="problem", unit_scale=True, file=sys.stderr)
    progress = None if bar is None else bar.update
    try:
        if numba:
            wrenches, residual = solve_batch(
                _for_kernel(pos),
                _for_kernel(com),
                _for_kernel(h),
                None if cost is None else _for_kernel(cost),
                out=shared_empty((k, pos.shape[1], 6)),
                residual=shared_empty((k,)),
                chunk=None if progress is None else DEFAULT_CHUNK,
                progress=progress,
                engine=kernel_engine,
            )
        else:
            wrenches, residual = solve_numpy_forked(pos, com, h, cost, progress)
    except ValueError as exc:  # a cost entry not > 0
        raise ColumnarError(str(exc), array_named(str(exc))) from None
    finally:
        if bar is not None:
            bar.close()
    blame_non_finite(pos, com, h, cost, residual)
    return wrenches, residual


def _open_output(path: str) -> BinaryIO:
    """`path` for writing, created if missing but not truncated (`run_npz` cuts it to length).

    Truncating a file to zero and rewriting it makes ext4 flush it on close (``auto_da_alloc``,
    which guards against the replace-by-truncate pattern), a wait this path does not need.
    """
    flags = os.O_WRONLY | os.O_CREAT | getattr(os, "O_BINARY", 0)
    return open(os.open(path, flags, 0o666), "wb")


def run_npz(
    source: str | bytes, out_path: str | None, stdout: BinaryIO, engine: str = "auto"
) -> int:
    """Solve a columnar batch and write ``wrenches`` and ``residual`` to `out_path`.

    Returns the exit code: 0 served, 1 not served (a JSON error on stderr).
    """
    try:
        if out_path is None:
            raise ColumnarError("a .npz input needs --out FILE.npz (or --out - for stdout)")
        pos, com, h, cost = checked_arrays(read_npz(source), check_costs=False)
        wrenches, residual = _solve_checked(pos, com, h, cost, None, engine)
        outputs = {
            "wrenches": wrenches,
            "residual": residual,
            "status": problem_status(h, residual),
        }
        if out_path == "-":
            write_npz(stdout, outputs)
            stdout.flush()
        else:
            with _open_output(out_path) as handle:
                write_npz(handle, outputs)
                if handle.seekable():
                    handle.truncate()
    except ColumnarError as error:
        return _fail(error.to_wire())
    except ValueError as exc:  # e.g. --engine numba without numba
        return _fail({"error": {"code": "invalid_request", "message": str(exc)}})
    except OSError as exc:
        return _fail({"error": {"code": "invalid_request", "message": f"cannot write: {exc}"}})
    return 0


def _fail(message: dict[str, Any]) -> int:
    import orjson

    sys.stderr.write(orjson.dumps(message).decode() + "\n")
    return 1


def run_npz_argv(argv: Sequence[str]) -> int | None:
    """Serve ``solve IN.npz [--out OUT] [--engine E]`` without building the full parser.

    ``allocsvc``'s parser imports every subcommand's module (slow, more so with the solvers);
    these arguments need none of them. Returns the exit code, or None for any other command
    line (options abbreviated or repeated, other options, stdin, ``--help``): then the full
    parser handles it, with the same result for these arguments.
    """
    if not argv or argv[0] != "solve":
        return None
    source: str | None = None
    options: dict[str, str] = {}
    rest = list(argv[1:])
    while rest:
        token = rest.pop(0)
        name, equals, value = token.partition("=")
        if name in ("--out", "--engine") and name not in options:
            if not equals:
                if not rest:
                    return None
                value = rest.pop(0)
            options[name] = value
        elif source is None and not token.startswith("-") and is_npz(token):
            source = token
        else:
            return None
    engine = options.get("--engine", "auto")
    if source is None or engine not in ENGINES:
        return None
    return run_npz(source, options.get("--out"), sys.stdout.buffer, engine)


def main(argv: list[str] | None = None) -> int:
    """``python -m allocsvc.cli.columnar IN.npz OUT.npz``: the same path without the other CLI
    subcommands' imports (the full ``allocsvc`` parser imports every subcommand's module)."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 2:
        sys.stderr.write("usage: python -m allocsvc.cli.columnar IN.npz OUT.npz|-\n")
        return 1
    return run_npz(args[0], args[1], sys.stdout.buffer)


if __name__ == "__main__":
    exit_code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    # Nothing is left to clean up: the interpreter's teardown (numpy's and OpenBLAS's
    # finalisation) would be a noticeable part of this entry point's run time.
    os._exit(exit_code)
