"""A bare Zenoh echo queryable: the baseline every service row is measured against.

``python -m allocsvc_bench.echo --listen tcp/127.0.0.1:PORT [--key benchecho/**]`` replies to
each query with its own payload, through the same session configuration as the service
(`allocsvc.service.build_config`), and prints ``allocsvc-echo: serving`` on stderr when ready.
It is a callback queryable, so zenoh-python serves it on one Python thread of its own — as the
service's default (inline) design serves each of its queryables — and does nothing else: the
leanest Python queryable there is.
"""

from __future__ import annotations

import argparse
import signal
import sys
import threading
from typing import Any

ECHO_KEY = "benchecho/**"


def main(listen: list[str], key: str = ECHO_KEY) -> int:
    """Serve until SIGINT/SIGTERM; returns the exit code."""
    import zenoh

    from allocsvc.service import build_config, open_session

    stop = threading.Event()
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    session = open_session(build_config(listen=listen))
    encoding = zenoh.Encoding.APPLICATION_JSON  # made once, as the service does

    def on_query(query: Any) -> None:
        with query:
            payload = query.payload
            query.reply(query.key_expr, payload.to_bytes() if payload else b"", encoding=encoding)

    queryable = session.declare_queryable(key, on_query, complete=True)
    sys.stderr.write(f"allocsvc-echo: serving {key} on {', '.join(listen)}\n")
    sys.stderr.flush()
    stop.wait()
    queryable.undeclare()
    session.close()
    return 0


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--listen", action="append", required=True)
    parser.add_argument("--key", default=ECHO_KEY)
    arguments = parser.parse_args()
    sys.exit(main(arguments.listen, arguments.key))
