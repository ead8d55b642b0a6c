"""Service rows: the real service in a subprocess against a bare echo queryable.

Both run as separate processes (``python -m allocsvc.cli serve`` and `allocsvc_bench.echo`), with
the same session configuration (`allocsvc.service.build_config` with one listen endpoint), and
the same `allocsvc.client.Client` (one session to each: a Zenoh client-mode session talks to one
endpoint) sends every query, so the echo measures exactly what Zenoh, the client and the process
hop cost — the service's own work is the rest. Echo and service take turns: sequential queries
in blocks of 50 and 8-client throughput in rounds, in a rotating order, and the ratios are
medians of the ratios of back-to-back measurements, so load from elsewhere on the machine hits
both alike. (``benchmarks/service_overhead.py`` takes the JSON handling out: what is left is the
service's own overhead.)
"""

from __future__ import annotations

import os
import socket
import statistics
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import ExitStack, contextmanager
from functools import partial
from typing import IO, Any

import orjson

from allocsvc.codec.columnar import encode_arrays

from . import problems
from .table import Row
from .timing import percentile

READY_TIMEOUT = 120.0
PACKAGE_PARENT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
"""The directory holding `allocsvc_bench` (``benchmarks/`` of a checkout, or site-packages)."""
MS = 1e3
ECHO_SOLVE = "benchecho/solve"
JSON_BATCH_CAP_BYTES = 1 << 28
"""The bench service's JSON byte cap [bytes]: room for the JSON batch of the columnar problems."""


def free_port() -> int:
    """A TCP port that is free on 127.0.0.1 right now."""
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return int(sock.getsockname()[1])


def _wait_ready(stream: IO[str], marker: str, process: subprocess.Popen[str]) -> None:
    deadline = time.monotonic() + READY_TIMEOUT
    seen: list[str] = []
    while time.monotonic() < deadline:
        line = stream.readline()
        if not line:
            if process.poll() is not None:
                raise RuntimeError(f"process exited before ready: {''.join(seen)[-2000:]}")
            continue
        seen.append(line)
        if marker in line:
            # Keep draining stderr so the child never blocks on a full pipe.
            threading.Thread(target=lambda: [None for _ in stream], daemon=True).start()
            return
    raise RuntimeError(f"not ready after {READY_TIMEOUT:g} s: {''.join(seen)[-2000:]}")


@contextmanager
def spawned(args: list[str], marker: str) -> Iterator[subprocess.Popen[str]]:
    """Start a process, wait for `marker` on its stderr, terminate it on exit."""
    # The echo runs as ``python -m allocsvc_bench.echo``: importable there too from a checkout.
    path = os.pathsep.join(filter(None, (PACKAGE_PARENT, os.environ.get("PYTHONPATH"))))
    env = dict(os.environ, PYTHONUNBUFFERED="1", PYTHONPATH=path)
    process = subprocess.Popen(
        args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env
    )
    try:
        assert process.stderr is not None
        _wait_ready(process.stderr, marker, process)
        yield process
    finally:
        process.terminate()
        try:
            process.wait(timeout=30)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()


def _latencies(send: Callable[[], Any], count: int) -> list[float]:
    out = []
    for _ in range(count):
        start = time.perf_counter()
        send()
        out.append(time.perf_counter() - start)
    return out


def _paired(values: list[float], base: list[float]) -> float:
    """Median over rounds of value / base, each pair measured back to back."""
    return statistics.median(v / b for v, b in zip(values, base, strict=True))


def _rotated(items: list[Any], turn: int) -> list[Any]:
    """`items` starting at position `turn` (mod len): no series always goes first."""
    shift = turn % len(items)
    return items[shift:] + items[:shift]


def _throughput(
    make_client: Callable[[], Any], key: str, payload: bytes, clients: int, seconds: float
) -> float:
    """Replies per second with `clients` threads, each with its own session, for `seconds`."""
    sessions = [make_client() for _ in range(clients)]
    for client in sessions:  # connected and warm before the clock starts
        client.query_raw(key, payload)
    counts = [0] * clients
    stop = threading.Event()
    barrier = threading.Barrier(clients + 1)

    def work(index: int) -> None:
        client = sessions[index]
        barrier.wait()
        while not stop.is_set():
            client.query_raw(key, payload)
            counts[index] += 1

    threads = [threading.Thread(target=work, args=(i,), daemon=True) for i in range(clients)]
    for thread in threads:
        thread.start()
    barrier.wait()
    start = time.perf_counter()
    time.sleep(seconds)
    stop.set()
    for thread in threads:
        thread.join()
    elapsed = time.perf_counter() - start
    for client in sessions:
        client.close()
    return sum(counts) / elapsed


def rows(quick: bool, say: Callable[[str], None]) -> list[Row]:
    """Sequential latency, 8-client throughput and a 10⁴-problem batch, each vs the echo."""
    try:
        import allocsvc.service  # noqa: F401  (the service must exist in this build)
        from allocsvc.client import Client
    except ImportError as exc:
        return [Row("service rows", 0.0, "—", note=f"skipped: {exc}")]
    service_port, echo_port = free_port(), free_port()
    service_ep, echo_ep = f"tcp/127.0.0.1:{service_port}", f"tcp/127.0.0.1:{echo_port}"
    count = 300 if quick else 3_000
    rounds, seconds = (1, 1.0) if quick else (4, 1.5)  # 8-client rounds, length of one [s]
    batch_size = 1_000 if quick else 10_000
    rows: list[Row] = []
    say("service: starting")
    with ExitStack() as stack:
        stack.enter_context(
            spawned(
                # A JSON batch of the columnar row's problems is ≈ 33 MB: beyond the default cap.
                [
                    sys.executable,
                    "-m",
                    "allocsvc.cli",
                    "serve",
                    "--listen",
                    service_ep,
                    "--max-payload-bytes",
                    str(JSON_BATCH_CAP_BYTES),
                ],
                "serving",
            )
        )
        stack.enter_context(
            spawned([sys.executable, "-m", "allocsvc_bench.echo", "--listen", echo_ep], "serving")
        )

        def make_client(endpoint: str) -> Any:
            return Client(connect=endpoint, timeout=60.0)

        client = stack.enter_context(make_client(service_ep))
        echo = stack.enter_context(make_client(echo_ep))
        default = orjson.dumps(problems.solve_request(2, seed=7))
        unchecked = orjson.dumps(problems.solve_request(2, seed=7, cross_check=False))
        matrix = orjson.dumps(problems.with_cost_matrices(problems.solve_request(2, seed=7)))
        ok, body = client.query_raw("solve", default)
        if not ok or b'"optimal"' not in body:
            raise RuntimeError(f"the service did not solve the benchmark request: {body[:300]!r}")
        for _ in range(100):  # warm both paths
            client.query_raw("solve", default)
            echo.query_raw(ECHO_SOLVE, default)
        say("service: sequential")
        senders: list[tuple[str, Callable[[], Any]]] = [
            ("echo", lambda: echo.query_raw(ECHO_SOLVE, default)),
            ("default", lambda: client.query_raw("solve", default)),
            ("unchecked", lambda: client.query_raw("solve", unchecked)),
            ("matrix", lambda: client.query_raw("solve", matrix)),
        ]
        lat: dict[str, list[float]] = {name: [] for name, _ in senders}
        block_p50: dict[str, list[float]] = {name: [] for name, _ in senders}
        block_p99: dict[str, list[float]] = {name: [] for name, _ in senders}
        block = 50
        for turn in range(count // block):  # interleaved blocks: load hits every series alike
            for name, send in _rotated(senders, turn):
                times = _latencies(send, block)
                lat[name] += times
                block_p50[name].append(statistics.median(times))
                block_p99[name].append(percentile(times, 99))
        p50 = {k: statistics.median(v) * MS for k, v in lat.items()}
        p99 = {k: percentile(v, 99) * MS for k, v in lat.items()}
        for name, label in (
            ("default", "cross-check ON (service default for a lone request)"),
            ("unchecked", "cross-check OFF (options.cross_check false)"),
            ("matrix", "full cost matrices, cross-check ON"),
        ):
            ratio = _paired(block_p50[name], block_p50["echo"])
            rows.append(
                Row(
                    f"service 2-arm solve, sequential round trip p50, {label}",
                    p50[name],
                    "ms",
                    "bare echo queryable p50",
                    p50["echo"],
                    ratio,
                    "≤ 1.3× echo (ratio = service/echo)",
                    ratio <= 1.3,
                    f"p99 {p99[name]:.3f} ms vs echo p99 {p99['echo']:.3f} ms; {count} "
                    "queries each, one client session, interleaved blocks of 50 (ratio: median "
                    "of the blocks' p50 ratios)",
                )
            )
        p99_ratio = _paired(block_p99["default"], block_p99["echo"])
        rows.append(
            Row(
                "service 2-arm solve, sequential round trip p99, cross-check ON",
                p99["default"],
                "ms",
                "bare echo queryable p99",
                p99["echo"],
                p99_ratio,
                "≤ 1.5× echo p99",
                p99_ratio <= 1.5,
                f"{count} queries each, interleaved blocks of 50 (ratio: median of the blocks' p99 "
                f"ratios; over all queries {p99['default'] / p99['echo']:.2f}×); cross-check OFF "
                f"p99 {p99['unchecked']:.3f} ms",
            )
        )
        say("service: 8 clients")
        series = [
            ("echo", echo_ep, ECHO_SOLVE, default),
            ("default", service_ep, "solve", default),
            ("unchecked", service_ep, "solve", unchecked),
        ]
        tput: dict[str, list[float]] = {name: [] for name, *_ in series}
        for turn in range(rounds):
            for name, endpoint, key, payload in _rotated(series, turn):
                tput[name].append(
                    _throughput(partial(make_client, endpoint), key, payload, 8, seconds)
                )
        for name, label in (("default", "cross-check ON"), ("unchecked", "cross-check OFF")):
            ratio = _paired(tput[name], tput["echo"])
            rows.append(
                Row(
                    f"service throughput, 8 concurrent clients, {label}",
                    statistics.median(tput[name]),
                    "req/s",
                    "echo, 8 clients",
                    statistics.median(tput["echo"]),
                    ratio,
                    "≥ 0.8× echo",
                    ratio >= 0.8,
                    f"8 threads with a session each, {rounds} round(s) of {seconds:g} s per "
                    "series, interleaved (median; ratio: median of the rounds' ratios); client, "
                    "echo and service share the 2 cores",
                )
            )
        say(f"service: batch of {batch_size:,}")
        batch = (
            b"["
            + b",".join(
                orjson.dumps(problems.solve_request(2, seed=8, index=i)) for i in range(batch_size)
            )
            + b"]"
        )
        timings: dict[str, list[float]] = {"service": [], "echo": []}
        for _ in range(1 if quick else 3):
            for name, session, key in (("service", client, "solve"), ("echo", echo, ECHO_SOLVE)):
                start = time.perf_counter()
                ok, body = session.query_raw(key, batch)
                timings[name].append(time.perf_counter() - start)
                if name == "service" and not ok:
                    raise RuntimeError(f"batch failed: {body[:300]!r}")
        t_service = statistics.median(timings["service"])
        t_echo = statistics.median(timings["echo"])
        rate = batch_size / t_service
        rows.append(
            Row(
                f"service batch of {batch_size:,} problems in JSON, end to end",
                rate / 1e3,
                "k/s",
                "echo of the same payload",
                batch_size / t_echo / 1e3,
                rate / (batch_size / t_echo),
                "≥ 100 k/s" + ("" if batch_size >= 10_000 else " (at 10⁴)"),
                rate >= 100_000 if batch_size >= 10_000 else None,
                f"{len(batch) / 1e6:.1f} MB request; cross-check OFF (the default for batch "
                f"items); {t_service:.2f} s per batch",
            )
        )
        rows.append(_columnar_row(quick, say, client, echo))
        rows.append(_rust_columnar_row(quick, say, service_ep, rows[-1]))
    return rows


def _rust_example(name: str) -> str | None:
    """The Rust client's example `name` as ``clients/build.sh rust`` built it, if it did."""
    build = os.path.join(os.path.dirname(PACKAGE_PARENT), "clients", "build.sh")
    if not os.path.exists(build):
        return None
    paths = subprocess.run([build, "paths"], capture_output=True, text=True, check=False).stdout
    found = dict(line.split("=", 1) for line in paths.splitlines() if "=" in line)
    example = os.path.join(found.get("RUST_BIN", ""), "examples", name)
    return example if os.access(example, os.X_OK) else None


def _rust_columnar_row(
    quick: bool, say: Callable[[str], None], service_ep: str, python_row: Row
) -> Row:
    """The same columnar batch through the Rust client (``clients/rust/examples/columnar.rs``,
    its own problems of the same shape), against the Python client's row of this run."""
    figure = "service columnar batch (.npz) of {:,} problems, end to end, Rust client"
    size = 10_000 if quick else 100_000
    example = _rust_example("columnar")
    if example is None:
        return Row(
            figure.format(size), 0.0, "—", note="skipped: build it with clients/build.sh rust"
        )
    say(f"service: columnar batch of {size:,} through the Rust client")
    rounds = 3 if quick else 7
    done = subprocess.run(
        [example, service_ep, str(size), str(rounds)],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )
    if done.returncode != 0:
        raise RuntimeError(f"the Rust columnar example failed: {done.stderr[-500:]}")
    result = orjson.loads(done.stdout.strip().splitlines()[-1])
    times = result["seconds"]
    rate = size / statistics.median(times)
    return Row(
        figure.format(size),
        rate / 1e6,
        "M/s",
        "Python client, same size (the row above)",
        python_row.value,
        rate / 1e6 / python_row.value if python_row.value else 0.0,
        "≥ 2 M/s",
        rate >= 2e6 if not quick else None,
        f"n=2, diag costs; {result['payload_bytes'] / 1e6:.1f} MB in, through shared memory "
        f"with the client's default shared-memory feature (TCP without it); median of {len(times)} "
        f"({min(times) * 1e3:.0f}–{max(times) * 1e3:.0f} ms)",
    )


def _columnar_row(quick: bool, say: Callable[[str], None], client: Any, echo: Any) -> Row:
    """A columnar batch (`Client.solve_columnar`) against the JSON batch of the same problems."""
    size = 10_000 if quick else 100_000
    json_size = size // 10 if quick else size
    arrays = problems.columnar_arrays(size, 2, seed=12)
    say(f"service: columnar batch of {size:,}")
    client.solve_columnar(arrays, timeout=120.0)  # the first one may wait for the kernel
    columnar: list[float] = []
    echoed: list[float] = []
    payload = bytes(encode_arrays(arrays))
    for _ in range(3 if quick else 7):
        start = time.perf_counter()
        answer = client.solve_columnar(arrays, timeout=120.0)
        columnar.append(time.perf_counter() - start)
        start = time.perf_counter()
        echo.query_raw(ECHO_SOLVE, payload, timeout=120.0)
        echoed.append(time.perf_counter() - start)
    if not (answer["status"] == 0).all():
        raise RuntimeError("the columnar batch was not solved")
    say(f"service: the same {json_size:,} problems as a JSON batch")
    batch = orjson.dumps([problems.columnar_as_request(arrays, i) for i in range(json_size)])
    json_times = []
    for _ in range(1 if quick else 2):
        start = time.perf_counter()
        ok, body = client.query_raw("solve", batch, timeout=600.0)
        json_times.append(time.perf_counter() - start)
        if not ok:
            raise RuntimeError(f"the JSON batch failed: {body[:300]!r}")
    rate = size / statistics.median(columnar)
    json_rate = json_size / statistics.median(json_times)
    ratio = rate / json_rate
    return Row(
        f"service columnar batch (.npz) of {size:,} problems, end to end, Python client",
        rate / 1e6,
        "M/s",
        f"JSON batch of the same problems{'' if json_size == size else f' ({json_size:,})'}",
        json_rate / 1e6,
        ratio,
        "≥ 2 M/s and ≥ 50× JSON",
        rate >= 2e6 and ratio >= 50 if not quick else None,
        f"n=2, diag costs; {len(payload) / 1e6:.1f} MB in, shared memory (same machine); "
        f"median of {len(columnar)} ({min(columnar) * 1e3:.0f}–{max(columnar) * 1e3:.0f} ms); "
        f"echo of the same payload as plain bytes {statistics.median(echoed) * 1e3:.0f} ms; "
        f"JSON {len(batch) / 1e6:.0f} MB, {statistics.median(json_times):.2f} s",
    )
