"""The layers: the core imports neither zenoh nor the CLI libraries, nor does any I/O layer."""

from __future__ import annotations

import subprocess
import sys

import pytest

FORBIDDEN_IN_CORE = (
    "zenoh",
    "tqdm",
    "matplotlib",
    "orjson",
    "fastjsonschema",
    "argparse",
    "allocsvc.cli",
    "allocsvc.service",
    "allocsvc.codec",
    "allocsvc.client",
    "cvxpy",
    "qpsolvers",
)


def _modules_after(statement: str) -> set[str]:
    code = f"import sys; {statement}; print('\\n'.join(sorted(sys.modules)))"
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=120
    )
    return set(result.stdout.split())


def test_core_is_pure_numerics() -> None:
    loaded = _modules_after("from allocsvc.core import *; import allocsvc.kernels.packed")
    assert "numpy" in loaded and "pinocchio" in loaded
    leaked = [m for m in FORBIDDEN_IN_CORE if m in loaded]
    assert leaked == [], f"allocsvc.core pulled in {leaked}"


def test_the_batched_kernel_module_needs_neither_pinocchio_nor_numba_at_import() -> None:
    """The columnar CLI's start-up: `allocsvc.kernels.batched` alone (re-exports are lazy)."""
    loaded = _modules_after("import allocsvc.kernels.batched")
    assert "numpy" in loaded
    assert "pinocchio" not in loaded and "numba" not in loaded


def test_the_columnar_entry_point_starts_lean() -> None:
    """``python -m allocsvc.cli.columnar`` (and ``allocsvc solve IN.npz``): numpy and the .npz
    module only, no solvers, no JSON codec, no CLI libraries until an error or a terminal."""
    loaded = _modules_after("import allocsvc.cli.columnar")
    assert "numpy" in loaded and "allocsvc.codec.npz" in loaded
    heavy = ("pinocchio", "numba", "orjson", "jsonschema_rs", "tqdm", "argparse", "zenoh")
    assert [m for m in heavy if m in loaded] == []
    assert [m for m in loaded if m.startswith(("allocsvc.solvers", "allocsvc.core."))] == []


@pytest.mark.parametrize(
    "module",
    ["allocsvc", "allocsvc.codec", "allocsvc.codec.dispatch", "allocsvc.allocation.allocate"],
)
def test_library_layers_do_not_import_zenoh_or_cli(module: str) -> None:
    loaded = _modules_after(f"import {module}")
    assert "zenoh" not in loaded and "tqdm" not in loaded and "allocsvc.cli" not in loaded
