"""``options.deadline_ms``: a request's time budget, counted from the payload's receipt.

Work that cannot start within it is refused and work that ends after it is cut, both as
``solver_failed`` at ``/options/deadline_ms``: never a late answer. solve checks before and
after its pass, and a limited request before each of its solver stages
(`allocsvc.allocation.limits.allocate_with_limits`' checkpoint); motion and plan also after
each robot's inverse kinematics, plan after every sample, and both once their reply is built.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from ..errors import SolverFailed


def deadline_budget_ms(item: Any) -> float | None:
    """The request's ``options.deadline_ms`` when it sets a budget (a positive number), else
    None: a request without one is never refused or cut for time."""
    options = item.get("options") if isinstance(item, dict) else None
    budget = options.get("deadline_ms") if isinstance(options, dict) else None
    if not isinstance(budget, (int, float)) or isinstance(budget, bool) or budget <= 0:
        return None
    return budget


def check_deadline(item: Any, received_at: float | None, stage: str) -> None:
    """Refuse (before) or cut (after) work past the request's ``options.deadline_ms``."""
    if received_at is None:
        return
    budget = deadline_budget_ms(item)
    if budget is None:
        return
    elapsed_ms = (time.monotonic() - received_at) * 1e3
    if elapsed_ms > budget:
        raise SolverFailed(
            f"deadline of {budget:g} ms exceeded {stage} ({elapsed_ms:.3g} ms since receipt)",
            "/options/deadline_ms",
        )


def deadline_checker(item: Any, received_at: float | None) -> Callable[[str], None] | None:
    """`check_deadline` bound to a request, or None when it has no budget (or no receipt
    time): the stages of a long operation call it with the stage's name."""
    options = item.get("options") if isinstance(item, dict) else None
    if received_at is None or not isinstance(options, dict) or options.get("deadline_ms") is None:
        return None
    return lambda stage: check_deadline(item, received_at, stage)
