"""Columnar (``.npz``, encoding ``application/x-npz``) solve batches through the real service.

The service runs in another process (`conftest.RunningService`); its answers must equal the
CLI's columnar answers for the same file (the same kernel), the Pinocchio-free closed form of
the core for every problem (`allocsvc.core.distribution.solve_closed_form`, the oracle), and
the JSON replies to the same problems. Bad arrays get the JSON error reply naming the array;
a 10⁵-problem payload (beyond the JSON byte cap) is served by default.
"""

from __future__ import annotations

import io
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import zenoh

from allocsvc.client import COLUMNAR_ENCODING, Client
from allocsvc.codec.columnar import STATUS_OPTIMAL, encode_arrays
from allocsvc.core.distribution import solve_closed_form
from allocsvc.core.grasp import grasp_blocks
from allocsvc.core.problem import AllocationProblem
from allocsvc.errors import InvalidRequest, TooLarge
from allocsvc_bench.problems import columnar_as_request

from ..cli_runner import run_cli
from .conftest import RunningService, subprocess_env

pytestmark = pytest.mark.timeout(300)

COLUMNAR_TIMEOUT = 120.0
"""Longest wait for a columnar answer [s]: the first one may wait for the batched kernel to
compile on a fresh machine."""

AGREEMENT = 1e-10
"""Service against the oracle, relative to max(1, max|φ|): two closed forms in float64."""


def columnar_batch(k: int, n: int = 2, cost: bool = True, seed: int = 3) -> dict[str, np.ndarray]:
    """A random columnar batch of `k` problems with `n` arms (task frame, SI units)."""
    rng = np.random.default_rng(seed)
    arrays = {
        "grapple_positions": rng.normal(size=(k, n, 3)),
        "com": rng.normal(size=(k, 3)) * 0.1,
        "required_wrench": rng.normal(size=(k, 6)) * 20,
    }
    if cost:
        arrays["cost_diagonal"] = rng.uniform(0.5, 3.0, size=(k, n, 6))
    return arrays


def oracle_wrenches(arrays: dict[str, np.ndarray], index: int) -> np.ndarray:
    """φ (n, 6) of problem `index` by the core's closed form (eq. 19b), one problem at a time."""
    positions = arrays["grapple_positions"][index]
    n = positions.shape[0]
    diagonal = arrays.get("cost_diagonal")
    costs = np.stack(
        [np.diag(diagonal[index, i]) if diagonal is not None else np.eye(6) for i in range(n)]
    )
    problem = AllocationProblem(
        grasp_blocks=grasp_blocks(positions, arrays["com"][index]),
        cost_blocks=costs,
        required_wrench=arrays["required_wrench"][index],
        arm_names=tuple(f"arm{i}" for i in range(n)),
    )
    return np.asarray(solve_closed_form(problem).wrenches).reshape(n, 6)


@pytest.mark.parametrize(("n", "cost"), [(2, True), (3, False), (1, True)])
def test_columnar_answers_equal_the_cli_and_the_oracle(
    client: Client, tmp_path: Path, n: int, cost: bool
) -> None:
    arrays = columnar_batch(400, n, cost)
    answer = client.solve_columnar(arrays, timeout=COLUMNAR_TIMEOUT)
    assert answer["wrenches"].shape == (400, n, 6) and answer["wrenches"].dtype == np.float64
    assert answer["residual"].shape == (400,) and answer["status"].shape == (400,)
    assert np.all(answer["status"] == STATUS_OPTIMAL)
    assert float(answer["residual"].max()) < 1e-9 * float(np.abs(arrays["required_wrench"]).max())
    source, target = tmp_path / "in.npz", tmp_path / "out.npz"
    np.savez(source, **arrays)
    result = run_cli("solve", str(source), "--out", str(target), "--engine", "numba")
    assert result.returncode == 0, result.stderr
    with np.load(target) as cli:
        assert np.array_equal(cli["wrenches"], answer["wrenches"])  # the same kernel
        assert np.array_equal(cli["residual"], answer["residual"])
        assert np.array_equal(cli["status"], answer["status"])
    for index in range(0, 400, 7):
        expected = oracle_wrenches(arrays, index)
        scale = max(1.0, float(np.abs(expected).max()))
        assert np.abs(answer["wrenches"][index] - expected).max() <= AGREEMENT * scale, index


def test_columnar_answers_equal_the_json_replies(client: Client) -> None:
    arrays = columnar_batch(60, 2, True, seed=5)
    answer = client.solve_columnar(arrays, timeout=COLUMNAR_TIMEOUT)
    replies = client.solve([columnar_as_request(arrays, index) for index in range(60)])
    for index, reply in enumerate(replies):
        assert reply["status"] == "optimal", reply
        wrenches = np.array([[*arm["force"], *arm["torque"]] for arm in reply["arms"]])
        scale = max(1.0, float(np.abs(wrenches).max()))
        assert np.abs(answer["wrenches"][index] - wrenches).max() <= AGREEMENT * scale
        assert answer["residual"][index] <= AGREEMENT * scale


def test_a_payload_beyond_the_json_byte_cap_is_served(client: Client) -> None:
    """10⁵ problems with costs: 21.6 MB, beyond max_payload_bytes (16 MiB) of JSON payloads."""
    arrays = columnar_batch(100_000, 2, True, seed=9)
    assert len(encode_arrays(arrays)) > client.info()["limits"]["max_payload_bytes"]
    answer = client.solve_columnar(arrays, timeout=COLUMNAR_TIMEOUT)
    assert answer["wrenches"].shape == (100_000, 2, 6)
    assert np.all(answer["status"] == STATUS_OPTIMAL)
    for index in (0, 54_321, 99_999):
        expected = oracle_wrenches(arrays, index)
        scale = max(1.0, float(np.abs(expected).max()))
        assert np.abs(answer["wrenches"][index] - expected).max() <= AGREEMENT * scale


def _bad(change: Callable[[dict[str, np.ndarray]], None]) -> dict[str, np.ndarray]:
    arrays = columnar_batch(50, 2, True, seed=1)
    change(arrays)
    return arrays


def _set(name: str, value: Any) -> Callable[[dict[str, np.ndarray]], None]:
    return lambda arrays: arrays.__setitem__(name, value)


def _poke(name: str, index: tuple[int, ...], value: float) -> Callable[[dict[str, Any]], None]:
    def change(arrays: dict[str, np.ndarray]) -> None:
        arrays[name] = arrays[name].copy()
        arrays[name][index] = value

    return change


@pytest.mark.parametrize(
    ("change", "name", "words"),
    [
        (_set("grapple_positions", np.zeros((50, 2, 2))), "grapple_positions", "shape"),
        (_set("com", np.zeros((49, 3))), "com", "shape"),
        (_set("required_wrench", np.zeros((50, 3))), "required_wrench", "shape"),
        (_set("cost_diagonal", np.ones((50, 3, 6))), "cost_diagonal", "shape"),
        (_set("com", np.zeros((50, 3), dtype=np.complex128)), "com", "real numbers"),
        (_set("required_wrench", np.zeros((50, 6), dtype=bool)), "required_wrench", "real"),
        (_set("bogus", np.zeros(3)), "bogus", "unknown"),
        (lambda arrays: arrays.pop("com"), "com", "missing"),
        (_poke("required_wrench", (7, 2), np.nan), "required_wrench", "problem 7"),
        (_poke("grapple_positions", (3, 1, 0), np.inf), "grapple_positions", "problem 3"),
        (_poke("com", (11, 0), -np.inf), "com", "problem 11"),
        (_poke("cost_diagonal", (4, 0, 5), -1.0), "cost_diagonal", "> 0"),
        (_poke("cost_diagonal", (9, 1, 1), np.nan), "cost_diagonal", "> 0"),
    ],
)
def test_bad_arrays_get_the_json_error_naming_them(
    client: Client, change: Callable[[dict[str, np.ndarray]], None], name: str, words: str
) -> None:
    with pytest.raises(InvalidRequest) as caught:
        client.solve_columnar(_bad(change), timeout=COLUMNAR_TIMEOUT)
    assert caught.value.path == "/" + name
    assert words in caught.value.message


def test_caps_count_problems_and_arms(start_service: Callable[..., RunningService]) -> None:
    service = start_service("--max-columnar-problems", "40", "--max-arms", "3")
    with service.client(timeout=COLUMNAR_TIMEOUT) as capped:
        assert capped.info()["limits"]["max_columnar_problems"] == 40
        assert capped.solve_columnar(columnar_batch(40, 3))["wrenches"].shape == (40, 3, 6)
        for arrays, words in (
            (columnar_batch(41, 2), "41 problems"),
            (columnar_batch(5, 4), "4 arms"),
        ):
            with pytest.raises(TooLarge) as caught:
                capped.solve_columnar(arrays)
            assert caught.value.path == "/grapple_positions" and words in caught.value.message


def _raw(service: RunningService, key: str, payload: bytes) -> zenoh.Reply:
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", f'["{service.endpoint}"]')
    with zenoh.open(config) as session:
        replies = list(
            session.get(key, payload=payload, encoding=COLUMNAR_ENCODING, timeout=COLUMNAR_TIMEOUT)
        )
    assert len(replies) == 1
    return replies[0]


def test_not_an_npz_and_other_operations_are_refused(service: RunningService) -> None:
    reply = _raw(service, "allocsvc/solve", b"not a zip archive")
    assert reply.err is not None and str(reply.err.encoding).startswith("application/json")
    assert b'"invalid_request"' in reply.err.payload.to_bytes()
    one_array = io.BytesIO()
    np.save(one_array, np.zeros(3))
    reply = _raw(service, "allocsvc/solve", one_array.getvalue())
    assert reply.err is not None and b"invalid_request" in reply.err.payload.to_bytes()
    for operation in ("info", "motion", "plan"):
        reply = _raw(service, f"allocsvc/{operation}", bytes(encode_arrays(columnar_batch(3))))
        assert reply.err is not None
        body = reply.err.payload.to_bytes()
        assert b'"invalid_request"' in body and b"solve and decompose only" in body, body


def test_a_plain_zenoh_client_reads_the_reply_with_np_load(service: RunningService) -> None:
    """The reply is a standard .npz (CRC-32 checked by np.load's zip reader)."""
    arrays = columnar_batch(30, 2)
    reply = _raw(service, "allocsvc/solve", bytes(encode_arrays(arrays)))
    assert reply.ok is not None and str(reply.ok.encoding) == "application/x-npz"
    with np.load(io.BytesIO(reply.ok.payload.to_bytes())) as answer:
        assert sorted(answer.files) == ["residual", "status", "wrenches"]
        assert answer["status"].dtype == np.int8
        for index in (0, 29):
            assert np.abs(answer["wrenches"][index] - oracle_wrenches(arrays, index)).max() < 1e-9


def test_concurrent_clients_each_get_their_own_answers(service: RunningService) -> None:
    """Eight clients at once, each with its own session, mixing lone JSON requests and columnar
    batches of their own problems: every answer belongs to its own question."""
    failures: list[str] = []
    barrier = threading.Barrier(8)

    def work(number: int) -> None:
        try:
            with service.client(timeout=COLUMNAR_TIMEOUT) as mine:
                barrier.wait()
                for round_number in range(6):
                    seed = 100 * number + round_number
                    arrays = columnar_batch(20 + number, 2, True, seed=seed)
                    answer = mine.solve_columnar(arrays)
                    if answer["wrenches"].shape[0] != 20 + number:
                        failures.append(f"client {number}: wrong batch size")
                    index = round_number % (20 + number)
                    expected = oracle_wrenches(arrays, index)
                    if np.abs(answer["wrenches"][index] - expected).max() > 1e-9:
                        failures.append(f"client {number}: columnar answer not its own")
                    request = columnar_as_request(arrays, index) | {
                        "id": f"c{number}-{round_number}"
                    }
                    reply = mine.solve(request)
                    got = np.array([[*arm["force"], *arm["torque"]] for arm in reply["arms"]])
                    if reply.get("id") != request["id"] or np.abs(got - expected).max() > 1e-9:
                        failures.append(f"client {number}: JSON reply not its own: {reply}")
        except Exception as exc:  # noqa: BLE001 — any failure in a thread is reported below
            failures.append(f"client {number}: {exc!r}")

    threads = [threading.Thread(target=work, args=(number,)) for number in range(8)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join(240)
    assert failures == [] and not any(thread.is_alive() for thread in threads)


def load_state_batch(k: int, seed: int = 6) -> dict[str, np.ndarray]:
    """A columnar batch whose h comes from the load state (eq. 6) instead of required_wrench."""
    rng = np.random.default_rng(seed)
    arrays = columnar_batch(k, 2, True, seed=seed)
    del arrays["required_wrench"]
    quaternions = rng.normal(size=(k, 4))
    arrays.update(
        mass=rng.uniform(1.0, 20.0, k),
        inertia=np.stack([np.diag(rng.uniform(0.1, 1.0, 3)) for _ in range(k)]),
        orientation=quaternions / np.linalg.norm(quaternions, axis=1, keepdims=True),
        com_acceleration=rng.normal(size=(k, 3)),
        angular_velocity=rng.normal(size=(k, 3)),
        angular_acceleration=rng.normal(size=(k, 3)),
        task_wrench=rng.normal(size=(k, 6)),
        gravity=np.array([0.0, 0.0, -1.62]),
    )
    return arrays


def test_load_state_columns_give_the_json_required_wrench(client: Client) -> None:
    """h from the load state is the one a JSON request with the same load gets (bit for bit:
    the same kernel computes it), and the wrenches are the oracle's for that h."""
    arrays = load_state_batch(40)
    answer = client.solve_columnar(arrays, timeout=COLUMNAR_TIMEOUT)
    assert np.all(answer["status"] == STATUS_OPTIMAL)
    for index in range(0, 40, 3):
        request = {
            "load": {
                "mass": float(arrays["mass"][index]),
                "inertia": arrays["inertia"][index].tolist(),
                "pose": {"orientation": arrays["orientation"][index].tolist()},
                "twist": {"angular": arrays["angular_velocity"][index].tolist()},
                "acceleration": {
                    "linear": arrays["com_acceleration"][index].tolist(),
                    "angular": arrays["angular_acceleration"][index].tolist(),
                },
            },
            "gravity": arrays["gravity"].tolist(),
            "task_wrench": {
                "force": arrays["task_wrench"][index, :3].tolist(),
                "torque": arrays["task_wrench"][index, 3:].tolist(),
            },
            "arms": [{"name": "a", "grapple": {"position": [0.5, 0.0, 0.0]}}],
        }
        reply = client.solve(request)
        h = np.array([*reply["required_wrench"]["force"], *reply["required_wrench"]["torque"]])
        given = {name: arrays[name] for name in ("grapple_positions", "com", "cost_diagonal")}
        expected = oracle_wrenches({**given, "required_wrench": np.tile(h, (40, 1))}, index)
        scale = max(1.0, float(np.abs(expected).max()))
        assert np.abs(answer["wrenches"][index] - expected).max() <= AGREEMENT * scale


@pytest.mark.parametrize(
    ("change", "name", "words"),
    [
        (_poke("mass", (4,), -1.0), "mass", "problem 4: mass must be > 0"),
        (_poke("angular_velocity", (3, 1), np.nan), "angular_velocity", "problem 3"),
        (_poke("orientation", (2, 0), 3.0), "orientation", "problem 2"),
        (_poke("inertia", (5, 0, 0), -2.0), "inertia", "problem 5"),
        (_set("inertia", np.ones((40, 3))), "inertia", "shape"),
        (_set("required_wrench", np.zeros((40, 6))), "mass", "not both"),
        (lambda arrays: arrays.pop("mass"), "mass", "mass"),
    ],
)
def test_bad_load_state_arrays_are_named(
    client: Client, change: Callable[[dict[str, np.ndarray]], None], name: str, words: str
) -> None:
    arrays = load_state_batch(40)
    change(arrays)
    with pytest.raises(InvalidRequest) as caught:
        client.solve_columnar(arrays, timeout=COLUMNAR_TIMEOUT)
    assert caught.value.path == "/" + name
    assert words in caught.value.message


def decompose_batch(k: int, n: int = 3, seed: int = 8) -> dict[str, np.ndarray]:
    """A columnar decompose batch: geometry and costs, measured and nominal wrenches."""
    rng = np.random.default_rng(seed)
    arrays = columnar_batch(k, n, True, seed=seed)
    del arrays["required_wrench"]
    arrays["measured"] = rng.normal(size=(k, n, 6)) * 10
    arrays["nominal"] = rng.normal(size=(k, n, 6))
    return arrays


def _wrench_rows(items: list[dict[str, Any]], part: str) -> np.ndarray:
    return np.array([[*item[part]["force"], *item[part]["torque"]] for item in items])


def test_columnar_decompose_equals_the_json_decompose(client: Client) -> None:
    """The physical split of each problem is the JSON decompose's for the same problem, and the
    counter-active part moves nothing: B·φ⁻ = 0 (its net wrench is the measured one's)."""
    arrays = decompose_batch(30)
    answer = client.decompose_columnar(arrays, timeout=COLUMNAR_TIMEOUT)
    assert answer["coactive"].shape == (30, 3, 6) and answer["net_wrench"].shape == (30, 6)
    for index in range(0, 30, 4):
        request = columnar_as_request({**arrays, "required_wrench": np.zeros((30, 6))}, index)
        del request["required_wrench"]
        for name in ("measured", "nominal"):
            request[name] = [
                {"name": f"arm{i}", "force": w[:3].tolist(), "torque": w[3:].tolist()}
                for i, w in enumerate(arrays[name][index])
            ]
        reply = client.decompose(request)
        scale = max(1.0, float(np.abs(arrays["measured"][index]).max()))
        for part in ("coactive", "counteractive"):
            got = answer[part][index]
            assert np.abs(got - _wrench_rows(reply["arms"], part)).max() <= AGREEMENT * scale
        net = reply["net_wrench"]
        expected_net = np.array([*net["force"], *net["torque"]])
        assert np.abs(answer["net_wrench"][index] - expected_net).max() <= AGREEMENT * scale
    total = answer["coactive"] + answer["counteractive"]
    assert np.abs(total - arrays["measured"]).max() <= AGREEMENT * 10


@pytest.mark.parametrize(
    ("change", "name", "words"),
    [
        (_set("measured", np.zeros((30, 3, 5))), "measured", "shape"),
        (_set("nominal", np.zeros((30, 2, 6))), "nominal", "shape"),
        (_poke("measured", (6, 1, 2), np.nan), "measured", "problem 6"),
        (lambda arrays: arrays.pop("measured"), "measured", "missing"),
        (_set("required_wrench", np.zeros((30, 6))), "required_wrench", "unknown"),
        (_poke("cost_diagonal", (2, 0, 0), 0.0), "cost_diagonal", "> 0"),
    ],
)
def test_bad_decompose_arrays_are_named(
    client: Client, change: Callable[[dict[str, np.ndarray]], None], name: str, words: str
) -> None:
    arrays = decompose_batch(30)
    change(arrays)
    with pytest.raises(InvalidRequest) as caught:
        client.decompose_columnar(arrays, timeout=COLUMNAR_TIMEOUT)
    assert caught.value.path == "/" + name
    assert words in caught.value.message


def _locked_kib(pid: int) -> int:
    """VmLck of process `pid` [KiB] (Linux)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmLck:"):
            return int(line.split()[1])
    raise AssertionError("no VmLck line")


CLIENT_PROCESS = """
import sys
import numpy as np
from allocsvc.client import Client
from allocsvc_bench.problems import columnar_arrays
with Client([sys.argv[1]]) as client:
    answer = client.solve_columnar(columnar_arrays(100_000, 2, seed=1), timeout=120.0)
    assert (answer["status"] == 0).all()
"""


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="reads /proc (Linux)")
def test_a_client_process_leaves_at_most_its_small_pool_locked_in_the_service(
    start_service: Callable[..., RunningService],
) -> None:
    """Zenoh 1.x keeps a sender's whole shared-memory pool mapped and locked in the receiver
    after the sender exits, so each client process that sent a large columnar request through
    shared memory costs a long-running service its pool: the client's pool is kept at
    `CLIENT_POOL_BYTES` (not the service's 256 MiB), and the service's growth per client process
    stays within it (plus Zenoh's 1.25 MiB of metadata per process)."""
    import subprocess
    import sys

    from allocsvc.transport import CLIENT_POOL_BYTES, DEFAULT_POOL_BYTES

    assert CLIENT_POOL_BYTES <= DEFAULT_POOL_BYTES // 4
    service = start_service()
    run = [sys.executable, "-c", CLIENT_PROCESS, service.endpoint]
    subprocess.run(run, check=True, env=subprocess_env(), timeout=300)  # the service's own pool
    before = _locked_kib(service.process.pid)
    for _ in range(2):
        subprocess.run(run, check=True, env=subprocess_env(), timeout=300)
    grown_kib = _locked_kib(service.process.pid) - before
    assert grown_kib <= 2 * (CLIENT_POOL_BYTES // 1024 + 2048), grown_kib
