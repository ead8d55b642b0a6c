"""Two rules of the robot kernel that the other robot tests leave open.

- The damped least-squares step of the IK (`robot_rows.damped_step`, out = Jᵀ (J Jᵀ + λ² I)⁻¹ V)
  against numpy's solve of the same system, on Jacobians whose Gram matrix's Cholesky factor
  exists (the step's first route) with a damping large enough to matter.
- Which effort limits the closed form names active: a limit is active when its slack is at most
  ACTIVE_TOLERANCE · s, with s = max(max|h|, max|φ|) (h the required wrench, φ the arms'
  wrenches). On two UR5s carrying a box, max|h| (the weight) is twice max|φ| and the cost φᵀCφ
  is far larger than both, so a slack just above or below the bound tells the scale apart.
  Oracle: the closed form's own reply without the limit (its torques, h, φ).
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np
import pytest

from allocsvc.codec.operations import OperationContext, solve_operation
from allocsvc.kernels.robot_rows import damped_step
from allocsvc.robots import named_model
from allocsvc.tolerances import ACTIVE_TOLERANCE
from tests.robots.scenes import two_ur5_box

pytestmark = pytest.mark.fast

UR5_JOINTS = named_model("ur5").joint_names


def _numpy_step(jacobian: np.ndarray, rhs: np.ndarray, damping: float) -> np.ndarray:
    gram = jacobian @ jacobian.T + damping**2 * np.eye(6)
    return jacobian.T @ np.linalg.solve(gram, rhs)


@pytest.mark.parametrize("seed", [3, 4])
@pytest.mark.parametrize("positive", [True, False])
def test_the_damped_step_is_numpys_solve_of_the_damped_system(seed: int, positive: bool) -> None:
    """A 6 × 7 Jacobian (all entries positive, or of both signs) with λ = 0.5."""
    rng = np.random.default_rng(seed)
    jacobian = rng.uniform(0.0, 1.0, (6, 7)) if positive else rng.normal(size=(6, 7))
    rhs = rng.normal(size=6)
    out = np.full(7, np.nan)
    damped_step(jacobian, rhs, 0.5, out)
    np.testing.assert_allclose(out, _numpy_step(jacobian, rhs, 0.5), rtol=1e-12, atol=1e-12)


def _solved(request: dict[str, Any]) -> dict[str, Any]:
    return solve_operation(copy.deepcopy(request), OperationContext())


@pytest.mark.parametrize("fraction", [0.75, 2.0])
def test_an_effort_limit_is_active_within_the_tolerance_of_the_request_s_scale(
    fraction: float,
) -> None:
    """The left arm's largest torque |τ_j| at the closed form, its limit |τ_j| + δ with
    δ = fraction · ACTIVE_TOLERANCE · s: active for fraction 0.75, not for 2."""
    request = two_ur5_box()
    plain = _solved(request)
    h = np.array([*plain["required_wrench"]["force"], *plain["required_wrench"]["torque"]])
    phi = np.array([[*arm["force"], *arm["torque"]] for arm in plain["arms"]])
    scale = max(float(np.abs(h).max()), float(np.abs(phi).max()))
    # the scale's two parts differ, and the cost is neither
    assert float(np.abs(h).max()) > 1.5 * float(np.abs(phi).max())
    assert plain["cost"] > 10 * scale
    tau = np.array(plain["arms"][0]["joint_torques"])
    joint = int(np.argmax(np.abs(tau)))
    limit: list[float | None] = [None] * 6
    limit[joint] = abs(float(tau[joint])) + fraction * ACTIVE_TOLERANCE * scale
    request["arms"][0]["robot"]["effort_limit"] = limit
    reply = _solved(request)
    assert (reply["status"], reply["method"]) == ("optimal", "closed_form")
    side = "max" if tau[joint] > 0 else "min"
    named = [f"effort:{UR5_JOINTS[joint]}:{side}"] if fraction < 1 else []
    assert reply["active_limits"] == [
        {"name": "left", "limits": named},
        {"name": "right", "limits": []},
    ]
    for answer, before in zip(reply["arms"], plain["arms"], strict=True):
        assert (answer["force"], answer["torque"]) == (before["force"], before["torque"])
