"""Where a tick of the ROS topic pair spends its time, stage by stage, at 1 kHz.

``python -m allocsvc_bench.ros_stages [--ticks N] [--cold]`` starts ``allocsvc serve --ros``
in a process of its own with timers wrapped around the stream path's own functions (the
zenoh callback `RosNode._on_state`, `RosNode.answer_state`, `Interfaces.decode`/`encode`,
and the node's `solve_request` and `run_item`; nothing is re-implemented), warms it as
the topic rows do (`ros_rows`), streams ``LoadTask`` messages at 1 kHz and prints
p50/p90/p99/max of each stage. With ``--cold`` the service starts on an empty numba cache and
the stream begins right after its readiness line, while its kernels still compile.
`time.perf_counter` reads one monotonic clock in both processes, so the client's put and
arrival stamps line up with the service's. The service writes its stamps to a JSON file when
it stops.
"""

from __future__ import annotations

import atexit
import functools
import json
import os
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import orjson

from .ros_rows import ROS_ARGS, WARM_CACHE, WARM_UP_TICKS, _stream, _task_payloads, _wait_warm
from .service_rows import MS, free_port, spawned
from .timing import percentile

STAGES = (
    ("client put → service callback", "put", "enter"),
    ("CDR decode", "decode", None),
    ("translation to the JSON request", "translate", None),
    ("run_item (the solve operation)", "handle", None),
    ("CDR encode", "encode", None),
    ("rest of answer_state (reply fields)", "rest", None),
    ("publisher.put, inside the callback", "answered", "left"),
    ("service put → client arrival", "left", "arrival"),
    ("put to arrival", "put", "arrival"),
)
"""Each printed stage: label, and either a timed function's name or the stamps it runs between."""


def _timed(function: Callable[..., Any], name: str, record: Callable[[str, float], None]) -> Any:
    @functools.wraps(function)
    def timed(*args: Any, **kwargs: Any) -> Any:
        start = time.perf_counter()
        try:
            return function(*args, **kwargs)
        finally:
            record(name, time.perf_counter() - start)

    return timed


def serve_timed(stamps_path: str, serve_args: list[str]) -> int:
    """``allocsvc serve`` with the stream path's functions timed; stamps go to `stamps_path`."""
    from allocsvc.cli import main as cli_main
    from allocsvc.ros import node
    from allocsvc.ros.interfaces import Interfaces

    ticks: dict[int, dict[str, float]] = {}
    current = threading.local()

    def record(name: str, seconds: float) -> None:
        tick = getattr(current, "tick", None)
        if tick is not None:
            tick[name] = tick.get(name, 0.0) + seconds

    on_state, answer_state = node.RosNode._on_state, node.RosNode.answer_state

    def timed_on_state(self: Any, sample: Any) -> None:
        enter = time.perf_counter()
        data = sample.payload.to_bytes()
        index = int.from_bytes(data[4:8], "little")  # the header's stamp.sec
        current.tick = {"enter": enter}
        try:
            on_state(self, sample)
        finally:
            current.tick["left"] = time.perf_counter()
            ticks[index] = current.tick
            current.tick = None

    def timed_answer_state(self: Any, payload: bytes) -> bytes:
        start = time.perf_counter()
        try:
            return answer_state(self, payload)
        finally:
            current.tick["answered"] = time.perf_counter()
            current.tick["answer"] = current.tick["answered"] - start

    node.RosNode._on_state = timed_on_state  # type: ignore[method-assign]
    node.RosNode.answer_state = timed_answer_state  # type: ignore[method-assign]
    node.solve_request = _timed(node.solve_request, "translate", record)
    node.run_item = _timed(node.run_item, "handle", record)
    Interfaces.decode = _timed(Interfaces.decode, "decode", record)  # type: ignore[method-assign]
    Interfaces.encode = _timed(Interfaces.encode, "encode", record)  # type: ignore[method-assign]
    atexit.register(lambda: Path(stamps_path).write_text(json.dumps(ticks)))
    return cli_main(["serve", *serve_args])


def main(ticks: int, cold: bool = False) -> None:
    """Stream `ticks` messages (after the warm-up ticks) and print each stage's figures; `cold`:
    on an empty numba cache, from the service's readiness line on."""
    import zenoh

    from allocsvc.ros.graph import data_key
    from allocsvc.ros.interfaces import load_interfaces
    from allocsvc.ros.messages import message_from

    interfaces = load_interfaces()
    endpoint = f"tcp/127.0.0.1:{free_port()}"
    with tempfile.TemporaryDirectory() as folder:
        if cold:
            os.environ["NUMBA_CACHE_DIR"] = str(Path(folder) / "numba")  # the service inherits it
        else:
            subprocess.run([sys.executable, "-c", WARM_CACHE], check=True)
        stamps_path = str(Path(folder) / "stamps.json")
        with ExitStack() as stack:
            command = [sys.executable, "-m", "allocsvc_bench.ros_stages", "--serve", stamps_path]
            stack.enter_context(spawned([*command, "--listen", endpoint, *ROS_ARGS], "serving"))
            config = zenoh.Config()
            config.insert_json5("mode", '"peer"')
            config.insert_json5("connect/endpoints", orjson.dumps([endpoint]).decode())
            config.insert_json5("scouting/multicast/enabled", "false")
            session = stack.enter_context(zenoh.open(config))
            if not cold:
                _wait_warm(session)
            task, commands = interfaces.messages["LoadTask"], interfaces.messages["WrenchCommands"]
            stream = _stream(
                session,
                data_key(0, "/allocsvc/load_task", task.dds_name, task.type_hash),
                data_key(0, "/allocsvc/wrench_commands", commands.dds_name, commands.type_hash),
                _task_payloads(interfaces, message_from, None, ticks),
            )
        service = {int(k): v for k, v in json.loads(Path(stamps_path).read_text()).items()}
    print(_table(stream.sent, stream.arrived, service))
    print(f"{len(stream.latencies)} of {ticks} answered at {stream.rate_hz:.0f} Hz")


def _table(sent: list[float], arrived: list[float], service: dict[int, dict[str, float]]) -> str:
    values: dict[str, list[float]] = {label: [] for label, _, _ in STAGES}
    for index in range(WARM_UP_TICKS, len(sent)):
        tick = service.get(index)
        if tick is None or not arrived[index]:
            continue
        tick = {**tick, "put": sent[index], "arrival": arrived[index]}
        timed = ("decode", "translate", "handle", "encode")
        tick["rest"] = tick["answer"] - sum(tick.get(name, 0.0) for name in timed)
        for label, first, last in STAGES:
            value = tick.get(first, 0.0) if last is None else tick[last] - tick[first]
            values[label].append(value * MS)
    lines = [f"{'stage':50s} {'p50':>8s} {'p90':>8s} {'p99':>8s} {'max':>8s}  [ms]"]
    for label, series in values.items():
        figures = (statistics.median(series), *(percentile(series, q) for q in (90, 99)))
        lines.append(f"{label:50s} " + " ".join(f"{v:8.3f}" for v in (*figures, max(series))))
    return "\n".join(lines)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--serve"]:
        sys.exit(serve_timed(sys.argv[2], sys.argv[3:]))
    arguments = sys.argv[1:]
    count = int(arguments[arguments.index("--ticks") + 1]) if "--ticks" in arguments else 5_000
    main(count, cold="--cold" in arguments)
