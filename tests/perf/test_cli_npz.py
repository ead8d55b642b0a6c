"""``allocsvc solve FILE.npz --out OUT.npz`` round trip, and clear errors for wrong inputs."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from allocsvc.kernels import batched

from ..cli_runner import run_cli


def _arrays(k: int = 500, n: int = 3, cost: bool = True) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(11)
    out = {
        "grapple_positions": rng.normal(size=(k, n, 3)),
        "com": rng.normal(size=(k, 3)) * 0.1,
        "required_wrench": rng.normal(size=(k, 6)) * 20,
    }
    if cost:
        out["cost_diagonal"] = rng.uniform(0.5, 3.0, size=(k, n, 6))
    return out


@pytest.mark.parametrize(("cost", "engine"), [(True, "auto"), (False, "auto"), (True, "numba")])
def test_npz_round_trip(tmp_path: Path, cost: bool, engine: str) -> None:
    arrays = _arrays(cost=cost)
    source, target = tmp_path / "in.npz", tmp_path / "out.npz"
    np.savez(source, **arrays)
    result = run_cli("solve", str(source), "--out", str(target), "--engine", engine)
    assert result.returncode == 0, result.stderr
    with np.load(target) as out:
        assert sorted(out.files) == ["residual", "status", "wrenches"]
        wrenches, residual = out["wrenches"], out["residual"]
        assert out["status"].dtype == np.int8 and np.all(out["status"] == 0)
    expected, _ = batched.solve_batch_numpy(
        arrays["grapple_positions"],
        arrays["com"],
        arrays["required_wrench"],
        arrays.get("cost_diagonal"),
    )
    assert wrenches.shape == (500, 3, 6) and residual.shape == (500,)
    np.testing.assert_allclose(wrenches, expected, rtol=1e-12, atol=1e-12)
    assert np.all(residual < 1e-10)


def test_npz_detected_by_magic_on_stdin_and_written_to_stdout(tmp_path: Path) -> None:
    source = tmp_path / "in.bin"
    np.savez(open(source, "wb"), **_arrays(k=20))
    result = run_cli("solve", "-", "--out", "-", stdin=source.read_bytes())
    assert result.returncode == 0, result.stderr
    target = tmp_path / "out.npz"
    target.write_bytes(result.stdout)
    with np.load(target) as out:
        assert out["wrenches"].shape == (20, 3, 6)


@pytest.mark.parametrize(
    ("change", "name"),
    [
        ({"grapple_positions": np.zeros((500, 3, 2))}, "grapple_positions"),
        ({"com": np.zeros((499, 3))}, "com"),
        ({"required_wrench": np.zeros((500, 3))}, "required_wrench"),
        ({"cost_diagonal": np.ones((500, 2, 6))}, "cost_diagonal"),
        ({"cost_diagonal": -np.ones((500, 3, 6))}, "cost_diagonal"),
        ({"bogus": np.zeros(3)}, "bogus"),
    ],
)
def test_wrong_arrays_are_named(tmp_path: Path, change: dict[str, np.ndarray], name: str) -> None:
    arrays = _arrays()
    arrays.update(change)
    source = tmp_path / "in.npz"
    np.savez(source, **arrays)
    result = run_cli("solve", str(source), "--out", str(tmp_path / "out.npz"))
    assert result.returncode == 1
    error = json.loads(result.stderr.decode().strip().splitlines()[-1])["error"]
    assert error["code"] == "invalid_request"
    assert error["path"] == "/" + name and name in error["message"]
    assert not (tmp_path / "out.npz").exists()


def test_missing_array_and_missing_out_and_non_finite(tmp_path: Path) -> None:
    arrays = _arrays()
    del arrays["com"]
    source = tmp_path / "in.npz"
    np.savez(source, **arrays)
    result = run_cli("solve", str(source), "--out", str(tmp_path / "o.npz"))
    assert result.returncode == 1 and b'"/com"' in result.stderr
    arrays = _arrays()
    np.savez(source, **arrays)
    result = run_cli("solve", str(source))
    assert result.returncode == 1 and b"--out" in result.stderr
    arrays["required_wrench"][7, 2] = np.nan
    np.savez(source, **arrays)
    result = run_cli("solve", str(source), "--out", str(tmp_path / "o.npz"))
    assert result.returncode == 1
    error = json.loads(result.stderr)["error"]
    assert error["path"] == "/required_wrench" and "problem 7" in error["message"]
