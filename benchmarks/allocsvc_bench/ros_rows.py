"""ROS 2 rows: ``serve --ros``'s service round trip against the JSON service's, and the topic
pair at 1 kHz.

The rows measure what a user sees once ``serve --ros`` says it is serving, on a machine that
has run allocsvc before: numba's cache is filled first (`fill_kernel_cache`, in this process),
then the service starts and the rows begin as soon as its readiness line is out. (The ROS node
declares nothing until it is warm — kernels loaded, each answer path run, its heap collected and
frozen: `allocsvc.ros.node.warm_stream` — so that line is the signal; nothing else is waited
for.)

One service process (``allocsvc serve --ros --ros-router none``) answers both faces; one client
Zenoh session connected to it sends both: a query with the JSON payload on ``allocsvc/solve``
and one with the CDR payload and an rmw_zenoh attachment on the ROS key, the same 2-arm problem,
payloads encoded once beforehand and replies taken as bytes — the same client machinery, so
the ratio is what the ROS face costs the service (CDR in and out, the translation) on top of
the JSON path it goes through. Blocks of 50 alternate, and the ratio is the median of the
blocks' p50 ratios. The topic pair: ``LoadTask`` messages put at 1 kHz on an absolute
schedule (sleeping between puts; each with its index in the header stamp), every
``WrenchCommands`` answer timed from its put to its arrival in the same process. Right after
each topic run the same payloads go through a bare topic echo (`ros_echo`, a process of its
own that republishes each sample): its tail is the client's, the transport's and the
machine's, the baseline the topic pair's tail is read against. (With ``--only=topic`` the first
stream starts half a second after the readiness line: the first messages a controller sends.)
Each topic row's note also gives the CPU time the service and the echo spent per message (from
``/proc``): on a loaded machine a latency tail says more about the neighbours than about the
service, this figure hardly does.

``python -m allocsvc_bench.ros_rows [--quick] [--only=service|--only=topic]``.
"""

from __future__ import annotations

import gc
import os
import statistics
import sys
import threading
import time
from collections.abc import Callable
from contextlib import ExitStack
from dataclasses import dataclass
from typing import Any

import orjson

from . import problems
from .service_rows import MS, _latencies, _paired, _rotated, free_port, spawned
from .table import Row
from .timing import percentile

ROS_ARGS = ("--ros", "--ros-router", "none")
"""The client connects to the service directly, as rmw_zenoh's peers do once the router has
introduced them."""
RATE_HZ = 1000.0
TICK_TARGET_MS = 2.0


def fill_kernel_cache() -> None:
    """Compile (or load) every kernel a service warms up, so that numba's cache holds them.

    In this process: where the bench's earlier rows loaded them here already, this costs
    nothing. The solve codec is imported first, as in a service: the program kernels' warm-up
    installs the entries built on them in higher layers (DAQP's native call, the limits' row
    program) only once their modules are imported; without them the service compiled those
    itself before it was ready."""
    import allocsvc.codec.solve  # noqa: F401
    from allocsvc.codec import columnar
    from allocsvc.kernels import requests

    requests.warm_up()
    columnar.warm_up()


def _ros_values(request: dict[str, Any]) -> dict[str, Any]:
    """The ``Solve`` fields of a `problems.solve_request` (pose, dynamics, diagonal costs)."""

    def xyz(values: list[float]) -> dict[str, float]:
        return dict(zip("xyz", map(float, values), strict=True))

    def pose(value: dict[str, Any]) -> dict[str, Any]:
        orientation = value.get("orientation", [0.0, 0.0, 0.0, 1.0])
        return {
            "position": xyz(value["position"]),
            "orientation": dict(zip("xyzw", map(float, orientation), strict=True)),
        }

    load = request["load"]
    inertia = load["inertia"]
    values: dict[str, Any] = {
        "id": str(request.get("id", "")),
        "load": {
            "inertia": {
                "m": float(load["mass"]),
                "com": xyz(load["com"]),
                **{f"i{a}{b}": float(inertia[i][j]) for i, j, a, b in _UPPER},
            },
            "pose": pose(load["pose"]),
            "twist": {k: xyz(v) for k, v in load.get("twist", {}).items()},
            "acceleration": {k: xyz(v) for k, v in load.get("acceleration", {}).items()},
        },
        "gravity": xyz(request.get("gravity", [0.0, 0.0, -9.81])),
        "arms": [
            {"name": a["name"], "grapple": pose(a["grapple"]), "cost": a["cost"]["diagonal"]}
            for a in request["arms"]
        ],
    }
    cross_check = request.get("options", {}).get("cross_check")
    if cross_check is not None:
        values["options"] = {"cross_check": 1 if cross_check else 2}
    return values


_UPPER = tuple((i, j, "xyz"[i], "xyz"[j]) for i in range(3) for j in range(i, 3))
"""The upper triangle of the inertia: row, column and the axes of its ``i<a><b>`` field."""


PARTS = ("service", "topic")
"""What `rows` measures: the service round trips, the topic pair (``--only`` picks one)."""


def rows(quick: bool, say: Callable[[str], None], parts: tuple[str, ...] = PARTS) -> list[Row]:
    """The ROS service's round trip vs the JSON service's, and the topic pair at 1 kHz beside
    a bare topic echo (`ros_echo`) in a process of its own."""
    try:
        import zenoh

        from allocsvc.ros.interfaces import load_interfaces
        from allocsvc.ros.messages import message_from
    except ImportError as exc:
        return [Row("ROS rows", 0.0, "—", note=f"skipped: {exc}")]
    interfaces = load_interfaces()
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    echo_endpoint = f"tcp/127.0.0.1:{free_port()}"
    out: list[Row] = []
    say("ros: filling numba's cache")
    fill_kernel_cache()
    say("ros: starting")
    with ExitStack() as stack:
        served = stack.enter_context(
            spawned(
                [sys.executable, "-m", "allocsvc.cli", "serve", "--listen", endpoint, *ROS_ARGS],
                "serving",
            )
        )
        echo_args = ["--listen", echo_endpoint, "--subscribe", ECHO_KEYS[0]]
        echoed = stack.enter_context(
            spawned(
                [
                    sys.executable,
                    "-m",
                    "allocsvc_bench.ros_echo",
                    *echo_args,
                    "--publish",
                    ECHO_KEYS[1],
                ],
                "allocsvc-ros-echo: serving",
            )
        )
        config = zenoh.Config()
        config.insert_json5("mode", '"peer"')
        config.insert_json5("connect/endpoints", orjson.dumps([endpoint, echo_endpoint]).decode())
        config.insert_json5("scouting/multicast/enabled", "false")
        session = stack.enter_context(zenoh.open(config))
        if "service" in parts:
            out += _service_rows(session, interfaces, message_from, 300 if quick else 3_000, say)
        if "topic" in parts:
            ticks = 300 if quick else 5_000
            pids = (served.pid, echoed.pid)
            out += _topic_rows(session, interfaces, message_from, ticks, say, pids)
    return out


def _service_rows(
    session: Any, interfaces: Any, message_from: Any, count: int, say: Callable[[str], None]
) -> list[Row]:
    """The ROS service's round trip against the JSON service's, cross-check on and off."""
    from allocsvc.ros.graph import attachment, data_key
    from allocsvc.ros.interfaces import Interfaces

    request_type = Interfaces.store_name("Solve", "Request")
    response_type = Interfaces.store_name("Solve", "Response")
    solve = interfaces.services["Solve"]
    solve_key = data_key(0, "/allocsvc/solve", solve.dds_name, solve.type_hash)
    gid = bytes(range(16))
    series: list[tuple[str, Callable[[], Any]]] = []
    for checked in (None, False):
        request = problems.solve_request(2, seed=7, cross_check=checked)
        json_payload = orjson.dumps(request)
        ros_message = message_from(interfaces.store, request_type, _ros_values(request))
        ros_payload = interfaces.encode(ros_message, request_type)
        json_reply = orjson.loads(_get(session, "allocsvc/solve", json_payload, None))
        ros_reply = interfaces.decode(
            _get(session, solve_key, ros_payload, attachment(1, gid)), response_type
        )
        same = [[a.wrench.force.x, a.wrench.torque.z] for a in ros_reply.arms] == [
            [a["force"][0], a["torque"][2]] for a in json_reply["arms"]
        ]
        if not same or ros_reply.error_code:
            raise RuntimeError(f"ROS and JSON answers differ: {ros_reply} vs {json_reply}")
        tag = "ON" if checked is None else "OFF"
        series.append((f"json {tag}", _sender(session, "allocsvc/solve", json_payload, None)))
        series.append((f"ros {tag}", _sender(session, solve_key, ros_payload, gid)))
    for _, send in series:  # warm every path
        for _ in range(100):
            send()
    say("ros: service round trips")
    block = 50
    lat: dict[str, list[float]] = {name: [] for name, _ in series}
    block_p50: dict[str, list[float]] = {name: [] for name, _ in series}
    for turn in range(count // block):
        for name, send in _rotated(series, turn):
            times = _latencies(send, block)
            lat[name] += times
            block_p50[name].append(statistics.median(times))
    out = []
    for tag, label in (("ON", "cross-check ON (default)"), ("OFF", "cross-check OFF")):
        ros, json_ = f"ros {tag}", f"json {tag}"
        ratio = _paired(block_p50[ros], block_p50[json_])
        out.append(
            Row(
                f"ROS 2 service /allocsvc/solve round trip p50, 2 arms, {label}",
                statistics.median(lat[ros]) * MS,
                "ms",
                "JSON allocsvc/solve p50, same client session",
                statistics.median(lat[json_]) * MS,
                ratio,
                "≤ 1.3× the JSON service's",
                ratio <= 1.3,
                f"p99 {percentile(lat[ros], 99) * MS:.3f} ms vs JSON p99 "
                f"{percentile(lat[json_], 99) * MS:.3f} ms; {count} queries each, "
                "interleaved blocks of 50 (ratio: median of the blocks' p50 ratios)",
            )
        )
    return out


def _get(session: Any, key: str, payload: bytes, attached: bytes | None) -> bytes:
    import zenoh

    for reply in session.get(
        key,
        payload=payload,
        attachment=attached,
        target=zenoh.QueryTarget.ALL_COMPLETE,
        timeout=60.0,
    ):
        if reply.ok is not None:
            return bytes(reply.ok.payload.to_bytes())
        raise RuntimeError(f"error reply on {key}: {reply.err.payload.to_bytes()[:300]!r}")
    raise RuntimeError(f"no reply on {key}")


def _sender(session: Any, key: str, payload: bytes, gid: bytes | None) -> Callable[[], bytes]:
    """One round trip per call; a ROS request carries a fresh rmw_zenoh attachment."""
    from allocsvc.ros.graph import attachment

    sequence = iter(range(1, 1 << 62))
    if gid is None:
        return lambda: _get(session, key, payload, None)
    return lambda: _get(session, key, payload, attachment(next(sequence), gid))


ECHO_KEYS = ("benchros/load_task", "benchros/wrench_commands")
"""The echo process's topics (`ros_echo`): the same payloads, put and taken back, no work."""


def _task_payloads(
    interfaces: Any, message_from: Any, checked: bool | None, ticks: int
) -> list[bytes]:
    """`ticks` + 200 warm-up CDR ``LoadTask`` messages, each with its index as header stamp."""
    task = interfaces.messages["LoadTask"]
    values = _ros_values(problems.solve_request(2, seed=7, cross_check=checked))
    values.pop("id")
    payloads = []
    for index in range(ticks + WARM_UP_TICKS):
        values["header"] = {"stamp": {"sec": index}, "frame_id": "task"}
        message = message_from(interfaces.store, task.name, values)
        payloads.append(interfaces.encode(message, task.name))
    return payloads


WARM_UP_TICKS = 200


@dataclass
class _Stream:
    """One run of the topic pair: latency of each answered message [s], what went wrong."""

    latencies: list[float]
    lost: int
    failed: int
    rate_hz: float
    sent: list[float]
    """`time.perf_counter` at each message's put (warm-up ticks included) [s]."""
    arrived: list[float]
    """`time.perf_counter` at each answer's arrival, 0 if none came [s]."""

    @property
    def met(self) -> bool:
        return (
            percentile(self.latencies, 99) * MS <= TICK_TARGET_MS
            and self.lost == 0
            and self.failed == 0
            and self.rate_hz >= 0.99 * RATE_HZ
        )

    def summary(self) -> str:
        return (
            f"p50 {statistics.median(self.latencies) * MS:.3f} ms, "
            f"p99 {percentile(self.latencies, 99) * MS:.3f} ms, "
            f"max {max(self.latencies) * MS:.3f} ms"
        )


def _stream(session: Any, task_key: str, commands_key: str, payloads: list[bytes]) -> _Stream:
    """Put `payloads` at `RATE_HZ` on `task_key`; time each answer on `commands_key` from its
    put to its arrival (matched by the header stamp's index)."""
    from allocsvc.ros.graph import attachment

    sent = [0.0] * len(payloads)
    arrived = [0.0] * len(payloads)
    failed = []
    done = threading.Event()
    stamp_offset = 4 + 0  # CDR header, then the header's stamp.sec (int32)

    def on_answer(sample: Any) -> None:
        data = sample.payload.to_bytes()
        index = int.from_bytes(data[stamp_offset : stamp_offset + 4], "little")
        arrived[index] = time.perf_counter()
        if b"invalid_request" in data or b"internal" in data:
            failed.append(index)
        if index == len(payloads) - 1:
            done.set()

    gc.collect()
    gc.freeze()  # the client's own heap (payloads, interfaces) is never scanned while it times
    subscriber = session.declare_subscriber(commands_key, on_answer)
    publisher = session.declare_publisher(task_key)
    gid = bytes(range(16, 32))
    try:
        time.sleep(0.5)  # the subscription reaches the service
        period = 1.0 / RATE_HZ
        start = time.perf_counter()
        for index, payload in enumerate(payloads):
            delay = start + index * period - time.perf_counter()
            if delay > 0:  # sleep, not spin: the service shares the machine's cores
                time.sleep(delay)
            sent[index] = time.perf_counter()
            publisher.put(payload, attachment=attachment(index + 1, gid))
        done.wait(30.0)
    finally:
        publisher.undeclare()
        subscriber.undeclare()
    measured = range(WARM_UP_TICKS, len(payloads))
    answered = [i for i in measured if arrived[i]]
    latencies = [arrived[i] - sent[i] for i in answered] or [float("nan")]
    first, last = (
        (min(arrived[i] for i in answered), max(arrived[i] for i in answered))
        if answered
        else (0.0, 0.0)
    )
    rate = (len(answered) - 1) / (last - first) if last > first else 0.0
    return _Stream(latencies, len(measured) - len(answered), len(failed), rate, sent, arrived)


def _cpu_seconds(pid: int) -> float | None:
    """CPU time a process has used so far, user and system, all threads [s]; None where
    ``/proc`` has no such figure (not Linux)."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii") as stat:
            fields = stat.read().rsplit(")", 1)[1].split()
    except OSError:
        return None
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def _streamed(
    session: Any, keys: tuple[str, str], payloads: list[bytes], pid: int
) -> tuple[_Stream, float | None]:
    """`_stream`, and the CPU time process `pid` spent per message meanwhile [s] (None if
    unknown): what answering costs it, a figure the machine's load barely moves."""
    before = _cpu_seconds(pid)
    stream = _stream(session, *keys, payloads)
    after = _cpu_seconds(pid)
    per_message = None if before is None or after is None else (after - before) / len(payloads)
    return stream, per_message


def _topic_rows(
    session: Any,
    interfaces: Any,
    message_from: Any,
    ticks: int,
    say: Callable[[str], None],
    pids: tuple[int, int],
) -> list[Row]:
    """The topic pair at 1 kHz, the stream's default and with cross-checks asked, each run
    right before the bare echo with the same payloads (its p99 is the row's baseline); `pids`:
    the service's and the echo's processes, whose CPU time per message the notes give."""
    from allocsvc.ros.graph import data_key

    task, commands = interfaces.messages["LoadTask"], interfaces.messages["WrenchCommands"]
    task_key = data_key(0, "/allocsvc/load_task", task.dds_name, task.type_hash)
    commands_key = data_key(0, "/allocsvc/wrench_commands", commands.dds_name, commands.type_hash)
    out = []
    for checked in (None, True):
        label = (
            "cross-check ON (asked per message)"
            if checked
            else "the stream's default, no cross-check"
        )
        payloads = _task_payloads(interfaces, message_from, checked, ticks)
        say(f"ros: the topic pair at 1 kHz, then the topic echo, {label}")
        pair, pair_cpu = _streamed(session, (task_key, commands_key), payloads, pids[0])
        echo, echo_cpu = _streamed(session, ECHO_KEYS, payloads, pids[1])
        cpu = (
            ""
            if pair_cpu is None or echo_cpu is None
            else f"; CPU per message: service {pair_cpu * 1e6:.0f} µs, echo {echo_cpu * 1e6:.0f} µs"
        )
        p99 = percentile(pair.latencies, 99) * MS
        echo_p99 = percentile(echo.latencies, 99) * MS
        out.append(
            Row(
                f"ROS 2 topic pair LoadTask -> WrenchCommands at 1 kHz, p99 latency, 2 arms, "
                f"{label}",
                p99,
                "ms",
                "bare topic echo p99 (no work, same payloads, right after)",
                echo_p99,
                p99 / TICK_TARGET_MS,
                f"p99 ≤ {TICK_TARGET_MS:g} ms (ratio: p99 / {TICK_TARGET_MS:g} ms), every "
                "message answered at 1 kHz",
                pair.met,
                f"{pair.summary()}; {len(pair.latencies)} of {ticks} answered ({pair.lost} lost, "
                f"{pair.failed} errors) at {pair.rate_hz:.0f} Hz; echo {echo.summary()}, "
                f"{echo.lost} lost; put to arrival in one client session{cpu}",
            )
        )
    return out


def main() -> None:
    """``python -m allocsvc_bench.ros_rows [--quick] [--only=service|--only=topic]``: print the
    ROS rows (all of them unless told)."""
    from .table import format_table

    arguments = sys.argv[1:]
    quick = "--quick" in arguments
    parts = tuple(p for p in PARTS if f"--only={p}" in arguments) or PARTS
    print(format_table(rows(quick, lambda message: print(message, file=sys.stderr), parts)))


if __name__ == "__main__":
    main()
