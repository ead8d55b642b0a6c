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
    loaded = _modules_after("from allocsvc.core import *; import allocsvc.kernels.requests")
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
    ["allocsvc", "allocsvc.codec", "allocsvc.codec.dispatch", "allocsvc.allocation.allocator"],
)
def test_library_layers_do_not_import_zenoh_or_cli(module: str) -> None:
    loaded = _modules_after(f"import {module}")
    assert "zenoh" not in loaded and "tqdm" not in loaded and "allocsvc.cli" not in loaded


LAYERS = (
    ("allocsvc.errors", "allocsvc.tolerances", "allocsvc.version"),
    ("allocsvc.core",),
    ("allocsvc.kernels",),
    ("allocsvc.robots",),
    ("allocsvc.solvers",),
    ("allocsvc.allocation",),
    ("allocsvc.motion",),
    ("allocsvc.codec",),
    ("allocsvc.transport",),
    ("allocsvc.ros",),  # the ROS 2 node: translates to the codec's requests, beside the service
    ("allocsvc.service", "allocsvc.client", "allocsvc.cli", "allocsvc.__main__"),
)
"""The layers, lowest first: a module may import its own layer and the ones below it."""


def _layer_of(module: str) -> int:
    for rank, prefixes in enumerate(LAYERS):
        if any(module == p or module.startswith(p + ".") for p in prefixes):
            return rank
    return len(LAYERS)  # the package root (`allocsvc`): lazy re-exports of every layer


def _import_graph() -> dict[str, set[str]]:
    """Module → the allocsvc modules it imports (at any level of the file, lazily or not)."""
    import ast
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "allocsvc"
    modules: dict[str, tuple[Path, bool]] = {}
    for path in root.rglob("*.py"):
        parts = ("allocsvc", *path.relative_to(root).with_suffix("").parts)
        is_package = parts[-1] == "__init__"
        modules[".".join(parts[:-1] if is_package else parts)] = (path, is_package)
    graph: dict[str, set[str]] = {}
    for module, (path, is_package) in modules.items():
        targets: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = module.split(".") if is_package else module.split(".")[:-1]
                    base = base[: len(base) - node.level + 1]
                    target = ".".join([*base, *([node.module] if node.module else [])])
                else:
                    target = node.module or ""
                for alias in node.names:
                    sub = f"{target}.{alias.name}"
                    targets.add(sub if sub in modules else target)
            elif isinstance(node, ast.Import):
                targets.update(alias.name for alias in node.names)
        graph[module] = {t for t in targets if t in modules and t != module}
    return graph


def test_every_import_points_to_the_same_layer_or_below() -> None:
    wrong = [
        f"{module} -> {target}"
        for module, targets in _import_graph().items()
        if module != "allocsvc"
        for target in targets
        if _layer_of(target) > _layer_of(module)
    ]
    assert wrong == []


def test_there_are_no_import_cycles() -> None:
    """Package ``__init__`` re-exports aside, no module reaches itself through its imports."""
    graph = {
        module: {t for t in targets if not module.startswith(t + ".")}
        for module, targets in _import_graph().items()
    }
    cycles: list[list[str]] = []
    state: dict[str, int] = {}  # 1: on the current path, 2: done

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in sorted(graph[module]):
            if state.get(target) == 1:
                cycles.append([*path[path.index(target) :], target])
            elif target not in state:
                visit(target, [*path, target])
        state[module] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    assert cycles == []


def test_tolerances_live_in_one_file() -> None:
    """No module but `allocsvc.tolerances` defines a tolerance or threshold of its own."""
    import re
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "allocsvc"
    pattern = re.compile(r"^[A-Z_]*(TOLERANCE|THRESHOLD)[A-Z_]*\s*(:[^=]*)?=", re.M)
    defined = [
        str(path.relative_to(root))
        for path in root.rglob("*.py")
        if path.name != "tolerances.py" and pattern.search(path.read_text(encoding="utf-8"))
    ]
    assert defined == []
