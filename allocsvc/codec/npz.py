"""Columnar arrays in ``.npz`` archives: mapped reading, a faster writer, the input names.

The columnar format (docs/design.md §4) is a standard ``.npz``: one ``NAME.npy`` member per
array. `load_arrays` reads a batch's input arrays (`INPUT_ARRAYS`, checked by `check_names`),
`write_npz` writes arrays; both are what `np.load` and `np.savez` do, faster on large batches,
and either side reads what the other writes. Only numpy and the standard library are imported
(the CLI's ``.npz`` path starts with this module), and nothing here solves anything.

Why they are faster (the figures are in docs/performance.md):

- reading: `np.load` copies every member out of the zip and checks its
  CRC-32. `load_arrays` maps the file and returns views of the stored (uncompressed) ``.npy``
  members (`map_npz`), their headers parsed by pattern (`read_npy_header`); the data is paged in
  as it is used. The input's CRC is not checked on this path — as with `np.load` and
  ``mmap_mode`` on a ``.npy`` — but every header, size, dtype and shape is; anything unusual
  (compressed members, Fortran order, object dtypes, bytes from stdin) goes through `np.load`.
- writing: `np.savez` copies each array through `nditer` chunks and computes
  the CRC-32 on one core. `write_npz` writes the same standard zip straight from the arrays,
  the CRC-32 of a large member computed in one thread per core (`parallel_crc32`; `zlib`
  releases the GIL) while the member is written.
"""

from __future__ import annotations

import functools
import io
import math
import mmap
import os
import re
import struct
import threading
import time
import zipfile
import zlib
from collections.abc import Callable
from typing import IO, Any, BinaryIO, NamedTuple

import numpy as np
from numpy.lib import format as npy_format

try:  # ISA-L's CRC-32 (SIMD): several times zlib's speed; the same checksum
    from isal.isal_zlib import crc32 as _crc32
except ImportError:  # pragma: no cover - isal is a dependency; zlib is the fallback
    _crc32 = zlib.crc32

NPZ_MAGIC = b"PK\x03\x04"
"""The first bytes of a zip archive, hence of every ``.npz``."""

INPUT_ARRAYS: tuple[str, ...] = ("grapple_positions", "com", "required_wrench", "cost_diagonal")
"""The arrays of a columnar solve batch, in their order (docs/design.md §4)."""

REQUIRED_ARRAYS: tuple[str, ...] = INPUT_ARRAYS[:3]
"""The arrays a batch must have (``cost_diagonal`` is optional: identity costs)."""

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
        """The ``{"error": {...}}`` object of the wire (the CLI writes it on stderr)."""
        body: dict[str, Any] = {"code": "invalid_request", "message": str(self)}
        if self.array is not None:
            body["path"] = "/" + self.array
        return {"error": body}


def is_npz(path: str, head: bytes | None = None) -> bool:
    """True for a ``.npz`` name, or for content that starts with the zip magic."""
    if path.lower().endswith(".npz"):
        return True
    return head is not None and head.startswith(NPZ_MAGIC)


def usable_cores() -> int:
    """The cores this process may run on (its affinity mask where the OS has one)."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


# --------------------------------------------------------------------------------------------
# Reading: views of the stored members of a mapped file.
# --------------------------------------------------------------------------------------------


_NPY_SPACE = r"[ \t\n\r\f]*"  # the white space Python's tokenizer skips (not \v, not non-ASCII)
_NPY_SIZE = r"(?:0|[1-9][0-9]*)"  # a decimal int literal (no leading zero, ASCII digits)
_NPY_ENTRY = (
    rf"'(descr|fortran_order|shape)'{_NPY_SPACE}:{_NPY_SPACE}"  # a key, then its value:
    r"('[^'\\\n\r]*'|True|False"  # a string without escapes, a bool,
    rf"|\({_NPY_SPACE}\)|\((?:{_NPY_SPACE}{_NPY_SIZE}{_NPY_SPACE},)+"  # a tuple: () or (3,)
    rf"(?:{_NPY_SPACE}{_NPY_SIZE})?{_NPY_SPACE}\))"  # or (3, 4) ((3) is an int, not a shape)
)
_NPY_ENTRIES = re.compile(_NPY_ENTRY)
_NPY_DICT = re.compile(
    rf"\{{{_NPY_SPACE}{_NPY_ENTRY}{_NPY_SPACE},{_NPY_SPACE}{_NPY_ENTRY}{_NPY_SPACE},"
    rf"{_NPY_SPACE}{_NPY_ENTRY}{_NPY_SPACE}(?:,{_NPY_SPACE})?\}}{_NPY_SPACE}"
)  # no two runs of white space side by side: a long run that fails is read once, not n²/2 times
_NPY_PLAIN_DESCR = re.compile(r"[<>|=]?[A-Za-z][A-Za-z0-9]*(?:\[[0-9]*[A-Za-z]+\])?")
"""The descr of one plain dtype as `numpy.lib.format` writes it ('<f8', '|b1', '<M8[ns]')."""
NPY_MAX_HEADER_BYTES = 10_000
"""The longest ``.npy`` header read (numpy's own ``max_header_size`` default): a longer one is
left to `np.load`, which refuses it as unsafe."""
_NP_LOAD_LOCK = threading.Lock()
_NPY_LENGTH = {1: struct.Struct("<H"), 2: struct.Struct("<I"), 3: struct.Struct("<I")}


def read_npy_header(handle: IO[bytes]) -> tuple[tuple[int, ...], bool, np.dtype[Any]] | None:
    """The shape, Fortran order and dtype of the ``.npy`` header at `handle` (left after it),
    or None if it is not the plain dictionary that ``numpy.lib.format`` writes.

    Parsed by pattern, not with `numpy.lib.format` (which calls `ast.literal_eval`): CPython
    3.11 before 3.11.8 can raise ``SystemError`` when two threads parse with `ast` at once, and
    the service and the client read headers on several threads.
    """
    magic = handle.read(8)
    if len(magic) != 8 or magic[:6] != b"\x93NUMPY" or magic[6] not in _NPY_LENGTH or magic[7]:
        return None  # numpy reads versions 1.0, 2.0 and 3.0 only
    length_format = _NPY_LENGTH[magic[6]]
    length_bytes = handle.read(length_format.size)
    if len(length_bytes) != length_format.size:
        return None
    (length,) = length_format.unpack(length_bytes)
    if length > NPY_MAX_HEADER_BYTES:
        return None
    text = handle.read(length).decode("utf-8" if magic[6] == 3 else "latin-1", "replace")
    if _NPY_DICT.fullmatch(text) is None:
        return None
    entries = dict(_NPY_ENTRIES.findall(text))
    descr, fortran, shape = entries.get("descr"), entries.get("fortran_order"), entries.get("shape")
    if len(entries) != 3 or descr is None or fortran is None or shape is None:
        return None  # a key twice
    if not descr.startswith("'") or fortran not in ("True", "False") or shape[0] != "(":
        return None
    if _NPY_PLAIN_DESCR.fullmatch(descr[1:-1]) is None:
        return None  # a comma string, a repeat or a sub-array: np.dtype would call `ast` too
    try:
        dtype = np.dtype(descr[1:-1])
    except (TypeError, ValueError):
        return None
    return tuple(int(size) for size in re.findall(r"\d+", shape)), fortran == "True", dtype


def _stored_member(
    handle: BinaryIO, mapped: mmap.mmap | bytes, info: zipfile.ZipInfo
) -> np.ndarray | None:
    """A view of the ``.npy`` member `info` in `mapped` (the bytes `handle` reads); None unless
    plain and uncompressed."""
    if info.compress_type != zipfile.ZIP_STORED or info.flag_bits & 1 or info.file_size < 10:
        return None
    handle.seek(info.header_offset)
    local = handle.read(_LOCAL.size)
    if len(local) != _LOCAL.size or not local.startswith(NPZ_MAGIC):
        return None
    *_, name_length, extra_length = _LOCAL.unpack(local)
    start = info.header_offset + _LOCAL.size + name_length + extra_length
    handle.seek(start)
    header = read_npy_header(handle)
    if header is None:
        return None
    shape, fortran_order, dtype = header
    if fortran_order or dtype.hasobject or dtype.names is not None or dtype.subdtype is not None:
        return None
    offset = handle.tell()
    count = math.prod(shape)  # exact: a product beyond 64 bits must not wrap to a small size
    end = offset + count * dtype.itemsize
    if end - start != info.file_size or end > len(mapped):
        return None
    return np.frombuffer(mapped, dtype, count, offset).reshape(shape)


def map_npz(path: str) -> dict[str, np.ndarray] | None:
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


def view_npz(buffer: bytes) -> dict[str, np.ndarray] | None:
    """The members of the ``.npz`` held in `buffer` as views of it (no copy, no CRC check).

    What `map_npz` does for a file, for bytes received from the network: the arrays are
    read-only views of `buffer` and keep it alive. Returns None if any member is not a plain
    stored ``.npy`` (or the bytes are not a zip): `np.load` then reads it and reports what is
    wrong.
    """
    handle = io.BytesIO(buffer)
    try:
        arrays = {}
        for info in zipfile.ZipFile(handle).infolist():
            npy = info.filename.endswith(".npy")
            array = _stored_member(handle, buffer, info) if npy else None
            if array is None:
                return None
            arrays[info.filename[: -len(".npy")]] = array
    except (zipfile.BadZipFile, OSError, ValueError):  # not a zip, cut short
        return None
    return arrays


def read_npz(source: str | bytes) -> dict[str, np.ndarray]:
    """Every array of a ``.npz`` file name or its bytes, by member name (without ``.npy``).

    Plain stored members (what `np.savez` and `write_npz` write) are views of the mapped file
    (`map_npz`) or of the bytes (`view_npz`); anything else goes through `np.load`.

    Raises
    ------
    ColumnarError
        If it is not a readable ``.npz``.
    """
    viewed = map_npz(source) if isinstance(source, str) else view_npz(source)
    if viewed is not None:
        return viewed
    try:
        with _NP_LOAD_LOCK:  # np.load parses headers with `ast` (see `read_npy_header`)
            archive = np.load(io.BytesIO(source) if isinstance(source, bytes) else source)
            if not hasattr(archive, "files"):
                raise ColumnarError("the input is a single .npy array, not a .npz archive")
            with archive:
                return {name: archive[name] for name in archive.files}  # members read here
    except ColumnarError:
        raise
    except (OSError, OverflowError, SyntaxError, ValueError, zipfile.BadZipFile) as exc:
        # OverflowError: a size past 64 bits; SyntaxError: a descr np.dtype reads with `ast`
        raise ColumnarError(f"cannot read the .npz input: {exc}") from None


def load_arrays(source: str | bytes) -> dict[str, np.ndarray]:
    """The input arrays of a ``.npz`` file name or its bytes (`read_npz`), names checked
    (`check_names`).

    Raises
    ------
    ColumnarError
        If it is not a readable ``.npz``, lacks a required array or has an unknown one.
    """
    return check_names(read_npz(source))


def check_names(
    arrays: dict[str, Any],
    inputs: tuple[str, ...] = INPUT_ARRAYS,
    required: tuple[str, ...] = REQUIRED_ARRAYS,
) -> dict[str, Any]:
    """`arrays` itself, once its names are checked against `inputs` (keys only; by default
    those of a columnar solve).

    Raises
    ------
    ColumnarError
        Naming an unknown array, or a missing one of `required`.
    """
    unknown = sorted(set(arrays) - set(inputs))
    if unknown:
        raise ColumnarError(
            f"unknown array(s) {', '.join(unknown)}; expected {', '.join(inputs)}",
            unknown[0],
        )
    missing = [name for name in required if name not in arrays]
    if missing:
        raise ColumnarError(f"missing required array(s) {', '.join(missing)}", missing[0])
    return arrays


def array_named(message: str) -> str | None:
    """The input array an error message is about (one starting with its name), else None."""
    return next((name for name in INPUT_ARRAYS if message.startswith(name)), None)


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
    modulo the polynomial, the power by repeated squaring (≈ 70 multiplications).
    """
    power, square, exponent = 1 << 31, 1 << 30, 8 * length2  # x⁰, x¹ (reflected)
    while exponent:
        if exponent & 1:
            power = _crc32_multiply(square, power)
        square = _crc32_multiply(square, square)
        exponent >>= 1
    return _crc32_multiply(power, crc1) ^ crc2


def parallel_crc32(data: memoryview, value: int) -> int:
    """``zlib.crc32(data, value)``, split over one thread per core for large `data`."""
    parts = min(usable_cores(), len(data) // CRC_PART_MIN_BYTES)
    if parts < 2:
        return int(_crc32(data, value))
    bounds = [len(data) * i // parts for i in range(parts + 1)]
    crcs = [0] * parts

    def part(i: int) -> None:
        crcs[i] = int(_crc32(data[bounds[i] : bounds[i + 1]]))

    threads = [threading.Thread(target=part, args=(i,)) for i in range(1, parts)]
    for thread in threads:
        thread.start()
    crcs[0] = int(_crc32(data[: bounds[1]], value))
    for thread in threads:
        thread.join()
    value = crcs[0]
    for i in range(1, parts):
        value = crc32_combine(value, crcs[i], bounds[i + 1] - bounds[i])
    return value


def _npy_header(shape: tuple[int, ...], dtype: np.dtype) -> bytes:
    """The version 1.0 ``.npy`` header of a C-ordered array of `shape` and `dtype`."""
    header = io.BytesIO()
    fields = {"descr": npy_format.dtype_to_descr(dtype), "fortran_order": False, "shape": shape}
    npy_format.write_array_header_1_0(header, fields)
    return header.getvalue()


class _Member(NamedTuple):
    """Where one stored ``NAME.npy`` member lies in a written ``.npz`` (`_layout`)."""

    filename: bytes
    extra: bytes  # the local header's extra field: padding that aligns the data
    header: bytes  # the .npy header
    offset: int  # of the local header
    data_offset: int  # of the array's first byte, a multiple of ALIGN
    size: int  # .npy header and data [bytes]: the member's size in the zip

    def local(self, stamp: tuple[int, int], crc: int) -> bytes:
        """The zip local file header of this stored member."""
        fields = (0, 0, *stamp, crc, self.size, self.size, len(self.filename), len(self.extra))
        return _LOCAL.pack(NPZ_MAGIC, 20, *fields) + self.filename + self.extra


def _layout(specs: dict[str, tuple[tuple[int, ...], np.dtype]]) -> tuple[list[_Member], int]:
    """The members of a ``.npz`` of arrays of these shapes and dtypes (by name, in order), and
    the offset of its central directory: what `write_npz` writes and `PreparedNpz` fills."""
    members = []
    offset = 0
    for name, (shape, dtype) in specs.items():
        filename = f"{name}.npy".encode()
        header = _npy_header(shape, dtype)
        nbytes = int(np.prod(shape, dtype=np.int64)) * dtype.itemsize
        pad = -(offset + _LOCAL.size + len(filename) + len(header)) % ALIGN
        if 0 < pad < 4:  # an extra field takes 4 bytes at least
            pad += ALIGN
        extra = struct.pack("<2H", _PADDING_ID, pad - 4) + bytes(pad - 4) if pad else b""
        data_offset = offset + _LOCAL.size + len(filename) + len(extra) + len(header)
        members.append(_Member(filename, extra, header, offset, data_offset, len(header) + nbytes))
        offset = data_offset + nbytes
    return members, offset


def _directory(members: list[_Member], crcs: list[int], stamp: tuple[int, int], at: int) -> bytes:
    """The central directory and its end record, at offset `at` of the archive."""
    central = []
    external = 0o100644 << 16  # a regular file, rw-r--r--
    for member, crc in zip(members, crcs, strict=True):
        common = (0, 0, *stamp, crc, member.size, member.size, len(member.filename))
        central.append(
            _CENTRAL.pack(
                b"PK\x01\x02", 3 << 8 | 20, 20, *common, 0, 0, 0, 0, external, member.offset
            )
            + member.filename
        )
    directory = b"".join(central)
    count = len(central)
    return directory + _END.pack(b"PK\x05\x06", 0, 0, count, count, len(directory), at, 0)


def _dos_stamp() -> tuple[int, int]:
    """Now as MS-DOS time and date (the zip headers' modification stamp)."""
    now = time.localtime()
    return (
        now.tm_hour << 11 | now.tm_min << 5 | now.tm_sec // 2,
        (now.tm_year - 1980) << 9 | now.tm_mon << 5 | now.tm_mday,
    )


def _write_patched(
    stream: BinaryIO, local: Callable[[int], bytes], header: bytes, data: memoryview
) -> int:
    """Write a member (local header, ``.npy`` header, data) while threads compute its CRC-32,
    then rewrite the local header with it; returns the CRC. `stream` must be seekable.

    ``write`` and ``zlib.crc32`` both release the GIL, so on several cores the CRC runs beside
    the write instead of before it.
    """
    crc = [0]

    def compute() -> None:
        crc[0] = parallel_crc32(data, int(_crc32(header)))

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
    stamp = _dos_stamp()
    members, end = _layout({name: (a.shape, a.dtype) for name, a in arrays.items()})
    crcs = []
    for member, array in zip(members, arrays.values(), strict=True):
        data = array.reshape(-1).view(np.uint8).data  # its bytes, also of an empty array
        local = functools.partial(member.local, stamp)
        if stream.seekable() and len(data) >= CRC_PART_MIN_BYTES:
            crc = _write_patched(stream, local, member.header, data)
        else:
            crc = parallel_crc32(data, int(_crc32(member.header)))
            stream.write(local(crc) + member.header)
            stream.write(data)
        crcs.append(crc)
    stream.write(_directory(members, crcs, stamp, end))


class PreparedNpz:
    """A ``.npz`` laid out in one buffer before its arrays are computed: a kernel writes its
    outputs straight into `arrays` (views of `buffer`), `seal` then adds the CRC-32s and the
    zip headers. The answer's data is written once, where it is sent from, with no copy into an
    encoder; the bytes are those `write_npz` writes for the same arrays.

    Parameters
    ----------
    specs
        Shape and dtype of each array, by member name (without ``.npy``), in order.
    """

    def __init__(self, specs: dict[str, tuple[tuple[int, ...], np.dtype]]) -> None:
        self._members, self._end = _layout(specs)
        self._directory_bytes = (
            _CENTRAL.size * len(specs)
            + _END.size
            + sum(len(member.filename) for member in self._members)
        )
        self.buffer = bytearray(self._end + self._directory_bytes)
        self.arrays = {
            name: np.frombuffer(
                self.buffer, dtype, int(np.prod(shape, dtype=np.int64)), member.data_offset
            ).reshape(shape)
            for (name, (shape, dtype)), member in zip(specs.items(), self._members, strict=True)
        }

    def seal(self) -> bytearray:
        """Write the headers and the CRC-32s of what `arrays` now hold; return the archive.

        The views in `arrays` stay valid; write nothing to them after this.
        """
        stamp = _dos_stamp()
        view = memoryview(self.buffer)
        crcs = []
        for member in self._members:
            start = member.offset + _LOCAL.size + len(member.filename) + len(member.extra)
            view[start : start + len(member.header)] = member.header
            crc = parallel_crc32(view[start : start + member.size], 0)
            local = member.local(stamp, crc)
            view[member.offset : member.offset + len(local)] = local
            crcs.append(crc)
        view[self._end :] = _directory(self._members, crcs, stamp, self._end)
        view.release()
        return self.buffer


class _BufferWriter:
    """A seekable binary stream over a preallocated `bytearray` (`npz_bytes`): every write is
    one copy into it, with no growth and no final copy out."""

    def __init__(self, size: int) -> None:
        self.buffer = bytearray(size)
        self._view = memoryview(self.buffer)
        self._position = 0
        self.end = 0

    def write(self, data: bytes | memoryview) -> int:
        size = len(data) if isinstance(data, bytes) else data.nbytes
        self._view[self._position : self._position + size] = data
        self._position += size
        self.end = max(self.end, self._position)
        return size

    def tell(self) -> int:
        return self._position

    def seek(self, position: int, whence: int = 0) -> int:
        self._position = position
        return position

    def seekable(self) -> bool:
        return True

    def flush(self) -> None:
        """Nothing is buffered."""

    def close(self) -> None:
        """Release the view into the buffer (a bytearray with an exported view cannot shrink)."""
        self._view.release()


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytearray:
    """`arrays` as the bytes of one ``.npz``, as `write_npz` writes it, in one buffer.

    The buffer is allocated once at an upper bound of the archive's size and cut to length
    in place: the arrays' data is copied once, into it.
    """
    arrays = {name: np.ascontiguousarray(array) for name, array in arrays.items()}
    bound = 22 + sum(
        2 * (_LOCAL.size + _CENTRAL.size + len(name) + 8) + 2 * ALIGN + 4096 + array.nbytes
        for name, array in arrays.items()
    )
    writer = _BufferWriter(bound)
    write_npz(writer, arrays)  # type: ignore[arg-type]
    writer.close()
    del writer.buffer[writer.end :]  # in place: no view of it is left
    return writer.buffer
