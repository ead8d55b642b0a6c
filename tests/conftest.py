"""The fast subset's marker, the property tests' hypothesis profile, the slow tests first.

The fast subset is the list ``[tool.mutmut] pytest_add_cli_args_test_selection`` of
pyproject.toml — the tests mutation testing runs (`tests.mutation`) — and every test collected
from it carries the ``fast`` marker, so that ``python3 -m pytest -q -m fast`` runs it.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path

import pytest
from hypothesis import Phase, settings

ROOT = Path(__file__).resolve().parents[1]

# Property tests are seeded: the same examples every run, no example database that a failure
# (or a mutant under test) would leave behind, and no deadline on a shared 2-core machine.
# Under mutation testing (`tests.mutation` sets ALLOCSVC_HYPOTHESIS_PROFILE=mutation) a failing
# example is not shrunk: the verdict is all that is wanted, and shrinking takes minutes.
settings.register_profile("allocsvc", derandomize=True, database=None, deadline=None)
settings.register_profile(
    "mutation", settings.get_profile("allocsvc"), phases=(Phase.explicit, Phase.generate)
)
settings.load_profile(os.environ.get("ALLOCSVC_HYPOTHESIS_PROFILE", "allocsvc"))


def fast_subset() -> tuple[Path, ...]:
    """The fast subset's paths, from pyproject.toml."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    return tuple(
        ROOT / path for path in data["tool"]["mutmut"]["pytest_add_cli_args_test_selection"]
    )


FAST_SUBSET = fast_subset()


SLOW_FIRST = tuple(
    ROOT / "tests" / name
    for name in (
        "reliability/test_live_fuzz.py",
        "perf/test_bench_quick.py",
        "test_readme_commands.py",
        "reliability/test_fuzz_codec.py",
        "clients/test_clients.py",
        "test_cli_motion.py",
        "reliability/test_live_load.py",
        "reliability/test_live_restart.py",
    )
)
"""Files whose tests take tens of seconds each, run first: two xdist workers (``-n 2``, work
stealing) then end on short tests instead of one of them finishing a long one alone. Only the
order changes (each file's tests keep theirs); a file missing here merely runs in its place."""


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    for item in items:
        if any(item.path == path or item.path.is_relative_to(path) for path in FAST_SUBSET):
            item.add_marker(pytest.mark.fast)
    rank = {path: index for index, path in enumerate(SLOW_FIRST)}
    items.sort(key=lambda item: rank.get(item.path, len(SLOW_FIRST)))  # stable
