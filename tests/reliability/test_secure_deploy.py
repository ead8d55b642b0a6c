"""The hardened deployment of ``deploy/secure/``: TLS, user/password authentication, access control.

A real ``allocsvc serve --config deploy/secure/service.json5`` (paths pointed at a temporary
directory, certificates made by ``deploy/secure/make-certs.sh`` at test time) on a loopback TLS
port. The test proves that:

- an ``operator`` client with the password and the CA, over TLS, is served (solve, info,
  liveliness) — through `allocsvc.Client` given ``deploy/secure/client.json5``;
- a client without credentials, with a wrong password, without the CA, or speaking plain TCP is
  refused at connection time (`ServiceUnavailable` "cannot connect");
- the ACL separates authenticated users: a ``monitor`` gets ``info`` but no ``solve``;
- no authenticated session can answer in the service's name: a queryable an operator declares on
  ``allocsvc/solve`` never receives another client's query (the ACL denies remote
  ``declare_queryable`` under ``allocsvc/**``);
- the config refuses to start on a plain TCP endpoint (``transport.link.protocols``).
"""

from __future__ import annotations

import json
import subprocess
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import zenoh

from allocsvc.client import Client, ServiceUnavailable

from ..service.conftest import REPO, RunningService, free_port, run_cli

SECURE = REPO / "deploy" / "secure"
PLACEHOLDER_DIR = "/etc/allocsvc/secure"
USERS = {"operator": "op-pw-8d1e", "monitor": "mon-pw-27c4"}

REQUEST = {
    "id": "secure-1",
    "load": {"mass": 3.0, "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]},
    "arms": [
        {"name": "a", "grapple": {"position": [0.2, 0, 0]}},
        {"name": "b", "grapple": {"position": [-0.2, 0, 0]}},
    ],
}


@pytest.fixture(scope="module")
def secrets(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A directory with the CA, the service's certificate and key, users.txt, both configs."""
    directory = tmp_path_factory.mktemp("secure")
    subprocess.run(
        ["sh", str(SECURE / "make-certs.sh"), str(directory), "localhost", "127.0.0.1"],
        check=True,
        capture_output=True,
        timeout=60,
    )
    users = directory / "users.txt"
    users.write_text("".join(f"{user}:{password}\n" for user, password in USERS.items()))
    users.chmod(0o600)
    for name in ("service.json5", "client.json5"):
        text = (SECURE / name).read_text().replace(PLACEHOLDER_DIR, str(directory))
        (directory / name).write_text(text)
    return directory


@pytest.fixture(scope="module")
def secure_service(
    start_service: Callable[..., RunningService], secrets: Path
) -> Iterator[RunningService]:
    """The hardened instance, on a free loopback TLS port."""
    yield start_service("--config", str(secrets / "service.json5"), protocol="tls")


def client_config(
    secrets: Path, user: str | None = "operator", password: str | None = None, ca: bool = True
) -> zenoh.Config:
    """``client.json5`` with `user`/`password` (None: no credentials) and with or without CA."""
    config = zenoh.Config.from_file(str(secrets / "client.json5"))
    credentials = {"user": user, "password": password or USERS.get(user or "", "")}
    config.insert_json5("transport/auth/usrpwd", json.dumps(credentials if user else {}))
    if not ca:
        config.insert_json5("transport/link/tls/root_ca_certificate", "null")
    return config


def connect(service: RunningService, config: zenoh.Config, endpoint: str | None = None) -> Client:
    """A `Client` of `service` on `config`, with a single quick connection attempt."""
    return Client([endpoint or service.endpoint], config=config, timeout=5.0, connect_retries=0)


def test_operator_with_credentials_is_served(secure_service: RunningService, secrets: Path) -> None:
    with connect(secure_service, client_config(secrets)) as client:
        reply = client.solve(REQUEST)
        assert reply["id"] == "secure-1" and reply["status"] == "optimal"
        assert client.info()["instance_id"] == secure_service.instance_id
        assert client.alive() == [secure_service.instance_id]


@pytest.mark.parametrize(
    ("user", "password", "ca"),
    [
        (None, None, True),
        ("operator", "wrong", True),
        ("intruder", "x", True),
        ("operator", None, False),
    ],
    ids=["no-credentials", "wrong-password", "unknown-user", "no-ca"],
)
def test_without_credentials_is_refused(
    secure_service: RunningService,
    secrets: Path,
    user: str | None,
    password: str | None,
    ca: bool,
) -> None:
    with pytest.raises(ServiceUnavailable, match="cannot connect"):
        connect(secure_service, client_config(secrets, user, password, ca))


def test_plain_tcp_is_refused(secure_service: RunningService) -> None:
    plain = zenoh.Config()
    plain.insert_json5("transport/auth/usrpwd", json.dumps(dict(user="operator", password="x")))
    endpoint = f"tcp/127.0.0.1:{secure_service.port}"
    with pytest.raises(ServiceUnavailable, match="cannot connect"):
        connect(secure_service, plain, endpoint)


def test_monitor_gets_info_not_solve(secure_service: RunningService, secrets: Path) -> None:
    with connect(secure_service, client_config(secrets, "monitor")) as client:
        assert client.info()["limits"]["max_arms"] > 0
        with pytest.raises(ServiceUnavailable, match="no allocsvc service answers allocsvc/solve"):
            client.solve(REQUEST)


def raw_session(service: RunningService, config: zenoh.Config) -> zenoh.Session:
    """A plain Zenoh session on `config`, connected to `service` (no allocsvc code)."""
    config.insert_json5("connect/endpoints", json.dumps([service.endpoint]))
    return zenoh.open(config)


def test_no_session_can_answer_in_the_service_name(
    secure_service: RunningService, secrets: Path
) -> None:
    impostor_queries: list[str] = []

    def answer(query: zenoh.Query) -> None:
        impostor_queries.append(str(query.key_expr))
        query.reply(query.key_expr, b'{"id": "secure-1", "status": "optimal", "arms": []}')

    with raw_session(secure_service, client_config(secrets)) as impostor:
        queryable = impostor.declare_queryable("allocsvc/solve", answer)
        try:
            with raw_session(secure_service, client_config(secrets)) as victim:
                replies = list(
                    victim.get("allocsvc/solve", payload=json.dumps(REQUEST).encode(), timeout=5.0)
                )
        finally:
            queryable.undeclare()
    assert impostor_queries == []
    assert len(replies) == 1 and replies[0].ok is not None
    assert "cost" in json.loads(replies[0].ok.payload.to_bytes())  # the real service's answer


def test_secure_config_refuses_plain_tcp_listen(secrets: Path) -> None:
    result = run_cli(
        "serve",
        "--config",
        str(secrets / "service.json5"),
        "--listen",
        f"tcp/127.0.0.1:{free_port()}",
        timeout=120.0,
    )
    assert result.returncode == 1
    assert b"allocsvc: error:" in result.stderr and b"Unsupported protocol: tcp" in result.stderr
