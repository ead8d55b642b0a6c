"""The ``.npy`` header parser of the columnar reader, against `numpy.lib.format` as the oracle."""

from __future__ import annotations

import ast
import io
import json
import threading
import zipfile
from typing import Any

import numpy as np
import pytest
from numpy.lib import format as npy_format

from allocsvc.codec import npz
from allocsvc.codec.columnar import handle_columnar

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
    reader = (
        npy_format.read_array_header_1_0
        if version == (1, 0)
        else (npy_format.read_array_header_2_0)
    )
    expected = reader(oracle)
    handle = io.BytesIO(written + b"data")
    assert npz.read_npy_header(handle) == expected
    assert handle.tell() == len(written)  # left at the data


def test_fortran_order_and_other_key_orders_are_read() -> None:
    text = "{'shape': (2, 3), 'fortran_order': True, 'descr': '<f8'}"
    header = b"\x93NUMPY\x01\x00" + len(text).to_bytes(2, "little") + text.encode()
    assert npz.read_npy_header(io.BytesIO(header)) == ((2, 3), True, np.dtype("<f8"))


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
    assert npz.read_npy_header(io.BytesIO(header)) is None


@pytest.mark.parametrize("head", [b"", b"\x93NUMPY", b"\x93NUMPY\x04\x00\x10\x00", b"PK\x03\x04"])
def test_cut_or_foreign_magic_is_refused(head: bytes) -> None:
    assert npz.read_npy_header(io.BytesIO(head)) is None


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


def _header(text: str, version: tuple[int, int] = (1, 0)) -> bytes:
    encoded = text.encode("utf-8" if version[0] == 3 else "latin-1")
    length = len(encoded).to_bytes(2 if version[0] == 1 else 4, "little")
    return b"\x93NUMPY" + bytes(version) + length + encoded


def _numpy_refuses(header: bytes) -> bool:
    try:
        npy_format.read_array(io.BytesIO(header + bytes(24)))  # what np.load reads a member with
    except ValueError:
        return True
    return False


PLAIN = "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }"


@pytest.mark.parametrize(
    ("text", "version"),
    [
        (PLAIN, (1, 1)),  # a minor version numpy does not read
        (PLAIN, (2, 7)),
        (PLAIN.replace("(3,)", "(3)"), (1, 0)),  # an int, not a tuple
        (PLAIN.replace("(3,)", "(03,)"), (1, 0)),  # not a Python int literal
        (PLAIN.replace("(3,)", "(\u0663,)"), (3, 0)),  # ARABIC-INDIC DIGIT THREE
        (PLAIN.replace(", 'shape'", ",\xa0'shape'"), (1, 0)),  # no-break space
        (PLAIN.replace(", 'shape'", ",\x0b'shape'"), (1, 0)),  # vertical tab
        (PLAIN.replace("(3,)", "(3,\u2003)"), (3, 0)),  # EM SPACE
        (PLAIN.replace("'<f8'", "'<f8\n'"), (1, 0)),  # a line break inside a string
    ],
)
def test_what_numpy_refuses_is_refused(text: str, version: tuple[int, int]) -> None:
    """Nothing numpy would refuse is read as an array (a network payload's header)."""
    header = _header(text, version)
    assert _numpy_refuses(header)
    assert npz.read_npy_header(io.BytesIO(header)) is None


@pytest.mark.parametrize(
    "text",
    [
        PLAIN.replace(", 'shape'", ",\x0c'shape'"),  # form feed: Python skips it
        PLAIN.replace(", 'shape'", ",\r\n\t'shape'"),
        PLAIN.replace("(3,)", "( 3 , )"),
        "{'descr': '<f8', 'fortran_order': False, 'shape': (0, 3)}",
    ],
)
def test_white_space_python_skips_is_read_as_numpy_reads_it(text: str) -> None:
    array = npy_format.read_array(io.BytesIO(_header(text) + bytes(24)))
    assert npz.read_npy_header(io.BytesIO(_header(text))) == (array.shape, False, array.dtype)


def _archive_of(npy: bytes) -> bytes:
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w", zipfile.ZIP_STORED) as archive:
        archive.writestr("grapple_positions.npy", npy)
    return buffer.getvalue()


@pytest.mark.parametrize("shape", [(2**70,), (2**32, 2**32, 3), (0, 2**70)])
def test_a_size_beyond_64_bits_is_a_columnar_error_not_an_overflow(shape: tuple[int, ...]) -> None:
    """A product of sizes must neither raise OverflowError (an internal error on the wire) nor
    wrap around to a small size."""
    text = f"{{'descr': '<f8', 'fortran_order': False, 'shape': {shape}, }}"
    payload = _archive_of(_header(text) + bytes(24))
    assert npz.view_npz(payload) is None  # not a view: np.load reports it
    with pytest.raises(npz.ColumnarError, match=r"cannot read the \.npz input"):
        npz.read_npz(payload)
    outcome = handle_columnar("solve", payload, 1000, 8)
    assert not outcome.ok
    assert json.loads(bytes(outcome.body))["error"]["code"] == "invalid_request"


def test_a_header_longer_than_numpys_cap_is_refused_as_numpy_refuses_it() -> None:
    """numpy reads at most 10 000 header bytes from untrusted input; so does the parser, and
    a payload with a longer one is an invalid request, not a view."""
    text = PLAIN + " " * (npz.NPY_MAX_HEADER_BYTES + 1 - len(PLAIN))
    header = _header(text, (2, 0))
    assert _numpy_refuses(header)
    assert npz.read_npy_header(io.BytesIO(header)) is None
    short = _header(text[: npz.NPY_MAX_HEADER_BYTES], (2, 0))
    assert npz.read_npy_header(io.BytesIO(short)) == ((3,), False, np.dtype("<f8"))
    outcome = handle_columnar("solve", _archive_of(header + bytes(24)), 1000, 8)
    assert json.loads(bytes(outcome.body))["error"]["code"] == "invalid_request"


def test_a_long_run_of_white_space_is_read_once() -> None:
    """Two runs of white space side by side (around the optional last comma) made a failing
    match try every split of a run: n²/2 steps, minutes for a megabyte of spaces."""
    text = PLAIN.rstrip(", }") + " " * 1_000_000 + "x"
    assert npz._NPY_DICT.fullmatch(text) is None


@pytest.mark.parametrize("descr", ["01<f8", "3f8", "(2,3)f8", "f8,i4", "<f8,", "2i4"])
def test_a_descr_np_dtype_would_read_with_ast_is_left_to_np_load(
    descr: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """np.dtype parses comma strings and repeats with `ast.literal_eval` (the race this parser
    avoids) and raises SyntaxError for some ('01<f8'), which was an internal error on the wire:
    such a descr is not read here; np.load reads or refuses it, under its lock."""
    text = PLAIN.replace("'<f8'", repr(descr))

    def no_ast(text: str) -> None:
        raise AssertionError(f"ast.literal_eval({text!r}) outside np.load's lock")

    with monkeypatch.context() as patch:
        patch.setattr(ast, "literal_eval", no_ast)
        assert npz.read_npy_header(io.BytesIO(_header(text))) is None
        for plain in ("<f8", "|b1", ">i4", "<U7", "|S3", "<M8[ns]", "<m8[10ms]", "<c16"):
            header = _header(PLAIN.replace("'<f8'", repr(plain)))
            assert npz.read_npy_header(io.BytesIO(header)) == ((3,), False, np.dtype(plain))
    outcome = handle_columnar("solve", _archive_of(_header(text) + bytes(144)), 1000, 8)
    assert json.loads(bytes(outcome.body))["error"]["code"] == "invalid_request"
