"""The fast subset's marker, the property tests' hypothesis profile, the slow tests first, the
compiled kernels compiled once before xdist's workers start.

The fast subset is the list ``[tool.mutmut] pytest_add_cli_args_test_selection`` of
pyproject.toml — the tests mutation testing runs (`tests.mutation`) — and every test collected
from it carries the ``fast`` marker, so that ``python3 -m pytest -q -m fast`` runs it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
import tomllib
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import TYPE_CHECKING, Any

import pytest
from hypothesis import Phase, settings

if TYPE_CHECKING:
    from allocsvc.client import Client

    from .service.conftest import RunningService

ROOT = Path(__file__).resolve().parents[1]

# Property tests are seeded: the same examples every run, no example database that a failure
# (or a mutant under test) would leave behind, and no deadline on a shared 2-core machine.
# Under mutation testing (`tests.mutation` sets ALLOCSVC_HYPOTHESIS_PROFILE=mutation) a failing
# example is not shrunk: the verdict is all that is wanted, and shrinking takes minutes.
settings.register_profile("allocsvc", derandomize=True, database=None, deadline=None)
settings.register_profile(
    "mutation", settings.get_profile("allocsvc"), phases=(Phase.explicit, Phase.generate)
)
settings.load_profile(os.environ.get("ALLOCSVC_HYPOTHESIS_PROFILE", "allocsvc"))


def fast_subset() -> tuple[Path, ...]:
    """The fast subset's paths, from pyproject.toml."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    return tuple(
        ROOT / path for path in data["tool"]["mutmut"]["pytest_add_cli_args_test_selection"]
    )


FAST_SUBSET = fast_subset()


SLOW_FIRST = tuple(
    ROOT / "tests" / name
    for name in (
        "reliability/test_live_fuzz.py",
        "perf/test_bench_quick.py",
        "test_readme_commands.py",
        "reliability/test_fuzz_codec.py",
        "clients/test_clients.py",
        "test_cli_motion.py",
        "reliability/test_live_load.py",
        "reliability/test_live_restart.py",
    )
)
"""Files whose tests take tens of seconds each, run first: two xdist workers (``-n 2``, work
stealing) then end on short tests instead of one of them finishing a long one alone. Only the
order changes (each file's tests keep theirs); a file missing here merely runs in its place."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if any(item.path == path or item.path.is_relative_to(path) for path in FAST_SUBSET):
            item.add_marker(pytest.mark.fast)
    rank = {path: index for index, path in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.path, len(SLOW_FIRST)))  # stable


KERNEL_CACHE_WARM_UPS = (
    "from allocsvc.kernels import batched, fast, programs\n"
    "from allocsvc.solvers import daqp_native\n"
    "from allocsvc.allocation.limits import row_program\n"
    "from allocsvc.codec import columnar\n"
    "programs.install(); batched.warm_up(); columnar.warm_up(); fast.warm_up()",
    "from allocsvc.kernels import limit_rows, programs, request_bytes, request_rows, requests\n"
    "from allocsvc.kernels import robot_kernels\n"
    "kernel = programs.compile_entry(request_rows, 'solve_requests')\n"
    "requests._run(kernel, *requests._trivial_request())\n"
    "pack = programs.compile_entry(request_bytes, 'pack_requests', base=request_rows)\n"
    "requests._pack(pack, [requests._TRIVIAL_REQUEST_BYTES], [1])\n"
    "robot_kernels.install(); limit_rows.install()",
)
"""Two halves of the kernels' compilation, one per core: the program kernels (with the entries
built on them in higher layers, which `programs.install` installs once their modules are
imported: DAQP's, `allocsvc.solvers.daqp_native`, and the binding-limits QP's,
`allocsvc.allocation.limits.row_program`) and the batch kernels (the one signature each that
every caller's batches call, a received columnar payload's too: `batched.solve_batch` passes
read-only inputs, so `columnar.warm_up` after `batched.warm_up` only loads); the request kernel
and the plain pass (the same dispatchers, sources and signatures as
`allocsvc.kernels.requests.warm_up`'s, so numba's cache keys are the same) with the robot and
limit kernels its warm-up compiles beside them. The halves take about the same CPU time
(`benchmarks/kernel_compile.py --halves`). Every kernel a service's warm-up compiles must be
here: a kernel left out is compiled by each service process a test starts, in the background,
while its queries wait for the CPU."""


def warm_kernel_cache() -> str:
    """Compile every numba kernel into its on-disk cache (``__pycache__`` beside the source),
    in two subprocesses side by side; a one-line account of what it took.

    numba keys its cache by the source file's path and mtime, so a fresh clone has none: without
    this, each xdist worker and every service or CLI process a test starts before some process
    has written the cache compiles the kernels itself (tens of seconds of CPU each). numba
    writes each cache file to a temporary name and renames it, so processes sharing the cache
    read whole files; after this they only load.
    """
    start = time.perf_counter()
    children = [
        subprocess.Popen(
            [sys.executable, "-c", script],
            cwd=ROOT,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        for script in KERNEL_CACHE_WARM_UPS
    ]
    errors = [child.communicate()[1].strip() for child in children]
    elapsed = time.perf_counter() - start
    failed = [
        (error.splitlines() or ["no message"])[-1]
        for child, error in zip(children, errors, strict=True)
        if child.returncode
    ]
    if failed:
        return f"numba kernel cache: warm-up failed after {elapsed:.1f} s ({'; '.join(failed)})"
    return f"numba kernel cache: ready in {elapsed:.1f} s"


def pytest_sessionstart(session: pytest.Session) -> None:
    """Under xdist (``-n``), compile the kernels once in the controller before the workers
    start (xdist starts them in its own, later, ``pytest_sessionstart``)."""
    config = session.config
    distributed = bool(config.getoption("numprocesses", default=None))
    if hasattr(config, "workerinput") or not distributed or os.environ.get("ALLOCSVC_NO_NUMBA"):
        return
    from allocsvc.kernels.batched import HAVE_NUMBA

    if HAVE_NUMBA:
        config.get_terminal_writer().line(warm_kernel_cache())


# -- the live service, one default instance per xdist worker for every test directory ----------
# (defined here, not in tests/service/conftest.py, so that tests/service, tests/reliability,
# tests/compliance and tests/clients share it: a conftest's fixture imported into another
# directory's conftest would be a second fixture, and a second instance per worker)


@pytest.fixture(scope="session")
def start_service() -> Iterator[Callable[..., RunningService]]:
    """Start extra instances (``start_service("--no-cross-check")``, keywords as `RunningService`);
    each is stopped at the end with SIGTERM and must exit 0 with an empty stdout."""
    from .service.conftest import RunningService

    started: list[RunningService] = []

    def start(*extra: str, **options: Any) -> RunningService:
        instance = RunningService(*extra, **options)
        started.append(instance)
        return instance

    yield start
    failures = []
    for instance in started:
        if instance.process.poll() is not None and instance.process.returncode == 0:
            continue  # a test already stopped it and checked it
        code = instance.terminate()
        out = instance.stdout()
        if code != 0 or out:
            failures.append(f"{instance.endpoint}: exit {code}, stdout {out[:200]!r}")
    assert not failures, failures


@pytest.fixture(scope="session")
def service(start_service: Callable[..., RunningService]) -> RunningService:
    """The shared instance with default options."""
    return start_service()


@pytest.fixture(scope="session")
def client(service: RunningService) -> Iterator[Client]:
    """A `Client` of the shared instance."""
    with service.client() as connected:
        yield connected
