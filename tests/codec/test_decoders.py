"""The shared decoders as a library caller meets them: without the schema in front.

`allocsvc.codec.geometry`'s decoders (poses, wrench pairs, loads, costs) serve solve,
decompose, motion and the robot codecs; `json_io` reads and writes every payload;
`schemas.as_json_data` turns a Python caller's data into what the schema judges. The service
always validates first, so these refusals are what a caller of the codec's functions sees when
it skips the schema: each must name the field (its JSON pointer) and say what is wrong, exactly.
The oracle is the input itself: the pointer of the field a case breaks, the numbers it gave.
"""

from __future__ import annotations

import json
from typing import Any

import numpy as np
import orjson
import pytest

from allocsvc.codec.geometry import decode_cost, decode_load, decode_pair, decode_pose
from allocsvc.codec.json_io import dump_json, parse_json
from allocsvc.codec.schemas import MAX_MESSAGE_CHARS, as_json_data, validator
from allocsvc.errors import InvalidJson, InvalidRequest, TooLarge

from ..vector_cases import load_cases


def refused(call: Any, *args: Any) -> tuple[str, str | None]:
    """(message, pointer) of the InvalidRequest `call(*args)` raises."""
    with pytest.raises(InvalidRequest) as raised:
        call(*args)
    return raised.value.message, raised.value.path


@pytest.mark.parametrize(
    ("pose", "message", "pointer"),
    [
        ({"position": [1.0, 2.0]}, "must be an array of 3 numbers", "/p/position"),
        ({"position": [1.0, float("nan"), 0.0]}, "numbers must be finite", "/p/position"),
        ({"orientation": [0.0, 0.0, 1.0]}, "must be an array of 4 numbers", "/p/orientation"),
        ({"orientation": [0.0, 0.0, float("inf"), 1.0]}, "numbers must be finite",
         "/p/orientation"),
    ],
    ids=["position-size", "position-nan", "orientation-size", "orientation-inf"],
)  # fmt: skip
def test_a_malformed_pose_names_its_field(pose: dict[str, Any], message: str, pointer: str) -> None:
    assert refused(decode_pose, pose, "/p") == (message, pointer)


def test_a_pose_is_decoded_and_its_omissions_are_the_identity() -> None:
    """The oracle: R(q) of a quaternion written out by hand (90° about z)."""
    half = np.sqrt(0.5)
    pose = decode_pose({"position": [1.0, -2.0, 3.0], "orientation": [0, 0, half, half]}, "/p")
    np.testing.assert_allclose(pose.translation, [1.0, -2.0, 3.0], rtol=0, atol=0)
    np.testing.assert_allclose(pose.rotation, [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    for omitted in (None, {}):
        identity = decode_pose(omitted, "/p")
        assert np.array_equal(identity.homogeneous, np.eye(4))


@pytest.mark.parametrize("part", ["linear", "angular"])
def test_a_malformed_pair_names_its_half(part: str) -> None:
    obj = {part: [1.0, 2.0, 3.0, 4.0]}
    assert refused(decode_pair, obj, "linear", "angular", "/load/twist") == (
        "must be an array of 3 numbers",
        f"/load/twist/{part}",
    )
    got = decode_pair({"linear": [1, 2, 3], "angular": [4, 5, 6]}, "linear", "angular", "/t")
    assert got.tolist() == [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]


@pytest.mark.parametrize("huge", [10**400, -(10**400)], ids=["plus", "minus"])
def test_an_integer_beyond_float64_is_not_finite_at_its_field(huge: int) -> None:
    """A Python caller's 400-digit integer is refused as a non-finite number where it stands,
    not an internal error from the float conversion."""
    obj = {"force": [0.0, huge, 0.0]}
    assert refused(decode_pair, obj, "force", "torque", "/measured/0") == (
        "numbers must be finite",
        "/measured/0/force",
    )
    assert refused(decode_pose, {"position": [huge, 0, 0]}, "/arms/1/grapple") == (
        "numbers must be finite",
        "/arms/1/grapple/position",
    )


@pytest.mark.parametrize(
    ("load", "message", "pointer"),
    [
        ({"pose": {"position": [0.0]}}, "must be an array of 3 numbers", "/load/pose/position"),
        ({"com": [0.0, 0.0]}, "must be an array of 3 numbers", "/load/com"),
        ({"twist": {"linear": [0.0]}}, "must be an array of 3 numbers", "/load/twist/linear"),
        ({"twist": {"angular": [0.0]}}, "must be an array of 3 numbers",
         "/load/twist/angular"),
        ({"acceleration": {"angular": [0.0]}}, "must be an array of 3 numbers",
         "/load/acceleration/angular"),
        ({"mass": 0.0}, "mass must be a finite number > 0 [kg]", "/load/mass"),
        ({"mass": -2.0}, "mass must be a finite number > 0 [kg]", "/load/mass"),
        ({"mass": float("inf")}, "mass must be a finite number > 0 [kg]", "/load/mass"),
        ({"mass": 1.0, "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, -1]]},
         "inertia about the CoM must be symmetric positive definite", "/load/inertia"),
    ],
    ids=["pose", "com", "twist-linear", "twist-angular", "acceleration", "mass-0", "mass-neg",
         "mass-inf", "inertia"],
)  # fmt: skip
def test_a_malformed_load_names_its_field(load: dict[str, Any], message: str, pointer: str) -> None:
    full = {"mass": 1.0, "inertia": np.eye(3).tolist(), **load}
    assert refused(decode_load, full, "/load", True) == (message, pointer)


def test_a_load_is_decoded_with_its_dynamics() -> None:
    """Every field lands where `RigidLoad` documents it (the numbers given are the oracle)."""
    inertia = [[0.3, 0.01, 0.0], [0.01, 0.2, 0.0], [0.0, 0.0, 0.1]]
    load = decode_load(
        {
            "mass": 2.5,
            "inertia": inertia,
            "com": [0.1, 0.2, 0.3],
            "pose": {"position": [1.0, 0.0, 0.0]},
            "twist": {"linear": [1, 2, 3], "angular": [4, 5, 6]},
            "acceleration": {"linear": [7, 8, 9], "angular": [10, 11, 12]},
        },
        "/load",
        True,
    )
    assert load.mass == 2.5
    assert load.inertia_in_load.tolist() == inertia
    assert load.com_in_load.tolist() == [0.1, 0.2, 0.3]
    assert load.com_in_task.tolist() == [1.1, 0.2, 0.3]
    assert [*load.com_velocity_in_task, *load.angular_velocity_in_task] == [1, 2, 3, 4, 5, 6]
    assert [*load.com_acceleration_in_task, *load.angular_acceleration_in_task] == list(
        range(7, 13)
    )


@pytest.mark.parametrize(
    ("cost", "message", "pointer"),
    [
        ({"weight": 0.0}, "weight must be a finite number > 0", "/arms/2/cost/weight"),
        ({"weight": float("nan")}, "weight must be a finite number > 0", "/arms/2/cost/weight"),
        ({"diagonal": [1, 1, 1, 1, 1, 0]}, "every diagonal entry must be > 0",
         "/arms/2/cost/diagonal"),
        ({"diagonal": [1, 1, 1]}, "must be an array of 6 numbers", "/arms/2/cost/diagonal"),
        ({"matrix": np.eye(5).tolist()}, "matrix must be 6 rows of 6 numbers",
         "/arms/2/cost/matrix"),
        ({"matrix": (-np.eye(6)).tolist()}, "cost matrix must be symmetric positive definite",
         "/arms/2/cost/matrix"),
    ],
    ids=["weight-0", "weight-nan", "diagonal-0", "diagonal-size", "matrix-size", "matrix-spd"],
)  # fmt: skip
def test_a_malformed_cost_names_its_field(cost: dict[str, Any], message: str, pointer: str) -> None:
    assert refused(decode_cost, cost, "/arms/2/cost") == (message, pointer)


def test_each_cost_form_is_the_matrix_it_states() -> None:
    diagonal = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    assert np.array_equal(decode_cost(None, "/c"), np.eye(6))
    assert np.array_equal(decode_cost({"weight": 3.0}, "/c"), 3.0 * np.eye(6))
    assert np.array_equal(decode_cost({"diagonal": diagonal}, "/c"), np.diag(diagonal))
    matrix = np.eye(6) + 0.1 * (np.ones((6, 6)) - np.eye(6))
    assert np.array_equal(decode_cost({"matrix": matrix.tolist()}, "/c"), matrix)


def test_replies_with_numpy_numbers_are_written_as_json() -> None:
    """`dump_json` accepts numpy arrays and scalars (the codec's replies carry them)."""
    reply = {"phi": np.array([[1.5, -2.0]]), "cost": np.float64(0.25), "n": np.int64(3)}
    assert json.loads(dump_json(reply)) == {"phi": [[1.5, -2.0]], "cost": 0.25, "n": 3}


def test_a_payload_nesting_past_the_parser_limit_is_too_large_not_invalid() -> None:
    """orjson stops at 1024 levels; that is a size refusal (too_large), not malformed JSON."""
    with pytest.raises(TooLarge) as raised:
        parse_json(b"[" * 1100 + b"]" * 1100)
    assert raised.value.message.startswith("payload nests too deeply: ")
    assert raised.value.code == "too_large"
    with pytest.raises(InvalidJson) as malformed:
        parse_json(b"[1, 2")
    assert malformed.value.message.startswith("payload is not valid JSON: ")


def test_data_without_a_json_form_is_refused_at_the_root() -> None:
    with pytest.raises(InvalidRequest) as raised:
        as_json_data({"load": {"mass": object()}})
    assert raised.value.path == ""
    try:
        orjson.dumps({"load": {"mass": object()}}, option=orjson.OPT_SERIALIZE_NUMPY)
    except TypeError as exc:
        expected = f"the request is not JSON data: {exc}"
    assert raised.value.message == expected
    assert as_json_data({"m": np.float32(0.5), "v": np.arange(2)}) == {"m": 0.5, "v": [0, 1]}


def test_a_message_of_exactly_the_cap_is_kept_whole() -> None:
    """Only a message longer than MAX_MESSAGE_CHARS is cut: one of exactly that length is sent
    as it is, with no ellipsis."""
    validate = validator("decompose.request.schema.json")
    valid = next(case.case["request"] for case in load_cases() if case.key == "decompose")

    def message_for(name_length: int) -> str:
        request = json.loads(json.dumps(valid))
        request["arms"][0]["grapple"] = "x" * name_length
        with pytest.raises(InvalidRequest) as raised:
            validate(request)
        assert raised.value.path == "/arms/0/grapple"
        return raised.value.message

    overhead = len(message_for(10)) - 10
    assert overhead > 0 and not message_for(10).endswith("…")
    exact = message_for(MAX_MESSAGE_CHARS - overhead)
    assert len(exact) == MAX_MESSAGE_CHARS and not exact.endswith("…")
    longer = message_for(MAX_MESSAGE_CHARS - overhead + 1)
    assert len(longer) == MAX_MESSAGE_CHARS and longer.endswith("…")


def test_a_mass_given_without_dynamics_is_still_checked() -> None:
    """decompose needs no dynamics, but a mass it is given must still be a mass."""
    assert refused(decode_load, {"mass": -2.0}, "/load", False) == (
        "mass must be a finite number > 0 [kg]",
        "/load/mass",
    )


@pytest.mark.parametrize(
    ("inertia", "message"),
    [
        ([], "inertia about the CoM must be symmetric positive definite"),
        ([[1.0, 0.0, 0.0], [0.0, float("inf"), 0.0], [0.0, 0.0, 1.0]],
         "inertia about the CoM must be finite"),
    ],
    ids=["empty", "inf"],
)  # fmt: skip
def test_an_inertia_that_is_no_matrix_is_refused_where_it_is(
    inertia: list[Any], message: str
) -> None:
    load = {"mass": 1.0, "inertia": inertia}
    assert refused(decode_load, load, "/load", True) == (message, "/load/inertia")


def test_the_envelope_refuses_a_non_object_and_a_newer_version_exactly() -> None:
    from allocsvc.codec.envelope import SCHEMA_VERSION, check_envelope
    from allocsvc.errors import UnsupportedVersion

    assert refused(check_envelope, [1, 2]) == ("a request must be a JSON object", "")
    with pytest.raises(UnsupportedVersion) as raised:
        check_envelope({"schema_version": SCHEMA_VERSION + 1})
    assert raised.value.path == "/schema_version"
    assert raised.value.message == (
        f"schema_version {SCHEMA_VERSION + 1} is newer than this service knows ({SCHEMA_VERSION})"
    )
    check_envelope({"schema_version": SCHEMA_VERSION})
    check_envelope({})


@pytest.mark.parametrize(
    ("value", "echoed"),
    [(2**64 - 1, True), (2**64, False), (-(2**63), True), (-(2**63) - 1, False), (True, False)],
    ids=["u64-max", "beyond-u64", "i64-min", "beyond-i64", "bool"],
)
def test_an_integer_id_is_echoed_only_within_64_bits(value: int, echoed: bool) -> None:
    """Every integer a 64-bit client can send back (int64 min to uint64 max) is echoed; one
    beyond, or a boolean, is never guessed at."""
    from allocsvc.codec.envelope import request_id

    assert request_id({"id": value}) == (value if echoed else None)
