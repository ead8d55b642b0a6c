"""The columnar (``.npz``) solve and decompose paths called in-process, against numpy.

`handle_columnar` is what the service runs on a ``.npz`` payload; here its answers are read
back with `numpy.load` and compared with the closed form written out in numpy (φ = W⁻¹Bᵀ
(B W⁻¹ Bᵀ)⁻¹ h, W = diag(cost)), and its refusals by code, message and wire ``path``.
"""

from __future__ import annotations

import io
import json
import zipfile

import numpy as np
import pytest

from allocsvc.codec import columnar
from allocsvc.codec.npz import ColumnarError, npz_bytes
from allocsvc.errors import TooLarge
from allocsvc.tolerances import RELATIVE_RESIDUAL_THRESHOLD

pytestmark = pytest.mark.fast

RNG = np.random.default_rng(19)
K, N = 3, 2
POSITIONS = RNG.normal(size=(K, N, 3))
COM = RNG.normal(size=(K, 3))
WRENCH = RNG.normal(size=(K, 6))
COSTS = RNG.uniform(0.5, 2.0, size=(K, N, 6))


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def _grasp(pos: np.ndarray, com: np.ndarray) -> np.ndarray:
    """B (6, 6n): each arm's wrench at its grapple, moved to the CoM."""
    return np.hstack(
        [np.block([[np.eye(3), np.zeros((3, 3))], [_skew(p - com), np.eye(3)]]) for p in pos]
    )


def _distribution(pos: np.ndarray, com: np.ndarray, cost: np.ndarray) -> np.ndarray:
    """D (6n, 6) = W⁻¹Bᵀ(B W⁻¹ Bᵀ)⁻¹, the oracle of eq. 24b."""
    grasp = _grasp(pos, com)
    w_inv = np.diag(1.0 / cost.reshape(-1))
    return w_inv @ grasp.T @ np.linalg.inv(grasp @ w_inv @ grasp.T)


def _answer(outcome: columnar.ColumnarOutcome) -> dict[str, np.ndarray]:
    assert outcome.ok, bytes(outcome.body)
    with np.load(io.BytesIO(bytes(outcome.body))) as archive:
        return {name: archive[name] for name in archive.files}


def _error(outcome: columnar.ColumnarOutcome) -> dict[str, object]:
    assert not outcome.ok
    return json.loads(bytes(outcome.body))["error"]


def _solve(arrays: dict[str, np.ndarray], max_problems: int = 10, max_arms: int = 10):
    return columnar.handle_columnar("solve", bytes(npz_bytes(arrays)), max_problems, max_arms)


def test_a_solve_payload_answers_the_closed_form_with_and_without_costs() -> None:
    for cost in (COSTS, None):
        arrays = {"grapple_positions": POSITIONS, "com": COM, "required_wrench": WRENCH}
        if cost is not None:
            arrays["cost_diagonal"] = cost
        answer = _answer(_solve(arrays))
        assert list(answer) == list(columnar.OUTPUT_ARRAYS)
        weights = np.ones((K, N, 6)) if cost is None else cost
        for p in range(K):
            expected = _distribution(POSITIONS[p], COM[p], weights[p]) @ WRENCH[p]
            np.testing.assert_allclose(answer["wrenches"][p].reshape(-1), expected, atol=1e-12)
            net = _grasp(POSITIONS[p], COM[p]) @ answer["wrenches"][p].reshape(-1)
            assert answer["residual"][p] == pytest.approx(np.abs(net - WRENCH[p]).max(), abs=1e-12)
        assert answer["status"].dtype == np.int8
        assert answer["status"].tolist() == [columnar.STATUS_OPTIMAL] * K


def test_the_load_state_stands_for_the_required_wrench() -> None:
    mass = np.array([2.0, 3.0, 0.5])
    acceleration = RNG.normal(size=(K, 3))
    gravity = np.array([0.5, -1.0, -9.0])
    arrays = {
        "grapple_positions": POSITIONS,
        "com": COM,
        "mass": mass,
        "com_acceleration": acceleration,
        "gravity": gravity,  # one vector for every problem
    }
    answer = _answer(_solve(arrays))
    for p in range(K):
        h = np.concatenate([mass[p] * (acceleration[p] - gravity), np.zeros(3)])
        expected = _distribution(POSITIONS[p], COM[p], np.ones((N, 6))) @ h
        np.testing.assert_allclose(answer["wrenches"][p].reshape(-1), expected, atol=1e-12)
    h = columnar.required_wrench_of_load_state(
        {"mass": mass, "gravity": np.tile(gravity, (K, 1))}, K
    )
    np.testing.assert_allclose(h[:, :3], -mass[:, None] * gravity, atol=1e-12)
    assert np.all(h[:, 3:] == 0.0)


@pytest.mark.parametrize(
    ("arrays", "message", "path"),
    [
        (
            {"orientation": np.tile([0.0, 0.0, 0.0, 1.0], (K, 1))},
            "give required_wrench or the load state with its mass",
            "/mass",
        ),
        ({"mass": np.ones(K + 1)}, f"mass must have shape ({K}), not ({K + 1},)", "/mass"),
        (
            {"mass": np.ones(K), "com_acceleration": np.zeros((K, 4))},
            f"com_acceleration must have shape ({K}, 3), not ({K}, 4)",
            "/com_acceleration",
        ),
        (
            {"mass": np.array([1.0, -1.0, 1.0])},
            "problem 1: mass must be > 0 [kg]",
            "/mass",
        ),
        (
            {"mass": np.ones(K), "required_wrench": WRENCH},
            "give required_wrench or the load state (mass), not both",
            "/mass",
        ),
    ],
)
def test_load_state_refusals_name_the_array(
    arrays: dict[str, np.ndarray], message: str, path: str
) -> None:
    error = _error(_solve({"grapple_positions": POSITIONS, "com": COM, **arrays}))
    assert error == {"code": "invalid_request", "message": message, "path": path}


def test_a_bad_shape_is_refused_with_the_batch_checks_message() -> None:
    error = _error(
        _solve({"grapple_positions": POSITIONS, "com": COM[:, :2], "required_wrench": WRENCH})
    )
    assert error == {
        "code": "invalid_request",
        "message": f"com must have shape (K, 3) = ({K}, 3), not ({K}, 2)",
        "path": "/com",
    }


@pytest.mark.parametrize(("max_problems", "max_arms"), [(K - 1, N), (K, N - 1)])
def test_the_caps_are_refused_naming_grapple_positions(max_problems: int, max_arms: int) -> None:
    arrays = {"grapple_positions": POSITIONS, "com": COM, "required_wrench": WRENCH}
    expected = (
        f"{K} problems exceed the cap of {max_problems}"
        if max_problems < K
        else f"{N} arms exceed the cap of {max_arms}"
    )
    error = _error(_solve(arrays, max_problems, max_arms))
    assert error == {"code": "too_large", "message": expected, "path": "/grapple_positions"}
    with pytest.raises(TooLarge) as raised:
        columnar.check_caps(arrays, max_problems, max_arms)
    assert (raised.value.message, raised.value.path) == (expected, "/grapple_positions")


def test_a_non_finite_input_names_the_problem_and_the_array() -> None:
    for name in ("grapple_positions", "com", "required_wrench"):
        arrays = {
            "grapple_positions": POSITIONS.copy(),
            "com": COM.copy(),
            "required_wrench": WRENCH.copy(),
            "cost_diagonal": COSTS.copy(),
        }
        arrays[name][2].flat[1] = np.nan
        with pytest.raises(ColumnarError) as raised:
            columnar.solve_columnar(arrays, 10, 10)
        assert (str(raised.value), raised.value.array) == (
            f"problem 2: {name} is not finite",
            name,
        )
    costs = COSTS.copy()
    costs[1, 0, 0] = np.nan
    with pytest.raises(ColumnarError) as raised:  # the batch check refuses it first
        columnar.solve_columnar({**arrays, "cost_diagonal": costs}, 10, 10)
    assert (str(raised.value), raised.value.array) == (
        "cost_diagonal entries must all be > 0 (finite, positive weights)",
        "cost_diagonal",
    )
    with pytest.raises(ColumnarError) as raised:  # a solve that checks costs slice by slice
        columnar.blame_non_finite(POSITIONS, COM, WRENCH, costs, np.array([0.0, np.nan, 0.0]))
    assert (str(raised.value), raised.value.array) == (
        "problem 1: cost_diagonal is not finite",
        "cost_diagonal",
    )
    residual = np.array([0.0, np.inf, np.nan])
    with pytest.raises(ColumnarError) as raised:
        columnar.blame_non_finite(POSITIONS, COM, WRENCH, COSTS, residual)
    assert (str(raised.value), raised.value.array) == (
        "problem 1: the input gives a singular system",
        None,
    )
    assert columnar.blame_non_finite(POSITIONS, COM, WRENCH, None, np.zeros(K)) is None


def test_problem_status_compares_the_residual_with_the_largest_entry_of_h() -> None:
    h = np.array([[1.0, 0.0, 0.0, 100.0, 0.0, 0.0], [0.0] * 6, [0.0, -4.0, 0.0, 0.0, 0.0, 2.0]])
    scale = np.abs(h).max(axis=1)
    scale[scale == 0.0] = 1.0
    for factor in (0.5, 2.0):
        residual = factor * RELATIVE_RESIDUAL_THRESHOLD * scale
        expected = (residual > RELATIVE_RESIDUAL_THRESHOLD * scale).astype(np.int8)
        assert columnar.problem_status(h, residual).tolist() == expected.tolist()
        out = np.full(K, 7, np.int8)
        assert columnar.problem_status(h, residual, out=out) is out
        assert out.tolist() == expected.tolist()


def _compressed(arrays: dict[str, np.ndarray]) -> bytes:
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    return buffer.getvalue()


def test_a_compressed_archive_may_inflate_to_its_bound_and_no_further() -> None:
    positions = np.zeros((K, N, 3))
    members = 3
    bound = (
        members * columnar.MEMBER_OVERHEAD_BYTES
        + (9 * N + 9 + columnar.LOAD_STATE_ENTRIES) * K * columnar.MAX_ITEM_BYTES
    )

    def archive(extra: int) -> tuple[bytes, int]:
        payload = _compressed(
            {
                "grapple_positions": positions,
                "required_wrench": np.zeros((K, 6)),
                "com": np.zeros(extra, np.uint8),  # byte by byte: only its size matters here
            }
        )
        inflated = sum(i.file_size for i in zipfile.ZipFile(io.BytesIO(payload)).infolist())
        return payload, inflated

    _, inflated = archive(0)
    at_bound, size = archive(bound - inflated)
    assert size == bound
    columnar.check_expansion(at_bound, K, N)
    beyond, size = archive(bound - inflated + 1)
    with pytest.raises(TooLarge) as raised:
        columnar.check_expansion(beyond, K, N)
    assert raised.value.message == (
        f"the archive's members inflate to {bound + 1} bytes, more than {K} problems "
        f"of {N} arms need ({bound})"
    )


def test_a_decompose_payload_splits_the_measured_wrenches() -> None:
    measured = RNG.normal(size=(K, N, 6))
    nominal = RNG.normal(size=(K, N, 6))
    arrays = {
        "grapple_positions": POSITIONS,
        "com": COM,
        "cost_diagonal": COSTS,
        "measured": measured,
        "nominal": nominal,
    }
    outcome = columnar.handle_columnar("decompose", bytes(npz_bytes(arrays)), 10, 10)
    answer = _answer(outcome)
    for p in range(K):
        grasp = _grasp(POSITIONS[p], COM[p])
        split = _distribution(POSITIONS[p], COM[p], COSTS[p]) @ grasp
        deviation = (measured[p] - nominal[p]).reshape(-1)
        counter = deviation - split @ deviation
        np.testing.assert_allclose(answer["counteractive"][p].reshape(-1), counter, atol=1e-12)
        np.testing.assert_allclose(
            answer["coactive"][p].reshape(-1), measured[p].reshape(-1) - counter, atol=1e-12
        )
        np.testing.assert_allclose(
            answer["net_wrench"][p], grasp @ measured[p].reshape(-1), atol=1e-12
        )
    error = _error(
        columnar.handle_columnar(
            "decompose", bytes(npz_bytes({"grapple_positions": POSITIONS, "com": COM})), 10, 10
        )
    )
    assert error == {
        "code": "invalid_request",
        "message": "missing required array(s) measured",
        "path": "/measured",
    }


def test_other_operations_are_refused() -> None:
    arrays = {"grapple_positions": POSITIONS, "com": COM, "required_wrench": WRENCH}
    error = _error(columnar.handle_columnar("allocate", bytes(npz_bytes(arrays)), 10, 10))
    assert error == {
        "code": "invalid_request",
        "message": "application/x-npz payloads are served on solve and decompose only, "
        "not on allocate",
    }


def test_an_unexpected_fault_is_answered_as_internal_and_logged(
    monkeypatch: pytest.MonkeyPatch, caplog: pytest.LogCaptureFixture
) -> None:
    def broken_reader(payload: bytes) -> dict[str, np.ndarray]:  # a stand-in fault
        raise RuntimeError("planted")

    monkeypatch.setattr(columnar, "read_npz", broken_reader)
    arrays = {"grapple_positions": POSITIONS, "com": COM, "required_wrench": WRENCH}
    with caplog.at_level("ERROR", logger="allocsvc"):
        error = _error(_solve(arrays))
    assert error == {
        "code": "internal",
        "message": "internal error (RuntimeError); see the service log",
    }
    assert [r.getMessage() for r in caplog.records] == ["internal error in a columnar solve"]


def test_a_non_finite_measured_wrench_is_named_with_its_problem() -> None:
    measured = RNG.normal(size=(K, N, 6))
    measured[1, 1, 4] = np.inf
    arrays = {"grapple_positions": POSITIONS, "com": COM, "measured": measured}
    error = _error(columnar.handle_columnar("decompose", bytes(npz_bytes(arrays)), 10, 10))
    assert error == {
        "code": "invalid_request",
        "message": "problem 1: measured is not finite",
        "path": "/measured",
    }
