"""What the mathematics guarantees, over every request form (seeded hypothesis examples).

- B·φ = h, with B built here from the request (not from the reply).
- Uniform cost scaling: C → k·C leaves D, hence φ, unchanged (eq. 19b: k cancels).
- Rigid motion of the whole scene: seen from a moved task frame x' = R x + p, every wrench
  turns by blkdiag(R, R) and the cost stays — with task-frame costs turned too.
- Frame changes of costs: the same cost re-stated in another frame gives the same φ.
- Internal wrench: φ − D h lies in null B, and it is the commanded squeeze projected there.

Each request goes through the codec and the request kernel, as a client's would.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.spatial.transform import Rotation

from allocsvc.tolerances import CLOSED_FORM_SCALE_TOLERANCE

from ..oracle import oracle
from .requests import (
    COST_FRAMES,
    COST_KINDS,
    call,
    moved_scene,
    request_of_form,
    restated_costs,
    scaled_costs,
    wrenches,
)

AGREEMENT = 1e-9
"""Two routes to the same φ (a moved frame, a re-stated cost) agree to this · max(1, |φ|, |h|):
each is exact to round-off of 6 × 6 solves (measured ≤ 1e-13), but the inputs themselves carry
the round-off of the rotations applied to them."""

forms = st.fixed_dictionaries(
    {
        "seed": st.integers(0, 2**31 - 1),
        "n_arms": st.integers(1, 4),
        "kind": st.sampled_from(COST_KINDS),
        "frame": st.sampled_from(COST_FRAMES),
        "given_h": st.booleans(),
        "internal": st.booleans(),
    }
)
EXAMPLES = settings(max_examples=40)


def _scale(*arrays: np.ndarray) -> float:
    return max(1.0, *(float(np.max(np.abs(a))) for a in arrays))


@EXAMPLES
@given(form=forms)
def test_the_answer_meets_b_phi_equals_h_and_the_oracle(form: dict[str, Any]) -> None:
    request = request_of_form(**form)
    body = call("solve", request)
    expected = oracle(request)
    phi = wrenches(body)
    h = expected.problem.required_wrench
    net = np.einsum("nij,nj->i", expected.problem.grasp_blocks, phi)
    assert np.max(np.abs(net - h)) <= 1e-11 * _scale(h, phi)
    assert np.max(np.abs(phi - expected.closed.wrenches)) <= AGREEMENT * expected.scale
    reported_h = body["required_wrench"]["force"] + body["required_wrench"]["torque"]
    assert np.max(np.abs(np.array(reported_h) - h)) <= AGREEMENT * expected.scale


@EXAMPLES
@given(form=forms, exponent=st.integers(-8, 8))
def test_uniform_cost_scaling_leaves_phi_unchanged(form: dict[str, Any], exponent: int) -> None:
    request = request_of_form(**form)
    phi = wrenches(call("solve", request))
    body = call("solve", scaled_costs(request, 10.0**exponent))
    assert np.max(np.abs(wrenches(body) - phi)) <= CLOSED_FORM_SCALE_TOLERANCE * _scale(phi)
    assert body["cost"] > 0.0 or not np.any(phi)


@EXAMPLES
@given(
    form=forms,
    turn=st.lists(st.floats(-1.0, 1.0), min_size=4, max_size=4).filter(
        lambda q: sum(x * x for x in q) > 0.1
    ),
    offset=st.lists(st.floats(-100.0, 100.0), min_size=3, max_size=3),
)
def test_a_rigid_motion_of_the_whole_scene_turns_every_wrench(
    form: dict[str, Any], turn: list[float], offset: list[float]
) -> None:
    request = request_of_form(**form)
    rotation = Rotation.from_quat(turn).as_matrix()
    body = call("solve", request)
    moved = call("solve", moved_scene(request, rotation, np.asarray(offset)))
    phi = wrenches(body)
    expected = np.concatenate([phi[:, :3] @ rotation.T, phi[:, 3:] @ rotation.T], axis=1)
    h = np.array(body["required_wrench"]["force"] + body["required_wrench"]["torque"])
    scale = _scale(phi, h)
    assert np.max(np.abs(wrenches(moved) - expected)) <= AGREEMENT * scale
    moved_h = np.array(moved["required_wrench"]["force"] + moved["required_wrench"]["torque"])
    assert np.max(np.abs(moved_h - np.concatenate([rotation @ h[:3], rotation @ h[3:]]))) <= (
        AGREEMENT * scale
    )
    assert abs(moved["cost"] - body["cost"]) <= AGREEMENT * max(1.0, body["cost"])


@EXAMPLES
@given(form=forms, data=st.data())
def test_a_cost_restated_in_another_frame_gives_the_same_phi(
    form: dict[str, Any], data: st.DataObject
) -> None:
    request = request_of_form(**form)
    frames = data.draw(
        st.lists(st.sampled_from(COST_FRAMES), min_size=len(request["arms"]),
                 max_size=len(request["arms"]))
    )  # fmt: skip
    phi = wrenches(call("solve", request))
    restated = call("solve", restated_costs(request, frames))
    assert np.max(np.abs(wrenches(restated) - phi)) <= AGREEMENT * _scale(phi)


@EXAMPLES
@given(form=forms)
def test_the_commanded_squeeze_is_its_projection_onto_null_b(form: dict[str, Any]) -> None:
    """φ = D h + (I − D B) φ_int: the squeeze adds exactly its null-B part, nothing else."""
    request = request_of_form(**{**form, "internal": True})
    without = dict(request)
    without.pop("internal_wrench")
    expected = oracle(without)
    grasp, distribution = expected.problem.grasp, expected.closed.distribution
    internal = np.asarray(request["internal_wrench"])
    squeeze = internal - distribution @ (grasp @ internal)
    phi = wrenches(call("solve", request)).ravel()
    free = wrenches(call("solve", without)).ravel()
    scale = _scale(phi, internal, expected.problem.required_wrench)
    assert np.max(np.abs(phi - free - squeeze)) <= AGREEMENT * scale
    assert np.max(np.abs(grasp @ (phi - free))) <= 1e-11 * scale


def _decompose_request(
    form: dict[str, Any], rng: np.random.Generator, split: str
) -> tuple[dict[str, Any], np.ndarray]:
    request = request_of_form(**{**form, "given_h": False, "internal": False})
    request.pop("task_wrench")
    measured = rng.normal(size=(len(request["arms"]), 6)) * 30.0
    request["measured"] = [
        {"name": arm["name"], "force": m[:3].tolist(), "torque": m[3:].tolist()}
        for arm, m in zip(request["arms"], measured, strict=True)
    ]
    request["split"] = split
    return request, measured.ravel()


def _parts(body: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    arms = body["arms"]
    assert isinstance(arms, list)
    co = np.concatenate([arm["coactive"]["force"] + arm["coactive"]["torque"] for arm in arms])
    counter = np.concatenate(
        [arm["counteractive"]["force"] + arm["counteractive"]["torque"] for arm in arms]
    )
    return co, counter


@EXAMPLES
@given(form=forms)
def test_the_physical_split_is_c_orthogonal_and_its_counteractive_part_moves_nothing(
    form: dict[str, Any],
) -> None:
    request, measured = _decompose_request(
        form, np.random.default_rng(int(form["seed"])), "physical"
    )
    co, counter = _parts(call("decompose", request))
    problem = oracle(
        {**request, "required_wrench": {"force": [0.0] * 3, "torque": [0.0] * 3}}
    ).problem
    scale = _scale(measured)
    assert np.max(np.abs(co + counter - measured)) <= 1e-12 * scale
    assert np.max(np.abs(problem.grasp @ counter)) <= 1e-10 * scale
    assert abs(co @ problem.cost @ counter) <= 1e-9 * (measured @ problem.cost @ measured)
    # The co-active part lies in range D = S⁺: it is the optimal φ for its own net wrench.
    distribution = oracle(
        {**request, "required_wrench": {"force": [1.0, 0, 0], "torque": [0.0] * 3}}
    ).closed.distribution
    assert np.max(np.abs(distribution @ (problem.grasp @ co) - co)) <= 1e-9 * scale


@EXAMPLES
@given(form=forms)
def test_the_euclidean_split_is_orthogonal_and_equals_the_physical_one_for_isotropic_costs(
    form: dict[str, Any],
) -> None:
    request, measured = _decompose_request(
        form, np.random.default_rng(int(form["seed"])), "euclidean"
    )
    co, counter = _parts(call("decompose", request))
    scale = _scale(measured)
    assert np.max(np.abs(co + counter - measured)) <= 1e-12 * scale
    distribution = oracle(
        {**request, "required_wrench": {"force": [1.0, 0, 0], "torque": [0.0] * 3}}
    ).closed.distribution
    assert abs(co @ counter) <= 1e-9 * (measured @ measured)
    assert np.max(np.abs(distribution.T @ counter)) <= 1e-9 * scale * max(
        1.0, np.abs(distribution).max()
    )
    # C = a·I (one weight for every arm): the two splits coincide (eq. 25).
    for arm in request["arms"]:
        arm["cost"] = {"weight": 2.5}
    euclidean = _parts(call("decompose", request))
    physical = _parts(call("decompose", {**request, "split": "physical"}))
    for a, b in zip(euclidean, physical, strict=True):
        assert np.max(np.abs(a - b)) <= 1e-10 * scale


@EXAMPLES
@given(form=forms, split=st.sampled_from(["physical", "euclidean"]))
def test_both_splits_are_splits_of_the_deviation_from_the_nominal(
    form: dict[str, Any], split: str
) -> None:
    """With a nominal φ_nom the counter-active part is that of φ − φ_nom: the same as the
    split of φ − φ_nom alone, and the co-active part is φ minus it."""
    rng = np.random.default_rng(int(form["seed"]) + 1)
    request, measured = _decompose_request(form, rng, split)
    nominal = rng.normal(size=measured.shape) * 10.0
    request["nominal"] = [
        {"name": arm["name"], "force": n[:3].tolist(), "torque": n[3:].tolist()}
        for arm, n in zip(request["arms"], nominal.reshape(-1, 6), strict=True)
    ]
    co, counter = _parts(call("decompose", request))
    deviation = measured - nominal
    alone = dict(request)
    alone.pop("nominal")
    alone["measured"] = [
        {"name": arm["name"], "force": d[:3].tolist(), "torque": d[3:].tolist()}
        for arm, d in zip(request["arms"], deviation.reshape(-1, 6), strict=True)
    ]
    _, counter_of_deviation = _parts(call("decompose", alone))
    scale = _scale(measured, nominal)
    assert np.max(np.abs(counter - counter_of_deviation)) <= 1e-11 * scale
    assert np.max(np.abs(co + counter - measured)) <= 1e-12 * scale
