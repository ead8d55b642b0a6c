"""The .npz reader and writer (`allocsvc.codec.npz`), the columnar CLI's forked numpy solve
(`allocsvc.cli.fork_pool`) and its argv fast path (`allocsvc.cli.columnar`)."""

from __future__ import annotations

import io
import os
import zipfile
import zlib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from allocsvc.cli import columnar, fork_pool
from allocsvc.codec import npz
from allocsvc.kernels import batched

from ..cli_runner import run_cli
from ..random_problems import random_columnar_batch


def _arrays(k: int, n: int = 2, seed: int = 5) -> dict[str, Any]:  # Any: np.savez(**arrays)
    return random_columnar_batch(k, n, seed)


@pytest.mark.parametrize("split", [1, 7, 4096, 99_999])
def test_crc32_combine_matches_zlib(split: int) -> None:
    data = np.random.default_rng(1).bytes(100_000)
    combined = npz.crc32_combine(
        zlib.crc32(data[:split]), zlib.crc32(data[split:]), len(data) - split
    )
    assert combined == zlib.crc32(data)


def test_parallel_crc32_matches_zlib(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(npz, "CRC_PART_MIN_BYTES", 1000)
    monkeypatch.setattr(npz, "usable_cores", lambda: 3)
    data = np.random.default_rng(2).bytes(10_007)
    assert npz.parallel_crc32(memoryview(data), 12345) == zlib.crc32(data, 12345)


def test_written_npz_is_a_standard_aligned_zip(tmp_path: Path) -> None:
    arrays = {"wrenches": np.arange(60.0).reshape(5, 2, 6), "residual": np.arange(5.0)}
    target = tmp_path / "out.npz"
    with open(target, "wb") as handle:
        npz.write_npz(handle, arrays)
    with zipfile.ZipFile(target) as archive:
        assert archive.testzip() is None  # every CRC-32 checks
        assert [i.compress_type for i in archive.infolist()] == [zipfile.ZIP_STORED] * 2
    with np.load(target) as loaded:
        assert loaded.files == ["wrenches", "residual"]
        for name, array in arrays.items():
            np.testing.assert_array_equal(loaded[name], array)
    mapped = npz.map_npz(str(target))
    assert mapped is not None
    for name, array in arrays.items():
        assert mapped[name].flags.aligned and mapped[name].ctypes.data % npz.ALIGN == 0
        np.testing.assert_array_equal(mapped[name], array)


def test_mapped_input_equals_np_load_and_unusual_inputs_fall_back(tmp_path: Path) -> None:
    arrays = _arrays(50)
    plain, packed = tmp_path / "plain.npz", tmp_path / "packed.npz"
    np.savez(plain, **arrays)
    np.savez_compressed(packed, **arrays)
    mapped = npz.map_npz(str(plain))
    assert mapped is not None and sorted(mapped) == sorted(arrays)
    for name, array in arrays.items():
        np.testing.assert_array_equal(mapped[name], array)
        assert mapped[name].flags.writeable  # copy-on-write mapping
    assert npz.map_npz(str(packed)) is None
    loaded = npz.load_arrays(str(packed))  # through np.load
    np.testing.assert_array_equal(loaded["com"], arrays["com"])
    fortran = tmp_path / "fortran.npz"
    np.savez(fortran, **{**arrays, "com": np.asfortranarray(arrays["com"])})
    assert npz.map_npz(str(fortran)) is None
    (tmp_path / "junk.npz").write_bytes(b"PK\x03\x04 not really a zip")
    assert npz.map_npz(str(tmp_path / "junk.npz")) is None
    with pytest.raises(npz.ColumnarError, match="cannot read"):
        npz.load_arrays(str(tmp_path / "junk.npz"))


def test_forked_solve_is_bit_identical_to_the_serial_fallback(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    monkeypatch.setattr(fork_pool, "FORK_MIN_PROBLEMS", 100)
    monkeypatch.setattr(fork_pool, "usable_cores", lambda: 3)
    arrays = _arrays(1001, n=3)
    done: list[int] = []
    wrenches, residual = fork_pool.solve_numpy_forked(
        arrays["grapple_positions"],
        arrays["com"],
        arrays["required_wrench"],
        arrays["cost_diagonal"],
        done.append,
    )
    expected, expected_residual = batched.solve_batch_numpy(
        arrays["grapple_positions"],
        arrays["com"],
        arrays["required_wrench"],
        arrays["cost_diagonal"],
    )
    np.testing.assert_array_equal(wrenches, expected)
    np.testing.assert_array_equal(residual, expected_residual)
    assert sum(done) == 1001


def test_output_overwritten_in_place_is_cut_to_length(tmp_path: Path) -> None:
    arrays = _arrays(300)
    source, target = tmp_path / "in.npz", tmp_path / "out.npz"
    np.savez(source, **arrays)
    target.write_bytes(b"x" * 1_000_000)  # longer than the result
    result = run_cli("solve", str(source), "--out", str(target))
    assert result.returncode == 0, result.stderr
    with zipfile.ZipFile(target) as archive:
        assert archive.testzip() is None
    with np.load(target) as out:
        assert out["wrenches"].shape == (300, 2, 6)


def test_input_file_as_its_own_output(tmp_path: Path) -> None:
    arrays = _arrays(300)
    source = tmp_path / "in.npz"
    np.savez(source, **arrays)
    expected, _ = batched.solve_batch_numpy(*arrays.values())
    result = run_cli("solve", str(source), "--out", str(source))
    assert result.returncode == 0, result.stderr
    with np.load(source) as out:
        np.testing.assert_allclose(out["wrenches"], expected, rtol=1e-12, atol=1e-12)


def test_numba_engine_gets_aligned_writable_copies(tmp_path: Path) -> None:
    from allocsvc.kernels.batched import HAVE_NUMBA

    if not HAVE_NUMBA:  # installed but turned off (ALLOCSVC_NO_NUMBA=1, as mutation runs do)
        pytest.skip("numba is not in use")
    arrays = _arrays(300)
    source = tmp_path / "in.npz"
    np.savez(source, **arrays)
    mapped = npz.load_arrays(str(source))
    assert not mapped["grapple_positions"].flags.aligned  # np.savez leaves it at offset 199
    wrenches, _ = columnar.solve_arrays(mapped, engine="numba")
    expected, _ = batched.solve_batch_numpy(*arrays.values())
    np.testing.assert_allclose(wrenches, expected, rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize(
    "argv",
    [
        [],
        ["solve"],
        ["solve", "in.json", "--out", "o"],
        ["solve", "-", "--out", "o.npz"],
        ["solve", "in.npz", "--out"],
        ["solve", "in.npz", "--out", "a", "--out", "b"],
        ["solve", "in.npz", "--ou", "a"],
        ["solve", "in.npz", "--engine", "fast", "--out", "a"],
        ["solve", "in.npz", "--out", "a", "--cross-check"],
        ["solve", "in.npz", "--help"],
        ["--log-level", "INFO", "solve", "in.npz", "--out", "a"],
        ["decompose", "in.npz", "--out", "a"],
    ],
)
def test_argv_fast_path_leaves_other_command_lines_to_the_parser(argv: list[str]) -> None:
    assert columnar.run_npz_argv(argv) is None


def test_argv_fast_path_serves_the_npz_forms(tmp_path: Path) -> None:
    source = str(tmp_path / "in.npz")
    np.savez(source, **_arrays(20))
    targets = [str(tmp_path / f"out{i}.npz") for i in range(3)]
    forms = [
        ["solve", source, "--out", targets[0]],
        ["solve", f"--out={targets[1]}", source, "--engine=numpy"],
        ["solve", "--engine", "auto", "--out", targets[2], source],
    ]
    for argv, target in zip(forms, targets, strict=True):
        assert columnar.run_npz_argv(argv) == 0
        with np.load(target) as out:
            assert out["wrenches"].shape == (20, 2, 6)


def test_stdout_output_is_the_same_archive(tmp_path: Path) -> None:
    source = tmp_path / "in.npz"
    np.savez(source, **_arrays(40))
    target = tmp_path / "out.npz"
    stdout = io.BytesIO()
    assert columnar.run_npz(str(source), "-", stdout) == 0
    assert columnar.run_npz(str(source), str(target), io.BytesIO()) == 0
    file_bytes = target.read_bytes()
    assert len(stdout.getvalue()) == len(file_bytes) == os.path.getsize(target)
    with np.load(io.BytesIO(stdout.getvalue())) as out:
        assert out["residual"].shape == (40,)


@pytest.mark.parametrize("bad", [10, 990])  # in the parent's slice, in a child's
def test_forked_solve_names_a_non_positive_cost_in_any_slice(
    monkeypatch: pytest.MonkeyPatch, bad: int
) -> None:
    monkeypatch.setattr(fork_pool, "FORK_MIN_PROBLEMS", 100)
    monkeypatch.setattr(fork_pool, "usable_cores", lambda: 2)
    arrays = _arrays(1000)
    arrays["cost_diagonal"][bad, 1, 4] = 0.0
    with pytest.raises(npz.ColumnarError, match="cost_diagonal") as error:
        columnar.solve_arrays(arrays, show_progress=False)
    assert error.value.array == "cost_diagonal"


def test_seekable_and_unseekable_outputs_are_the_same_bytes(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(npz, "CRC_PART_MIN_BYTES", 1000)  # the patched path for wrenches
    moment = npz.time.strptime("2024-05-06 07:08:10", "%Y-%m-%d %H:%M:%S")
    monkeypatch.setattr(npz.time, "localtime", lambda: moment)
    arrays = {"wrenches": np.arange(7200.0).reshape(600, 2, 6), "residual": np.ones(600)}
    target = tmp_path / "out.npz"
    with open(target, "wb") as handle:
        npz.write_npz(handle, arrays)  # seekable: CRC patched into the local header
    piped = io.BytesIO()
    unseekable = io.BufferedWriter(_Unseekable(piped))
    npz.write_npz(unseekable, arrays)
    unseekable.flush()
    assert target.read_bytes() == piped.getvalue()
    with zipfile.ZipFile(target) as archive:
        assert archive.testzip() is None


class _Unseekable(io.RawIOBase):
    def __init__(self, sink: io.BytesIO) -> None:
        self.sink = sink

    def writable(self) -> bool:
        return True

    def write(self, data: object) -> int:
        return self.sink.write(data)  # type: ignore[arg-type]


def test_a_member_claiming_more_bytes_than_the_file_falls_back(tmp_path: Path) -> None:
    source = tmp_path / "in.npz"
    np.savez(source, **_arrays(50))
    cut = tmp_path / "cut.npz"
    data = source.read_bytes()
    cut.write_bytes(data[:1000] + data[-300:])  # members' data gone, central directory kept
    assert npz.map_npz(str(cut)) is None
    with pytest.raises(npz.ColumnarError):
        npz.load_arrays(str(cut))


def test_forked_solve_without_a_process_to_spare_solves_every_slice_here(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    def no_fork() -> int:
        raise BlockingIOError("fork: Resource temporarily unavailable")

    monkeypatch.setattr(fork_pool, "FORK_MIN_PROBLEMS", 100)
    monkeypatch.setattr(fork_pool, "usable_cores", lambda: 3)
    monkeypatch.setattr(fork_pool, "fork_process", no_fork)
    arrays = _arrays(500)
    wrenches, _ = columnar.solve_arrays(arrays, show_progress=False, engine="numpy")
    expected, _ = batched.solve_batch_numpy(*arrays.values())
    np.testing.assert_array_equal(wrenches, expected)
