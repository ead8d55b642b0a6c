"""The ``.npz`` writer and reader in-process: names, zip stamps, alignment, views."""

from __future__ import annotations

import io
import time
import zipfile

import numpy as np
import pytest

from allocsvc.codec import npz

pytestmark = pytest.mark.fast


def test_is_npz_by_name_or_by_the_zip_magic() -> None:
    assert npz.is_npz("batch.NPZ")
    assert npz.is_npz("batch.bin", b"PK\x03\x04rest")
    assert not npz.is_npz("batch.bin", b"\x93NUMPY")
    assert not npz.is_npz("batch.bin")


def test_an_unknown_array_is_named_on_the_wire() -> None:
    with pytest.raises(npz.ColumnarError) as raised:
        npz.check_names({"grapple_positions": 0, "com": 0, "required_wrench": 0, "zeta": 0, "b": 0})
    assert raised.value.to_wire() == {
        "error": {
            "code": "invalid_request",
            "message": "unknown array(s) b, zeta; expected "
            "grapple_positions, com, required_wrench, cost_diagonal",
            "path": "/b",
        }
    }


def test_the_written_members_carry_todays_dos_stamp() -> None:
    for _ in range(3):  # a minute may turn between the two clocks: then try again
        before = time.localtime()
        payload = bytes(npz.npz_bytes({"a": np.arange(3.0)}))
        after = time.localtime()
        if before.tm_min == after.tm_min:
            break
    stamp = zipfile.ZipFile(io.BytesIO(payload)).infolist()[0].date_time
    assert stamp[:5] == (after.tm_year, after.tm_mon, after.tm_mday, after.tm_hour, after.tm_min)
    assert before.tm_sec // 2 * 2 <= stamp[5] <= after.tm_sec // 2 * 2


@pytest.mark.parametrize("name_length", range(1, 70))
def test_every_member_is_aligned_and_read_back_as_a_view(name_length: int) -> None:
    arrays = {"x" * name_length: np.arange(6.0).reshape(2, 3), "y": np.arange(5, dtype=np.int8)}
    payload = bytes(npz.npz_bytes(arrays))
    viewed = npz.view_npz(payload)
    assert viewed is not None
    start = np.frombuffer(payload, np.uint8).ctypes.data
    for name, array in arrays.items():
        assert (viewed[name].ctypes.data - start) % npz.ALIGN == 0
        np.testing.assert_array_equal(viewed[name], array)
        assert viewed[name].dtype == array.dtype
    with np.load(io.BytesIO(payload)) as archive:  # numpy reads it too, CRC-32 checked
        for name, array in arrays.items():
            np.testing.assert_array_equal(archive[name], array)
