"""ROS 2's own tools as the oracle: the interface package built by colcon from ROS 2's wheels
(``ros/build.sh``), its generated type descriptions and Python classes, and rclpy's serialiser.

- The RIHS01 hashes (and the descriptions hashed) that rosidl_generator_type_description wrote
  for every type of the package, and for every type they reference, are allocsvc's.
- CDR: seeded random messages of every type, and every type at its defaults, built with the
  generated classes and serialised by ``rclpy.serialization`` are allocsvc's bytes, header
  included; allocsvc reads ROS's bytes as the values they were made of, and rclpy reads
  allocsvc's bytes as those values too.
- docs/ros.md's ``ros2 service call`` line and its rclpy node build their requests with the
  generated types, and these are the requests the service tests send (examples/box.json).

ROS code runs only in the venv's Python, in one subprocess per check (`tests/ros/rclpy_oracle.py`
through ``ros/build.sh run``). As the clients' tests do, a missing build is made here under CI
(``CI=true``) or with ``ALLOCSVC_BUILD_ROS=1``; otherwise the tests are skipped with the command
(.ci/run builds it first, a warm cache in a second).
"""

from __future__ import annotations

import json
import math
import os
import re
import shlex
import shutil
import subprocess
import time
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from allocsvc.ros.interfaces import (
    PACKAGE,
    SERVICES,
    Interfaces,
    interface_directory,
    load_interfaces,
)
from allocsvc.ros.messages import message_from
from allocsvc.ros.translate import solve_request

from .test_cdr import _filled, _types

ROOT = Path(__file__).resolve().parents[2]
BUILD = ROOT / "ros" / "build.sh"
ORACLE = Path(__file__).with_name("rclpy_oracle.py")
ROS_DOC = ROOT / "docs" / "ros.md"
SEEDS = range(6)
SPECIAL_FLOATS = (math.inf, -math.inf, math.nan, -0.0, 5e-324)

# A cold build (venv and colcon) takes minutes on 2 cores; .ci/run builds first.
pytestmark = pytest.mark.timeout(1800)


def _paths() -> dict[str, str]:
    out = subprocess.run(["bash", str(BUILD), "paths"], capture_output=True, text=True, check=True)
    return dict(line.split("=", 1) for line in out.stdout.splitlines() if "=" in line)


@lru_cache(maxsize=1)
def _workspace() -> Path:
    found = _paths()
    if found["ROS_BUILT"] != "yes":
        if os.environ.get("CI") != "true" and os.environ.get("ALLOCSVC_BUILD_ROS") != "1":
            pytest.skip(
                "the interface package is not built for these files and wheels: run "
                "`bash ros/build.sh` (CI builds it; ALLOCSVC_BUILD_ROS=1 builds it here)"
            )
        build = subprocess.run(["bash", str(BUILD)], capture_output=True, text=True, check=False)
        assert build.returncode == 0, f"ros/build.sh failed:\n{build.stderr[-4000:]}"
        found = _paths()
        assert found["ROS_BUILT"] == "yes", found
    return Path(found["ROS_WORKSPACE"])


def _oracle(job: dict[str, Any]) -> dict[str, Any]:
    """`job` done by rclpy_oracle.py in the built workspace's environment."""
    _workspace()
    done = subprocess.run(
        ["bash", str(BUILD), "run", "python", str(ORACLE)],
        input=json.dumps(job),
        capture_output=True,
        text=True,
        check=False,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-4000:]
    result: dict[str, Any] = json.loads(done.stdout)
    return result


def _ros_name(store_name: str) -> str:
    """rosidl's name of a type of the store: a service's parts are ``pkg/srv/Name_Part``."""
    package, _, stem = store_name.split("/")
    service, _, part = stem.rpartition("_")
    if service in SERVICES and part in ("Request", "Response"):
        return f"{package}/srv/{stem}"
    return store_name


def plain(value: Any) -> Any:
    """A rosbags message's values as rclpy_oracle's plain JSON (floats as ``{"f": hex}``)."""
    if hasattr(value, "__dataclass_fields__"):
        fields = load_interfaces().store.fielddefs[value.__msgtype__][1]  # not the constants
        return {name: plain(getattr(value, name)) for name, _ in fields}
    if isinstance(value, (bool, str)):
        return value
    if isinstance(value, (float, np.floating)):
        return {"f": float(value).hex()}
    if isinstance(value, (int, np.integer)):
        return int(value)
    return [plain(item) for item in value]


def _with_specials(values: Any, rng: np.random.Generator) -> Any:
    """`values` with about a fifth of its floats replaced by ±inf, NaN, -0 or a subnormal."""
    if isinstance(values, dict):
        return {name: _with_specials(value, rng) for name, value in values.items()}
    if isinstance(values, list):
        return [_with_specials(value, rng) for value in values]
    if isinstance(values, float) and rng.random() < 0.2:
        return SPECIAL_FLOATS[int(rng.integers(len(SPECIAL_FLOATS)))]
    return values


@lru_cache(maxsize=1)
def _round_trips() -> tuple[list[tuple[str, str, Any, bytes]], dict[str, Any]]:
    """Every type at its defaults and with seeded random values: (type, case, message, our
    bytes), and what the oracle made of them."""
    interfaces = load_interfaces()
    store = interfaces.store
    cases = []
    for type_name in _types():
        cases.append((type_name, "defaults", {}))
        for seed in SEEDS:
            rng = np.random.default_rng(seed)
            values = _filled(store, type_name, seed)
            cases.append((type_name, f"seed {seed}", _with_specials(values, rng)))
    rows = []
    for type_name, case, values in cases:
        message = message_from(store, type_name, values)
        rows.append((type_name, case, message, interfaces.encode(message, type_name)))
    job = {  # a type at its defaults is the generated class's own (nothing set on it)
        "encode": [
            {"type": _ros_name(t), "values": {} if case == "defaults" else plain(m)}
            for t, case, m, _ in rows
        ],
        "decode": [{"type": _ros_name(t), "payload": ours.hex()} for t, _, _, ours in rows],
    }
    return rows, _oracle(job)


def test_rosidl_type_hashes_and_descriptions_are_ours() -> None:
    """For every .msg/.srv, the JSON rosidl_generator_type_description wrote: each type it
    lists (the type, a service's request, response and event, every referenced type) has our
    RIHS01 hash, and the description it hashed, less default values, is ours."""
    share = _workspace() / "install" / PACKAGE / "share" / PACKAGE
    interfaces = load_interfaces()
    definitions = sorted(
        f"{kind}/{path.stem}"
        for kind in ("msg", "srv")
        for path in (interface_directory() / kind).glob(f"*.{kind}")
    )
    written = sorted(f"{path.parent.name}/{path.stem}" for path in share.glob("*/*.json"))
    assert written == definitions
    hashed: set[str] = set()
    for name in written:
        generated = json.loads((share / f"{name}.json").read_text())
        for entry in generated["type_hashes"]:
            type_name = entry["type_name"]
            assert interfaces.hash_of(type_name) == entry["hash_string"], (name, type_name)
            hashed.add(type_name)
        description = _without_defaults(generated["type_description_msg"])
        own = description["type_description"]["type_name"]
        assert own == f"{PACKAGE}/{name}"
        assert interfaces.description_of(own) == description, name
    services = {f"{PACKAGE}/srv/{s}" for s in SERVICES}
    assert {interfaces.services[n.rsplit("/", 1)[1]].type_hash for n in services} == {
        interfaces.hash_of(n) for n in services
    }
    assert {f"{s}_{p}" for s in services for p in ("Request", "Response", "Event")} <= hashed
    assert {"geometry_msgs/msg/Pose", "std_msgs/msg/Header"} <= hashed


def _without_defaults(value: Any) -> Any:
    """A generated description without ``default_value`` (not part of the hashed form)."""
    if isinstance(value, dict):
        return {k: _without_defaults(v) for k, v in value.items() if k != "default_value"}
    if isinstance(value, list):
        return [_without_defaults(item) for item in value]
    return value


_SIZES = {"bool": 1, "int8": 1, "uint8": 1, "char": 1, "byte": 1, "octet": 1, "int16": 2}
_SIZES.update({"uint16": 2, "int32": 4, "uint32": 4, "float32": 4})
_SIZES.update({"int64": 8, "uint64": 8, "float64": 8})


def value_bytes(store: Any, type_name: str, payload: bytes) -> tuple[list[bool], int]:
    """Which bytes of a CDR `payload` (encapsulation header first) hold values, and where the
    values end: CDR's layout walked from the type's fields (each primitive aligned to its size
    from the end of the header, a string or sequence a uint32 count first). The other bytes,
    alignment padding and what follows the values, carry nothing: Fast CDR leaves them as the
    buffer had them, and rclpy's buffer is the type support's estimate of the size."""
    mask = [True] * 4 + [False] * (len(payload) - 4)
    position = 4

    def take(size: int) -> int:
        nonlocal position
        position += -(position - 4) % size
        start, position = position, position + size
        mask[start:position] = [True] * size
        return start

    def count() -> int:
        return int.from_bytes(payload[take(4) : position], "little")

    def walk(kind: int, detail: Any) -> None:
        nonlocal position
        if kind == 2:
            for _, field in store.fielddefs[detail][1]:
                walk(*field)
        elif kind == 1 and detail[0] == "string":
            length = count()
            mask[position : position + length] = [True] * length
            position += length
        elif kind == 1:
            take(_SIZES[detail[0]])
        else:
            element, size = detail
            for _ in range(size if kind == 3 else count()):
                walk(*element)

    walk(2, type_name)
    return mask, position


def test_rclpy_serialises_every_type_to_our_bytes() -> None:
    """Every value byte as ours, the values ending where ours end, our padding zero."""
    rows, done = _round_trips()
    store = load_interfaces().store
    assert len(done["encoded"]) == len(rows)
    for (type_name, case, _, ours), theirs in zip(rows, done["encoded"], strict=True):
        assert_same_values(store, type_name, bytes.fromhex(theirs), ours, case)


def assert_same_values(store: Any, type_name: str, theirs: bytes, ours: bytes, case: str) -> None:
    """`theirs` (rclpy's) holds `ours`'s bytes at every value byte, and its values end where
    ours end; ours has zeros where there is no value."""
    assert theirs[:4] == b"\x00\x01\x00\x00", (type_name, case)  # CDR, little endian
    mask, end = value_bytes(store, type_name, theirs)
    assert end == len(ours), (type_name, case)
    values = mask[:end]
    assert [b for b, v in zip(theirs[:end], values, strict=True) if v] == [
        b for b, v in zip(ours, values, strict=True) if v
    ], (type_name, case)
    assert not any(b for b, v in zip(ours, values, strict=True) if not v), (type_name, case)


def test_we_read_rclpys_bytes_and_rclpy_reads_ours_as_the_values_sent() -> None:
    rows, done = _round_trips()
    interfaces = load_interfaces()
    for (type_name, case, message, _), theirs, read in zip(
        rows, done["encoded"], done["decoded"], strict=True
    ):
        sent = plain(message)
        assert plain(interfaces.decode(bytes.fromhex(theirs), type_name)) == sent, (type_name, case)
        assert read == sent, (type_name, case)


def test_the_round_trips_cover_every_type_and_special_numbers() -> None:
    """Not a vacuous comparison: every type, sequences filled, ±inf and NaN on the wire."""
    rows, _ = _round_trips()
    assert {t for t, *_ in rows} == set(_types())
    payloads = b"".join(ours for *_, ours in rows)
    for special in (math.inf, -math.inf, math.nan):
        assert np.array([special]).tobytes() in payloads
    request = Interfaces.store_name("Solve", "Request")
    arms = [arm for t, _, message, _ in rows if t == request for arm in message.arms]
    assert any(len(arm.limits) and len(arm.limits[0].friction) and len(arm.robot) for arm in arms)


def _documented_call() -> str:
    (line,) = [
        text for text in ROS_DOC.read_text().splitlines() if text.startswith("ros2 service call")
    ]
    _, _, _, service, service_type, request_yaml = shlex.split(line)
    assert (service, service_type) == ("/allocsvc/solve", "allocsvc_interfaces/srv/Solve")
    return request_yaml


def _documented_node() -> str:
    (block,) = [
        text
        for text in re.findall(r"```python\n(.*?)```", ROS_DOC.read_text(), re.S)
        if "class TwoArmLift" in text
    ]
    return block


def test_the_documented_call_and_node_build_the_box_request_with_the_generated_types() -> None:
    """The ``ros2 service call`` YAML set on the generated ``Solve.Request``, and the node's
    own ``task`` on ``Solve.Request`` and ``LoadTask``, serialised by rclpy: the first is the
    request the service tests send for that line (its answer is examples/box.json's), and the
    node asks for the same solve, on the service and on the topic pair."""
    request_yaml = _documented_call()
    done = _oracle(
        {
            "yaml": {"type": f"{PACKAGE}/srv/Solve_Request", "text": request_yaml},
            "node": _documented_node(),
        }
    )
    interfaces = load_interfaces()
    store = interfaces.store
    name = Interfaces.store_name("Solve", "Request")
    sent = message_from(store, name, yaml.safe_load(request_yaml))
    from_yaml = bytes.fromhex(done["from_yaml"])
    assert_same_values(store, name, from_yaml, interfaces.encode(sent, name), "ros2 service call")
    node_request, node_task = (bytes.fromhex(payload) for payload in done["node_requests"])
    line_json = solve_request(interfaces.decode(from_yaml, name), None)
    assert solve_request(interfaces.decode(node_request, name), None) == line_json
    task = interfaces.decode(node_task, f"{PACKAGE}/msg/LoadTask")
    assert solve_request(task, None) == line_json
    assert (task.header.stamp.sec, task.header.stamp.nanosec, task.header.frame_id) == (
        1,
        2,
        "world",
    )


def test_a_changed_definition_wheel_or_pin_is_a_new_build_never_a_stale_one(
    tmp_path: Path,
) -> None:
    """ros/build.sh's keys, on a copy of ros/ with a cache of empty stand-ins: a build counts
    only once finished, for the very files of the package, the wheels pip resolved and the
    pins (comments aside)."""
    shutil.copytree(ROOT / "ros", tmp_path / "ros")
    script = tmp_path / "ros" / "build.sh"
    env = {**os.environ, "ALLOCSVC_CACHE": str(tmp_path / "cache")}

    def paths() -> dict[str, str]:
        out = subprocess.run(
            ["bash", str(script), "paths"], capture_output=True, text=True, check=True, env=env
        )
        return dict(line.split("=", 1) for line in out.stdout.splitlines())

    def finish(found: dict[str, str]) -> None:
        venv = Path(found["ROS_PYTHON"]).parents[1]
        if not (venv / "done").exists():
            venv.mkdir(parents=True)
            (venv / "freeze.txt").write_text("ros-rclpy==9.1.2\n")
            (venv / "done").touch()
            found = paths()
        workspace = Path(found["ROS_WORKSPACE"])
        workspace.mkdir(parents=True)
        assert paths()["ROS_BUILT"] == "no"  # started, not finished
        (workspace / "done").touch()
        assert paths()["ROS_BUILT"] == "yes"

    assert paths()["ROS_BUILT"] == "no"
    finish(paths())
    built = paths()
    arm = tmp_path / "ros" / "allocsvc_interfaces" / "msg" / "Arm.msg"
    original = arm.read_text()
    arm.write_text(original + "float64 extra\n")
    assert paths()["ROS_BUILT"] == "no"
    arm.write_text(original)
    assert paths() == built
    freeze = Path(built["ROS_PYTHON"]).parents[1] / "freeze.txt"
    freeze.write_text("ros-rclpy==9.1.3\n")
    assert paths()["ROS_BUILT"] == "no"
    freeze.write_text("ros-rclpy==9.1.2\n")
    requirements = tmp_path / "ros" / "requirements.txt"
    pins = requirements.read_text()
    requirements.write_text("# a comment changes nothing\n" + pins)
    assert paths() == built
    requirements.write_text(pins.replace("ros-rclpy==9.1.2", "ros-rclpy==9.1.1"))
    changed = paths()
    assert changed["ROS_BUILT"] == "no" and changed["ROS_PYTHON"] != built["ROS_PYTHON"]


def test_a_build_prunes_old_keys_but_never_under_a_running_command(tmp_path: Path) -> None:
    """After a build, ros/build.sh removes other keys' directories — all but the newest two
    finished ones of each kind, and every unfinished one — and removes nothing while a ``run``
    command holds the cache (on a copy of ros/ with a cache of empty stand-ins)."""
    shutil.copytree(ROOT / "ros", tmp_path / "ros")
    script = tmp_path / "ros" / "build.sh"
    cache = tmp_path / "cache" / "ros"
    env = {**os.environ, "ALLOCSVC_CACHE": str(tmp_path / "cache")}

    def call(*arguments: str) -> subprocess.CompletedProcess[str]:
        return subprocess.run(
            ["bash", str(script), *arguments], capture_output=True, text=True, env=env, check=True
        )

    found = dict(line.split("=", 1) for line in call("paths").stdout.splitlines())
    venv = Path(found["ROS_PYTHON"]).parents[1]
    venv.mkdir(parents=True)
    (venv / "freeze.txt").write_text("ros-rclpy==9.1.2\n")
    (venv / "done").touch()
    found = dict(line.split("=", 1) for line in call("paths").stdout.splitlines())
    workspace = Path(found["ROS_WORKSPACE"])
    (workspace / "install").mkdir(parents=True)
    (workspace / "install" / "local_setup.bash").touch()
    (workspace / "done").touch()
    others = []
    for age, name in enumerate(("venv-new", "venv-mid", "venv-old", "ws-new", "ws-mid", "ws-old")):
        other = cache / name
        other.mkdir()
        (other / "done").touch()
        os.utime(other, (1e9 - age % 3 * 1e6, 1e9 - age % 3 * 1e6))
        others.append(other)
    (cache / "ws-unfinished").mkdir()
    os.utime(cache / "ws-unfinished", (2e9, 2e9))  # newest, yet not done

    holding = subprocess.Popen(
        ["bash", str(script), "run", "sleep", "30"], env=env, stderr=subprocess.PIPE, text=True
    )
    try:
        deadline = time.monotonic() + 20
        held = False
        while not held and time.monotonic() < deadline:  # until `run` holds use.lock
            probe = subprocess.run(
                ["flock", "-n", "-x", str(cache / "use.lock"), "true"], check=False
            )
            held = probe.returncode != 0
            time.sleep(0.05)
        assert held, "ros/build.sh run did not take the cache's use lock"
        in_use = call("build")
        assert "in use" in in_use.stderr
        assert all(other.exists() for other in others) and (cache / "ws-unfinished").exists()
    finally:
        holding.terminate()
        holding.wait(30)
    call("build")
    left = sorted(p.name for p in cache.iterdir() if p.is_dir())
    assert left == sorted([venv.name, workspace.name, "venv-new", "venv-mid", "ws-new", "ws-mid"])
