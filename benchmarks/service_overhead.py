"""What does the service cost beyond a bare Zenoh echo, with the JSON handling taken out?

Starts, each in its own process, the bare echo queryable of `allocsvc_bench.echo` and the real
service (`allocsvc.service.main`), with `allocsvc.codec.dispatch.handle_payload` replaced by
one of:

- ``const``: returns a fixed 2-arm solve reply at once — what is left is the service's own
  overhead (threads, GIL, logging, reply) on top of Zenoh's;
- ``work:N``: the same reply after N µs of pure-Python work (measured hot, in a loop) per
  2-arm request's worth of payload bytes (a batch of 100 works 100 times longer) — a stand-in
  for the JSON handling the other figures are waiting for;
- ``real``: the real `handle_payload`.

It then drives every server from this process with the same `allocsvc.client.Client` and the
same 2-arm solve request: sequential round trips (p50, p99; interleaved blocks of 50, so load
from elsewhere on the machine hits every series alike), 8 concurrent client sessions (median
throughput over interleaved rounds) and the server's CPU time per request (user + system over
all its threads, from ``/proc/<pid>/stat``, during the 8-client rounds; and the part of it on
the server's Python threads, the rest being Zenoh's runtime threads).

A variant is ``NAME=SPEC``, SPEC a comma-separated list of ``echo``, ``workers:N`` (the
service's pool), ``body:B``, ``check:on`` (cross-check lone requests, the service's default; off
here), ``gather:receiving`` (the receiving thread answers the groups of lone requests it takes
itself instead of handing them to the gathering worker), ``switch:S``
(``sys.setswitchinterval`` [s]), ``rev:R`` (the ``service.py`` of git revision R — or the
file at path R — instead of the checkout's, for before/after figures; it must import what this
checkout has) and ``tree:DIR`` (the server runs the whole package of the checkout at DIR — the
codec included — with its own numba cache: before/after figures of any change) and
``plain:N`` (`allocsvc.codec.solve.PLAIN_PASS_MIN_REQUESTS` set to N: which gathered groups
take the plain pass) and ``groups:FILE`` (the sizes of the groups of lone requests answered in
one pass, written to FILE as JSON when the server stops)::

    python benchmarks/service_overhead.py echo=echo before=rev:HEAD~1,body:const \\
        after=body:const
    python benchmarks/service_overhead.py echo=echo main=tree:/path/to/main,check:on \\
        this=check:on --default-request

Without variants it measures the echo and the service, with ``body:const``. How the service's
handler design was chosen with it: docs/performance.md, "The service's handler design".
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from random import Random
from types import ModuleType
from typing import Any

import orjson

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from allocsvc_bench import problems  # noqa: E402
from allocsvc_bench.timing import percentile  # noqa: E402

DEFAULT_VARIANTS = ("echo=echo", "service=body:const")
BLOCK = 50
shuffle = Random(8).shuffle


# -- the server side (run as ``python service_overhead.py --serve ...``) ----------------------


def _service_module(rev: str | None) -> ModuleType:
    """`allocsvc.service`, or the ``service.py`` of git revision `rev` (or the file at path
    `rev`) loaded in its place."""
    if rev is None:
        import allocsvc.service

        return allocsvc.service
    path = Path(rev)
    if not path.is_file():
        source = subprocess.run(
            ["git", "show", f"{rev}:allocsvc/service.py"], cwd=REPO, capture_output=True, check=True
        ).stdout
        path = Path(tempfile.mkdtemp()) / "service_at_rev.py"
        path.write_bytes(source)
    name = "allocsvc._service_at_rev"  # inside the package: its relative imports resolve
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


GATHER_HAND_OFF = "if len(lone) == 1 and gatherer.idle:"
"""The line of `Service._receive` that keeps a lone request on the receiving thread and hands
requests that came together to the gathering worker."""


def _answer_groups_on_the_receiving_thread(module: ModuleType) -> None:
    """``gather:receiving``: the receiving thread answers every group it takes itself (no
    hand-off to the gathering worker, so no GIL passed between the two while replies go out);
    the rest of `Service._receive` as it is."""
    import inspect
    import textwrap

    source = textwrap.dedent(inspect.getsource(module.Service._receive))
    if GATHER_HAND_OFF not in source:
        raise SystemExit("gather:receiving: Service._receive no longer has the hand-off line")
    namespace: dict[str, Any] = {}
    exec(  # the service's own source, one condition changed
        compile(source.replace(GATHER_HAND_OFF, "if lone:"), "receive_groups", "exec"),
        vars(module),
        namespace,
    )
    module.Service._receive = namespace["_receive"]


def _busy(iterations: int) -> int:
    """Pure-Python work: dict and list traffic, like decoding JSON into objects."""
    total = 0
    for number in range(iterations):
        item: dict[str, Any] = {"x": number, "y": [number, number + 1.0]}
        total += len(item["y"]) + item["x"]
    return total


def _iterations_for(microseconds: float) -> int:
    """How many `_busy` iterations take `microseconds` when hot (calibrated here)."""
    if microseconds <= 0:
        return 0
    count = 1000
    timings = []
    for _ in range(20):
        start = time.perf_counter()
        _busy(count)
        timings.append(time.perf_counter() - start)
    per_iteration = min(timings) / count
    return max(1, round(microseconds * 1e-6 / per_iteration))


def serve(listen: str, spec: dict[str, str]) -> int:
    """Run one server until SIGTERM; its readiness line on stderr contains ``serving``."""
    if "switch" in spec:
        sys.setswitchinterval(float(spec["switch"]))
    if "echo" in spec:
        from allocsvc_bench import echo

        return echo.main([listen], "allocsvc/**")
    module = _service_module(spec.get("rev"))
    from allocsvc.codec.dispatch import Outcome, handle_payload
    from allocsvc.codec.operations import OperationContext

    request = orjson.dumps(problems.solve_request(2, seed=7, cross_check=False))
    reply = handle_payload("solve", request, OperationContext()).body
    body = spec.get("body", "real")
    if body == "const":
        setattr(module, "handle_payload", lambda *_: Outcome(True, reply))  # noqa: B010
        # gathered lone requests: the same constant reply for each
        setattr(  # noqa: B010
            module,
            "handle_lone_payloads",
            lambda _op, payloads, _ctx, _received_at=None: [Outcome(True, reply)] * len(payloads),
        )
    elif body.startswith("work:"):
        per_byte = _iterations_for(float(body.split(":", 1)[1])) / len(request)

        def working(_operation: str, payload: bytes, _context: Any) -> Any:
            _busy(round(per_byte * max(len(payload), len(request))))  # a batch: N times longer
            return Outcome(True, reply)

        setattr(module, "handle_payload", working)  # noqa: B010
    elif body != "real":
        raise SystemExit(f"unknown body {body!r}")
    if "plain" in spec:
        from allocsvc.codec import solve as solve_codec

        solve_codec.PLAIN_PASS_MIN_REQUESTS = int(spec["plain"])
    if spec.get("gather") == "receiving":
        _answer_groups_on_the_receiving_thread(module)
    elif "gather" in spec:
        raise SystemExit(f"unknown gather {spec['gather']!r}")
    config = module.build_config([listen])
    options: dict[str, Any] = {}
    if "workers" in spec:
        options["workers"] = int(spec["workers"])
    check = spec.get("check", "off") == "on"
    if "groups" in spec:
        _count_groups(module, Path(spec["groups"]))
    return int(module.main(config, cross_check=check, **options))


def _count_groups(module: ModuleType, path: Path) -> None:
    """``groups:FILE``: count the size of every group of lone requests the service answers in
    one pass, and write the counts to FILE (JSON: size → passes) when the server stops."""
    import atexit
    from collections import Counter

    sizes: Counter[int] = Counter()
    answer = module.handle_lone_payloads

    def counted(operation: str, payloads: Any, *args: Any, **kwargs: Any) -> Any:
        sizes[len(payloads)] += 1
        return answer(operation, payloads, *args, **kwargs)

    module.handle_lone_payloads = counted
    atexit.register(
        lambda: path.write_bytes(orjson.dumps({str(k): n for k, n in sorted(sizes.items())}))
    )


# -- the client side --------------------------------------------------------------------------


def free_port() -> int:
    """A TCP port on 127.0.0.1 that is free right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        port: int = sock.getsockname()[1]
        return port


def parse_spec(text: str) -> dict[str, str]:
    """``workers:2,body:const`` → ``{"workers": "2", "body": "const"}``."""
    spec = {}
    for part in filter(None, text.split(",")):
        name, _, value = part.partition(":")
        spec[name] = value
    return spec


@dataclass
class Server:
    """One server process and what was measured against it."""

    name: str
    spec: str
    endpoint: str = ""
    process: subprocess.Popen[str] | None = None
    latencies: list[float] = field(default_factory=list)
    block_p50: list[float] = field(default_factory=list)  # one per interleaved pass
    block_p99: list[float] = field(default_factory=list)
    rates: list[float] = field(default_factory=list)  # one per round
    cpu_per_request: list[float] = field(default_factory=list)
    python_cpu_per_request: list[float] = field(default_factory=list)
    """The part of `cpu_per_request` spent on the server's Python threads (not Zenoh's)."""
    client_cpu_per_request: list[float] = field(default_factory=list)

    def start(self) -> None:
        self.endpoint = f"tcp/127.0.0.1:{free_port()}"
        script, env = __file__, None
        tree = parse_spec(self.spec).get("tree")
        if tree is not None:  # that checkout's package and this script, nothing of this one
            script = str(Path(tree) / "benchmarks" / "service_overhead.py")
            env = {**os.environ, "PYTHONPATH": f"{tree}{os.pathsep}{Path(tree) / 'benchmarks'}"}
        self.process = subprocess.Popen(
            [sys.executable, script, "--serve", self.spec, "--listen", self.endpoint],
            env=env,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert self.process.stderr is not None
        seen = []
        for line in self.process.stderr:
            seen.append(line)
            if "serving" in line:
                break
        else:
            raise RuntimeError(f"{self.name} did not start: {''.join(seen)[-2000:]}")
        stream = self.process.stderr
        threading.Thread(target=lambda: [None for _ in stream], daemon=True).start()

    def python_cpu_seconds(self) -> float:
        """User + system CPU time of the server's Python threads so far [s] (the threads the
        kernel names after the interpreter; Zenoh's runtime names its own: rx, tx, net, …)."""
        assert self.process is not None
        total = 0
        directory = f"/proc/{self.process.pid}/task"
        for task in os.listdir(directory):
            try:
                with open(f"{directory}/{task}/stat", encoding="ascii") as handle:
                    name, fields = handle.read().split("(", 1)[1].rsplit(")", 1)
            except OSError:  # the thread ended meanwhile
                continue
            if name.startswith("python"):
                values = fields.split()
                total += int(values[11]) + int(values[12])
        return total / os.sysconf("SC_CLK_TCK")

    def cpu_seconds(self) -> float:
        """User + system CPU time of the server process so far [s]."""
        assert self.process is not None
        with open(f"/proc/{self.process.pid}/stat", encoding="ascii") as handle:
            fields = handle.read().rsplit(")", 1)[1].split()
        return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")

    def stop(self) -> None:
        if self.process is not None:
            self.process.terminate()
            self.process.wait(60)


def sequential(client: Any, payload: bytes, count: int) -> list[float]:
    """Round-trip times of `count` queries one after another [s]."""
    out = []
    for _ in range(count):
        start = time.perf_counter()
        client.query_raw("solve", payload)
        out.append(time.perf_counter() - start)
    return out


def concurrent(server: Server, payload: bytes, clients: int, seconds: float) -> None:
    """`clients` threads with a session each for `seconds`; records rate and CPU/request."""
    from allocsvc.client import Client

    sessions = [Client(connect=server.endpoint, timeout=60.0) for _ in range(clients)]
    for session in sessions:
        session.query_raw("solve", payload)
    counts = [0] * clients
    stop = threading.Event()
    barrier = threading.Barrier(clients + 1)

    def work(index: int) -> None:
        session = sessions[index]
        barrier.wait()
        while not stop.is_set():
            session.query_raw("solve", payload)
            counts[index] += 1

    threads = [threading.Thread(target=work, args=(i,)) for i in range(clients)]
    for thread in threads:
        thread.start()
    barrier.wait()
    cpu_before, start = server.cpu_seconds(), time.perf_counter()
    python_before = server.python_cpu_seconds()
    own_before = sum(os.times()[:2])
    time.sleep(seconds)
    stop.set()
    for thread in threads:
        thread.join()
    elapsed, cpu = time.perf_counter() - start, server.cpu_seconds() - cpu_before
    python_cpu = server.python_cpu_seconds() - python_before
    server.client_cpu_per_request.append((sum(os.times()[:2]) - own_before) / sum(counts))
    for session in sessions:
        session.close()
    server.rates.append(sum(counts) / elapsed)
    server.cpu_per_request.append(cpu / sum(counts))
    server.python_cpu_per_request.append(python_cpu / sum(counts))


def measure(
    servers: list[Server],
    count: int,
    rounds: int,
    seconds: float,
    clients: int,
    unchecked: bool = True,
) -> None:
    """Interleaved sequential blocks, then interleaved concurrent rounds, on every server (in a
    new random order each pass). `unchecked`: the request says ``options.cross_check`` false;
    else it says nothing and each server's default (``check:on``) decides."""
    from allocsvc.client import Client

    cross_check = False if unchecked else None
    payload = orjson.dumps(problems.solve_request(2, seed=7, cross_check=cross_check))
    sessions = [Client(connect=s.endpoint, timeout=60.0) for s in servers]
    try:
        for session in sessions:  # warm every path
            for _ in range(200):
                session.query_raw("solve", payload)
        pairs = list(zip(servers, sessions, strict=True))
        for _ in range(max(1, count // BLOCK)):
            shuffle(pairs)  # no server always follows the same one
            for server, session in pairs:
                block = sequential(session, payload, BLOCK)
                server.latencies += block
                server.block_p50.append(statistics.median(block))
                server.block_p99.append(percentile(block, 99))
    finally:
        for session in sessions:
            session.close()
    order = list(servers)
    for _ in range(rounds):
        shuffle(order)
        for server in order:
            concurrent(server, payload, clients, seconds)


def _paired(values: list[float], base: list[float]) -> float:
    """Median over passes of value / base, each pair measured back to back (load alike)."""
    return statistics.median(v / b for v, b in zip(values, base, strict=True))


def report(servers: list[Server], clients: int) -> None:
    """A Markdown table; ratios against the first server (the echo by default) are medians of
    the ratios of back-to-back measurements (a 50-query block's p50 or p99, a concurrent round)."""
    base = servers[0]
    print()
    print(
        f"| server | p50 [ms] | vs {base.name} | p99 [ms] | vs {base.name} "
        f"| {clients}-client [req/s] | vs {base.name} | server CPU [µs/req] "
        "| of which Python threads | client CPU [µs/req] |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for server in servers:
        p50 = statistics.median(server.latencies)
        p99 = percentile(server.latencies, 99)
        rate = statistics.median(server.rates) if server.rates else float("nan")
        rate_ratio = _paired(server.rates, base.rates) if server.rates else float("nan")
        cpu = statistics.median(server.cpu_per_request) if server.cpu_per_request else 0.0
        own = statistics.median(server.client_cpu_per_request or [0.0])
        python = statistics.median(server.python_cpu_per_request or [0.0])
        print(
            f"| {server.name} | {p50 * 1e3:.3f} | {_paired(server.block_p50, base.block_p50):.2f} "
            f"| {p99 * 1e3:.3f} | {_paired(server.block_p99, base.block_p99):.2f} "
            f"| {rate:.0f} | {rate_ratio:.2f} | {cpu * 1e6:.0f} | {python * 1e6:.0f} "
            f"| {own * 1e6:.0f} |"
        )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("variants", nargs="*", help="NAME=SPEC (see the module docstring)")
    parser.add_argument("--count", type=int, default=3000, help="sequential queries per server")
    parser.add_argument("--rounds", type=int, default=5, help="concurrent rounds per server")
    parser.add_argument("--seconds", type=float, default=1.5, help="length of one round [s]")
    parser.add_argument("--clients", type=int, default=8)
    parser.add_argument(
        "--default-request",
        action="store_true",
        help="send the request without options.cross_check, so that check:on cross-checks it "
        "(the bench's cross-check ON rows); by default it says false",
    )
    parser.add_argument("--serve", help=argparse.SUPPRESS)
    parser.add_argument("--listen", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.serve is not None:
        return serve(args.listen, parse_spec(args.serve))
    servers = [Server(*v.split("=", 1)) for v in (args.variants or DEFAULT_VARIANTS)]
    print(
        f"python {sys.version.split()[0]}, {os.cpu_count()} cores, load average "
        f"{os.getloadavg()[0]:.1f}; {args.count} sequential queries per server, {args.rounds} "
        f"rounds of {args.seconds:g} s with {args.clients} clients",
        flush=True,
    )
    try:
        for server in servers:
            server.start()
        measure(
            servers, args.count, args.rounds, args.seconds, args.clients, not args.default_request
        )
    finally:
        for server in servers:
            server.stop()
    report(servers, args.clients)
    print(f"\nload average at the end {os.getloadavg()[0]:.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
