"""A ROS 2 deployment without ROS: a Zenoh router standing for ``rmw_zenohd``, ``allocsvc serve
--ros`` connected to it, and zenoh-ros2-sdk (an independent implementation of rmw_zenoh's
conventions) as the ROS side.

Every process listens on a port picked free at start; the service also listens on a port of
its own, so the JSON client of the comparisons talks to the same process directly.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from allocsvc.client import Client

from ..service.conftest import RunningService, free_port, subprocess_env
from ..stderr_lines import StderrLines
from .ros_definitions import write_definitions

ROUTER_SCRIPT = """
import sys, time, zenoh
config = zenoh.Config()
config.insert_json5("mode", '"router"')
config.insert_json5("listen/endpoints", '["tcp/127.0.0.1:%s"]' % sys.argv[1])
config.insert_json5("scouting/multicast/enabled", "false")
session = zenoh.open(config)
sys.stderr.write("router: ready\\n")
sys.stderr.flush()
while True:
    time.sleep(3600)
"""
"""A Zenoh router, as ``rmw_zenohd`` is one (router mode, gossip on, multicast off)."""


class RosRouter:
    """A router process on a free port."""

    def __init__(self) -> None:
        self.port = free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.process = subprocess.Popen(
            [sys.executable, "-c", ROUTER_SCRIPT, str(self.port)],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            env=subprocess_env(),
        )
        StderrLines(self.process).wait_for("router: ready", 60.0, "zenoh router")

    def stop(self) -> None:
        self.process.terminate()
        self.process.wait(30)


@pytest.fixture(scope="session", autouse=True)
def kernel_cache(request: pytest.FixtureRequest) -> None:
    """numba's cache filled before any ``serve --ros`` starts: the node declares itself (and
    the service prints its readiness line) only once its kernels are in, so on a stale cache
    each service would compile them first. Under xdist the controller has filled it
    (`tests.conftest.pytest_sessionstart`); a run without ``-n`` fills it here, once."""
    from allocsvc.kernels.batched import HAVE_NUMBA

    from ..conftest import warm_kernel_cache

    if HAVE_NUMBA and not hasattr(request.config, "workerinput"):
        warm_kernel_cache()


@pytest.fixture(scope="session")
def ros_router() -> Iterator[RosRouter]:
    router = RosRouter()
    yield router
    router.stop()


@pytest.fixture(scope="session")
def ros_service(ros_router: RosRouter) -> Iterator[RunningService]:
    """``allocsvc serve --ros`` connected to the router, domain 0, default names."""
    service = RunningService("--ros", "--ros-router", ros_router.endpoint, "--ros-domain", "0")
    yield service
    code = service.terminate()
    assert code == 0, "".join(service.lines[-20:])
    assert service.stdout() == b""


@pytest.fixture(scope="session")
def json_client(ros_service: RunningService) -> Iterator[Client]:
    """A JSON client of the same process."""
    with ros_service.client() as client:
        yield client


@pytest.fixture(scope="session")
def sdk_registry(tmp_path_factory: pytest.TempPathFactory) -> Any:
    """zenoh-ros2-sdk's message registry, reading the definitions from a local directory."""
    from zenoh_ros2_sdk import get_registry

    directory = write_definitions(Path(tmp_path_factory.mktemp("ros_messages")))
    registry = get_registry(str(directory))
    assert registry.messages_dir == directory, "the SDK's registry was made before this fixture"
    return registry
