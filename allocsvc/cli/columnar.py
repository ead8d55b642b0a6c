"""``allocsvc solve FILE.npz --out OUT.npz``: columnar batches (docs/design.md §4).

Input arrays: ``grapple_positions`` (K, n, 3) and ``com`` (K, 3) in task coordinates [m],
``required_wrench`` (K, 6) at the CoM in task axes [N, N m], optional ``cost_diagonal``
(K, n, 6) in task axes (identity when absent). Output arrays: ``wrenches`` (K, n, 6) — arm on
load at grapple origin, task axes, in solve's convention — and ``residual`` (K,) = max|B·φ − h|.
Like the JSON CLI, no cross-check runs: the residual is reported instead.

Only numpy and the kernel are imported on this path (no solvers, no codec, no orjson or tqdm
unless an error or a terminal needs them), and ``allocsvc solve IN.npz --out OUT`` comes here
before the full parser (`run_npz_argv`). Where the time goes and what this module does about it
(K = 10⁶, n = 2, diagonal costs: 216 MB in, 104 MB out; measured on the 2-core target with
both cores free, `allocsvc bench` rows 15–18; before → after):

- reading (0.14 s → 1 ms): `np.load` copies every member out of the zip and checks its
  CRC-32. `load_arrays` maps the file and returns views of the stored (uncompressed) ``.npy``
  members, their headers parsed with `numpy.lib.format`; the data is paged in as it is solved.
  The input's CRC is not checked on this path — as with `np.load` and ``mmap_mode`` on a
  ``.npy`` — but every header, size, dtype and shape is; anything unusual (compressed members,
  Fortran order, object dtypes, stdin) goes through `np.load`.
- solving (0.30 s → 0.17–0.21 s): the numpy fallback (``engine="auto-process"``: numba's
  start-up costs more than it saves below `NUMBA_MIN_PROBLEMS_PER_PROCESS`) makes ≈ 150 short
  ufunc calls per chunk. Two threads barely help (0.21 s): every call hands the GIL over, which
  costs about as much as the call. This process solves one batch and exits, so it forks: one
  worker process per core solves its slice into shared memory, checking its slice's costs on
  the way (`_solve_numpy_forked`). The library (`allocsvc.kernels.batched`) never forks: its
  callers may hold threads and locks (the service does).
- writing (0.15 s → 0.05 s): `np.savez` copies each array through `nditer` chunks and computes
  the CRC-32 on one core. `write_npz` writes the same standard zip straight from the arrays,
  the CRC-32 of a large member computed in one thread per core (`zlib` releases the GIL) while
  the member is written. An existing output file is overwritten in place, then cut to length:
  truncating it to zero first makes ext4 flush the new data on close (``auto_da_alloc``),
  ≈ 40–70 ms more here.
- exiting: the lean entry (``python -m allocsvc.cli.columnar``) leaves through ``os._exit``;
  ``gc.freeze()`` before the fork spares the others the final collection (≈ 20 ms).
"""

from __future__ import annotations

import functools
import io
import mmap
import os
import struct
import sys
import threading
import time
import zipfile
import zlib
from collections.abc import Callable, Sequence
from typing import Any, BinaryIO

import numpy as np
from numpy.lib import format as npy_format

NPZ_MAGIC = b"PK\x03\x04"
"""The first bytes of a zip archive, hence of every ``.npz``."""

INPUT_ARRAYS: tuple[str, ...] = ("grapple_positions", "com", "required_wrench", "cost_diagonal")
REQUIRED_ARRAYS: tuple[str, ...] = INPUT_ARRAYS[:3]

ENGINE = "auto-process"
"""One batch per process: the numpy fallback below `NUMBA_MIN_PROBLEMS_PER_PROCESS` problems,
where numba's start-up (import and cache load, ≈ 0.5 s) would cost more than it saves
(`allocsvc.kernels.batched`)."""

ENGINES: tuple[str, ...] = ("auto", "numba", "numpy")
"""The ``--engine`` choices."""

PROGRESS_MIN_PROBLEMS = 1_000_000
"""Batches at least this large show a progress bar on stderr (when it is a terminal)."""

FORK_MIN_PROBLEMS = 100_000
"""Problems per worker process at least (≈ 25 ms of work): a fork costs ≈ 2 ms, and the
worker's first touches of the inputs and outputs a few more."""

CRC_PART_MIN_BYTES = 8 << 20
"""Bytes per CRC-32 thread at least, and of a member written while its CRC-32 is computed:
below, starting a thread gains less than it costs."""

ALIGN = 64
"""Byte alignment of the array data in the written ``.npz`` (as `numpy.lib.format` aligns the
data inside a ``.npy``), so a reader that maps the file gets aligned arrays without a copy."""

_LOCAL = struct.Struct("<4s5H3L2H")  # zip local file header: 30 bytes
_CENTRAL = struct.Struct("<4s6H3L5H2L")  # zip central directory entry: 46 bytes
_END = struct.Struct("<4s4H2LH")  # zip end of central directory: 22 bytes
_PADDING_ID = 0xD935  # extra field ID of the alignment padding (zipalign's, for Android APKs)
_CRC_POLY = 0xEDB88320  # CRC-32 polynomial, reflected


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


# --------------------------------------------------------------------------------------------
# Reading: views of the stored members of a mapped file.
# --------------------------------------------------------------------------------------------


def _stored_member(handle: BinaryIO, mapped: mmap.mmap, info: zipfile.ZipInfo) -> np.ndarray | None:
    """A view of the ``.npy`` member `info` in `mapped`; None unless plain and uncompressed."""
    if info.compress_type != zipfile.ZIP_STORED or info.flag_bits & 1 or info.file_size < 10:
        return None
    handle.seek(info.header_offset)
    local = handle.read(_LOCAL.size)
    if len(local) != _LOCAL.size or not local.startswith(NPZ_MAGIC):
        return None
    *_, name_length, extra_length = _LOCAL.unpack(local)
    start = info.header_offset + _LOCAL.size + name_length + extra_length
    handle.seek(start)
    try:
        version = npy_format.read_magic(handle)
        if version == (1, 0):
            shape, fortran_order, dtype = npy_format.read_array_header_1_0(handle)
        elif version == (2, 0):
            shape, fortran_order, dtype = npy_format.read_array_header_2_0(handle)
        else:
            return None
    except ValueError:
        return None
    if fortran_order or dtype.hasobject or dtype.names is not None or dtype.subdtype is not None:
        return None
    offset = handle.tell()
    count = int(np.prod(shape, dtype=np.int64))
    end = offset + count * dtype.itemsize
    if end - start != info.file_size or end > len(mapped):
        return None
    return np.frombuffer(mapped, dtype, count, offset).reshape(shape)


def _map_npz(path: str) -> dict[str, np.ndarray] | None:
    """The members of the ``.npz`` at `path` as views of the mapped file (no copy, no CRC check).

    The mapping is copy-on-write (``ACCESS_COPY``), so the views are writable arrays — numba
    compiles read-only arrays as a separate signature — and the file is never modified. Returns
    None if any member is not a plain stored ``.npy`` (or the file is not a zip): `np.load`
    then reads it and reports what is wrong.
    """
    try:
        with open(path, "rb") as handle:
            members = zipfile.ZipFile(handle).infolist()
            mapped = mmap.mmap(handle.fileno(), 0, access=mmap.ACCESS_COPY)
            arrays = {}
            for info in members:
                npy = info.filename.endswith(".npy")
                array = _stored_member(handle, mapped, info) if npy else None
                if array is None:
                    return None
                arrays[info.filename[: -len(".npy")]] = array
    except (zipfile.BadZipFile, OSError, ValueError):  # missing, unreadable, not a zip, cut
        return None
    return arrays


def load_arrays(source: str | bytes) -> dict[str, np.ndarray]:
    """The input arrays of a ``.npz`` file name or its bytes.

    A file whose members are all stored ``.npy`` (what `np.savez` writes) is mapped, not read;
    compressed archives and bytes from stdin go through `np.load`.

    Raises
    ------
    ColumnarError
        If it is not a readable ``.npz``, lacks a required array or has an unknown one.
    """
    mapped = _map_npz(source) if isinstance(source, str) else None
    if mapped is not None:
        return _checked_names(mapped)
    try:
        archive = np.load(io.BytesIO(source) if isinstance(source, bytes) else source)
        if not hasattr(archive, "files"):
            raise ColumnarError("the input is a single .npy array, not a .npz archive")
        with archive:
            _checked_names(dict.fromkeys(archive.files))
            return {name: archive[name] for name in archive.files}  # members read here
    except ColumnarError:
        raise
    except (OSError, ValueError, zipfile.BadZipFile) as exc:
        raise ColumnarError(f"cannot read the .npz input: {exc}") from None


def _checked_names(arrays: dict[str, Any]) -> dict[str, Any]:
    unknown = sorted(set(arrays) - set(INPUT_ARRAYS))
    if unknown:
        raise ColumnarError(
            f"unknown array(s) {', '.join(unknown)}; expected {', '.join(INPUT_ARRAYS)}",
            unknown[0],
        )
    missing = [name for name in REQUIRED_ARRAYS if name not in arrays]
    if missing:
        raise ColumnarError(f"missing required array(s) {', '.join(missing)}", missing[0])
    return arrays


# --------------------------------------------------------------------------------------------
# Solving.
# --------------------------------------------------------------------------------------------


def _array_named(message: str) -> str | None:
    return next((name for name in INPUT_ARRAYS if message.startswith(name)), None)


def _cores() -> int:
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


def numpy_workers(k: int) -> int:
    """Processes the numpy fallback runs in for `k` problems: one per core, at least
    `FORK_MIN_PROBLEMS` problems each; 1 without ``os.fork``."""
    return max(1, min(_cores(), k // FORK_MIN_PROBLEMS)) if hasattr(os, "fork") else 1


def _solve_numpy_forked(
    pos: np.ndarray,
    com: np.ndarray,
    h: np.ndarray,
    cost: np.ndarray | None,
    progress: Callable[[int], None] | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The numpy fallback on every core: one forked worker process per slice of the batch.

    The outputs live in shared anonymous memory; each child solves its slice into it and exits
    with ``os._exit`` (no cleanup, no buffered output flushed twice), the parent solves the
    first slice (reporting `progress` for it, then for the others as they are done). Each
    slice's costs are checked where it is solved (`solve_batch`). A child that fails — a cost
    entry not > 0 in its slice, out of memory, killed — or could not be forked has its slice
    solved here, which raises the input's error if there is one. Without ``os.fork`` (Windows)
    or below `FORK_MIN_PROBLEMS` per worker, one process does it all.

    Raises
    ------
    ValueError
        If a cost entry is not > 0.
    """
    from ..kernels.batched import DEFAULT_CHUNK, solve_batch

    k, n = pos.shape[:2]
    workers = numpy_workers(k)
    if workers < 2:
        return solve_batch(
            pos, com, h, cost, chunk=DEFAULT_CHUNK, progress=progress, engine="numpy"
        )
    wrenches, residual = _shared_empty((k, n, 6)), _shared_empty((k,))
    bounds = [k * i // workers for i in range(workers + 1)]

    def solve_part(i: int, report: Callable[[int], None] | None = None) -> None:
        part = slice(bounds[i], bounds[i + 1])
        solve_batch(
            pos[part],
            com[part],
            h[part],
            None if cost is None else cost[part],
            out=wrenches[part],
            residual=residual[part],
            chunk=DEFAULT_CHUNK,
            progress=report,
            engine="numpy",
        )

    children: dict[int, int] = {}  # pid: slice
    try:
        for i in range(1, workers):
            try:
                pid = _fork()
            except OSError:  # no process to spare: the slices left are solved here
                break
            if pid == 0:  # the child: its slice, then out without any cleanup
                code = 1
                try:
                    solve_part(i)
                    code = 0
                finally:
                    os._exit(code)
            children[pid] = i
        solve_part(0, progress)
    finally:
        solved = {i for pid, i in children.items() if os.waitpid(pid, 0)[1] == 0}
    for i in range(1, workers):
        if i not in solved:
            solve_part(i)
        if progress is not None:
            progress(bounds[i + 1] - bounds[i])
    return wrenches, residual


def _fork() -> int:
    """``os.fork()`` after ``gc.freeze()``, without Python ≥ 3.12's warning about threads.

    Freezing before a fork is what the `gc` docs advise (collections in the child do not write
    to the parent's objects, so their pages stay shared); here it also spares this process's
    exit a full collection over every object of numpy and the core (≈ 20 ms of a 0.5 s run).
    The only other threads are idle (OpenBLAS's pool, tqdm's monitor); the child runs numpy
    ufuncs on its own slice and leaves through ``os._exit``, taking no lock they may hold.
    """
    import gc
    import warnings

    gc.freeze()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return os.fork()


def _shared_empty(shape: tuple[int, ...]) -> np.ndarray:
    """A float64 array of `shape` in anonymous shared memory (zeroed, 4 KiB pages).

    Shared, so forked workers can write it. And not `np.empty`: numpy asks for transparent huge
    pages on large arrays, and on the target (THP ``defrag=madvise``) faulting those in stalls on
    memory compaction — 384 MB took 0.5–0.9 s of system time there, 0.2 s in 4 KiB pages.
    """
    count = int(np.prod(shape))
    return np.frombuffer(mmap.mmap(-1, max(8 * count, 1)), np.float64, count).reshape(shape)


def _for_kernel(array: np.ndarray) -> np.ndarray:
    """`array`, copied if unaligned or read-only: numba compiles those as other signatures."""
    if array.flags.aligned and array.flags.writeable:
        return array
    copy = _shared_empty(array.shape)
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
    from ..kernels.batched import DEFAULT_CHUNK, check_batch, solve_batch, uses_numba

    kernel_engine = ENGINE if engine == "auto" else engine

    for name, array in arrays.items():
        if not (np.issubdtype(array.dtype, np.floating) or np.issubdtype(array.dtype, np.integer)):
            raise ColumnarError(f"{name} must hold real numbers, not {array.dtype}", name)
    try:
        # Shapes here; the costs' signs in the solve, slice by slice (on every core, forked).
        pos, com, h, cost = check_batch(
            arrays["grapple_positions"],
            arrays["com"],
            arrays["required_wrench"],
            arrays.get("cost_diagonal"),
            check_costs=False,
        )
    except ValueError as exc:
        raise ColumnarError(str(exc), _array_named(str(exc))) from None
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
                out=_shared_empty((k, pos.shape[1], 6)),
                residual=_shared_empty((k,)),
                chunk=None if progress is None else DEFAULT_CHUNK,
                progress=progress,
                engine=kernel_engine,
            )
        else:
            wrenches, residual = _solve_numpy_forked(pos, com, h, cost, progress)
    except ValueError as exc:  # a cost entry not > 0
        raise ColumnarError(str(exc), _array_named(str(exc))) from None
    finally:
        if bar is not None:
            bar.close()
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


# --------------------------------------------------------------------------------------------
# Writing: a standard .npz (stored members), CRC-32 on every core.
# --------------------------------------------------------------------------------------------


def _crc32_multiply(a: int, b: int) -> int:
    """a·b modulo the CRC-32 polynomial (reflected bit order), as zlib's ``multmodp``."""
    product = 0
    for bit in range(31, -1, -1):
        if a >> bit & 1:
            product ^= b
        b = (b >> 1) ^ _CRC_POLY if b & 1 else b >> 1
    return product


def crc32_combine(crc1: int, crc2: int, length2: int) -> int:
    """CRC-32 of A + B from crc1 = CRC-32 of A and crc2 = CRC-32 of B, `length2` = len(B) [bytes].

    zlib's ``crc32_combine`` (which Python's `zlib` does not expose): crc1 · x^(8 len2) + crc2
    modulo the polynomial, the power by repeated squaring (≈ 70 multiplications, ≈ 0.5 ms).
    """
    power, square, exponent = 1 << 31, 1 << 30, 8 * length2  # x⁰, x¹ (reflected)
    while exponent:
        if exponent & 1:
            power = _crc32_multiply(square, power)
        square = _crc32_multiply(square, square)
        exponent >>= 1
    return _crc32_multiply(power, crc1) ^ crc2


def _crc32(data: memoryview, value: int) -> int:
    """``zlib.crc32(data, value)``, split over one thread per core for large `data`."""
    parts = min(_cores(), len(data) // CRC_PART_MIN_BYTES)
    if parts < 2:
        return zlib.crc32(data, value)
    bounds = [len(data) * i // parts for i in range(parts + 1)]
    crcs = [0] * parts

    def part(i: int) -> None:
        crcs[i] = zlib.crc32(data[bounds[i] : bounds[i + 1]])

    threads = [threading.Thread(target=part, args=(i,)) for i in range(1, parts)]
    for thread in threads:
        thread.start()
    crcs[0] = zlib.crc32(data[: bounds[1]], value)
    for thread in threads:
        thread.join()
    value = crcs[0]
    for i in range(1, parts):
        value = crc32_combine(value, crcs[i], bounds[i + 1] - bounds[i])
    return value


def _npy_header(array: np.ndarray) -> bytes:
    header = io.BytesIO()
    npy_format.write_array_header_1_0(header, npy_format.header_data_from_array_1_0(array))
    return header.getvalue()


def _local_header(name: bytes, extra: bytes, size: int, stamp: tuple[int, int], crc: int) -> bytes:
    """The zip local file header of a stored member of `size` bytes."""
    fields = (0, 0, *stamp, crc, size, size, len(name), len(extra))
    return _LOCAL.pack(NPZ_MAGIC, 20, *fields) + name + extra


def _write_patched(
    stream: BinaryIO, local: Callable[[int], bytes], header: bytes, data: memoryview
) -> int:
    """Write a member (local header, ``.npy`` header, data) while threads compute its CRC-32,
    then rewrite the local header with it; returns the CRC. `stream` must be seekable.

    ``write`` and ``zlib.crc32`` both release the GIL: on 2 cores the output of K = 10⁶
    problems (104 MB) takes ≈ 47 ms instead of ≈ 54 ms (CRC on both cores, then the write).
    """
    crc = [0]

    def compute() -> None:
        crc[0] = _crc32(data, zlib.crc32(header))

    thread = threading.Thread(target=compute)
    thread.start()
    start = stream.tell()
    stream.write(local(0) + header)
    stream.write(data)
    thread.join()
    end = stream.tell()
    stream.seek(start)
    stream.write(local(crc[0]))
    stream.seek(end)
    return crc[0]


def write_npz(stream: BinaryIO, arrays: dict[str, np.ndarray]) -> None:
    """Write `arrays` to `stream` as a ``.npz``, as `np.savez` does, faster.

    A standard zip: one stored (uncompressed) member ``NAME.npy`` per array, version 1.0 ``.npy``
    headers, CRC-32 of every member, no data descriptors, so `np.load` and ``python -m zipfile
    -t`` read it and `stream` need not be seekable (when it is, a large member is written while
    its CRC-32 is computed, `_write_patched`). The data of each member starts on an
    `ALIGN`-byte boundary (padding in a local extra field). An archive too large for plain
    (non-zip64) headers is written by `np.savez`.

    Parameters
    ----------
    stream
        Binary output; C-contiguous arrays are written straight from their memory.
    arrays
        Arrays by member name (without ``.npy``).
    """
    arrays = {name: np.ascontiguousarray(array) for name, array in arrays.items()}
    if sum(a.nbytes + 1024 for a in arrays.values()) >= zipfile.ZIP64_LIMIT:
        np.savez(stream, **arrays)  # type: ignore[arg-type]
        return
    now = time.localtime()
    stamp = (  # MS-DOS time and date
        now.tm_hour << 11 | now.tm_min << 5 | now.tm_sec // 2,
        (now.tm_year - 1980) << 9 | now.tm_mon << 5 | now.tm_mday,
    )
    central = []
    offset = 0
    for name, array in arrays.items():
        filename = f"{name}.npy".encode()
        header = _npy_header(array)
        data = memoryview(array.data).cast("B")
        size = len(header) + len(data)
        pad = -(offset + _LOCAL.size + len(filename) + len(header)) % ALIGN
        if 0 < pad < 4:  # an extra field takes 4 bytes at least
            pad += ALIGN
        extra = struct.pack("<2H", _PADDING_ID, pad - 4) + bytes(pad - 4) if pad else b""
        local = functools.partial(_local_header, filename, extra, size, stamp)
        if stream.seekable() and len(data) >= CRC_PART_MIN_BYTES:
            crc = _write_patched(stream, local, header, data)
        else:
            crc = _crc32(data, zlib.crc32(header))
            stream.write(local(crc) + header)
            stream.write(data)
        common = (0, 0, *stamp, crc, size, size, len(filename))
        external = 0o100644 << 16  # a regular file, rw-r--r--
        central.append(
            _CENTRAL.pack(b"PK\x01\x02", 3 << 8 | 20, 20, *common, 0, 0, 0, 0, external, offset)
            + filename
        )
        offset += _LOCAL.size + len(filename) + len(extra) + size
    directory = b"".join(central)
    count = len(central)
    stream.write(
        directory + _END.pack(b"PK\x05\x06", 0, 0, count, count, len(directory), offset, 0)
    )


def _open_output(path: str) -> BinaryIO:
    """`path` for writing, created if missing but not truncated (`run_npz` cuts it to length).

    Truncating a file to zero and rewriting it makes ext4 flush it on close (``auto_da_alloc``,
    which guards against the replace-by-truncate pattern); here that is ≈ 40–70 ms for 104 MB.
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
        wrenches, residual = solve_arrays(load_arrays(source), engine=engine)
        outputs = {"wrenches": wrenches, "residual": residual}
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

    ``allocsvc``'s parser imports every subcommand's module (≈ 0.1 s, more with the solvers);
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
    # finalisation, ≈ 25 ms) would be a twentieth of this entry point's run time.
    os._exit(exit_code)
