"""``ALLOCSVC_ENDPOINT``: the command line's default endpoint (serve, demo, query, info)."""

from __future__ import annotations

import pytest

from allocsvc.cli import build_parser
from allocsvc.cli.endpoints import BUILT_IN_ENDPOINT, ENDPOINT_VARIABLE, default_endpoints


@pytest.mark.parametrize("value", [None, "", "   "])
def test_unset_or_blank_is_the_built_in_endpoint(
    value: str | None, monkeypatch: pytest.MonkeyPatch
) -> None:
    if value is None:
        monkeypatch.delenv(ENDPOINT_VARIABLE, raising=False)
    else:
        monkeypatch.setenv(ENDPOINT_VARIABLE, value)
    assert default_endpoints() == [BUILT_IN_ENDPOINT] == ["tcp/127.0.0.1:7447"]


def test_the_variable_names_the_default(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv(ENDPOINT_VARIABLE, " tcp/127.0.0.1:7500 ")
    assert default_endpoints() == ["tcp/127.0.0.1:7500"]


@pytest.mark.parametrize("command", ["serve", "demo", "query", "info"])
def test_help_states_the_variable(command: str) -> None:
    parser = build_parser()
    subparsers = next(a for a in parser._actions if a.dest == "command")
    text = subparsers.choices[command].format_help()  # type: ignore[attr-defined]
    assert f"${ENDPOINT_VARIABLE}" in " ".join(text.split())
