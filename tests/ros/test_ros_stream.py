"""The topic pair of ``serve --ros``: every ``LoadTask`` on ``/allocsvc/load_task`` is answered
by one ``WrenchCommands`` on ``/allocsvc/wrench_commands``, equal to the JSON service's reply."""

from __future__ import annotations

import copy
import json
import os
import queue
import struct
import subprocess
import sys
import time
from typing import Any

import pytest

from allocsvc.client import Client
from allocsvc.ros.graph import data_key
from allocsvc.ros.interfaces import load_interfaces

from ..service.conftest import RunningService
from .conftest import RosRouter
from .ros_messages import Messages, expected_answer, solve_answer
from .test_ros_service import CASES

ANSWER_TIMEOUT = 30.0


class Stream:
    """An SDK publisher of LoadTask and subscriber of WrenchCommands, and a plain Zenoh
    subscriber of the same commands that keeps their attachments."""

    def __init__(self, router: RosRouter) -> None:
        from zenoh_ros2_sdk import ROS2Publisher, ROS2Subscriber

        interfaces = load_interfaces()
        self.answers: queue.Queue[Any] = queue.Queue()
        self.subscriber = ROS2Subscriber(
            "/allocsvc/wrench_commands",
            "allocsvc_interfaces/msg/WrenchCommands",
            self.answers.put,
            router_port=router.port,  # the SDK hashes this type itself (no bounded sequence)
        )
        self.publisher = ROS2Publisher(
            "/allocsvc/load_task",
            "allocsvc_interfaces/msg/LoadTask",
            router_port=router.port,
            # The SDK 0.1.8 hashes bounded sequences (T[<=N]) wrongly; see test_ros_service.
            type_hash=interfaces.messages["LoadTask"].type_hash,
        )
        self.messages = Messages(self.publisher.session_mgr.store)
        commands = interfaces.messages["WrenchCommands"]
        key = data_key(0, "/allocsvc/wrench_commands", commands.dds_name, commands.type_hash)
        self.attachments: queue.Queue[bytes] = queue.Queue()
        self.raw = self.publisher.session_mgr.session.declare_subscriber(
            key, lambda sample: self.attachments.put(sample.attachment.to_bytes())
        )

    def send(self, request: dict[str, Any], sec: int, nanosec: int) -> None:
        fields = self.messages.solve_fields(request)
        self.publisher.publish(header=self.messages.header(sec, nanosec), **fields)

    def answer(self) -> Any:
        return self.answers.get(timeout=ANSWER_TIMEOUT)

    def close(self) -> None:
        self.raw.undeclare()
        self.publisher.close()
        self.subscriber.close()


@pytest.fixture(scope="module")
def stream(ros_service: RunningService, ros_router: RosRouter, sdk_registry: Any) -> Any:
    del ros_service, sdk_registry
    opened = Stream(ros_router)
    deadline = time.monotonic() + 60.0
    while True:  # until the routes are in place: one answer to a warm-up tick
        opened.send(CASES["box"], 0, 1)
        try:
            opened.answers.get(timeout=1.0)
            break
        except queue.Empty:
            assert time.monotonic() < deadline, "no WrenchCommands answer within 60 s"
    time.sleep(0.5)
    while not opened.answers.empty():
        opened.answers.get()
    while not opened.attachments.empty():
        opened.attachments.get()
    yield opened
    opened.close()


def _bits(value: Any) -> str:
    return json.dumps(value, sort_keys=True)


def test_every_state_message_gets_its_answer_equal_to_the_json_reply(
    stream: Stream, json_client: Client
) -> None:
    requests = []
    for tick in range(12):
        request = copy.deepcopy(CASES["cost forms and frames"])
        request["load"]["acceleration"]["linear"][2] = 0.1 * tick
        request["options"] = {}
        requests.append(request)
    for tick, request in enumerate(requests):
        stream.send(request, 100 + tick, 1000 * tick)
    for tick, request in enumerate(requests):
        answer = stream.answer()
        assert (answer.header.stamp.sec, answer.header.stamp.nanosec) == (100 + tick, 1000 * tick)
        assert answer.header.frame_id == "task" and answer.error_code == ""
        expected = json_client.solve(copy.deepcopy(request))
        assert _bits(solve_answer(answer)) == _bits(expected_answer(expected))


def test_limits_on_the_stream_equal_the_json_reply(stream: Stream, json_client: Client) -> None:
    request = CASES["friction and bounds"]
    stream.send(request, 7, 7)
    answer = stream.answer()
    assert answer.header.stamp.sec == 7
    assert _bits(solve_answer(answer)) == _bits(expected_answer(json_client.solve(request)))
    assert answer.method != "closed_form" and any(arm.active_limits for arm in answer.arms)


def test_a_refused_state_message_is_answered_with_its_error(stream: Stream) -> None:
    request = copy.deepcopy(CASES["box"])
    request["load"]["mass"] = 0.0
    stream.send(request, 9, 9)
    answer = stream.answer()
    assert (answer.header.stamp.sec, answer.error_code) == (9, "invalid_request")
    assert "(field load.inertia.m)" in answer.error_message
    assert len(answer.arms) == 0


def test_commands_carry_rmw_zenoh_attachments(stream: Stream) -> None:
    for tick in range(3):
        stream.send(CASES["box"], 20 + tick, 0)
    attachments = [stream.attachments.get(timeout=ANSWER_TIMEOUT) for _ in range(3)]
    for _ in range(3):
        stream.answer()
    parsed = [(*struct.unpack_from("<qqB", a), a[17:]) for a in attachments]
    sequences = [p[0] for p in parsed]
    assert sequences == list(range(sequences[0], sequences[0] + 3))
    assert {p[2] for p in parsed} == {16} and len({p[3] for p in parsed}) == 1
    now = time.time_ns()
    assert all(now - 60e9 < p[1] <= now for p in parsed)


_WARM_PROBE = """
import gc, json, zenoh
from argparse import Namespace
from allocsvc.cli.serve import _ros_node_factory
from allocsvc.codec.operations import OperationContext
from allocsvc.ros.node import RosNode

def collected(thing):  # in a generation the collector walks (the frozen one is not listed)
    return any(o is thing for o in gc.get_objects())

config = zenoh.Config()
config.insert_json5("scouting/multicast/enabled", "false")
config.insert_json5("listen/endpoints", "[]")
seen = {}
with zenoh.open(config) as session:
    for warm in (False, True):
        before = [[warm]]
        if warm:  # the node `serve --ros` makes
            arguments = Namespace(ros_domain=None, ros_namespace="/", ros_node="allocsvc")
            node = _ros_node_factory(arguments)(session, OperationContext())
        else:
            node = RosNode(session, OperationContext())
        node.start()  # with warm_up: returns once warm, then declares
        later = [[warm]]
        seen[str(warm)] = [
            collected(before), collected(later), gc.get_freeze_count(), sorted(node.keys)
        ]
        node.stop()
print(json.dumps(seen))
"""


def test_the_service_node_is_warm_and_frozen_before_it_declares_anything() -> None:
    """``serve --ros``'s node (``warm_up``) declares its services and topics only once its
    warm-up has frozen what the process holds; a plain node declares at once and leaves the
    collector alone, and what comes after the freeze is still the collector's. (No numba in
    the probe: its kernel warm-ups return at once; the answers still run.)"""
    probe = subprocess.run(
        [sys.executable, "-c", _WARM_PROBE],
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "ALLOCSVC_NO_NUMBA": "1"},
        check=True,
    )
    seen = json.loads(probe.stdout.strip().splitlines()[-1])
    keys = ["decompose", "load_task", "solve", "wrench_commands"]
    assert seen["False"] == [True, True, 0, keys]
    before, later, frozen, declared = seen["True"]
    assert not before and later
    assert frozen > 10_000  # modules, interfaces, the session's objects
    assert declared == keys


_STOP_PROBE = """
import json, os, signal, sys, threading, time, zenoh
from allocsvc.codec.operations import OperationContext
from allocsvc.kernels import requests
from allocsvc.ros.node import RosNode

config = zenoh.Config()
config.insert_json5("scouting/multicast/enabled", "false")
config.insert_json5("listen/endpoints", "[]")
from allocsvc.kernels.batched import HAVE_NUMBA
seen = {"handled": [], "numba": HAVE_NUMBA}
signal.signal(signal.SIGTERM, lambda number, _frame: seen["handled"].append(number))
requests._compiling.acquire()  # what a compile of the request kernel holds, for minutes
with zenoh.open(config) as session:
    by_stop = RosNode(session, OperationContext(), warm_up=True)
    starting = threading.Thread(target=by_stop.start)
    starting.start()
    time.sleep(0.5)
    began = time.monotonic()
    by_stop.stop()
    starting.join(5.0)
    seen["stop"] = [time.monotonic() - began, starting.is_alive(), by_stop.keys]

    by_signal = RosNode(session, OperationContext(), warm_up=True)
    threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGTERM)).start()
    began = time.monotonic()
    by_signal.start()  # on the main thread, as serve --ros starts it
    seen["signal"] = [time.monotonic() - began, by_signal.keys]
    seen["handler_back"] = signal.getsignal(signal.SIGTERM) is not None and (
        signal.getsignal(signal.SIGTERM).__name__ == "<lambda>"
    )
print(json.dumps(seen))
sys.stdout.flush()
os._exit(0)  # the warm-up threads still wait for the lock held above
"""


def test_stopping_the_node_while_a_kernel_compiles_is_prompt() -> None:
    """While the request kernel compiles (its lock held), a warming node's `stop` — or a
    SIGTERM to the process, on whose main thread it starts — ends its wait at once: nothing is
    declared, and the handler that was there still runs and is back afterwards."""
    probe = subprocess.run(
        [sys.executable, "-c", _STOP_PROBE],
        capture_output=True,
        text=True,
        timeout=60,
        env={k: v for k, v in os.environ.items() if k != "ALLOCSVC_NO_NUMBA"},
        check=True,
    )
    seen = json.loads(probe.stdout.strip().splitlines()[-1])
    if not seen["numba"]:
        pytest.skip("numba is not installed: no compile to wait for")
    took, alive, keys = seen["stop"]
    assert took < 1.0 and not alive and keys == {}
    took, keys = seen["signal"]
    assert 0.4 < took < 1.5 and keys == {}
    assert seen["handled"] == [15] and seen["handler_back"]
