"""Where a tick of the ROS topic pair spends its time, stage by stage, at 1 kHz.

``python -m allocsvc_bench.ros_stages [--ticks N] [--cold] [--cross-check]`` starts
``allocsvc serve --ros`` in a process of its own with timers wrapped around the stream path's
own functions (the zenoh callback `RosNode._on_state`, `RosNode.answer_state`,
`Interfaces.decode`/`encode`, and the node's `solve_request` and `run_item`; nothing is
re-implemented), on numba's cache filled as the topic rows fill it (`ros_rows`), streams
``LoadTask`` messages at 1 kHz from its readiness line on and prints p50/p90/p99/max of each
stage, the service's GC passes within the stream (a pass a few ms after the last put is the
service's shutdown), and where the slowest ticks spent their time. With ``--cold`` the service
starts on an empty numba cache (its readiness line then comes once the kernels are compiled);
with ``--cross-check`` every message asks for a cross-check (the topic rows' second row).
`time.perf_counter` reads one monotonic clock in both processes, so the client's put and
arrival stamps line up with the service's. The service writes its stamps to a JSON file when
it stops.
"""

from __future__ import annotations

import atexit
import functools
import gc
import json
import os
import statistics
import sys
import tempfile
import threading
import time
from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path
from typing import Any

import orjson

from .ros_rows import ROS_ARGS, WARM_UP_TICKS, _stream, _task_payloads, fill_kernel_cache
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
    collections: list[list[float]] = []  # [start, end, generation, CPU] of each GC pass
    current = threading.local()

    def on_collection(phase: str, info: dict[str, int]) -> None:
        now, cpu = time.perf_counter(), time.thread_time()
        if phase == "start":
            collections.append([now, now, float(info["generation"]), cpu])
        elif collections:
            collections[-1][1] = now
            collections[-1][3] = cpu - collections[-1][3]

    gc.callbacks.append(on_collection)

    def record(name: str, seconds: float) -> None:
        tick = getattr(current, "tick", None)
        if tick is not None:
            tick[name] = tick.get(name, 0.0) + seconds

    on_state, answer_state = node.RosNode._on_state, node.RosNode.answer_state

    def timed_on_state(self: Any, sample: Any) -> None:
        enter = time.perf_counter()
        data = sample.payload.to_bytes()
        index = int.from_bytes(data[4:8], "little")  # the header's stamp.sec
        current.tick = {"enter": enter, "cpu_enter": time.thread_time()}
        try:
            on_state(self, sample)
        finally:
            current.tick["left"] = time.perf_counter()
            current.tick["cpu"] = time.thread_time() - current.tick.pop("cpu_enter")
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
    atexit.register(
        lambda: Path(stamps_path).write_text(json.dumps({"ticks": ticks, "gc": collections}))
    )
    return cli_main(["serve", *serve_args])


def main(ticks: int, cold: bool = False, cross_check: bool = False) -> None:
    """Stream `ticks` messages (after the warm-up ticks) from the service's readiness line on
    and print each stage's figures; `cold`: on an empty numba cache; `cross_check`: each
    message asks for one."""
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
            fill_kernel_cache()
        stamps_path = str(Path(folder) / "stamps.json")
        with ExitStack() as stack:
            command = [sys.executable, "-m", "allocsvc_bench.ros_stages", "--serve", stamps_path]
            stack.enter_context(spawned([*command, "--listen", endpoint, *ROS_ARGS], "serving"))
            config = zenoh.Config()
            config.insert_json5("mode", '"peer"')
            config.insert_json5("connect/endpoints", orjson.dumps([endpoint]).decode())
            config.insert_json5("scouting/multicast/enabled", "false")
            session = stack.enter_context(zenoh.open(config))
            task, commands = interfaces.messages["LoadTask"], interfaces.messages["WrenchCommands"]
            stream = _stream(
                session,
                data_key(0, "/allocsvc/load_task", task.dds_name, task.type_hash),
                data_key(0, "/allocsvc/wrench_commands", commands.dds_name, commands.type_hash),
                _task_payloads(interfaces, message_from, True if cross_check else None, ticks),
            )
        stamps = json.loads(Path(stamps_path).read_text())
    service = {int(k): v for k, v in stamps["ticks"].items()}
    print(_table(stream.sent, stream.arrived, service))
    print(_collections(stream.sent, stamps["gc"]))
    print(_worst(stream.sent, stream.arrived, service, stamps["gc"]))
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


def _collections(sent: list[float], collections: list[list[float]]) -> str:
    """Count and pauses of the service's GC passes by generation, within the measured ticks
    (wall time, and the collecting thread's CPU time: a pass preempted by other processes is
    long in wall time only)."""
    first, last = sent[WARM_UP_TICKS], sent[-1] + 1.0
    lines = []
    for generation in (0, 1, 2):
        passes = [c for c in collections if c[2] == generation and first <= c[0] <= last]
        pauses = [(end - start) * MS for start, end, _, _ in passes]
        cpu = [used * MS for _, _, _, used in passes]
        longest = f"{max(pauses):.3f} ms (CPU {max(cpu):.3f} ms)" if pauses else "-"
        at = ", ".join(
            f"{(start - sent[-1]) * MS:+.0f}" for start, _, _, _ in passes if generation > 0
        )
        lines.append(
            f"GC generation {generation}: {len(pauses)} passes in the stream, "
            f"total {sum(pauses):.3f} ms (CPU {sum(cpu):.3f} ms), longest {longest}"
            + (f"; starting at {at} ms from the last put" if at else "")
        )
    return "\n".join(lines)


def _worst(
    sent: list[float],
    arrived: list[float],
    service: dict[int, dict[str, float]],
    collections: list[list[float]],
    count: int = 12,
) -> str:
    """The `count` slowest ticks, where their time went: waiting for the service's callback,
    inside it (wall and the answering thread's CPU), after its put; the GC passes that
    overlapped the tick, and whether the previous answer left the service after this put
    (a queue)."""
    measured = [i for i in range(WARM_UP_TICKS, len(sent)) if arrived[i] and i in service]
    measured.sort(key=lambda i: arrived[i] - sent[i], reverse=True)
    lines = [
        f"{'tick':>6s} {'total':>8s} {'wait':>8s} {'inside':>8s} {'cpu':>8s} {'after':>8s} "
        f"{'gc':>8s} queued  [ms]"
    ]
    for i in sorted(measured[:count]):
        tick = service[i]
        overlap = sum(
            min(end, arrived[i]) - max(start, sent[i])
            for start, end, _, _ in collections
            if start < arrived[i] and end > sent[i]
        )
        before = service.get(i - 1)
        queued = "yes" if before is not None and before["left"] > sent[i] else "no"
        figures = (
            arrived[i] - sent[i],
            tick["enter"] - sent[i],
            tick["left"] - tick["enter"],
            tick["cpu"],
            arrived[i] - tick["left"],
            overlap,
        )
        lines.append(f"{i:6d} " + " ".join(f"{v * MS:8.3f}" for v in figures) + f" {queued}")
    return "\n".join(lines)


if __name__ == "__main__":
    if sys.argv[1:2] == ["--serve"]:
        sys.exit(serve_timed(sys.argv[2], sys.argv[3:]))
    arguments = sys.argv[1:]
    count = int(arguments[arguments.index("--ticks") + 1]) if "--ticks" in arguments else 5_000
    main(count, cold="--cold" in arguments, cross_check="--cross-check" in arguments)
