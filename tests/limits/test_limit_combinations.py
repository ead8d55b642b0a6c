"""Every combination of limit kinds and frames at least once, against the cvxpy formulation.

Friction is stated in the grapple frame; component bounds in the grapple, the load or the task
frame. Here each friction model (cone, inscribed and circumscribed pyramid, with torsion and a
normal bound or with norm bounds) is combined with force and torque boxes in each of the three
frames, with rotations that differ from the grapple's — so a limit turned by the wrong rotation
gives a different optimum. The boxes are tight around the strictly feasible φ_f the problem is
built from, and each case checks that they bind (the answer differs from the one with friction
alone). Compared with cvxpy as in `test_limits_against_cvxpy.py`; then the same combinations
through the codec, where the frames come from the request's poses.
"""

from __future__ import annotations

import itertools
import json
from dataclasses import replace
from typing import Any

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from allocsvc.allocation.limits import ArmLimits, allocate_with_limits
from allocsvc.codec.dispatch import handle_payload
from allocsvc.codec.operations import OperationContext
from allocsvc.core.problem import AllocationProblem

from .problems import cvxpy_reference, margins, random_limited_problem, random_rotation
from .test_limits_against_cvxpy import (
    CONE_PHI_TOLERANCE,
    LINEAR_PHI_TOLERANCE,
    MARGIN_TOLERANCE,
    RESIDUAL_TOLERANCE,
)

BOUND_FRAMES = ("grapple", "load", "task")
FRICTION = ("cone", "pyramid", "pyramid_outer", "torsion", "normal_max")
EXTRAS = ("boxes", "boxes_and_norms")
BINDING = 1e-6
"""The boxes bind: the answer moves by more than this · max|φ| when they are added."""


def _with_boxes(
    problem: AllocationProblem, phi_f: np.ndarray, frame: str, rotation_load: np.ndarray,
    norms: bool,
) -> AllocationProblem:  # fmt: skip
    """`problem` with force and torque boxes in `frame` around φ_f (and norm bounds if asked)."""
    limits = []
    for i, arm in enumerate(problem.limits or ()):
        assert arm is not None
        rotation = {"grapple": arm.rotation_grapple_to_task, "load": rotation_load}.get(
            frame, np.eye(3)
        )
        force, torque = phi_f[6 * i : 6 * i + 3], phi_f[6 * i + 3 : 6 * i + 6]
        f_frame, t_frame = rotation.T @ force, rotation.T @ torque
        spread_f, spread_t = 0.04 * np.abs(f_frame) + 0.3, 0.05 * np.abs(t_frame) + 0.05
        limits.append(
            replace(
                arm,
                frame=frame,  # type: ignore[arg-type]
                rotation_frame_to_task=rotation,
                force_min=f_frame - spread_f,
                force_max=f_frame + spread_f,
                torque_min=t_frame - spread_t,
                torque_max=t_frame + spread_t,
                force_norm_max=float(np.linalg.norm(force)) * 1.05 if norms else None,
                torque_norm_max=float(np.linalg.norm(torque)) * 1.05 if norms else None,
            )
        )
    return replace(problem, limits=tuple(limits))


def _combined(friction: str, frame: str, extra: str, seed: int) -> tuple[Any, ...]:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 5))
    friction_only, phi_f = random_limited_problem(rng, n, friction)
    rotation_load = random_rotation(rng)
    combined = _with_boxes(friction_only, phi_f, frame, rotation_load, extra == "boxes_and_norms")
    return friction_only, combined, rotation_load


CASES = list(itertools.product(FRICTION, BOUND_FRAMES, EXTRAS))


@pytest.mark.parametrize(("friction", "frame", "extra"), CASES)
def test_friction_with_bounds_in_every_frame_matches_cvxpy(
    friction: str, frame: str, extra: str
) -> None:
    seed = 500 + CASES.index((friction, frame, extra))
    friction_only, problem, _ = _combined(friction, frame, extra, seed)
    allocation = allocate_with_limits(problem)
    assert allocation.status == "optimal" and allocation.wrenches is not None
    phi = allocation.wrenches.reshape(-1)
    scale = max(1.0, float(np.max(np.abs(phi))))
    alone = allocate_with_limits(friction_only).wrenches
    assert alone is not None
    assert np.max(np.abs(alone.reshape(-1) - phi)) > BINDING * scale, "the boxes must bind"
    reference = cvxpy_reference(problem)
    assert reference is not None
    linear = friction in ("pyramid", "pyramid_outer") and extra == "boxes"
    tolerance = LINEAR_PHI_TOLERANCE if linear else CONE_PHI_TOLERANCE
    assert np.max(np.abs(phi - reference)) <= tolerance * scale
    assert min(margins(problem, phi).values()) >= -MARGIN_TOLERANCE * scale
    h = problem.required_wrench
    assert np.max(np.abs(problem.grasp @ phi - h)) <= RESIDUAL_TOLERANCE * max(1.0, np.abs(h).max())


def _request(problem: AllocationProblem, rotation_load: np.ndarray) -> dict[str, Any]:
    """The wire form of a combined problem: the load turned by R_L, each grapple pose in the
    load frame, the boxes in their frame's axes, friction in the grapple frame, diagonal costs."""
    arms = []
    for i, (block, arm) in enumerate(zip(problem.grasp_blocks, problem.limits or (), strict=True)):
        assert isinstance(arm, ArmLimits) and arm.friction is not None
        lever_in_task = np.array([block[5, 1], block[3, 2], block[4, 0]])  # X(r − c) entries
        grapple_in_load = rotation_load.T @ arm.rotation_grapple_to_task
        friction = arm.friction
        limits: dict[str, Any] = {
            "frame": arm.frame,
            "force_min": arm.force_min.tolist(),  # type: ignore[union-attr]
            "force_max": arm.force_max.tolist(),  # type: ignore[union-attr]
            "torque_min": arm.torque_min.tolist(),  # type: ignore[union-attr]
            "torque_max": arm.torque_max.tolist(),  # type: ignore[union-attr]
            "friction": {
                "mu": friction.mu,
                "model": friction.model,
                "facets": friction.facets,
                "normal_min": friction.normal_min,
                **({"normal_max": friction.normal_max} if friction.normal_max else {}),
                **({"torsion_mu": friction.torsion_mu} if friction.torsion_mu else {}),
            },
        }
        arms.append(
            {
                "name": problem.arm_names[i],
                "grapple": {
                    "position": (rotation_load.T @ lever_in_task).tolist(),
                    "orientation": Rotation.from_matrix(grapple_in_load).as_quat().tolist(),
                },
                "cost": {"diagonal": np.diag(problem.cost_blocks[i]).tolist()},
                "limits": limits,
            }
        )
    h = problem.required_wrench
    return {
        "load": {
            "pose": {
                "position": [0.0, 0.0, 0.0],
                "orientation": Rotation.from_matrix(rotation_load).as_quat().tolist(),
            }
        },
        "required_wrench": {"force": h[:3].tolist(), "torque": h[3:].tolist()},
        "arms": arms,
        "options": {"cross_check": False},
    }


@pytest.mark.parametrize("frame", BOUND_FRAMES)
@pytest.mark.parametrize("friction", ["cone", "pyramid"])
def test_the_codec_turns_bounds_and_friction_by_the_request_poses(
    friction: str, frame: str
) -> None:
    """Same combination on the wire (CoM at the load origin): the same optimum as the library
    problem whose rotations were given directly."""
    seed = 900 + 3 * FRICTION.index(friction) + BOUND_FRAMES.index(frame)
    _, problem, rotation_load = _combined(friction, frame, "boxes", seed)
    expected = allocate_with_limits(problem).wrenches
    assert expected is not None
    outcome = handle_payload(
        "solve", json.dumps(_request(problem, rotation_load)).encode(), OperationContext()
    )
    body = json.loads(outcome.body)
    assert outcome.ok and body["status"] == "optimal", body
    got = np.array([arm["force"] + arm["torque"] for arm in body["arms"]])
    scale = max(1.0, float(np.max(np.abs(expected))))
    assert np.max(np.abs(got - expected)) <= CONE_PHI_TOLERANCE * scale
