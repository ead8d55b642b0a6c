"""The service never logs payload content unless asked (``serve --log-payloads``).

A marker string travels in a served request (its ``id``), in a refused one (an unknown field)
and in bytes that are not JSON. It must not appear in the service's stderr at the default log
level, nor at DEBUG (which does log one line per query: key and size); with ``--log-payloads`` it
does, which shows the check would see a leak.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import pytest

from allocsvc.errors import InvalidJson, InvalidRequest

from ..service.conftest import RunningService

MARKER = "payload-marker-5f3a9c"


def send_marked(instance: RunningService) -> None:
    """Three queries carrying `MARKER`: served, refused by the schema, not JSON."""
    request = {
        "id": MARKER,
        "load": {"mass": 1.0, "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]},
        "arms": [{"name": "a", "grapple": {}}],
    }
    with instance.client() as client:
        assert client.solve(request)["id"] == MARKER
        with pytest.raises(InvalidRequest):
            client.solve({**request, MARKER: 1})
        with pytest.raises(InvalidJson):
            client.solve(f"{{{MARKER}".encode())
        client.info()  # answered after the three: their log lines (if any) are written
    time.sleep(0.2)


def stderr_text(instance: RunningService) -> str:
    return "".join(instance.lines)


@pytest.mark.parametrize("level", [None, "DEBUG"])
def test_no_payload_in_logs(
    start_service: Callable[..., RunningService], level: str | None
) -> None:
    instance = start_service("--no-warm-up", log_level=level)
    send_marked(instance)
    text = stderr_text(instance)
    assert MARKER not in text, text[-2000:]
    if level == "DEBUG":  # the level really was on: one line per query, key and size only
        assert "query on allocsvc/solve:" in text and "bytes" in text


def test_log_payloads_flag_logs_them(start_service: Callable[..., RunningService]) -> None:
    instance = start_service("--log-payloads", "--no-warm-up")
    send_marked(instance)
    lines = [line for line in instance.lines if MARKER in line]
    assert len(lines) == 3, lines
    assert all("allocsvc.service.payloads" in line for line in lines)
