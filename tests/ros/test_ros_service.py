"""``allocsvc serve --ros`` against zenoh-ros2-sdk: the services, their answers bit for bit
against the JSON service's, errors, attachments and liveliness tokens."""

from __future__ import annotations

import copy
import json
import struct
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import zenoh

from allocsvc.client import Client
from allocsvc.ros.interfaces import load_interfaces
from allocsvc.ros.messages import message_from

from ..robots.scenes import two_ur5_box
from ..service.conftest import RunningService
from .conftest import RosRouter
from .ros_messages import Messages, expected_answer, solve_answer, wrench_of

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"
ROS_DOC = Path(__file__).resolve().parents[2] / "docs" / "ros.md"
CALL_TIMEOUT = 60.0


def _example(name: str) -> dict[str, Any]:
    return json.loads((EXAMPLES / name).read_text())


def _bits(value: Any) -> str:
    """JSON text of `value`: equal texts hold equal doubles (repr is exact; -0.0 shows)."""
    return json.dumps(value, sort_keys=True)


ROTATED = {"position": [0.5, -0.2, 0.8], "orientation": [0.1, -0.2, 0.3, 0.9273618495495703]}

CASES: dict[str, dict[str, Any]] = {
    "box": _example("box.json"),
    "cost forms and frames": {
        "id": "forms",
        "load": {
            "mass": 7.5,
            "inertia": [[0.3, 0.01, 0.0], [0.01, 0.2, 0.02], [0.0, 0.02, 0.25]],
            "com": [0.01, -0.02, 0.03],
            "pose": ROTATED,
            "twist": {"linear": [0.1, 0.0, 0.0], "angular": [0.0, 0.2, 0.3]},
            "acceleration": {"linear": [0.2, -0.1, 0.4], "angular": [0.1, 0.0, -0.2]},
        },
        "gravity": [0.0, 0.0, -9.80665],
        "task_wrench": {"force": [1.0, 2.0, -3.0], "torque": [0.1, 0.0, 0.2]},
        "arms": [
            {"name": "a", "grapple": {"position": [0.3, 0.1, 0.0]}, "cost": {"weight": 1.5}},
            {
                "name": "b",
                "grapple": ROTATED,
                "cost": {"diagonal": [1.0, 2.0, 3.0, 10.0, 20.0, 30.0]},
                "cost_frame": "load",
            },
            {
                "name": "c",
                "grapple": {"position": [-0.3, 0.0, 0.1]},
                "cost": {"matrix": (np.eye(6) * 2.0 + 0.1).tolist()},
                "cost_frame": "grapple",
            },
        ],
        "options": {"return_distribution": True},
    },
    "given h and a squeeze": {
        "load": {"com": [0.0, 0.0, 0.05]},
        "required_wrench": {"force": [0.0, 0.0, 100.0], "torque": [1.0, 0.0, 0.0]},
        "arms": [
            {"name": "left", "grapple": {"position": [0.3, 0.0, 0.0]}},
            {"name": "right", "grapple": {"position": [-0.3, 0.0, 0.0]}},
        ],
        "internal_wrench": [5.0, 0, 0, 0, 0, 0, -5.0, 0, 0, 0, 0, 0],
        "options": {"cross_check": False},
    },
    "friction and bounds": {
        **_example("friction_grasp.json"),
        "arms": [
            {
                **_example("friction_grasp.json")["arms"][0],
                "limits": {
                    "frame": "task",
                    "force_max": [None, 50.0, None],
                    "friction": {"mu": 0.6, "normal_max": 150.0, "model": "pyramid", "facets": 8},
                },
            },
            _example("friction_grasp.json")["arms"][1],
        ],
    },
    "infeasible, least squares": _example("friction_grasp_heavy.json"),
    "two UR5s with effort limits": two_ur5_box(
        effort_limit=[150.0, 150.0, 150.0, 28.0, 28.0, None]
    ),
}


@pytest.fixture(scope="module")
def solve_client(ros_service: RunningService, ros_router: RosRouter, sdk_registry: Any) -> Any:
    from zenoh_ros2_sdk import ROS2ServiceClient

    del ros_service, sdk_registry
    client = ROS2ServiceClient(
        "/allocsvc/solve",
        "allocsvc_interfaces/srv/Solve",
        router_port=ros_router.port,
        timeout=CALL_TIMEOUT,
        # The SDK 0.1.8 hashes bounded sequences (T[<=N]) as nested types named "T[<=N]":
        # it is given the hash that tests/ros/test_type_hash.py checks against an oracle.
        type_hash=load_interfaces().services["Solve"].type_hash,
    )
    yield client
    client.close()


@pytest.fixture(scope="module")
def messages(solve_client: Any) -> Messages:
    return Messages(solve_client.session_mgr.store)


def _call(client: Any, **fields: Any) -> Any:
    deadline = time.monotonic() + CALL_TIMEOUT
    while True:  # the first call may precede the routes the router gossips
        response = client.call(**fields)
        if response is not None or time.monotonic() > deadline:
            return response
        time.sleep(0.2)


@pytest.mark.parametrize("case", list(CASES))
def test_a_ros_solve_equals_the_json_reply_to_the_last_bit(
    case: str, solve_client: Any, messages: Messages, json_client: Client
) -> None:
    request = CASES[case]
    expected = json_client.solve(copy.deepcopy(request))
    response = _call(solve_client, id=str(request.get("id", "")), **messages.solve_fields(request))
    assert response is not None, "no answer from /allocsvc/solve"
    assert response.error_code == "" and response.error_message == ""
    assert response.id == str(request.get("id", ""))
    assert _bits(solve_answer(response)) == _bits(expected_answer(expected))
    if "cross_check" in expected:
        (check,) = response.cross_check
        assert check.solver == expected["cross_check"]["solver"] and check.agrees
        assert check.max_abs_diff == expected["cross_check"]["max_abs_diff"]
    else:
        assert len(response.cross_check) == 0
    if "distribution" in expected:
        assert _bits(response.distribution.tolist()) == _bits(
            [x for row in expected["distribution"] for x in row]
        )
    active = {item["name"]: item["limits"] for item in expected.get("active_limits", ())}
    assert {arm.name: list(arm.active_limits) for arm in response.arms if arm.active_limits} == {
        name: limits for name, limits in active.items() if limits
    }
    if "unallocated_wrench" in expected:
        (unallocated,) = response.unallocated_wrench
        assert _bits(wrench_of(unallocated)) == _bits(expected["unallocated_wrench"])


def test_the_documented_ros2_service_call_answers_like_box_json(
    solve_client: Any, json_client: Client
) -> None:
    """docs/ros.md's ``ros2 service call`` line, its YAML set on a default request as ros2cli
    does, is examples/box.json: the same answer."""
    import shlex

    import yaml

    (line,) = [
        text for text in ROS_DOC.read_text().splitlines() if text.startswith("ros2 service call")
    ]
    _, _, _, service, service_type, request_yaml = shlex.split(line)
    assert (service, service_type) == ("/allocsvc/solve", "allocsvc_interfaces/srv/Solve")
    store = solve_client.session_mgr.store
    request = message_from(store, solve_client.request_store_type, yaml.safe_load(request_yaml))
    fields = {name: getattr(request, name) for name in request.__dataclass_fields__}
    response = _call(solve_client, **fields)
    expected = json_client.solve(_example("box.json"))
    assert response.error_code == "" and response.id == expected["id"]
    assert _bits(solve_answer(response)) == _bits(expected_answer(expected))


def test_the_cases_cover_what_they_claim(json_client: Client) -> None:
    """The comparison above spans statuses and methods, not one easy case."""
    replies = {case: json_client.solve(copy.deepcopy(r)) for case, r in CASES.items()}
    assert replies["infeasible, least squares"]["status"] == "infeasible"
    assert replies["friction and bounds"]["active_limits"]
    assert replies["friction and bounds"]["method"] != "closed_form"
    assert "distribution" in replies["cost forms and frames"]
    assert all(arm["joint_torques"] for arm in replies["two UR5s with effort limits"]["arms"])


def test_a_refused_request_fills_error_code_and_message(
    solve_client: Any, messages: Messages, json_client: Client
) -> None:
    request = copy.deepcopy(CASES["box"])
    request["load"]["mass"] = 0.0  # a ROS default the contract refuses
    fields = messages.solve_fields(request)
    response = _call(solve_client, id="bad-1", **fields)
    assert response is not None
    with pytest.raises(Exception) as refused:
        json_client.solve(request)
    assert response.error_code == "invalid_request" == refused.value.code  # type: ignore[attr-defined]
    assert response.error_message.startswith(refused.value.message)  # type: ignore[attr-defined]
    assert "(field load.inertia.m)" in response.error_message
    assert response.status == "" and len(response.arms) == 0 and response.id == "bad-1"


def test_a_cost_of_the_wrong_length_is_refused_by_name(
    solve_client: Any, messages: Messages
) -> None:
    fields = messages.solve_fields(CASES["box"])
    fields["arms"][1].cost = np.array([1.0, 2.0])
    response = _call(solve_client, id="bad-2", **fields)
    assert response.error_code == "invalid_request"
    assert "(field arms[1].cost)" in response.error_message


def test_a_nan_bound_is_refused_not_unbounded(solve_client: Any, messages: Messages) -> None:
    request = copy.deepcopy(CASES["friction and bounds"])
    fields = messages.solve_fields(request)
    fields["arms"][0].limits[0].force_max = np.array([np.nan, 50.0, np.inf])
    response = _call(solve_client, id="bad-3", **fields)
    assert response.error_code == "invalid_request"
    assert "(field arms[0].limits[0].force_max[0])" in response.error_message


def _raw_get(
    ros_router: RosRouter, key: str, payload: bytes, attachment: bytes | None
) -> zenoh.Reply:
    """One query on `key` from a plain Zenoh session connected to the router."""
    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("connect/endpoints", json.dumps([ros_router.endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    with zenoh.open(config) as session:
        deadline = time.monotonic() + CALL_TIMEOUT
        while time.monotonic() < deadline:
            replies = list(
                session.get(
                    key,
                    payload=payload,
                    attachment=attachment,
                    target=zenoh.QueryTarget.ALL_COMPLETE,
                    timeout=10.0,
                )
            )
            if replies:
                (reply,) = replies
                return reply
            time.sleep(0.2)
    raise AssertionError(f"no reply on {key}")


def test_the_reply_attachment_echoes_sequence_number_and_client_gid(
    ros_service: RunningService, ros_router: RosRouter, solve_client: Any, messages: Messages
) -> None:
    del ros_service
    gid = bytes(range(16))
    request = struct.pack("<qqB", 4242, 1_700_000_000_000_000_000, 16) + gid
    payload = bytes(
        solve_client.session_mgr.store.serialize_cdr(
            solve_client.request_msg_class(id="att", **messages.solve_fields(CASES["box"])),
            solve_client.request_store_type,
        )
    )
    assert payload[:4] == b"\x00\x01\x00\x00"  # CDR, little endian
    before = time.time_ns()
    reply = _raw_get(ros_router, solve_client.keyexpr, payload, request)
    assert reply.ok is not None and reply.ok.attachment is not None
    echoed = reply.ok.attachment.to_bytes()
    sequence, stamp, length = struct.unpack_from("<qqB", echoed)
    assert (sequence, length, echoed[17:]) == (4242, 16, gid)
    assert stamp >= before  # the reply's own source timestamp
    answer = reply.ok.payload.to_bytes()
    assert answer[:4] == b"\x00\x01\x00\x00"
    assert str(reply.ok.encoding) == "application/cdr"


def test_a_payload_that_is_not_cdr_gets_an_error_response(
    ros_router: RosRouter, solve_client: Any
) -> None:
    reply = _raw_get(ros_router, solve_client.keyexpr, b"\x00\x01\x00\x00garbage", None)
    assert reply.ok is not None, "an error is a response, not a Zenoh error"
    response = solve_client.session_mgr.store.deserialize_cdr(
        reply.ok.payload.to_bytes(), solve_client.response_store_type
    )
    assert response.error_code == "invalid_request"
    assert "Solve_Request" in response.error_message


def test_decompose_equals_the_json_reply(
    ros_router: RosRouter, sdk_registry: Any, messages: Messages, json_client: Client
) -> None:
    from zenoh_ros2_sdk import ROS2ServiceClient

    del sdk_registry
    request = _example("measured.json")
    expected = json_client.decompose(copy.deepcopy(request))
    client = ROS2ServiceClient(
        "/allocsvc/decompose",
        "allocsvc_interfaces/srv/Decompose",
        router_port=ros_router.port,
        timeout=CALL_TIMEOUT,
        type_hash=load_interfaces().services["Decompose"].type_hash,
    )
    try:
        fields = messages.solve_fields(request)
        measured = [
            messages.ArmWrench(
                name=m["name"],
                wrench=messages.wrench(m),
                active_limits=[],
                joint_torques=np.zeros(0),
                effort_ratio=0.0,
            )
            for m in request["measured"]
        ]
        response = _call(
            client,
            id=request["id"],
            load=fields["load"],
            arms=fields["arms"],
            measured=measured,
            nominal=[],
            split="",
        )
    finally:
        client.close()
    assert response is not None and response.error_code == ""
    got = {
        "split": response.split,
        "arms": [
            {
                "name": a.name,
                "coactive": wrench_of(a.coactive),
                "counteractive": wrench_of(a.counteractive),
            }
            for a in response.arms
        ],
        "net_wrench": wrench_of(response.net_wrench),
        "counteractive_norm": response.counteractive_norm,
    }
    assert _bits(got) == _bits({k: expected[k] for k in got})


def test_liveliness_tokens_follow_rmw_zenoh(
    ros_service: RunningService, ros_router: RosRouter, sdk_registry: Any
) -> None:
    """The node and its four entities, in rmw_zenoh's layout; the SDK's graph sees them."""
    from zenoh_ros2_sdk import get_service_names_and_types, get_topic_names_and_types

    del sdk_registry
    interfaces = load_interfaces()
    config = zenoh.Config()
    config.insert_json5("connect/endpoints", json.dumps([ros_router.endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    session_id = ros_service.instance_id
    solve = interfaces.services["Solve"]
    commands = interfaces.messages["WrenchCommands"]

    def ours_in(keys: set[str]) -> list[str]:
        return sorted(key for key in keys if "/%/%/allocsvc" in key)

    with zenoh.open(config) as session:  # node, two servers, a publisher, a subscription
        ours = ours_in(_liveliness_keys(session, "@ros2_lv/0/**", lambda k: len(ours_in(k)) >= 5))
    assert f"@ros2_lv/0/{session_id}/0/0/NN/%/%/allocsvc" in ours
    expected_tail = {
        f"SS/%/%/allocsvc/%allocsvc%solve/{solve.dds_name}/{solve.type_hash}/::,10:,:,:,,",
        f"MP/%/%/allocsvc/%allocsvc%wrench_commands/{commands.dds_name}/{commands.type_hash}"
        "/::,10:,:,:,,",
    }
    tails = {key.split("/", 5)[5] for key in ours if key.startswith(f"@ros2_lv/0/{session_id}/0/")}
    assert expected_tail <= tails
    assert len(ours) == 5  # node, two servers, a publisher, a subscription
    services = _eventually(
        lambda: dict(get_service_names_and_types(router_port=ros_router.port, timeout=2.0)),
        lambda found: {"/allocsvc/solve", "/allocsvc/decompose"} <= set(found),
    )
    assert services["/allocsvc/solve"] == ["allocsvc_interfaces/srv/Solve"]
    assert services["/allocsvc/decompose"] == ["allocsvc_interfaces/srv/Decompose"]
    topics = _eventually(
        lambda: dict(get_topic_names_and_types(router_port=ros_router.port, timeout=2.0)),
        lambda found: {"/allocsvc/wrench_commands", "/allocsvc/load_task"} <= set(found),
    )
    assert topics["/allocsvc/wrench_commands"] == ["allocsvc_interfaces/msg/WrenchCommands"]
    assert topics["/allocsvc/load_task"] == ["allocsvc_interfaces/msg/LoadTask"]


def test_info_lists_the_ros_names_types_hashes_and_keys(
    json_client: Client, solve_client: Any
) -> None:
    """``allocsvc/info`` of a ``serve --ros`` instance names its ROS node, services and topics
    with their types, hashes and keys; the SDK's own key for the service is the one listed."""
    from allocsvc.codec.schemas import validator

    interfaces = load_interfaces()

    def entity(name: str, ros_type: Any) -> dict[str, str]:
        key = f"0/{name.lstrip('/')}/{ros_type.dds_name}/{ros_type.type_hash}"
        return {"name": name, "type": ros_type.name, "type_hash": ros_type.type_hash, "key": key}

    info = json_client.info()
    validator("info.reply.schema.json")(info)
    assert info["ros"] == {
        "domain": 0,
        "node": "/allocsvc",
        "services": [
            entity("/allocsvc/solve", interfaces.services["Solve"]),
            entity("/allocsvc/decompose", interfaces.services["Decompose"]),
        ],
        "subscriptions": [entity("/allocsvc/load_task", interfaces.messages["LoadTask"])],
        "publishers": [entity("/allocsvc/wrench_commands", interfaces.messages["WrenchCommands"])],
    }
    assert info["ros"]["services"][0]["type"] == "allocsvc_interfaces/srv/Solve"
    assert solve_client.keyexpr == info["ros"]["services"][0]["key"]


def _liveliness_keys(
    session: zenoh.Session, selector: str, done: Callable[[set[str]], bool]
) -> set[str]:
    """The liveliness tokens under `selector`, asked again until `done` holds for them or
    `CALL_TIMEOUT` has passed (a fresh session may not have its routes yet: a wait for the
    condition, not a fixed sleep, holds on a loaded machine)."""
    deadline = time.monotonic() + CALL_TIMEOUT
    while True:
        keys = {
            str(reply.ok.key_expr)
            for reply in session.liveliness().get(selector, timeout=5.0)
            if reply.ok is not None
        }
        if done(keys) or time.monotonic() > deadline:
            return keys
        time.sleep(0.1)


def _eventually(look: Any, done: Any) -> Any:
    """`look()` until `done` holds for its result (a fresh session learns the graph)."""
    deadline = time.monotonic() + CALL_TIMEOUT
    found = look()
    while not done(found) and time.monotonic() < deadline:
        time.sleep(0.2)
        found = look()
    return found


def test_domain_namespace_and_node_name_shape_every_name(
    ros_router: RosRouter, sdk_registry: Any
) -> None:
    """``--ros-domain 3 --ros-namespace /robot1 --ros-node arms``: the keys, tokens and service
    name follow, and a client of that domain reaches it."""
    from zenoh_ros2_sdk import ROS2ServiceClient

    del sdk_registry
    service = RunningService(
        "--ros",
        "--ros-domain",
        "3",
        "--ros-namespace",
        "/robot1",
        "--ros-node",
        "arms",
        "--ros-router",
        ros_router.endpoint,
    )
    assert any(
        "ROS 2 node /robot1/arms (domain 3): services /robot1/arms/solve" in line
        for line in service.lines
    )
    solve = load_interfaces().services["Solve"]
    config = zenoh.Config()
    config.insert_json5("connect/endpoints", json.dumps([service.endpoint]))
    config.insert_json5("scouting/multicast/enabled", "false")
    head = f"@ros2_lv/3/{service.instance_id}/0"
    wanted = {
        f"{head}/0/NN/%/%robot1/arms",
        f"{head}/1/SS/%/%robot1/arms/%robot1%arms%solve/{solve.dds_name}/{solve.type_hash}/"
        "::,10:,:,:,,",
    }
    with zenoh.open(config) as session:
        tokens = _liveliness_keys(session, "@ros2_lv/3/**", wanted.issubset)
    assert wanted <= tokens
    with service.client() as client:
        ros_info = client.info()["ros"]
    assert (ros_info["domain"], ros_info["node"]) == (3, "/robot1/arms")
    assert ros_info["services"][0]["key"].startswith("3/robot1/arms/solve/")
    try:
        client = ROS2ServiceClient(
            "/robot1/arms/solve",
            "allocsvc_interfaces/srv/Solve",
            domain_id=3,
            router_port=ros_router.port,
            timeout=CALL_TIMEOUT,
            type_hash=solve.type_hash,
        )
        assert client.keyexpr.startswith("3/robot1/arms/solve/")
        fields = Messages(client.session_mgr.store).solve_fields(CASES["box"])
        response = _call(client, id="ns", **fields)
        client.close()
    finally:
        assert service.terminate() == 0
    assert response is not None and response.status == "optimal"


def test_an_invalid_namespace_is_a_startup_error(ros_router: RosRouter) -> None:
    from ..service.conftest import run_cli

    result = run_cli(
        "serve",
        "--ros",
        "--ros-namespace",
        "/bad name",
        "--listen",
        "tcp/127.0.0.1:0",
        "--ros-router",
        ros_router.endpoint,
        timeout=120,
    )
    assert result.returncode == 1
    assert (
        result.stderr.decode()
        .strip()
        .endswith("invalid ROS namespace '/bad name': letters, digits, _ and /")
    )
    assert b"Traceback" not in result.stderr
