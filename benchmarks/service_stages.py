"""Where a lone ``solve`` request's time goes in the service, stage by stage, beside the echo.

Starts the real service (`allocsvc.service.Service`, cross-check on) or the bare echo
queryable's callback (as `allocsvc_bench.echo` serves it) in a subprocess, and sends 2-arm
requests from this process with `allocsvc.client.Client`: one session in turn (``--clients 1``)
or several at once. Each request carries its own ``id``; the server stamps it with
`time.monotonic()` (one clock for both processes on this machine) at each stage:

- ``to server``: the client's get → the receiving thread has the query (``_lone``'s stamp);
- ``copy``: the payload copied out of Zenoh;
- ``queue``: → the codec pass starts (0 when answered on the receiving thread at once);
- ``parse`` / ``solve`` / ``encode``: orjson's parse of this payload; the pass's
  ``solve_batch`` (decode, kernel, cross-check, reply objects; once per group); the replies'
  serialisation (to the end of `allocsvc.codec.lone.handle_lone_payloads`);
- ``reply call`` / ``finalise``: this query's ``query.reply`` and its finalisation (the final
  message, the ``with query`` exit);
- ``to client``: → the client has the reply (negative when the reply arrives before the server
  finished finalising);
- ``group``: how many lone requests were answered in that pass.

The stamps are taken by wrapping the service's functions from outside (the ids are read back
with orjson, which costs a few µs per stamp in ``copy`` and ``queue``): a diagnostic, not a
figure to compare with the bench rows. The requests start once the service's kernels are in
and its heap is frozen; the service's collections (`gc.callbacks`, from its start) are listed
after the table. Usage::

    python benchmarks/service_stages.py [--echo] [--clients 8] [--count 500] [--matrix]
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

import orjson

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from allocsvc_bench import problems  # noqa: E402

STAGES = (
    "to server",
    "copy",
    "queue",
    "parse",
    "solve",
    "encode",
    "reply call",
    "finalise",
    "to client",
    "total",
)
WARM_UP = 100
"""Requests each client sends before the stamped ones."""


def _id_of(payload: bytes) -> Any:
    return orjson.loads(payload).get("id")


def serve_service(listen: str, out: str) -> None:
    """The real service with its stage functions wrapped; stamps written to `out` at SIGTERM."""
    from allocsvc import service
    from allocsvc.codec import dispatch, lone
    from allocsvc.codec.operations import OperationContext

    monotonic = time.monotonic
    stamps: dict[Any, dict[str, float]] = {}
    group = threading.local()
    take_lone = service._lone

    def stamped_lone(*arguments: Any) -> Any:
        job = take_lone(*arguments)
        stamps[_id_of(job[3])] = {"received": job[4], "copied": monotonic()}
        return job

    answer_together = service.handle_lone_payloads

    def stamped_together(operation: str, payloads: Any, *rest: Any) -> Any:
        started = monotonic()
        group.ids = [_id_of(payload) for payload in payloads]
        for rid in group.ids:
            stamps[rid].update(started=started, group=len(group.ids))
        outcomes = answer_together(operation, payloads, *rest)
        encoded = monotonic()
        for rid in group.ids:
            stamps[rid]["encoded"] = encoded
        return outcomes

    parse = lone.parse_json

    def stamped_parse(payload: Any) -> Any:
        item = parse(payload)
        stamps[item.get("id")]["parsed"] = monotonic()
        return item

    solve_batch = dispatch.BATCH_OPERATIONS["solve"]

    def stamped_solve(items: Any, context: Any) -> Any:
        results = solve_batch(items, context)
        solved = monotonic()
        for rid in group.ids:
            stamps[rid]["solved"] = solved
        return results

    def serve_gathered(self: Any, jobs: list[Any]) -> None:
        """`Service._serve_gathered`'s reply loop, with each reply and finalisation timed."""
        received_at = [job[4] for job in jobs]
        context = self.context.received(received_at[0])
        payloads = [job[3] for job in jobs]
        outcomes = service.handle_lone_payloads("solve", payloads, context, received_at)
        for rid, (_, key_expr, query, _, _), outcome in zip(group.ids, jobs, outcomes, strict=True):
            before = monotonic()
            with query:
                query.reply(key_expr, outcome.body, encoding=service.JSON_ENCODING)
                replied = monotonic()
            stamps[rid].update(replied=replied, reply=replied - before, final=monotonic())
        for _ in jobs:
            next(self._answered)

    service._lone = stamped_lone  # type: ignore[assignment]
    service.handle_lone_payloads = stamped_together  # type: ignore[assignment]
    lone.parse_json = stamped_parse  # type: ignore[assignment]
    dispatch.BATCH_OPERATIONS["solve"] = stamped_solve
    service.Service._serve_gathered = serve_gathered  # type: ignore[method-assign]
    passes: list[tuple[float, int, float]] = []  # (start, generation, duration) of each collection
    began = [0.0]

    def collected(phase: str, info: dict[str, Any]) -> None:
        if phase == "start":
            began[0] = monotonic()
        else:
            passes.append((began[0], info["generation"], monotonic() - began[0]))

    gc.callbacks.append(collected)
    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    session = service.open_session(service.build_config(listen=[listen]))
    server = service.Service(session, context=OperationContext(cross_check_single=True))
    started = monotonic()
    server.start()
    frozen = float("nan")
    if server._settling is not None:  # stamped from steady state: kernels in, heap frozen
        server._settling.join()
        frozen = monotonic()
    sys.stderr.write("serving\n")
    sys.stderr.flush()
    stop.wait()
    server.stop()
    session.close()
    gc.callbacks.remove(collected)
    record = {"started": started, "frozen": frozen, "passes": passes}
    Path(out).write_text(json.dumps({"stamps": stamps, "service": record}))


def serve_echo(listen: str, out: str) -> None:
    """The bare echo queryable's callback (as `allocsvc_bench.echo`), stamped."""
    import zenoh

    from allocsvc.service import build_config, open_session

    monotonic = time.monotonic
    stamps: dict[Any, dict[str, float]] = {}
    encoding = zenoh.Encoding.APPLICATION_JSON

    def on_query(query: Any) -> None:
        received = monotonic()
        with query:
            payload = query.payload
            body = payload.to_bytes() if payload else b""
            copied = monotonic()
            query.reply(query.key_expr, body, encoding=encoding)
            replied = monotonic()
        stamps[_id_of(body)] = {
            **dict.fromkeys(("started", "parsed", "solved", "encoded"), copied),
            "received": received,
            "copied": copied,
            "replied": replied,
            "reply": replied - copied,
            "final": monotonic(),
            "group": 1,
        }

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    session = open_session(build_config(listen=[listen]))
    queryable = session.declare_queryable("allocsvc/solve", on_query, complete=True)
    sys.stderr.write("serving\n")
    sys.stderr.flush()
    stop.wait()
    queryable.undeclare()
    session.close()
    Path(out).write_text(json.dumps({"stamps": stamps, "service": None}))


def send(listen: str, request: dict[str, Any], count: int, clients: int) -> dict[str, Any]:
    """`count` requests from each of `clients` sessions at once: id → (sent, answered)."""
    from allocsvc.client import Client

    times: dict[str, tuple[float, float]] = {}

    def run(number: int) -> None:
        with Client(connect=listen, timeout=30.0) as client:
            for index in range(WARM_UP):
                client.query_raw("solve", orjson.dumps({**request, "id": f"w{number}-{index}"}))
            for index in range(count):
                rid = f"{number}-{index}"
                payload = orjson.dumps({**request, "id": rid})
                sent = time.monotonic()
                ok, body = client.query_raw("solve", payload)
                times[rid] = (sent, time.monotonic())
                if not ok:
                    raise RuntimeError(f"not answered: {body[:200]!r}")

    threads = [threading.Thread(target=run, args=(number,)) for number in range(clients)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    return times


def table(times: dict[str, tuple[float, float]], stamps: dict[str, dict[str, float]]) -> str:
    """Median of each stage over all requests, and its mean over the requests at p45–p55 and
    over the slowest 1.5 % (by round trip) [µs]."""
    rows = []
    for rid, (sent, answered) in times.items():
        s = stamps[rid]
        rows.append(
            {
                "to server": s["received"] - sent,
                "copy": s["copied"] - s["received"],
                "queue": s["started"] - s["copied"],
                "parse": s["parsed"] - s["started"],
                "solve": s["solved"] - s["parsed"],
                "encode": s["encoded"] - s["solved"],
                "reply call": s["reply"],
                "finalise": s["final"] - s["replied"],
                "to client": answered - s["final"],
                "total": answered - sent,
                "group": s["group"] * 1e-6,
            }
        )
    rows.sort(key=lambda row: row["total"])
    middle, slowest = (
        rows[int(len(rows) * 0.45) : int(len(rows) * 0.55)],
        rows[-max(1, len(rows) * 3 // 200) :],
    )
    lines = [
        "| stage | median [µs] | p45–p55 requests [µs] | slowest 1.5 % [µs] |",
        "|---|---:|---:|---:|",
    ]
    for name in (*STAGES, "group"):
        values = [row[name] * 1e6 for row in rows]
        lines.append(
            f"| {name} | {statistics.median(values):.1f} "
            f"| {statistics.mean(row[name] * 1e6 for row in middle):.1f} "
            f"| {statistics.mean(row[name] * 1e6 for row in slowest):.1f} |"
        )
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--echo", action="store_true", help="the bare echo instead of the service")
    parser.add_argument("--clients", type=int, default=1)
    parser.add_argument("--count", type=int, default=2000, help="stamped requests per client")
    parser.add_argument("--matrix", action="store_true", help="full cost matrices")
    parser.add_argument("--serve", help=argparse.SUPPRESS)
    parser.add_argument("--listen", help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve:
        (serve_echo if args.serve == "echo" else serve_service)(args.listen, args.out)
        return 0
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        listen = f"tcp/127.0.0.1:{sock.getsockname()[1]}"
    out = os.path.join(tempfile.mkdtemp(), "stamps.json")
    kind = "echo" if args.echo else "service"
    server = subprocess.Popen(
        [sys.executable, __file__, "--serve", kind, "--listen", listen, "--out", out],
        stderr=subprocess.PIPE,
        text=True,
    )
    assert server.stderr is not None
    for line in server.stderr:
        if "serving" in line:
            break
    stream = server.stderr
    threading.Thread(target=lambda: [None for _ in stream], daemon=True).start()
    request = problems.solve_request(2, seed=7)
    if args.matrix:
        request = problems.with_cost_matrices(request)
    load = os.getloadavg()[0]
    try:
        times = send(listen, request, args.count, args.clients)
    finally:
        server.terminate()
        server.wait(60)
    written = json.loads(Path(out).read_text())
    stamps = written["stamps"]
    print(
        f"{kind}, {args.clients} client session(s), {len(times)} requests, "
        f"load average {load:.1f} → {os.getloadavg()[0]:.1f}"
    )
    print(table(times, stamps))
    if written["service"] is not None:
        print(collections_report(written["service"], times))
    return 0


def collections_report(record: dict[str, Any], times: dict[str, tuple[float, float]]) -> str:
    """The service's collections (`gc.callbacks`) before and after its heap was frozen, and
    those that ran while the stamped requests were sent."""
    first = min(sent for sent, _ in times.values())
    last = max(answered for _, answered in times.values())
    started, frozen = record["started"], record["frozen"]
    lines = [
        f"heap frozen {frozen - started:.2f} s after start; stamped requests from "
        f"{first - started:.2f} s to {last - started:.2f} s"
    ]
    for label, keep in (
        ("before the freeze", lambda at: not at >= frozen),
        ("after the freeze", lambda at: at >= frozen),
        ("while the stamped requests ran", lambda at: first <= at <= last),
    ):
        for generation in range(3):
            durations = [d for at, g, d in record["passes"] if g == generation and keep(at)]
            if durations:
                lines.append(
                    f"  {label}: {len(durations)} gen-{generation} passes, longest "
                    f"{max(durations) * 1e3:.2f} ms, in all {sum(durations) * 1e3:.1f} ms"
                )
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
