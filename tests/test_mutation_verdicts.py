"""`tests.mutation` reads mutmut's exit codes: a test run killed by a signal is a kill."""

from __future__ import annotations

import json
import signal
from pathlib import Path

from tests import mutation


def test_a_run_killed_by_any_signal_counts_as_killed_and_is_not_reopened(tmp_path: Path) -> None:
    meta = tmp_path / "mutants" / "allocsvc" / "m.py.meta"
    meta.parent.mkdir(parents=True)
    codes = {
        "allocsvc.m.x_f__mutmut_1": 0,  # the tests passed
        "allocsvc.m.x_f__mutmut_2": 1,  # a test failed
        "allocsvc.m.x_f__mutmut_3": -signal.SIGABRT,  # glibc's heap check aborted
        "allocsvc.m.x_f__mutmut_4": -signal.SIGBUS,
        "allocsvc.m.x_f__mutmut_5": -signal.SIGSEGV,
        "allocsvc.m.x_f__mutmut_6": None,
    }
    meta.write_text(json.dumps({"exit_code_by_key": codes}), encoding="utf-8")
    (report,) = mutation.collect_reports(tmp_path, ["allocsvc/*"])
    assert report.verdicts_by_name == {
        "allocsvc.m.x_f__mutmut_1": "survived",
        "allocsvc.m.x_f__mutmut_2": "killed",
        "allocsvc.m.x_f__mutmut_3": "crashed",
        "allocsvc.m.x_f__mutmut_4": "crashed",
        "allocsvc.m.x_f__mutmut_5": "segfault",
        "allocsvc.m.x_f__mutmut_6": "not checked",
    }
    assert report.survivors == ["allocsvc.m.x_f__mutmut_1"]
    assert {"crashed", "segfault", "killed"} <= mutation.KILLED
    assert mutation.reopen_survivors(tmp_path, ["allocsvc/*"], None) == 1
    reopened = json.loads(meta.read_text(encoding="utf-8"))["exit_code_by_key"]
    assert reopened == {**codes, "allocsvc.m.x_f__mutmut_1": None}
