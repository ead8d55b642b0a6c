"""The command line's default Zenoh endpoint, and ``ALLOCSVC_ENDPOINT`` that replaces it.

``serve`` and ``demo`` listen on it and ``query`` and ``info`` connect to it when no
``--listen`` / ``--connect`` is given (``serve --config FILE`` listens where the file says).
Setting ``ALLOCSVC_ENDPOINT=tcp/127.0.0.1:7500`` moves all four at once, e.g. to run the
README's commands beside another service that holds port 7447.
"""

from __future__ import annotations

import os

ENDPOINT_VARIABLE = "ALLOCSVC_ENDPOINT"
"""Environment variable naming the default endpoint of ``serve``, ``demo``, ``query``, ``info``."""

BUILT_IN_ENDPOINT = "tcp/127.0.0.1:7447"
"""The default endpoint when ``ALLOCSVC_ENDPOINT`` is unset or empty: loopback, Zenoh's port."""

DEFAULT_HELP = f"default ${ENDPOINT_VARIABLE}, else {BUILT_IN_ENDPOINT}"
"""How ``--help`` states the default."""


def default_endpoints() -> list[str]:
    """``[$ALLOCSVC_ENDPOINT]`` when it is set and not blank, else ``[BUILT_IN_ENDPOINT]``."""
    value = os.environ.get(ENDPOINT_VARIABLE, "").strip()
    return [value or BUILT_IN_ENDPOINT]
