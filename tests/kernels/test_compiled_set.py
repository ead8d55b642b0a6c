"""`CompiledSet`: which entry serves, when the compiled ones are built, and what a failure leaves.

The set is generic over its entries: here `build` returns plain Python functions standing for
the compiled ones (telling them apart from the interpreted ones by what they return) and counts
its calls, so the rules are checked in the fast subset, where numba is off. numba being
available is `HAVE_NUMBA`; the tests that install set it for the set's module, since the fast
subset runs with ``ALLOCSVC_NO_NUMBA=1``.
"""

from __future__ import annotations

import logging
import threading
import time
import warnings
from collections.abc import Callable

import numpy as np
import pytest

from allocsvc.kernels import compiled_set
from allocsvc.kernels.compiled_set import CompiledSet, Kernel, quiet

BUILD_SECONDS = 0.2
"""How long a slow build holds the lock: the racing installs all reach it meanwhile."""


def interpreted_entry(x: float) -> str:
    return f"interpreted {x}"


def compiled_entry(x: float) -> str:
    return f"compiled {x}"


class Builds:
    """A `build` that counts its calls, optionally slow or failing."""

    def __init__(self, *, fails: bool = False, seconds: float = 0.0) -> None:
        self.calls = 0
        self.fails = fails
        self.seconds = seconds

    def __call__(self) -> dict[str, Kernel]:
        self.calls += 1
        if self.seconds:
            time.sleep(self.seconds)
        if self.fails:
            raise RuntimeError("no compiler today")
        return {"entry": compiled_entry}


def kernel_set(build: Callable[[], dict[str, Kernel]], ready: bool = True) -> CompiledSet:
    if ready:
        return CompiledSet("the test kernels", {"entry": interpreted_entry}, build)
    return CompiledSet("the test kernels", {"entry": interpreted_entry}, build, lambda: False)


@pytest.fixture
def numba_available(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compiled_set, "HAVE_NUMBA", True)


def test_before_install_the_interpreted_entry_serves_and_nothing_is_built(
    numba_available: None,
) -> None:
    builds = Builds()
    kernels = kernel_set(builds)
    assert kernels.get("entry")(1) == "interpreted 1"
    assert kernels.get("entry", compiled=False)(2) == "interpreted 2"
    assert kernels.find("entry") is None
    assert not kernels.installed()
    assert not kernels.failed()
    assert builds.calls == 0


@pytest.mark.parametrize("asked", [{"compiled": True}, {"wait": True}])
def test_asking_for_or_waiting_for_the_compiled_entry_installs_it(
    numba_available: None, asked: dict[str, bool]
) -> None:
    builds = Builds()
    kernels = kernel_set(builds)
    assert kernels.get("entry", **asked)(3) == "compiled 3"
    assert kernels.installed()
    assert kernels.find("entry") is compiled_entry
    assert builds.calls == 1


def test_once_installed_the_compiled_entry_serves_unless_the_interpreted_is_asked_for(
    numba_available: None,
) -> None:
    builds = Builds()
    kernels = kernel_set(builds)
    kernels.install()
    kernels.install()
    assert builds.calls == 1
    assert kernels.get("entry")(4) == "compiled 4"
    assert kernels.get("entry", compiled=None, wait=False)(5) == "compiled 5"
    assert kernels.get("entry", compiled=False)(6) == "interpreted 6"
    assert kernels.get("entry", compiled=False, wait=True)(7) == "interpreted 7"


def test_an_entry_the_build_lacks_is_served_interpreted(numba_available: None) -> None:
    kernels = CompiledSet(
        "the test kernels",
        {"entry": interpreted_entry, "other": interpreted_entry},
        Builds(),
    )
    assert kernels.get("other", compiled=True)(8) == "interpreted 8"
    assert kernels.get("entry")(9) == "compiled 9"


def test_a_failed_build_is_logged_once_and_leaves_the_interpreted_entries_for_good(
    numba_available: None, caplog: pytest.LogCaptureFixture
) -> None:
    builds = Builds(fails=True)
    kernels = kernel_set(builds)
    with caplog.at_level(logging.ERROR, logger="allocsvc"):
        assert kernels.get("entry", compiled=True)(10) == "interpreted 10"
        assert kernels.get("entry", wait=True)(11) == "interpreted 11"
        kernels.install()
    assert builds.calls == 1
    assert kernels.failed()
    assert not kernels.installed()
    assert kernels.find("entry") is None
    failures = [r.getMessage() for r in caplog.records if r.name == "allocsvc"]
    assert failures == ["compiling the test kernels failed; the interpreted ones serve"]
    assert caplog.records[-1].exc_info is not None


def test_a_set_not_ready_is_not_built_and_not_failed(numba_available: None) -> None:
    builds = Builds()
    kernels = kernel_set(builds, ready=False)
    assert kernels.get("entry", compiled=True)(12) == "interpreted 12"
    kernels.install()
    assert builds.calls == 0
    assert not kernels.failed()
    assert not kernels.installed()


def test_without_numba_nothing_is_built(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(compiled_set, "HAVE_NUMBA", False)
    builds = Builds()
    kernels = kernel_set(builds)
    assert kernels.get("entry", compiled=True)(13) == "interpreted 13"
    kernels.install()
    assert builds.calls == 0
    assert not kernels.installed()


def test_installs_racing_for_the_lock_build_once(numba_available: None) -> None:
    builds = Builds(seconds=BUILD_SECONDS)
    kernels = kernel_set(builds)
    start = threading.Barrier(4)

    def install() -> None:
        start.wait()
        kernels.install()

    threads = [threading.Thread(target=install) for _ in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert builds.calls == 1
    assert kernels.get("entry")(14) == "compiled 14"


def test_installs_racing_with_a_failing_build_try_once(numba_available: None) -> None:
    builds = Builds(fails=True, seconds=BUILD_SECONDS)
    kernels = kernel_set(builds)
    start = threading.Barrier(3)

    def install() -> None:
        start.wait()
        kernels.install()

    threads = [threading.Thread(target=install) for _ in range(3)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert builds.calls == 1
    assert kernels.failed()


def test_quiet_passes_the_arguments_and_result_and_silences_floating_point_warnings() -> None:
    def overflowing(a: np.ndarray, b: float) -> np.ndarray:
        return a * b

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        result = quiet(overflowing)(np.array([1e308, 2.0]), 1e10)
    assert np.isinf(result[0]) and result[1] == 2e10
    with warnings.catch_warnings(), pytest.raises(RuntimeWarning):
        warnings.simplefilter("error")
        overflowing(np.array([1e308]), 1e10)


@pytest.mark.skipif(not compiled_set.HAVE_NUMBA, reason="numba is off: nothing compiles")
def test_every_kernel_module_s_compiled_entries_install() -> None:
    """With numba on, each module's entries compile and serve: a broken warm-up call or
    compile (which would leave the interpreted entries serving, the same bits much slower) is
    a failure here, not a silent slowdown."""
    from allocsvc.allocation.limits import row_program
    from allocsvc.kernels import limit_rows, programs, robot_kernels
    from allocsvc.solvers import daqp_native

    for module in (programs, robot_kernels, limit_rows, daqp_native, row_program):
        module.install()
        kernels = module._kernels  # type: ignore[attr-defined]
        assert kernels.installed() and not kernels.failed(), module.__name__
        for name, interpreted in kernels.interpreted.items():
            assert kernels.get(name) is not interpreted, (module.__name__, name)
            if hasattr(module, "kernel"):  # the module's own accessor serves it too
                assert module.kernel(name) is kernels.get(name), (module.__name__, name)
