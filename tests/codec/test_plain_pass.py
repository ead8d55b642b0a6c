"""The plain pass (`allocsvc.kernels.request_bytes`): what it takes, it packs to the bit as the
general decoder does; what it does not take, the general decoder answers, so every refusal is
the same bytes.

The oracle is `allocsvc.codec.solve.decode_request`, the general decoder (the JSON schema check
by jsonschema-rs, then the code checks and the packing from the parsed JSON), run on the same
requests: the shared vectors (valid and invalid, batch items too), the benchmark's request forms,
and seeded mutations of them (wrong types, lengths, nulls, extra and missing keys, bounds).
"""

from __future__ import annotations

import copy
import io
import json
import marshal
import random
from typing import Any

import numpy as np
import pytest

from allocsvc.cli.batch import run_lines
from allocsvc.codec import solve as solve_codec
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.lone import handle_lone_payloads
from allocsvc.codec.operations import OperationContext
from allocsvc.core.load import STANDARD_GRAVITY_IN_TASK
from allocsvc.errors import AllocError
from allocsvc.kernels import request_bytes, requests
from allocsvc.kernels.batched import HAVE_NUMBA

from ..vector_cases import load_cases

MAX_ARMS = 16
SERVICE = OperationContext(single=True, cross_check_single=True)
LINES = OperationContext(single=True, cross_check_single=False)
"""The CLI's context for JSON Lines (no cross-check unless asked)."""


def _vector_requests() -> list[Any]:
    found: list[Any] = []
    for case in load_cases():
        request = case.case.get("request")
        if case.key == "solve" and request is not None:
            found += request if isinstance(request, list) else [request]
    return found


def _forms() -> list[dict[str, Any]]:
    arm = {"name": "a", "grapple": {"position": [0.3, 0, 0], "orientation": [0, 0, 0, 1]}}
    base = {
        "id": "x-1",
        "load": {
            "mass": 12,
            "inertia": [[0.2, 0, 0], [0, 0.3, 0], [0, 0, 0.4]],
            "com": [0, 0, 0.05],
            "pose": {"position": [0.1, 0.2, 0.3], "orientation": [0, 0, 0.6, 0.8]},
            "twist": {"linear": [0.1, 0, 0], "angular": [0, 0, 0.2]},
            "acceleration": {"linear": [1, 2, 3], "angular": [0, 0, 0.1]},
        },
        "gravity": [0, 0.5, -9.7],
        "task_wrench": {"force": [1, 2, 3], "torque": [0.1, 0.2, 0.3]},
        "arms": [
            {**arm, "cost": {"diagonal": [1, 2, 3, 4, 5, 6]}, "cost_frame": "grapple"},
            {**arm, "name": "b", "cost": {"weight": 2.5}, "cost_frame": "load"},
            {**arm, "name": "c", "cost": {"matrix": np.eye(6).tolist()}},
            {**arm, "name": "d"},
        ],
        "internal_wrench": [0.5] * 24,
        "options": {
            "method": "auto",
            "solver": None,
            "cross_check": None,
            "strict": False,
            "return_distribution": True,
            "on_infeasible": "least_squares",
            "deadline_ms": 60000,
        },
    }
    given = copy.deepcopy(base)
    given["required_wrench"] = {"force": [1, 2, 3]}
    del given["load"]["inertia"]
    return [base, given, {"load": {}, "required_wrench": {}, "arms": [arm]}]


_REPLACEMENTS: list[Any] = [
    None, True, False, 0, 1, -1, 1.0, 0.0, -0.0, -0.5, 2**31, 2**63, 10**30, "x", "", [], {},
    [1, 2, 3], [0, 0, 0, 1], [1] * 6, {"a": 1}, 3.5, float("nan"), float("inf"), "task",
    "load", "auto", "qp", {"weight": 1}, {"diagonal": [1] * 6}, 1e308, (1.0, 2.0, 3.0),
    np.float64(1.0), {"force_max": [1, 1, 1]},
]  # fmt: skip


def _mutated(request: Any, rng: random.Random) -> Any:
    request = copy.deepcopy(request)
    paths: list[list[Any]] = []

    def walk(value: Any, path: list[Any]) -> None:
        paths.append(path)
        if isinstance(value, (dict, list)):
            for key, child in value.items() if isinstance(value, dict) else enumerate(value):
                walk(child, [*path, key])

    walk(request, [])
    path = rng.choice(paths[1:]) if len(paths) > 1 else []
    if not path:
        return request
    parent = request
    for key in path[:-1]:
        parent = parent[key]
    choice = rng.random()
    replacement = rng.choice(_REPLACEMENTS)
    if choice < 0.55:
        parent[path[-1]] = replacement
    elif choice < 0.75 and isinstance(parent, dict):
        del parent[path[-1]]
    elif isinstance(parent, dict):
        parent[rng.choice(["limits", "robot", "colour", "name", "cost", "id"])] = replacement
    else:
        parent.append(replacement)
    return request


def _requests() -> list[Any]:
    seeds = _vector_requests() + _forms()
    rng = random.Random(18)
    mutated = []
    for _ in range(1200):
        request = rng.choice(seeds)
        for _ in range(rng.randint(1, 3)):
            request = _mutated(request, rng)
        mutated.append(request)
    return seeds + mutated


REQUESTS = _requests()


def _general(request: Any) -> tuple[Any, ...]:
    """The general decoder's outcome: the entry and its rows' bits, or the error sent."""
    try:
        entry, load_row, arm_rows = solve_codec.decode_request(0, request, False, MAX_ARMS)
        rows = np.array(load_row + arm_rows, dtype=float)
    except AllocError as error:
        return ("refused", error.to_wire())
    except (OverflowError, TypeError, ValueError) as error:
        return ("not packed", type(error).__name__)
    return ("packed", entry._replace(raw=None), rows.tobytes())


def _plain(requests_: list[Any]) -> requests.PackedRequests:
    encoded, counts = [], []
    for request in requests_:
        arms = request.get("arms") if type(request) is dict else None
        try:
            if type(arms) is not list or not 0 < len(arms) <= MAX_ARMS:
                raise ValueError("not packed")
            encoded.append(marshal.dumps(request, 2))
            counts.append(len(arms))
        except ValueError:
            encoded.append(b"")
            counts.append(0)
    packed = requests.pack_requests(encoded, counts, compiled=False)
    assert packed is not None
    return packed


def test_what_the_plain_pass_takes_the_general_decoder_packs_to_the_same_bits() -> None:
    packed = _plain(REQUESTS)
    taken = 0
    for k, request in enumerate(REQUESTS):
        if packed.plain[k] != request_bytes.PLAIN_YES:
            continue
        general = _general(request)
        first, last = packed.arm_start[k], packed.arm_start[k + 1]
        try:
            entry = solve_codec._plain_entry(
                k, request, packed.cost_kinds[first:last].tolist(), False
            )
        except AllocError as error:  # an unknown solver name: the same error as the general's
            assert general == ("refused", error.to_wire())
            continue
        if entry is None:  # a repeated name: the general decoder says where
            assert general[0] == "refused"
            continue
        assert general[0] == "packed", (request, general)
        rows = np.concatenate([packed.loads[k], packed.arms[first:last].reshape(-1)])
        assert rows.tobytes() == general[2], request
        assert entry._replace(item_index=0, raw=None) == general[1]
        taken += 1
    assert packed.taken == int(np.sum(packed.plain == request_bytes.PLAIN_YES))
    # The seeds and a good share of the mutations are plain requests; the rest go general.
    assert 40 < taken < len(REQUESTS) - 300


def test_the_plain_pass_takes_every_plain_form_and_no_limits_or_robots() -> None:
    forms = _forms()
    assert _plain(forms).taken == len(forms)
    limited = copy.deepcopy(forms[0])
    limited["arms"][0]["limits"] = {}
    robot = copy.deepcopy(forms[0])
    robot["arms"][0]["robot"] = {"model": "ur5", "q": [0.0] * 6}
    tuple_vector = copy.deepcopy(forms[0])
    tuple_vector["gravity"] = (0.0, 0.0, -9.81)
    long_id = {**forms[2], "id": 2**40}
    assert _plain([limited, robot, tuple_vector, long_id]).taken == 0


def _general_decoder_only(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every payload goes the general decoder (the oracle)."""
    monkeypatch.setattr(solve_codec, "PLAIN_PASS_MIN_REQUESTS", 1 << 60)


def _plain_pass_forced(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every payload goes the plain pass (interpreted: no compile needed), even one request."""
    pack = requests.pack_requests
    monkeypatch.setattr(
        requests, "pack_requests", lambda encoded, counts: pack(encoded, counts, compiled=False)
    )
    monkeypatch.setattr(requests, "ready", lambda: True)
    monkeypatch.setattr(solve_codec, "PLAIN_PASS_MIN_REQUESTS", 1)


@pytest.mark.parametrize("index", range(0, 1200, 61))
def test_replies_are_the_same_bytes_with_or_without_the_plain_pass(
    index: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    payloads = [_as_json(REQUESTS[index]), _as_json(REQUESTS[index : index + 20 : 3])]
    with monkeypatch.context() as general_only:
        _general_decoder_only(general_only)
        general = [handle_payload("solve", p, SERVICE) for p in payloads]
    _plain_pass_forced(monkeypatch)
    plain = [handle_payload("solve", p, SERVICE) for p in payloads]
    assert plain == general


@pytest.mark.parametrize("size", [2, 3, 5, 8])
def test_a_gathered_group_gets_through_the_plain_pass_what_each_request_gets_alone(
    size: int, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Groups as the service gathers them: valid, refused, limited, budgeted and invalid-JSON
    # payloads side by side; each must get the bytes it gets alone from the general decoder.
    payloads = [_as_json(request) for request in REQUESTS[size : size + 40 * size : 5]]
    payloads[1] = b"{not json"
    forms = [_as_json(form) for form in _forms()]
    groups = [
        [*payloads[start : start + size - 1], forms[start % len(forms)]]  # one plain at least
        for start in range(0, len(payloads), size - 1)
    ]
    with monkeypatch.context() as general_only:
        _general_decoder_only(general_only)
        alone = [[handle_payload("solve", p, SERVICE) for p in group] for group in groups]
    _plain_pass_forced(monkeypatch)
    monkeypatch.setattr(solve_codec, "PLAIN_PASS_MIN_REQUESTS", 2)  # the landed threshold
    taken = []
    pack = requests.pack_requests

    def counted(encoded: list[bytes], counts: list[int]) -> requests.PackedRequests | None:
        packed = pack(encoded, counts)
        taken.append(0 if packed is None else packed.taken)
        return packed

    monkeypatch.setattr(requests, "pack_requests", counted)
    gathered = [handle_lone_payloads("solve", group, SERVICE) for group in groups]
    assert gathered == alone
    assert sum(taken) >= len(groups) - 1  # the pass took requests (not where one was parsed)


def test_json_lines_through_the_plain_pass_are_the_lines_of_the_general_decoder(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    lines = [_as_json(request) for request in REQUESTS[:400]] + [b"", b"[1,", b"{}"]
    with monkeypatch.context() as general_only:
        _general_decoder_only(general_only)
        general = io.BytesIO()
        general_code = run_lines("solve", lines, LINES, general)
    _plain_pass_forced(monkeypatch)
    plain = io.BytesIO()
    assert run_lines("solve", lines, LINES, plain) == general_code
    assert plain.getvalue() == general.getvalue()
    assert plain.getvalue().count(b"\n") == len(lines) - 1  # one line per non-blank line


def _as_json(requests_: Any) -> bytes:
    """The JSON a client would send (NaN and inf as the invalid JSON they make)."""
    return json.dumps(requests_, default=float).encode()


def test_the_default_gravity_is_the_models() -> None:
    assert tuple(STANDARD_GRAVITY_IN_TASK) == (0.0, 0.0, request_bytes.STANDARD_GRAVITY_Z)


@pytest.mark.skipif(not HAVE_NUMBA, reason="numba is not installed")
def test_the_compiled_plain_pass_gives_the_interpreted_bits() -> None:
    encoded = []
    counts = []
    for request in REQUESTS[:600]:
        arms = request.get("arms") if type(request) is dict else None
        try:
            if type(arms) is not list or not 0 < len(arms) <= MAX_ARMS:
                raise ValueError("not packed")
            encoded.append(marshal.dumps(request, 2))
            counts.append(len(arms))
        except ValueError:
            encoded.append(b"")
            counts.append(0)
    interpreted = requests.pack_requests(encoded, counts, compiled=False)
    compiled = requests.pack_requests(encoded, counts, compiled=True)
    assert interpreted is not None and compiled is not None
    taken = interpreted.plain == request_bytes.PLAIN_YES
    assert np.array_equal(interpreted.plain, compiled.plain)
    assert interpreted.loads[taken].tobytes() == compiled.loads[taken].tobytes()
    arm_taken = np.repeat(taken, np.diff(interpreted.arm_start))
    assert interpreted.arms[arm_taken].tobytes() == compiled.arms[arm_taken].tobytes()
    assert np.array_equal(interpreted.cost_kinds[arm_taken], compiled.cost_kinds[arm_taken])
