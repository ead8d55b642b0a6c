"""The helpers a kernel module lists in ``CALLED`` are compiled once and called
(`allocsvc.kernels.programs._is_stage`); the rest of its ``HELPERS`` are inlined."""

from __future__ import annotations

from allocsvc.kernels import programs, request_bytes


def test_the_plain_pass_calls_exactly_the_helpers_it_lists_and_inlines_the_readers() -> None:
    assert set(request_bytes.CALLED) < set(request_bytes.HELPERS)  # a typo would inline it
    called = {name for name in request_bytes.HELPERS
              if programs._is_stage(getattr(request_bytes, name))}  # fmt: skip
    assert called == set(request_bytes.CALLED)
    assert {"read_int32", "read_number", "read_numbers", "read_key"}.isdisjoint(called)


def test_a_module_without_called_inlines_every_helper_that_is_no_entry() -> None:
    from allocsvc.kernels import program_rows

    assert not hasattr(program_rows, "CALLED")
    stages = {name for name in program_rows.HELPERS
              if programs._is_stage(getattr(program_rows, name))}  # fmt: skip
    assert stages == set(program_rows.HELPERS) & set(program_rows.ENTRIES)
