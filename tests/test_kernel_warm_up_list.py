"""The controller's compile-once warm-up (`tests/conftest.py`) names every kernel a service's
warm-up compiles.

A kernel left out is compiled by each service process a test starts, in the background, while
its queries wait for the CPU: in a fresh clone that made the suite slower and the live fuzz time
out. These checks read the sources, so they fail as soon as a kernel is added to the service's
warm-up and not to the list.
"""

from __future__ import annotations

import ast
import inspect
import re
from pathlib import Path

from allocsvc import service
from allocsvc.kernels import requests

from .conftest import KERNEL_CACHE_WARM_UPS

PACKAGE = Path(requests.__file__).resolve().parents[1]
WARM_UPS = "\n".join(KERNEL_CACHE_WARM_UPS)


def _installed_by_request_warm_up() -> set[str]:
    """The modules whose ``install()`` the request kernel's `_compile` calls."""
    tree = ast.parse(inspect.getsource(requests._compile))
    return {
        node.func.value.id
        for node in ast.walk(tree)
        if isinstance(node, ast.Call)
        and isinstance(node.func, ast.Attribute)
        and node.func.attr == "install"
        and isinstance(node.func.value, ast.Name)
    }


def _registered_with_program_install() -> set[str]:
    """Dotted names of the modules that hand `programs.install` an entry (`also_install`)."""
    found = set()
    for path in PACKAGE.rglob("*.py"):
        if re.search(r"^programs\.also_install\(", path.read_text(), re.MULTILINE):
            relative = path.relative_to(PACKAGE.parent).with_suffix("")
            found.add(".".join(relative.parts))
    return found


def test_the_request_warm_up_installs_the_kernels_this_list_knows() -> None:
    installed = _installed_by_request_warm_up()
    assert {"programs", "robot_kernels", "limit_rows"} <= installed  # the check reads them
    missing = {name for name in installed if not re.search(rf"\b{name}\.install\(\)", WARM_UPS)}
    assert not missing, f"the request warm-up installs {sorted(missing)}; the list does not"


def test_every_entry_built_on_the_program_kernels_is_imported_before_their_install() -> None:
    registered = _registered_with_program_install()
    assert "allocsvc.solvers.daqp_native" in registered  # the search finds what it looks for
    missing = set()
    for dotted in registered:
        package, _, module = dotted.rpartition(".")
        if not re.search(rf"from {re.escape(package)} import [\w, ]*\b{module}\b", WARM_UPS):
            missing.add(dotted)
    assert not missing, f"{sorted(missing)} register with programs.install but are not imported"


def _warm_ups_a_service_starts() -> set[str]:
    """``module.function`` of every thread target in `Service.start` named ``*warm_up*``."""
    tree = ast.parse(inspect.getsource(service.Service.start).lstrip().replace("\n    ", "\n"))
    return {
        f"{node.value.value.id}.{node.value.attr}"
        for node in ast.walk(tree)
        if isinstance(node, ast.keyword)
        and node.arg == "target"
        and isinstance(node.value, ast.Attribute)
        and isinstance(node.value.value, ast.Name)
        and "warm_up" in node.value.attr
    }


def test_every_warm_up_a_service_starts_in_a_thread_is_in_the_list() -> None:
    started = _warm_ups_a_service_starts()
    assert "columnar.warm_up" in started  # the check reads them
    missing = {name for name in started if not re.search(rf"\b{re.escape(name)}\(\)", WARM_UPS)}
    assert not missing, f"a service starts {sorted(missing)}; the list does not run them"


def _compile_entry_calls(source: str, names: dict[str, object]) -> set[tuple[str, str, str]]:
    """(module, entry, base module or "") of every ``compile_entry(module, "entry", base=…)``
    call in `source`, each module by its own name (`names` resolves the source's aliases)."""

    def module_name(node: ast.expr) -> str:
        assert isinstance(node, ast.Name), ast.dump(node)
        module = names.get(node.id)
        return str(getattr(module, "__name__", node.id)).rpartition(".")[2]

    found = set()
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Call):
            continue
        called = node.func
        name = called.attr if isinstance(called, ast.Attribute) else getattr(called, "id", "")
        if name != "compile_entry":
            continue
        entry = node.args[1]
        assert isinstance(entry, ast.Constant), ast.dump(entry)
        base = next((keyword.value for keyword in node.keywords if keyword.arg == "base"), None)
        base_name = "" if base is None else module_name(base)
        found.add((module_name(node.args[0]), entry.value, base_name))
    return found


def test_every_entry_the_request_warm_up_compiles_is_compiled_by_the_list() -> None:
    """The request kernel's warm-up compiles entries of its own (the request kernel, the plain
    pass): the list must compile each with the same module, entry and base (numba's cache key)."""
    source = inspect.getsource(requests.warm_up) + inspect.getsource(requests._compile)
    compiled = _compile_entry_calls(source, vars(requests))
    assert ("request_rows", "solve_requests", "") in compiled  # the check reads them
    listed = _compile_entry_calls(WARM_UPS, {})
    missing = compiled - listed
    assert not missing, f"the request warm-up compiles {sorted(missing)}; the list does not"
