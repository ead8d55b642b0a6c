"""allocsvc — optimal force distribution for robots with multiple cooperating arms.

Bruhm's closed-form optimal distribution (eq. 19b / 24b), cross-checked against QP solvers,
served over Zenoh with a JSON contract (`schemas/`), a CLI for batches, and this library.

Importing `allocsvc` or `allocsvc.core` loads neither zenoh nor the CLI libraries.
"""

from __future__ import annotations

from typing import Any

from .version import __version__

__all__ = ["Client", "__version__"]


def __getattr__(name: str) -> Any:
    # The client imports zenoh; load it only when asked for.
    if name == "Client":
        from .client import Client

        return Client
    raise AttributeError(name)
