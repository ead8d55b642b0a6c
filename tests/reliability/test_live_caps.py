"""Size caps over the wire: ``allocsvc serve --max-*`` flags, ``too_large`` beyond them, ``limits``.

The defaults (16 MiB per payload, 256 arms, 100 000 batch items, 32 levels of nesting) are what
`Caps()` says, what ``info`` reports under ``limits`` and what ``serve --help`` prints; a payload
one byte over 16 MiB is refused by a default instance, one of exactly 16 MiB is parsed.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from typing import Any

import pytest

from allocsvc.codec.operations import Caps
from allocsvc.errors import InvalidRequest, TooLarge
from allocsvc.robots.models import MAX_ROBOT_JOINTS, MAX_URDF_BYTES

from ..service.conftest import RunningService, run_cli

MIB = 1024 * 1024

SMALL = {"max_payload_bytes": 2048, "max_arms": 3, "max_batch": 4, "max_depth": 6}

ROBOT_CAPS = {"max_urdf_bytes": MAX_URDF_BYTES, "max_robot_joints": MAX_ROBOT_JOINTS}
"""Caps of robot models: fixed by the robots layer, not set by ``serve`` flags."""
"""The caps of the small instance, as ``info`` names them."""


def solve_request(arms: int = 2, **fields: Any) -> dict[str, Any]:
    """A valid solve request with `arms` arms on a circle (depth 4: load/inertia/row)."""
    request: dict[str, Any] = {
        "load": {"mass": 10.0, "inertia": [[0.1, 0, 0], [0, 0.2, 0], [0, 0, 0.3]]},
        "arms": [
            {"name": f"arm{i}", "grapple": {"position": [0.3 * (-1) ** i, 0.1 * i, 0.0]}}
            for i in range(arms)
        ],
    }
    request.update(fields)
    return request


def padded(request: dict[str, Any], size: int) -> bytes:
    """`request` as JSON padded with trailing spaces to exactly `size` bytes."""
    body = json.dumps(request).encode()
    assert len(body) <= size
    return body + b" " * (size - len(body))


@pytest.fixture(scope="module")
def small(start_service: Callable[..., RunningService]) -> RunningService:
    """An instance started with every cap flag set low."""
    flags = [f"--{name.replace('_', '-')}={value}" for name, value in SMALL.items()]
    return start_service("--no-cross-check", "--no-warm-up", *flags)


def test_default_limits_are_reported_and_documented(service: RunningService) -> None:
    defaults = Caps()
    expected = {
        "max_payload_bytes": 16 * MIB,
        "max_arms": defaults.max_arms,
        "max_batch": defaults.max_batch,
        "max_depth": defaults.max_depth,
        "max_columnar_problems": defaults.max_columnar_problems,
    }
    assert defaults.max_payload_bytes == 16 * MIB
    with service.client() as client:
        assert client.info()["limits"] == {**expected, **ROBOT_CAPS}
    help_text = " ".join(run_cli("serve", "--help").stdout.decode().split())  # argparse wraps
    for value in expected.values():
        assert f"(default {value})" in help_text


def test_default_payload_cap_is_16_mib(service: RunningService) -> None:
    with service.client(timeout=120.0) as client:
        with pytest.raises(TooLarge, match=f"exceeds the cap of {16 * MIB}"):
            client.solve(padded(solve_request(), 16 * MIB + 1))
        # Exactly at the cap: parsed and served (a valid request padded with whitespace).
        reply = client.solve(padded(solve_request(id="at-cap"), 16 * MIB))
        assert reply["id"] == "at-cap" and reply["status"] == "optimal"


def test_small_caps_are_reported(small: RunningService) -> None:
    with small.client() as client:
        limits = client.info()["limits"]
    assert limits == {**SMALL, "max_columnar_problems": Caps().max_columnar_problems, **ROBOT_CAPS}


def test_payload_cap_flag(small: RunningService) -> None:
    with small.client() as client:
        assert client.solve(padded(solve_request(id=1), 2048))["id"] == 1
        with pytest.raises(TooLarge, match="payload of 2049 bytes exceeds the cap of 2048"):
            client.solve(padded(solve_request(id=2), 2049))


def test_arms_cap_flag(small: RunningService) -> None:
    with small.client() as client:
        assert len(client.solve(solve_request(arms=3))["arms"]) == 3
        with pytest.raises(TooLarge, match="4 arms exceed the cap of 3") as refused:
            client.solve(solve_request(arms=4))
        assert refused.value.path == "/arms"
        with pytest.raises(TooLarge):
            client.decompose({"load": {}, "arms": solve_request(arms=4)["arms"], "measured": []})


def test_batch_cap_flag(small: RunningService) -> None:
    with small.client() as client:
        replies = client.solve([solve_request(id=i) for i in range(4)])
        assert [reply["id"] for reply in replies] == [0, 1, 2, 3]
        with pytest.raises(TooLarge, match="batch of 5 exceeds the cap of 4"):
            client.solve([solve_request(id=i) for i in range(5)])


def test_depth_cap_flag(small: RunningService) -> None:
    with small.client() as client:
        # 6 levels: batch → request → load → inertia → row is 5; one more wrapper is 6.
        assert client.solve([solve_request(id="d")])[0]["id"] == "d"
        with pytest.raises(InvalidRequest):  # 6 levels, within the cap: the schema refuses it
            client.solve({"load": {"a": [[[[1]]]]}, "arms": []})
        with pytest.raises(TooLarge, match="nests deeper than 6 levels"):
            client.solve({"load": {"a": [[[[[1]]]]]}, "arms": []})
