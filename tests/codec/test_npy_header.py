"""The ``.npy`` header parser of the columnar reader, against `numpy.lib.format` as the oracle."""

from __future__ import annotations

import io
import threading
from typing import Any

import numpy as np
import pytest
from numpy.lib import format as npy_format

from allocsvc.codec import npz

SHAPES = [(), (0,), (3,), (3, 4), (2, 3, 6), (100_000, 2, 6)]
DTYPES = ["<f8", "<f4", "|i1", "<i8", ">f8", "|b1"]


def _npy_bytes(shape: tuple[int, ...], dtype: str, version: tuple[int, int]) -> bytes:
    buffer = io.BytesIO()
    fields = {"descr": dtype, "fortran_order": False, "shape": shape}
    if version == (1, 0):
        npy_format.write_array_header_1_0(buffer, fields)
    else:
        npy_format.write_array_header_2_0(buffer, fields)
    return buffer.getvalue()


@pytest.mark.parametrize("version", [(1, 0), (2, 0)])
@pytest.mark.parametrize("dtype", DTYPES)
@pytest.mark.parametrize("shape", SHAPES)
def test_headers_numpy_writes_read_as_numpy_reads_them(
    shape: tuple[int, ...], dtype: str, version: tuple[int, int]
) -> None:
    written = _npy_bytes(shape, dtype, version)
    oracle = io.BytesIO(written)
    npy_format.read_magic(oracle)
    reader = npy_format.read_array_header_1_0 if version == (1, 0) else (
        npy_format.read_array_header_2_0
    )
    expected = reader(oracle)
    handle = io.BytesIO(written + b"data")
    assert npz._read_npy_header(handle) == expected
    assert handle.tell() == len(written)  # left at the data


def test_fortran_order_and_other_key_orders_are_read() -> None:
    text = "{'shape': (2, 3), 'fortran_order': True, 'descr': '<f8'}"
    header = b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text.encode()
    assert npz._read_npy_header(io.BytesIO(header)) == ((2, 3), True, np.dtype("<f8"))


@pytest.mark.parametrize(
    "text",
    [
        "{'descr': '<f8', 'fortran_order': False}",  # a key missing
        "{'descr': '<f8', 'descr': '<f8', 'shape': (3,)}",  # a key twice
        "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), 'extra': 1}",
        "{'descr': [('a', '<f8')], 'fortran_order': False, 'shape': (3,)}",  # structured
        "{'descr': '<zz', 'fortran_order': False, 'shape': (3,)}",  # no such dtype
        "{'descr': '<f8', 'fortran_order': 0, 'shape': (3,)}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': (-3,)}",
        "{'descr': '<f8', 'fortran_order': False, 'shape': 3}",
        "__import__('os')",
    ],
)
def test_anything_else_is_refused_for_np_load_to_report(text: str) -> None:
    header = b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text.encode()
    assert npz._read_npy_header(io.BytesIO(header)) is None


@pytest.mark.parametrize("head", [b"", b"\x93NUMPY", b"\x93NUMPY\x04\x00\x10\x00", b"PK\x03\x04"])
def test_cut_or_foreign_magic_is_refused(head: bytes) -> None:
    assert npz._read_npy_header(io.BytesIO(head)) is None


def test_many_threads_read_archives_at_once() -> None:
    """Eight threads reading archives at once all get their arrays (no `ast` race)."""
    arrays = {"a": np.arange(12.0).reshape(3, 4), "b": np.arange(5, dtype=np.int8)}
    archive = bytes(npz.npz_bytes(arrays))
    failures: list[Any] = []

    def read() -> None:
        try:
            for _ in range(200):
                answer = npz.read_npz(archive)
                if not all(np.array_equal(answer[name], arrays[name]) for name in arrays):
                    failures.append("wrong arrays")
        except Exception as exc:  # noqa: BLE001 — reported by the assertion below
            failures.append(exc)

    threads = [threading.Thread(target=read) for _ in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(60)
    assert failures == [] and not any(thread.is_alive() for thread in threads)
