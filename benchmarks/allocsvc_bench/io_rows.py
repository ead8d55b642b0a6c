"""The CLI on a columnar ``.npz`` (process start and file I/O included) and JSON Lines."""

from __future__ import annotations

import io
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import orjson

from allocsvc.cli.fork_pool import numpy_workers
from allocsvc.kernels import batched
from allocsvc.kernels import requests as request_kernel

from . import baselines, problems
from .table import Row
from .timing import interleaved

CLI = (sys.executable, "-m", "allocsvc.cli")


def _run(args: list[str], env: dict[str, str] | None = None) -> float:
    start = time.perf_counter()
    subprocess.run([*CLI, *args], check=True, capture_output=True, env=env)
    return time.perf_counter() - start


def _run_module(module: str, args: list[str]) -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", module, *args], check=True, capture_output=True)
    return time.perf_counter() - start


def npz_rows(quick: bool, say: Callable[[str], None]) -> list[Row]:
    """`allocsvc solve IN.npz --out OUT.npz` end to end vs plain batched numpy in-process."""
    k = 20_000 if quick else 1_000_000
    repeat = 1 if quick else 5
    pos, com, h, cost = problems.columnar(k, 2, seed=3)
    assert cost is not None
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        source, target = os.path.join(tmp, "in.npz"), os.path.join(tmp, "out.npz")
        np.savez(source, grapple_positions=pos, com=com, required_wrench=h, cost_diagonal=cost)
        say(f"CLI .npz K={k:,}")
        numba_args = ["solve", source, "--out", target, "--engine", "numba"]
        _run(["solve", source, "--out", target])  # warm the page cache
        _run(numba_args)  # and the JIT cache
        times: dict[str, list[float]] = {
            "cli": [],
            "numba": [],
            "lean": [],
            "plain": [],
            "help": [],
        }
        chunk = 100_000
        for _ in range(repeat):  # interleaved rounds
            times["cli"].append(_run(["solve", source, "--out", target]))
            times["numba"].append(_run(numba_args))
            times["lean"].append(_run_module("allocsvc.cli.columnar", [source, target]))
            begin = time.perf_counter()
            for s in range(0, k, chunk):
                part = slice(s, s + chunk)
                baselines.batched_numpy_plain(pos[part], com[part], h[part], cost[part])
            times["plain"].append(time.perf_counter() - begin)
            times["help"].append(_run(["--help"]))
        with np.load(target) as result:
            wrenches = result["wrenches"]
            residual = result["residual"]
        expected = baselines.batched_numpy_plain(pos[:1000], com[:1000], h[:1000], cost[:1000])
        agree = float(np.max(np.abs(wrenches[:1000] - expected)) / np.max(np.abs(expected)))
        t = {name: statistics.median(values) for name, values in times.items()}
        auto_engine = (
            "numba kernel"
            if batched.HAVE_NUMBA and k >= batched.NUMBA_MIN_PROBLEMS_PER_PROCESS
            else f"numpy fallback in {numpy_workers(k)} forked process(es)"
        )
        rows.append(
            Row(
                f"CLI solve .npz end to end, n=2, diag costs (K={k:,})",
                t["cli"],
                "s",
                "plain batched numpy in-process",
                t["plain"],
                t["plain"] / t["cli"],
                "≥ 5×" + ("" if k >= 1_000_000 else " (at K = 10⁶)"),
                (t["plain"] / t["cli"] >= 5.0) if k >= 1_000_000 else None,
                f"--engine auto ran the {auto_engine}; process start, imports, .npz read "
                f"(members mapped, not copied) and write (own zip writer, CRC-32 on every core) "
                f"included; no cross-check (CLI default); max residual "
                f"{float(residual.max()):.1e}; agrees to {agree:.1e} rel.; `allocsvc --help` "
                f"alone takes {t['help']:.2f} s",
            )
        )
        rows.append(
            Row(
                f"same, --engine numba (warm JIT cache) (K={k:,})",
                t["numba"],
                "s",
                "plain batched numpy in-process",
                t["plain"],
                t["plain"] / t["numba"],
                note="import numba and loading the cached kernels included",
            )
        )
        rows.append(
            Row(
                f"same, lean entry point python -m allocsvc.cli.columnar (K={k:,})",
                t["lean"],
                "s",
                "plain batched numpy in-process",
                t["plain"],
                t["plain"] / t["lean"],
                note="engine auto; the same path as `allocsvc solve` on these arguments (which "
                "skips the full parser too), but it leaves through os._exit, without the "
                "interpreter's teardown",
            )
        )
        if quick:  # a second cold compile of the batched kernel: full runs only
            return rows
        env = dict(os.environ)
        with tempfile.TemporaryDirectory() as cache:
            env["NUMBA_CACHE_DIR"] = cache
            first = _run(numba_args, env)
        rows.append(
            Row(
                f"same, --engine numba, first run with a cold JIT cache (K={k:,})",
                first,
                "s",
                "plain batched numpy in-process",
                t["plain"],
                t["plain"] / first,
                note="includes compiling the kernel once (later runs load it from the cache)",
            )
        )
    return rows


def jsonl_rows(quick: bool, say: Callable[[str], None]) -> list[Row]:
    """JSON Lines problems/s on one core: in-process steady state and the CLI end to end."""
    from allocsvc.cli.batch import run_lines
    from allocsvc.codec.operations import OperationContext

    count = 2_000 if quick else 20_000
    lines = [orjson.dumps(problems.solve_request(2, seed=4, index=i)) for i in range(count)]
    context = OperationContext(single=True, cross_check_single=False)
    say(f"JSON Lines x{count:,}")
    request_kernel.warm_up()  # the request kernel (the CLI loads it for ≥ 64 requests)
    run_lines("solve", lines[:200], context, io.BytesIO())  # first-call costs
    rounds, floor = [], []
    for _ in range(1 if quick else 3):
        start = time.perf_counter()
        run_lines("solve", lines, context, io.BytesIO())
        rounds.append(count / (time.perf_counter() - start))
        sink = io.BytesIO()
        start = time.perf_counter()
        for line in lines:
            sink.write(orjson.dumps(orjson.loads(line)) + b"\n")
        floor.append(count / (time.perf_counter() - start))
    rate, floor_rate = statistics.median(rounds), statistics.median(floor)
    rows = [
        Row(
            "JSON Lines solve, n=2, in-process (one core)",
            rate / 1e3,
            "k/s",
            "orjson parse+dump only",
            floor_rate / 1e3,
            rate / floor_rate,
            "≥ 50 k/s per core",
            rate >= 50_000,
            "parse, validate and pack, the request kernel (chunks of 4096 lines: one call "
            "each), encode per line; no cross-check (CLI default); the baseline is the floor "
            "that any JSON Lines path pays",
        )
    ]
    with tempfile.TemporaryDirectory() as tmp:
        source = os.path.join(tmp, "in.jsonl")
        with open(source, "wb") as handle:
            handle.write(b"\n".join(lines) + b"\n")
        t = _run(["solve", source])
    rows.append(
        Row(
            f"JSON Lines solve via the CLI, end to end ({count:,} lines)",
            count / t / 1e3,
            "k/s",
            note="process start (imports of the solvers and codec, loading the request kernel "
            "from numba's cache) included",
        )
    )
    return rows


def json_stage_rows(quick: bool) -> list[Row]:
    """Where a JSON solve spends its time: one row per stage of the one path [µs/request]."""
    from allocsvc.codec.json_io import dump_json
    from allocsvc.codec.solve import decode_request, solve_items

    count = 300 if quick else 2_000
    lines = [orjson.dumps(problems.solve_request(2, seed=6, index=i)) for i in range(count)]
    datas = [orjson.loads(line) for line in lines]
    request_kernel.warm_up()
    one_arm_start = np.array([0, 2], dtype=np.int64)
    packed_rows = []
    for data in datas:
        _, load_row, arm_rows = decode_request(0, data, False, 64)
        packed_rows.append(
            (np.array([load_row], dtype=float), np.array(arm_rows, dtype=float).reshape(2, -1))
        )
    replies = [solve_items([d], False, 64)[0] for d in datas]
    stages: list[tuple[str, Callable[[Any], object], list[Any]]] = [
        ("orjson parse", orjson.loads, lines),
        ("validate and pack one request", lambda d: decode_request(0, d, False, 64), datas),
        (
            "request kernel, one request",
            lambda rows: request_kernel.solve_packed(rows[0], rows[1], one_arm_start),
            packed_rows,
        ),
        ("whole solve path, one request", lambda d: solve_items([d], False, 64), datas),
        ("orjson dump", dump_json, replies),
    ]
    rows = []
    for name, fn, items in stages:
        rounds = []
        for _ in range(3 if quick else 7):
            start = time.perf_counter()
            for item in items:
                fn(item)
            rounds.append((time.perf_counter() - start) / len(items))
        rows.append(
            Row(
                f"JSON solve profile: {name}",
                statistics.median(rounds) * 1e6,
                "µs",
                note="per request, n=2, median of rounds; explains the JSON rows",
            )
        )
    return rows


def lone_request_forms() -> dict[str, dict[str, Any]]:
    """One 2-arm request in each form the solve path serves (the diagonal form is the baseline)."""
    base = problems.solve_request(2, seed=8, index=0)
    forms: dict[str, dict[str, Any]] = {}
    for name in ("diagonal", "weight", "matrix", "internal_wrench", "return_distribution"):
        request = orjson.loads(orjson.dumps(base))
        for number, arm in enumerate(request["arms"]):
            diagonal = [1.0 + number, 1.0 + number, 1.0 + number, 0.5, 0.5, 0.5]
            if name == "weight":
                arm["cost"] = {"weight": 1.0 + number}
            elif name == "matrix":
                matrix = np.diag(diagonal) + 0.05 * (np.ones((6, 6)) - np.eye(6))
                arm["cost"] = {"matrix": matrix.tolist()}
            else:
                arm["cost"] = {"diagonal": diagonal}
        if name == "internal_wrench":
            request["internal_wrench"] = [0.0, 5.0, 0.0, 0.0, 0.0, 0.0] * 2
        if name == "return_distribution":
            request["options"] = {"return_distribution": True}
        forms[name] = request
    return forms


def lone_request_rows(quick: bool) -> list[Row]:
    """Lone requests in-process (`handle_payload`), n = 2: every form against the diagonal form,
    the cross-check's extra time, and the limits' three regimes."""
    from allocsvc.codec.dispatch import handle_payload
    from allocsvc.codec.operations import OperationContext

    request_kernel.warm_up()
    off = OperationContext(single=True, cross_check_single=False)
    on = OperationContext(single=True, cross_check_single=True)
    forms = lone_request_forms()
    payloads = {name: orjson.dumps(request) for name, request in forms.items()}

    def sender(payload: bytes, context: OperationContext) -> Callable[[], Any]:
        return lambda: handle_payload("solve", payload, context)

    calls = {name: sender(payload, off) for name, payload in payloads.items()}
    calls["diagonal, cross-check on"] = sender(payloads["diagonal"], on)
    for regime, limits in LIMIT_REGIMES.items():
        request = orjson.loads(payloads["diagonal"])
        for arm in request["arms"]:
            arm["limits"] = limits
        calls[f"limits: {regime}"] = sender(orjson.dumps(request), off)
    calls["raw daqp.solve"] = raw_daqp_call(forms["diagonal"])
    for call in calls.values():
        for _ in range(50):
            call()
    number, repeat = (100, 3) if quick else (1000, 7)
    times = interleaved(calls, number, repeat)
    base = times["diagonal"]
    rows = []
    for name in forms:
        value = times[name] * 1e6
        rows.append(
            Row(
                f"lone solve in-process, n=2, {name} (cross-check off)",
                value,
                "µs",
                "diagonal form",
                base * 1e6,
                times[name] / base,
                "≤ 1.25× the diagonal form and ≤ 25 µs",
                times[name] <= 1.25 * base and value <= 25.0,
                "handle_payload: parse, validate, pack, kernel, reply, dump",
            )
        )
    extra = (times["diagonal, cross-check on"] - base) * 1e6
    rows.append(
        Row(
            "cross-check on a lone request, n=2, diagonal: extra time",
            extra,
            "µs",
            "diagonal form, cross-check off",
            base * 1e6,
            times["diagonal, cross-check on"] / base,
            "≤ 15 µs extra",
            extra <= 15.0,
            "the equality QP from the kernel's arrays, solved and certified by DAQP",
        )
    )
    rows.append(
        Row(
            "raw daqp.solve of the same equality QP (12 variables, 6 equalities), scaled",
            times["raw daqp.solve"] * 1e6,
            "µs",
            note="the cross-check's floor: DAQP's own call on the arrays the cross-check hands "
            "it, no scaling, certificate or comparison",
        )
    )
    for regime in LIMIT_REGIMES:
        target = LIMIT_TARGETS_US.get(regime)
        value = times[f"limits: {regime}"] * 1e6
        rows.append(
            Row(
                f"lone solve in-process, n=2, limits: {regime}",
                value,
                "µs",
                "diagonal form without limits",
                base * 1e6,
                times[f"limits: {regime}"] / base,
                "" if target is None else f"≤ {target:g} µs",
                None if target is None else value <= target,
                "cross-check off",
            )
        )
    return rows


def raw_daqp_call(request: dict[str, Any]) -> Callable[[], Any]:
    """DAQP's own call on the scaled equality QP of `request`, as the cross-check makes it."""
    import daqp

    from allocsvc.codec.solve import problem_of
    from allocsvc.solvers import equality_qp
    from allocsvc.solvers.daqp_ import EQUALITY_SENSE, SETTINGS
    from allocsvc.solvers.scaling import scale_program

    problem, _ = problem_of(request)
    scaled, _ = scale_program(equality_qp(problem), float(np.abs(problem.required_wrench).max()))
    assert scaled.A is not None and scaled.b is not None
    p, q, a, b = (np.ascontiguousarray(part) for part in (scaled.P, scaled.q, scaled.A, scaled.b))
    sense = np.full(a.shape[0], EQUALITY_SENSE, dtype=np.int32)
    return lambda: daqp.solve(p, q, a, b, b.copy(), sense, **SETTINGS)


LIMIT_REGIMES: dict[str, dict[str, Any]] = {
    "slack box (closed-form fast path)": {"force_max": [1e4, 1e4, 1e4]},
    "binding box": {"force_max": [1e4, 1e4, 70.0]},
    "exact friction cone": {"friction": {"mu": 0.5}},
    "infeasible box (closest wrench)": {"force_max": [1e4, 1e4, 20.0]},
}
"""Limits on both arms of the lone 2-arm request: slack; binding (the closed form puts 79 N
on arm0's z, the bound 70 N: a QP whose optimum is on the bound); an exact cone (the closed
form is inside it); infeasible (2 × 20 N cannot lift the 12 kg load: the closest-wrench stages
run, the reply is ``infeasible``)."""

LIMIT_TARGETS_US = {
    "slack box (closed-form fast path)": 40.0,
    "binding box": 80.0,
    "exact friction cone": 250.0,
}


def rows(quick: bool, say: Callable[[str], None]) -> list[Row]:
    """The CLI rows."""
    out = npz_rows(quick, say) + jsonl_rows(quick, say)
    say("JSON profile")
    out += json_stage_rows(quick)
    say("lone requests in-process, every form")
    return out + lone_request_rows(quick)
