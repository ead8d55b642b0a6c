"""Fuzzing the live service over Zenoh: ≥ 10 000 malformed or mutated payloads, none unanswered.

The payloads are those of the in-process codec fuzzing (`mutations.py`: structure-aware mutations
of the shared vectors, arbitrary JSON with extreme numbers) plus seeded random bytes,
truncations of valid requests, non-finite number tokens, deep nesting and huge arrays — sent to
a real ``allocsvc serve`` process with many queries in flight (`wire.pipelined_gets`).

What must hold, for every single query: exactly one reply, within the get's bound (no hang, no
loss, no duplicate); that reply is a JSON answer that validates against its reply schema, or an
``application/json`` error reply whose code is on the closed list and is not ``internal``. At
the end the process is alive, has logged no traceback, and still answers a good request.
"""

from __future__ import annotations

import json
import random
from collections import Counter
from collections.abc import Callable
from typing import Any

import pytest

from allocsvc.codec.operations import OPERATIONS
from allocsvc.errors import ERROR_CODES

from ..service.conftest import RunningService
from .mutations import SEEDS, json_value, mutated_request
from .test_fuzz_codec import ERROR_VALIDATOR, REPLY_VALIDATORS
from .wire import Answer, client_session, percentile, pipelined_gets, soak

GET_TIMEOUT_S = 60.0
"""Bound of every get [s]: a reply later than this counts as a hang."""

WINDOW = 128
"""Queries in flight at once."""

CORPUS_SIZE = 10_100
"""Queries of the CI run (the soak run sends 10x): seeded random bytes fill up to it."""

OPERATION_NAMES = sorted(OPERATIONS)

GOOD_SOLVE: dict[str, Any] = next(seed.case["request"] for seed in SEEDS if seed.key == "solve")
"""A valid solve request of the shared vectors."""

Query = tuple[str, bytes]


def _key(operation: str) -> str:
    return f"allocsvc/{operation}"


def _extremes(rng: random.Random) -> list[Query]:
    """Hand-made hostile payloads: nesting, huge arrays and strings, bad tokens, bad encodings."""
    base = GOOD_SOLVE
    base_bytes = json.dumps(base).encode()
    out: list[Query] = []
    for depth in (8, 31, 32, 33, 100, 1000, 10_000, 100_000):
        out.append((_key("solve"), b"[" * depth + b"]" * depth))
        out.append((_key("solve"), b'{"a":' * depth + b"1" + b"}" * depth))
        out.append((_key("plan"), b"[" * depth))  # unterminated
    for token in (b"NaN", b"Infinity", b"-Infinity", b"1e999", b"-1e999", b"1" * 5000):
        out.append((_key("solve"), base_bytes.replace(b"0.0", token, 1)))
    huge = dict(base, internal_wrench=[1.0] * 200_000)
    out.append((_key("solve"), json.dumps(huge).encode()))
    arms = dict(base, arms=[{"name": str(i), "grapple": {}} for i in range(5000)])
    out.append((_key("solve"), json.dumps(arms).encode()))
    out.append((_key("decompose"), json.dumps(arms).encode()))
    out.append((_key("solve"), json.dumps([base] * 2000).encode()))  # a large valid batch
    out.append((_key("solve"), json.dumps([{"x": i} for i in range(20_000)]).encode()))
    out.append((_key("solve"), json.dumps(dict(base, id="x" * 1_000_000)).encode()))
    out.append((_key("info"), b"\xef\xbb\xbf{}"))  # UTF-8 BOM
    out.append((_key("solve"), b'{"id": "\xff\xfe"}'))  # invalid UTF-8
    out.append((_key("solve"), b'{"id": 1, "id": 2, "load": {}, "arms": []}'))
    out.append((_key("solve"), b"\x00" * 1000))
    overflow = {  # the cross-check solver fails on it: max_abs_diff null, agrees false
        "load": {},
        "required_wrench": {"force": [-(10**19) - 1, 10, 2], "torque": [0.2, 0.4, 0.6]},
        "arms": [
            {"name": "a", "grapple": {}, "cost": {"diagonal": [1, 4, 1, 1, 1, 1]}},
            {"name": "b", "grapple": {}},
        ],
    }
    out.append((_key("solve"), json.dumps(overflow).encode()))
    for cut in sorted(rng.sample(range(1, len(base_bytes)), min(300, len(base_bytes) - 1))):
        out.append((_key("solve"), base_bytes[:cut]))
    return out


def _byte_mutation(rng: random.Random, payload: bytes) -> bytes:
    """`payload` with one slice flipped, deleted, duplicated or replaced by random bytes."""
    if not payload:
        return rng.randbytes(8)
    start = rng.randrange(len(payload))
    stop = min(len(payload), start + rng.choice((1, 1, 2, 8, 64)))
    action = rng.randrange(4)
    if action == 0:
        return payload[:start] + bytes(b ^ 0xFF for b in payload[start:stop]) + payload[stop:]
    if action == 1:
        return payload[:start] + payload[stop:]
    if action == 2:
        return payload[:stop] + payload[start:stop] * rng.randint(2, 50) + payload[stop:]
    return payload[:start] + rng.randbytes(stop - start) + payload[stop:]


def hostile_queries(scale: int = 1) -> list[Query]:
    """The fuzz corpus: `CORPUS_SIZE` x `scale` queries over every operation, deterministic.

    Each mutated request is used three times: as it is, on another operation than its own (a
    well-formed request of the wrong kind), and with one byte-level mutation of its JSON text
    (malformed next to valid).
    """
    rng = random.Random(9 + scale)
    drawing = random.Random(1)
    queries: list[Query] = []
    for _ in range(2500 * scale):
        operation, request = mutated_request(drawing)
        payload = json.dumps(request).encode()
        queries.append((_key(operation), payload))
        queries.append((_key(rng.choice(OPERATION_NAMES)), payload))
        queries.append((_key(operation), _byte_mutation(rng, payload)))
    drawing = random.Random(2)
    for index in range(500 * scale):
        payload = json.dumps(json_value(drawing)).encode()
        for shift in (0, 2):
            operation = OPERATION_NAMES[(index + shift) % len(OPERATION_NAMES)]
            queries.append((_key(operation), payload))
    queries.extend(_extremes(rng))
    for index in range(max(1300 * scale, CORPUS_SIZE * scale - len(queries))):
        operation = OPERATION_NAMES[index % len(OPERATION_NAMES)]
        size = rng.choice((0, 1, 2, 7, 64, 256, 4096))
        queries.append((_key(operation), rng.randbytes(size)))
    rng.shuffle(queries)  # heavy payloads mixed with light ones, as a noisy network would
    return queries


def check_answer(key: str, answer: Answer) -> str:
    """Assert the contract on one query's answer; return ``ok`` or the error code."""
    assert answer.done_at is not None, f"{key}: no finalisation within {GET_TIMEOUT_S} s (hang)"
    assert len(answer.replies) == 1, f"{key}: {len(answer.replies)} replies"
    ok, encoding, body = answer.replies[0]
    assert encoding.startswith("application/json"), (key, encoding, body[:200])
    data = json.loads(body)
    operation = key.rsplit("/", 1)[1]
    if not ok:
        ERROR_VALIDATOR.validate(data)
        code = data["error"]["code"]
        assert code in ERROR_CODES and code != "internal", data
        return str(code)
    for item in data if isinstance(data, list) else [data]:
        if "error" in item:
            ERROR_VALIDATOR.validate(item)
            assert item["error"]["code"] != "internal", item
        elif operation in REPLY_VALIDATORS:
            REPLY_VALIDATORS[operation].validate(item)
    return "ok"


def run_fuzz(instance: RunningService, queries: list[Query]) -> Counter[str]:
    """Send `queries` to `instance`, check every answer and the survivor; return code counts."""
    with client_session(instance.endpoint) as session:
        answers = pipelined_gets(session, queries, window=WINDOW, timeout=GET_TIMEOUT_S)
    outcomes: Counter[str] = Counter()
    for (key, _payload), answer in zip(queries, answers, strict=True):
        outcomes[check_answer(key, answer)] += 1
    latencies = [answer.latency_s for answer in answers if answer.latency_s is not None]
    print(
        f"\nlive fuzz: {len(queries)} queries, {sum(outcomes.values())} answered, "
        f"outcomes {dict(sorted(outcomes.items()))}, "
        f"max {max(latencies):.2f} s, p99 {percentile(latencies, 0.99) * 1e3:.1f} ms "
        f"(window {WINDOW})"
    )
    assert instance.process.poll() is None, "the service died"
    assert not [line for line in instance.lines if "Traceback" in line], instance.lines[-20:]
    with instance.client() as client:
        good = client.solve(dict(GOOD_SOLVE, id="after-fuzz"))
    assert good["id"] == "after-fuzz" and good["status"] in {"optimal", "infeasible"}
    return outcomes


def test_live_fuzz(service: RunningService) -> None:
    queries = hostile_queries()
    assert len(queries) >= 10_000
    outcomes = run_fuzz(service, queries)
    assert sum(outcomes.values()) == len(queries)
    assert outcomes["ok"] > 0 and outcomes["invalid_json"] > 0 and outcomes["too_large"] > 0


@pytest.mark.soak
@soak
def test_live_fuzz_soak(start_service: Callable[..., RunningService]) -> None:
    queries = hostile_queries(scale=10)
    outcomes = run_fuzz(start_service(), queries)
    assert sum(outcomes.values()) == len(queries) >= 100_000
