"""The reliability tests use the live-service fixtures of `tests/conftest.py` (`start_service`,
`service`, `client`), the instances `tests/service/conftest.py`'s `RunningService` runs."""
