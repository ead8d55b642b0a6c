"""The request kernel's first answer, before iterative refinement, and the refinement itself.

Refinement (φ += X M⁻¹ (h − Bφ) while the residual is large) repairs a wrong first answer, so
a fault in the first answer — the commanded squeeze left out of the target, a wrong sign —
would pass every test that only sees refined answers. Here the kernel runs with refinement off
(``PARAMETER_REFINEMENT_STEPS = 0`` and a residual threshold no answer exceeds): its first
answer must already be the oracle's, for every request form, with and without the squeeze.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from allocsvc.codec.solve import decode_request
from allocsvc.kernels import request_rows as rows
from allocsvc.kernels import requests as request_kernel

from ..oracle import oracle
from ..properties.requests import COST_FRAMES, COST_KINDS, request_of_form

AGREEMENT = 1e-9
"""The first answer equals the oracle's to this · max(1, |h|, |φ|) (measured ≤ 1e-13)."""


def packed(request: dict[str, Any]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The kernel's rows of one request, as the codec packs them."""
    _, load_row, arm_rows = decode_request(0, request, False, 16)
    loads = np.array([load_row], dtype=float)
    arms = np.array(arm_rows, dtype=float).reshape(-1, rows.ARM_FIELDS)
    return loads, arms, np.array([0, arms.shape[0]], dtype=np.int64)


def run_kernel(
    request: dict[str, Any], refinement_steps: int, residual_threshold: float
) -> tuple[np.ndarray, np.ndarray]:
    """φ (n, 6) and the summary row, from the interpreted kernel with these parameters."""
    loads, arms, starts = packed(request)
    parameters = request_kernel.PARAMETERS.copy()
    parameters[rows.PARAMETER_REFINEMENT_STEPS] = refinement_steps
    parameters[rows.PARAMETER_RESIDUAL] = residual_threshold
    arm_out = np.full((arms.shape[0], rows.ARM_OUT_FIELDS), np.nan)
    summary = np.full((1, rows.OUT_FIELDS), np.nan)
    rows.solve_requests(loads, arms, starts, parameters, arm_out, summary)
    assert summary[0, rows.OUT_STATUS] == rows.SOLVED
    return arm_out[:, rows.ARM_OUT_WRENCH : rows.ARM_OUT_WRENCH + 6], summary[0]


@settings(max_examples=30)
@given(
    seed=st.integers(0, 2**31 - 1),
    n_arms=st.integers(1, 4),
    kind=st.sampled_from(COST_KINDS),
    frame=st.sampled_from(COST_FRAMES),
    given_h=st.booleans(),
    internal=st.booleans(),
)
def test_the_first_answer_is_already_the_oracles(
    seed: int, n_arms: int, kind: str, frame: str, given_h: bool, internal: bool
) -> None:
    request = request_of_form(seed, n_arms, kind, frame, given_h, internal)
    phi, summary = run_kernel(request, refinement_steps=0, residual_threshold=np.inf)
    expected = oracle(request)
    assert np.max(np.abs(phi - expected.closed.wrenches)) <= AGREEMENT * expected.scale
    net = np.einsum("nij,nj->i", expected.problem.grasp_blocks, phi)
    h = expected.problem.required_wrench
    assert summary[rows.OUT_RESIDUAL] == pytest.approx(np.max(np.abs(net - h)), abs=1e-12)
    assert summary[rows.OUT_RESIDUAL] <= 1e-11 * expected.scale


def test_the_squeeze_alone_is_its_null_space_part() -> None:
    """h = 0 with a commanded internal wrench: the first answer is (I − D B) φ_int exactly."""
    request = request_of_form(3, 3, "matrix", "grapple", True, True)
    request["required_wrench"] = {"force": [0.0] * 3, "torque": [0.0] * 3}
    phi, _ = run_kernel(request, refinement_steps=0, residual_threshold=np.inf)
    expected = oracle(request)
    internal = np.asarray(request["internal_wrench"])
    distribution = expected.closed.distribution
    squeeze = internal - distribution @ (expected.problem.grasp @ internal)
    assert np.max(np.abs(phi.ravel() - squeeze)) <= AGREEMENT * max(1.0, np.abs(internal).max())
    assert np.max(np.abs(squeeze)) > 1.0  # the squeeze is not trivially zero


def _poorly_conditioned() -> dict[str, Any]:
    """One arm whose torque costs are 1e12 times its force costs: the first answer's residual
    is well above round-off of h, so refinement has work to do."""
    return {
        "load": {"mass": 2.0, "inertia": np.eye(3).tolist()},
        "arms": [
            {"name": "a", "grapple": {"position": [1.0, 0.5, 0.2]},
             "cost": {"diagonal": [1.0, 1.0, 1.0, 1e12, 1e12, 1e12]}},
            {"name": "b", "grapple": {"position": [-1.0, 0.5, 0.2]},
             "cost": {"diagonal": [1.0, 1.0, 1.0, 1e12, 1e12, 1e12]}},
        ],
        "required_wrench": {"force": [3.0, -7.0, 40.0], "torque": [1e3, -2e3, 5e2]},
    }  # fmt: skip


def test_refinement_runs_when_the_first_residual_is_large_and_reduces_it() -> None:
    request = _poorly_conditioned()
    _, first = run_kernel(request, refinement_steps=0, residual_threshold=np.inf)
    scale = max(np.abs(first[rows.OUT_REQUIRED_WRENCH : rows.OUT_REQUIRED_WRENCH + 6]).max(), 1.0)
    assert first[rows.OUT_RESIDUAL] > 1e-15 * scale  # something to refine
    _, refined = run_kernel(
        request, refinement_steps=2, residual_threshold=first[rows.OUT_RESIDUAL] / scale / 10
    )
    assert refined[rows.OUT_RESIDUAL] < first[rows.OUT_RESIDUAL]
    # Above the threshold nothing is refined: the answer is the first one, bit for bit.
    _, unrefined = run_kernel(
        request, refinement_steps=2, residual_threshold=first[rows.OUT_RESIDUAL] / scale * 10
    )
    assert unrefined[rows.OUT_RESIDUAL] == first[rows.OUT_RESIDUAL]


def test_an_accepted_asymmetric_cost_is_used_symmetrised() -> None:
    """A cost asymmetric within the tolerance is used as ½(C + Cᵀ), as the oracle uses it:
    the answers agree to round-off, far below what the asymmetry itself would move φ."""
    request = request_of_form(11, 2, "matrix", "task", True, False)
    matrix = np.array(request["arms"][0]["cost"]["matrix"])
    matrix[1, 0] += 8e-10 * np.abs(matrix).max()  # accepted: below 1e-9 of max|C|
    matrix[3, 5] -= 8e-10 * np.abs(matrix).max()
    request["arms"][0]["cost"]["matrix"] = matrix.tolist()
    phi, _ = run_kernel(request, refinement_steps=0, residual_threshold=np.inf)
    expected = oracle(request)  # decodes the cost through core.cost: ½(C + Cᵀ)
    assert np.max(np.abs(phi - expected.closed.wrenches)) <= 1e-13 * expected.scale
