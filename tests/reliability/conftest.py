"""The live-service fixtures of `tests/service/conftest.py`, shared with the reliability tests."""

from __future__ import annotations

from ..service.conftest import client, service, start_service

__all__ = ["client", "service", "start_service"]
