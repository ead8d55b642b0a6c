"""Mutation testing on demand: mutmut over the numerical modules, against the fast subset.

    python3 -m tests.mutation [MODULE ...] [--tests TEST ...] [--sample N [--seed S]]
                              [--sampler hash|order] [--timeout S] [--max-children N]
                              [--work DIR] [--recheck-survivors]

MODULE is a path or glob under the repository (``allocsvc/kernels/request_rows.py``,
``allocsvc/allocation/limits/*``; the ``allocsvc/`` prefix may be left out); without one, every
module of ``[tool.mutmut] only_mutate`` in pyproject.toml. The run happens in a scratch copy of
this checkout (``--work``, default ``$TMPDIR/allocsvc-mutation``), never in the checkout itself:
mutmut writes a ``mutants/`` tree of rewritten sources beside the code it mutates. A later run
in the same scratch copy re-tests only the functions whose source changed (mutmut keeps each
verdict with a hash of its function), so running module by module adds up.

The tests are the fast subset (``[tool.mutmut] pytest_add_cli_args_test_selection``, also the
``fast`` marker of ``tests/conftest.py``), run with ``ALLOCSVC_NO_NUMBA=1``: numba cannot compile
mutmut's rewritten functions, and the request kernel's interpreted run is the same source.

At the deadline (``--timeout``) the run is stopped; what was checked by then is kept and the
report says how many mutants were not checked. The report: per module the mutants killed,
survived, not covered by any test of the subset, timed out and not checked; the score
killed / (checked − explained equivalents); and every survivor with its diff, marked with the
reason when `tests.mutation_equivalents` explains it as equivalent.

``--recheck-survivors`` tests the survivors again (after tests were added or edited) and keeps
every kill: run it until the report says nothing is left unchecked.

``--sample N`` checks a seeded sample of N of the requested modules' mutants instead of all of
them; the report then covers the sample only. Already-checked sample mutants keep their
verdicts, so a stopped sampled run resumes where it stopped. The sample is the N mutants whose
names hash smallest with the seed (`hash_sample`): each mutant's draw depends on its own name,
so a change that adds or removes k mutants changes at most 2k members. Scratch copies sampled
before that rule existed keep the old one (`order_sample`, ``random.Random(seed).sample`` over
the sorted names, which any change redraws), so that their recorded runs go on with the same
sample; ``--sampler`` chooses for a scratch copy, which then keeps the choice.
"""

from __future__ import annotations

import argparse
import fnmatch
import hashlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from collections import Counter
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path

from .mutation_equivalents import EQUIVALENT, EQUIVALENT_FUNCTIONS, EQUIVALENT_PATTERNS

ROOT = Path(__file__).resolve().parents[1]
LOG_NAME = "mutmut.log"
STOP_GRACE_SECONDS = 60.0
"""After the deadline, how long mutmut may take to stop its workers and save, before SIGKILL."""

KILLED = frozenset({"killed", "timeout", "segfault", "crashed", "caught by type check"})
"""Verdicts that mean a test noticed the mutant (a timeout or a crash is noticed too)."""
CRASHED = "crashed"
"""The verdict of a test run killed by a signal mutmut does not name (SIGABRT from glibc's heap
checks, SIGBUS): mutmut calls it "suspicious", but the mutant was noticed."""
NOT_RUN = frozenset({"not checked", "check was interrupted by user", "skipped"})
SURVIVED = frozenset({"survived", "no tests", "suspicious"})
"""Verdicts that count as survivors (no test noticed the mutant)."""


@dataclass
class ModuleReport:
    """The verdicts of one mutated module."""

    path: str
    verdicts: Counter[str] = field(default_factory=Counter)
    survivors: list[str] = field(default_factory=list)
    verdicts_by_name: dict[str, str] = field(default_factory=dict)


def mutmut_config() -> dict[str, object]:
    """The ``[tool.mutmut]`` table of this checkout's pyproject.toml."""
    data = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    config: dict[str, object] = data["tool"]["mutmut"]
    return config


def module_patterns(modules: list[str]) -> list[str]:
    """The only_mutate globs of the requested modules (the ``allocsvc/`` prefix optional)."""
    if not modules:
        default = mutmut_config()["only_mutate"]
        assert isinstance(default, list)
        return [str(pattern) for pattern in default]
    return [m if m.startswith("allocsvc/") else f"allocsvc/{m}" for m in modules]


def checkout_files() -> list[str]:
    """The files of this checkout as git sees them: tracked and untracked, not ignored."""
    listed = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "-z"],
        cwd=ROOT,
        capture_output=True,
        check=True,
    ).stdout.decode()
    return [name for name in listed.split("\0") if name and (ROOT / name).is_file()]


def sync_scratch_copy(scratch: Path) -> list[str]:
    """Copy the checkout into `scratch`, only the files that differ (mtimes kept, so mutmut
    regenerates only changed modules); remove files the checkout no longer has. Returns the
    files copied (paths relative to the checkout)."""
    wanted = set(checkout_files())
    copied: list[str] = []
    for name in sorted(wanted):
        source, target = ROOT / name, scratch / name
        if target.is_file() and target.read_bytes() == source.read_bytes():
            continue
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(source, target)
        copied.append(name)
    for target in scratch.rglob("*"):
        relative = target.relative_to(scratch).as_posix()
        kept = {"mutants", LOG_NAME, MODULES_RECORD, SAMPLER_RECORD}  # the copy's own state
        if relative.split("/")[0] in kept or not target.is_file():
            continue
        if relative not in wanted and "__pycache__" not in relative:
            target.unlink()
    return copied


def write_mutmut_config(scratch: Path, patterns: list[str], tests: list[str] | None) -> None:
    """Point the scratch copy's ``[tool.mutmut]`` at the requested modules (and tests)."""
    pyproject = scratch / "pyproject.toml"
    text = pyproject.read_text(encoding="utf-8")
    settings = {"only_mutate": patterns}
    if tests:
        settings["pytest_add_cli_args_test_selection"] = tests
    for key, value in settings.items():
        text, count = re.subn(
            rf"^{key} = \[[^\]]*\]", f"{key} = {json.dumps(value)}", text, flags=re.M
        )
        assert count == 1, f"pyproject.toml: [tool.mutmut] needs exactly one `{key} = [...]`"
    pyproject.write_text(text, encoding="utf-8")


MODULES_RECORD = ".mutation-modules.json"
"""In a scratch copy: the module globs its mutants/ tree was last generated for."""


def forget_other_modules(scratch: Path, patterns: list[str]) -> list[str]:
    """Make a scratch copy last used for other modules fit for `patterns`.

    mutmut maps each test to the mutated functions it calls while it collects coverage
    ("stats") and keeps that map; a module that was not mutated then has no entry, so its
    mutants would be tried against none of the tests that reach it (false survivors). And it
    regenerates a module's mutants only when the source is newer than its copy under mutants/,
    which an unmutated copy usually is. So when the globs take in a module they did not: its
    copy under mutants/ is removed (mutmut generates it) and the stats are dropped (mutmut
    collects them afresh; verdicts of other modules are kept). Returns the removed copies."""
    record = scratch / MODULES_RECORD
    previous = json.loads(record.read_text(encoding="utf-8")) if record.is_file() else None
    removed: list[str] = []
    mutants = scratch / "mutants"
    if previous != patterns and mutants.is_dir():
        for path in sorted(mutants.rglob("*.py")):
            relative = path.relative_to(mutants).as_posix()
            new = any(fnmatch.fnmatch(relative, p) for p in patterns)
            old = any(fnmatch.fnmatch(relative, p) for p in previous or [])
            if new and not old:
                for companion in (path, path.with_name(path.name + ".meta")):
                    companion.unlink(missing_ok=True)
                removed.append(relative)
        if removed:
            (mutants / "mutmut-stats.json").unlink(missing_ok=True)
    record.write_text(json.dumps(patterns), encoding="utf-8")
    return removed


def forget_stale_coverage(scratch: Path, copied: list[str], patterns: list[str]) -> bool:
    """Drop mutmut's stats when a mutated module's source was copied in changed.

    mutmut keeps which tests reach which function, and which function calls which, from the
    run that collected its stats; later runs update the functions' hashes but not that map, so
    a function added since (or called from a new place) is tried against none of the tests that
    reach it: its mutants come out as false survivors. Dropped, the stats are collected afresh
    by the next ``mutmut run`` (a few minutes); the verdicts of unchanged functions are kept.
    Returns True if they were dropped."""
    stats = scratch / "mutants" / "mutmut-stats.json"
    changed = [name for name in copied if any(fnmatch.fnmatch(name, p) for p in patterns)]
    if changed and stats.is_file():
        stats.unlink()
        return True
    return False


def mutmut_environment(scratch: Path) -> dict[str, str]:
    """The environment mutmut runs in: the scratch copy's sources, kernels interpreted."""
    env = {
        key: value
        for key, value in os.environ.items()
        if key not in {"PYTHONPATH", "MUTANT_UNDER_TEST"}
    }
    # mutmut imports from scratch/mutants; the benchmarks and the compliance client from here.
    env["PYTHONPATH"] = os.pathsep.join(
        str(scratch / "mutants" / sub) for sub in ("benchmarks", "clients/compliance")
    )
    env["ALLOCSVC_NO_NUMBA"] = "1"
    env["ALLOCSVC_HYPOTHESIS_PROFILE"] = "mutation"
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    return env


GENERATE_MUTANTS = """
from os import makedirs
from mutmut.__main__ import copy_also_copy_files, create_mutants, store_lines_covered_by_tests
from mutmut.configuration import config, get_mutants_dir
from mutmut.mutation.trampoline import set_mutant_under_test
from mutmut.utils.file_utils import copy_src_dir, setup_source_paths
set_mutant_under_test("mutant_generation")
config()
makedirs(get_mutants_dir(), exist_ok=True)
copy_src_dir()
copy_also_copy_files()
setup_source_paths()
store_lines_covered_by_tests()
create_mutants(2)
"""
"""The first step of ``mutmut run`` alone: write the mutants and their ``.meta`` files."""


def generate_mutants(scratch: Path, log: Path) -> None:
    """Write the mutants of the configured modules without testing any (to sample from)."""
    with log.open("w", encoding="utf-8") as out:
        subprocess.run(
            [sys.executable, "-c", GENERATE_MUTANTS], cwd=scratch, env=mutmut_environment(scratch),
            stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL, check=True,
        )  # fmt: skip


def hash_sample(names: Iterable[str], size: int, seed: int) -> list[str]:
    """The `size` names (all of them when there are fewer) whose SHA-256 of ``f"{seed}:{name}"``
    is smallest, sorted. Whether a name is drawn depends on its own hash and the sample's
    threshold only: adding one name changes at most two members (it enters, the last leaves),
    and the order the names come in does not matter."""
    ranked = sorted(set(names), key=lambda name: hashlib.sha256(f"{seed}:{name}".encode()).digest())
    return sorted(ranked[:size])


def order_sample(names: Iterable[str], size: int, seed: int) -> list[str]:
    """``random.Random(seed).sample`` of `size` of the sorted names (all when there are fewer),
    sorted: the draw of the runs recorded before `hash_sample`. Any name added or removed
    shifts the positions after it, so a small change to the code redraws most of the sample."""
    ordered = sorted(set(names))
    return sorted(random.Random(seed).sample(ordered, min(size, len(ordered))))


SAMPLERS = {"hash": hash_sample, "order": order_sample}
SAMPLER_RECORD = ".mutation-sampler"
"""In a scratch copy: the name of the `SAMPLERS` entry its samples are drawn with."""


def sampler_of(scratch: Path, requested: str | None) -> str:
    """The sampler of `scratch`: `requested` if given, else the one recorded there, else
    ``order`` for a copy that holds mutants from before the record (its recorded runs drew so)
    and ``hash`` for a new one. The choice is recorded."""
    record = scratch / SAMPLER_RECORD
    if requested is not None:
        chosen = requested
    elif record.is_file():
        chosen = record.read_text(encoding="utf-8").strip()
    else:
        chosen = "order" if (scratch / "mutants").is_dir() else "hash"
    assert chosen in SAMPLERS, f"{record}: unknown sampler {chosen!r}"
    if scratch.is_dir():
        record.write_text(chosen, encoding="utf-8")
    return chosen


def sample_mutants(
    scratch: Path, patterns: list[str], size: int, seed: int, sampler: str = "hash"
) -> list[str]:
    """A seeded sample of `size` mutant names of the modules matching `patterns` (all of them
    when there are fewer), drawn by `SAMPLERS[sampler]`: the same names for the same code,
    size and seed."""
    names = [
        name for report in collect_reports(scratch, patterns) for name in report.verdicts_by_name
    ]
    return SAMPLERS[sampler](names, size, seed)


def run_mutmut(
    scratch: Path, max_children: int, timeout_s: float, log: Path, names: list[str] | None = None
) -> bool:
    """``mutmut run`` in `scratch` (over `names` only, if given) until done or the deadline;
    True if it finished."""
    env = mutmut_environment(scratch)
    command = [sys.executable, "-m", "mutmut", "run", "--max-children", str(max_children)]
    command += names or []
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        # A shell starts background jobs with SIGINT ignored, and mutmut would inherit that:
        # with a handler here, mutmut starts with the default, so the deadline can stop it.
        signal.signal(signal.SIGINT, signal.default_int_handler)
    with log.open("w", encoding="utf-8") as out:
        process = subprocess.Popen(
            command, cwd=scratch, env=env, stdout=out, stderr=subprocess.STDOUT,
            stdin=subprocess.DEVNULL, start_new_session=True,
        )  # fmt: skip
        try:
            process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGINT)  # mutmut stops its workers and saves
            try:
                process.wait(STOP_GRACE_SECONDS)
            except subprocess.TimeoutExpired:
                os.killpg(process.pid, signal.SIGKILL)
                process.wait()
            return False
    return process.returncode == 0


def collect_reports(
    scratch: Path, patterns: list[str], only: set[str] | None = None
) -> list[ModuleReport]:
    """The verdicts recorded in the ``.meta`` files of the requested modules (of the mutants
    named in `only`, if given)."""
    from mutmut.stats import status_by_exit_code

    reports = []
    for meta in sorted((scratch / "mutants").rglob("*.py.meta")):
        path = meta.relative_to(scratch / "mutants").as_posix().removesuffix(".meta")
        if not any(fnmatch.fnmatch(path, pattern) for pattern in patterns):
            continue
        data = json.loads(meta.read_text(encoding="utf-8"))
        report = ModuleReport(path)
        for name, code in sorted(data["exit_code_by_key"].items()):
            if only is not None and name not in only:
                continue
            verdict = verdict_of(code, status_by_exit_code[code])
            report.verdicts_by_name[name] = verdict
            report.verdicts[verdict] += 1
            if verdict in SURVIVED:
                report.survivors.append(name)
        reports.append(report)
    return reports


def verdict_of(code: int | None, mutmut_verdict: str) -> str:
    """The verdict of a mutant whose test run ended with `code`: mutmut's, except that a run
    killed by any signal (a negative code) is `CRASHED`, a kill."""
    if code is not None and code < 0 and mutmut_verdict not in KILLED:
        return CRASHED
    return mutmut_verdict


def reopen_survivors(scratch: Path, patterns: list[str], only: set[str] | None) -> int:
    """Mark the survivors (of `only`, if given) of the requested modules unchecked in their
    ``.meta`` files, so that the next run tests them again; return how many.

    mutmut itself re-opens survivors only for a new test file, and re-opens every verdict of
    the functions an edited test file covers; a sampled run hands mutmut only its unchecked
    mutants, so after a test change a complete sample would otherwise not be run at all."""
    from mutmut.stats import status_by_exit_code

    reopened = 0
    for meta in sorted((scratch / "mutants").rglob("*.py.meta")):
        path = meta.relative_to(scratch / "mutants").as_posix().removesuffix(".meta")
        if not any(fnmatch.fnmatch(path, pattern) for pattern in patterns):
            continue
        data = json.loads(meta.read_text(encoding="utf-8"))
        codes = data["exit_code_by_key"]
        for name, code in codes.items():
            verdict = verdict_of(code, status_by_exit_code[code])
            if (only is None or name in only) and verdict in SURVIVED:
                codes[name] = None
                reopened += 1
        meta.write_text(json.dumps(data), encoding="utf-8")
    return reopened


def survivor_diffs(scratch: Path, names: list[str]) -> dict[str, str]:
    """`mutmut show`'s diff of each named mutant, in one process."""
    if not names:
        return {}
    script = (
        "import json, sys\n"
        "from mutmut.mutation.diff_apply import get_diff_for_mutant\n"
        "def diff(name):\n"
        "    try:\n"
        "        return get_diff_for_mutant(name)\n"
        "    except Exception as error:  # a meta file mutmut is writing right now\n"
        "        return f'(no diff: {error!r})'\n"
        "print(json.dumps({name: diff(name) for name in json.load(sys.stdin)}))\n"
    )
    shown = subprocess.run(
        [sys.executable, "-c", script],
        cwd=scratch,
        input=json.dumps(names),
        capture_output=True,
        text=True,
        check=True,
    )
    diffs: dict[str, str] = json.loads(shown.stdout)
    return diffs


def mutated_lines(diff: str) -> str:
    """The ``+`` lines of a diff, stripped and joined: what an explanation is checked against."""
    lines = diff.splitlines()
    return " | ".join(
        line[1:].strip() for line in lines if line.startswith("+") and not line.startswith("+++")
    )


def print_report(reports: list[ModuleReport], diffs: dict[str, str], finished: bool) -> float:
    """Print the score and the survivors; return the score [%]."""
    total: Counter[str] = Counter()
    equivalent = 0
    unexplained: list[str] = []
    for report in reports:
        total.update(report.verdicts)
        checked = sum(n for verdict, n in report.verdicts.items() if verdict not in NOT_RUN)
        killed = sum(report.verdicts[v] for v in KILLED)
        print(
            f"{report.path}: {checked} checked of {sum(report.verdicts.values())}, "
            f"{killed} killed, {report.verdicts['survived']} survived, "
            f"{report.verdicts['no tests']} without a test, "
            f"{report.verdicts['not checked']} not checked"
        )
        for name in report.survivors:
            plus = mutated_lines(diffs.get(name, ""))
            function = EQUIVALENT_FUNCTIONS.get(name.rsplit("__mutmut_", 1)[0])
            explained = (
                (plus, function)
                if function is not None
                else EQUIVALENT.get(name)
                or next(
                    (
                        (plus, why)
                        for pattern, why in EQUIVALENT_PATTERNS
                        if re.match(pattern, plus)
                    ),
                    None,
                )
            )
            if explained is not None and explained[0] == plus:
                equivalent += 1
                print(f"  equivalent {name}: {explained[1]}")
            else:
                stale = " (stale explanation)" if explained is not None else ""
                unexplained.append(name)
                print(f"  SURVIVED{stale} {name}")
                for line in diffs.get(name, "").splitlines()[2:]:
                    print(f"      {line}")
    checked = sum(n for verdict, n in total.items() if verdict not in NOT_RUN)
    killed = sum(total[v] for v in KILLED)
    denominator = checked - equivalent
    state = "complete" if finished and not total["not checked"] else "PARTIAL"
    score = 100.0 * killed / denominator if denominator else float("nan")
    print(
        f"\n{state}: {checked} mutants checked, {total['not checked']} not checked; "
        f"{killed} killed, {equivalent} equivalent (explained), {len(unexplained)} unexplained "
        f"survivors; score {killed}/{denominator} = {score:.1f} % of the non-equivalent mutants"
    )
    return score


TOLERANCE_PINS = (
    "tests/properties/test_tolerances.py",
    "tests/robots/test_robot_tolerance_pins.py",
)
"""The tests that pin the tolerances (`--tolerances` runs them with each value moved)."""
UNPINNED = frozenset({"CLOSED_FORM_SCALE_TOLERANCE", "REFINEMENT_STEPS"})
"""A bound the tests themselves assert with (a looser one cannot fail a test), and a count."""


def tolerance_variants(source: str) -> list[tuple[str, str]]:
    """(label, changed source) for every tolerance of allocsvc/tolerances.py × 10 and ÷ 10: a
    scalar alone, a per-solver table all entries at once."""
    variants = []
    lines = source.splitlines(keepends=True)
    table: str | None = None
    tables: dict[str, list[int]] = {}
    for index, line in enumerate(lines):
        scalar = re.match(r"^([A-Z_]+) = ([0-9.e+-]+)\n", line)
        if scalar and scalar.group(1) not in UNPINNED:
            for factor in (10.0, 0.1):
                changed = [*lines]
                changed[index] = f"{scalar.group(1)} = {float(scalar.group(2)) * factor!r}\n"
                variants.append((f"{scalar.group(1)} x {factor:g}", "".join(changed)))
        start = re.match(r"^([A-Z_]+_TOLERANCE): dict\[str, float\] = \{", line)
        if start:
            table = start.group(1)
            tables[table] = []
        elif table and line.startswith("}"):
            table = None
        elif table and re.match(r'^    "\w+": [0-9.e+-]+,', line):
            tables[table].append(index)
    for name, rows in tables.items():
        for factor in (10.0, 0.1):
            changed = [*lines]
            for index in rows:
                key, value = re.match(r'^    ("\w+"): ([0-9.e+-]+),', lines[index]).groups()  # type: ignore[union-attr]
                changed[index] = (
                    f"    {key}: {float(value) * factor!r},{lines[index].split(',', 1)[1]}"
                )
            variants.append((f"{name} (every entry) x {factor:g}", "".join(changed)))
    return variants


def run_tolerance_pins(scratch: Path) -> int:
    """Run the pins with each tolerance moved 10× either way; each must fail. Returns how many
    moved tolerances the pins did not notice."""
    path = scratch / "allocsvc" / "tolerances.py"
    original = path.read_text(encoding="utf-8")
    env = {**os.environ, "PYTHONPATH": str(scratch), "ALLOCSVC_NO_NUMBA": "1"}
    command = [
        sys.executable,
        "-m",
        "pytest",
        "-q",
        "-x",
        "-p",
        "no:cacheprovider",
        *TOLERANCE_PINS,
    ]

    def pins_pass() -> bool:
        done = subprocess.run(command, cwd=scratch, env=env, capture_output=True, check=False)
        return done.returncode == 0

    assert pins_pass(), "the pins must pass at the documented values"
    missed = 0
    try:
        for label, changed in tolerance_variants(original):
            path.write_text(changed, encoding="utf-8")
            caught = not pins_pass()
            missed += not caught
            print(f"  {'caught' if caught else 'NOT CAUGHT'}: {label}", flush=True)
    finally:
        path.write_text(original, encoding="utf-8")
    print(f"{missed} moved tolerance(s) not caught by {', '.join(TOLERANCE_PINS)}")
    return missed


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m tests.mutation", description=__doc__)
    parser.add_argument("modules", nargs="*", help="paths or globs under allocsvc/")
    parser.add_argument("--timeout", type=float, default=1800.0, help="deadline [s]")
    parser.add_argument("--max-children", type=int, default=2, help="parallel mutant workers")
    parser.add_argument(
        "--work",
        type=Path,
        default=Path(tempfile.gettempdir()) / "allocsvc-mutation",
        help="scratch copy of the checkout (reused: verdicts of unchanged functions are kept)",
    )
    parser.add_argument(
        "--tests",
        nargs="+",
        help="a subset of the fast subset to run instead (its score is then a lower bound)",
    )
    parser.add_argument(
        "--sample", type=int, help="check a seeded sample of this many mutants, not all of them"
    )
    parser.add_argument("--seed", type=int, default=0, help="the sample's seed")
    parser.add_argument(
        "--sampler",
        choices=sorted(SAMPLERS),
        help="how the sample is drawn (default: the scratch copy's, hash for a new one)",
    )
    parser.add_argument(
        "--report-only", action="store_true", help="print the last run's verdicts, run nothing"
    )
    parser.add_argument(
        "--recheck-survivors",
        action="store_true",
        help="test the survivors again (after adding or editing tests), keeping the kills",
    )
    parser.add_argument(
        "--tolerances",
        action="store_true",
        help="instead: move each tolerance 10x either way and check that its pin fails",
    )
    args = parser.parse_args(argv)
    patterns = module_patterns(args.modules)
    scratch = args.work.resolve()
    assert not scratch.is_relative_to(ROOT), "--work must be outside the checkout"
    if args.tolerances:
        scratch = scratch / "tolerances"
        scratch.mkdir(parents=True, exist_ok=True)
        sync_scratch_copy(scratch)
        return 1 if run_tolerance_pins(scratch) else 0
    finished = True
    sample: set[str] | None = None
    if not args.report_only:
        scratch.mkdir(parents=True, exist_ok=True)
        copied = sync_scratch_copy(scratch)
        write_mutmut_config(scratch, patterns, args.tests)
        forget_other_modules(scratch, patterns)
        stale = forget_stale_coverage(scratch, copied, patterns)
        again = "; a mutated module changed: its coverage is collected again" if stale else ""
        print(
            f"mutating {', '.join(patterns)} in {scratch} ({len(copied)} files updated{again})",
            flush=True,
        )
    if args.sample is not None:
        # chosen before mutmut writes mutants/: a fresh copy has none yet and draws by hash
        sampler = sampler_of(scratch, args.sampler)
        if not args.report_only:
            generate_mutants(scratch, scratch / LOG_NAME)
        sample = set(sample_mutants(scratch, patterns, args.sample, args.seed, sampler))
        print(f"a sample of {len(sample)} mutants (seed {args.seed}, by {sampler})", flush=True)
    if not args.report_only:
        started = time.monotonic()
        if args.recheck_survivors:
            reopened = reopen_survivors(scratch, patterns, sample)
            print(f"{reopened} survivors to test again", flush=True)
        unchecked = None
        if sample is not None:
            unchecked = [
                name
                for report in collect_reports(scratch, patterns, sample)
                for name, verdict in report.verdicts_by_name.items()
                if verdict in NOT_RUN
            ]
        if unchecked != []:
            finished = run_mutmut(
                scratch, args.max_children, args.timeout, scratch / LOG_NAME, unchecked
            )
        print(f"mutmut ran {time.monotonic() - started:.0f} s; its log: {scratch / LOG_NAME}")
    reports = collect_reports(scratch, patterns, sample)
    if not reports:
        print(f"no mutants recorded for {patterns}: see {scratch / LOG_NAME}")
        return 1
    names = [name for report in reports for name in report.survivors]
    print_report(reports, survivor_diffs(scratch, names), finished)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
