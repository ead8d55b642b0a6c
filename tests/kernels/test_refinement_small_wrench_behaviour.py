"""Iterative refinement for a small required wrench: the trigger measures the residual against
max(|h|, |φ|) itself, with no floor at 1, so an answer in millinewtons is refined as an answer
in newtons is.

The request: two arms whose torque costs are 1e8 times their force costs (scaled condition
number ≈ 1.2e8, below the warning threshold), h of at most 0.01 N and 0.02 N m. Its first
answer (the kernel without refinement) misses h by ≈ 3e-9 of max(|h|, |φ|): more than the
trigger's 1e-9, but less than 1e-9 in absolute terms. The oracle: B·φ − h in numpy, B from
the grapple positions (the wrench [f; t] at grapple r seen at the CoM is [f; r × f + t]).
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np

from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.kernels import request_rows as rows
from allocsvc.tolerances import RELATIVE_RESIDUAL_THRESHOLD

from .test_request_kernel import run_kernel

POSITIONS = ([1.0, 0.5, 0.2], [-1.0, 0.5, 0.2])
H = np.array([3e-5, -7e-5, 4e-4, 1e-2, -2e-2, 5e-3])  # [N, N m]


def request(h: np.ndarray) -> dict[str, Any]:
    costs = [1.0, 1.0, 1.0, 1e8, 1e8, 1e8]
    return {
        "load": {"mass": 2.0, "inertia": np.eye(3).tolist()},
        "arms": [
            {"name": name, "grapple": {"position": position}, "cost": {"diagonal": costs}}
            for name, position in zip("ab", POSITIONS, strict=True)
        ],
        "required_wrench": {"force": h[:3].tolist(), "torque": h[3:].tolist()},
    }


def net_wrench(reply: dict[str, Any]) -> np.ndarray:
    total = np.zeros(6)
    for arm, position in zip(reply["arms"], POSITIONS, strict=True):
        force, torque = np.array(arm["force"]), np.array(arm["torque"])
        total[:3] += force
        total[3:] += np.cross(position, force) + torque
    return total


def test_the_first_answer_of_a_small_wrench_needs_refinement() -> None:
    """The premise: before refinement the residual is above the trigger relative to the
    answer's own size, yet below the trigger's threshold in absolute terms."""
    phi, first = run_kernel(request(H), refinement_steps=0, residual_threshold=np.inf)
    size = max(np.abs(H).max(), np.abs(phi).max())
    assert size < 1.0
    residual = first[rows.OUT_RESIDUAL]
    assert RELATIVE_RESIDUAL_THRESHOLD * size < residual <= RELATIVE_RESIDUAL_THRESHOLD


def test_a_small_required_wrench_is_refined_to_the_accuracy_of_a_large_one() -> None:
    for scale in (1.0, 1e3):  # millinewtons, and the same request in newtons
        h = H * scale
        outcome = handle_payload("solve", json.dumps(request(h)).encode(), OperationContext())
        reply = json.loads(outcome.body)
        assert outcome.ok and reply["status"] == "optimal", reply
        assert reply["warnings"] == []
        miss = np.abs(net_wrench(reply) - h).max()
        assert miss <= 1e-12 * np.abs(h).max()
        assert reply["residual"] <= 1e-12 * np.abs(h).max()
