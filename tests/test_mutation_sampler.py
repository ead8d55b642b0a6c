"""How `python3 -m tests.mutation --sample N` draws its sample: by each mutant name's hash, so
that a small change to the code keeps most of the sample, and by the old seeded order for the
scratch copies that were sampled so before (their recorded runs go on with the same sample);
and when a scratch copy's test coverage map is dropped so that mutmut collects it again."""

from __future__ import annotations

import hashlib
import random
from pathlib import Path

import pytest

from tests.mutation import (
    SAMPLER_RECORD,
    forget_stale_coverage,
    hash_sample,
    order_sample,
    sampler_of,
    sync_scratch_copy,
)


def names_of(functions: dict[str, int]) -> list[str]:
    """mutmut's names: ``module.x_function__mutmut_N`` for N = 1 … count per function."""
    return [
        f"allocsvc.m.x_{function}__mutmut_{n}"
        for function, count in functions.items()
        for n in range(1, count + 1)
    ]


FUNCTIONS = {f"f{index}": 5 + (7 * index) % 23 for index in range(40)}
NAMES = names_of(FUNCTIONS)


def smallest_hashes(names: list[str], size: int, seed: int) -> set[str]:
    """The oracle: the names whose hash, read as a 256-bit integer, is among the `size` least."""
    value = {name: int(hashlib.sha256(f"{seed}:{name}".encode()).hexdigest(), 16) for name in names}
    return set(sorted(names, key=value.__getitem__)[:size])


@pytest.mark.parametrize("seed", [0, 19])
def test_the_sample_is_the_names_of_the_smallest_hashes_whatever_their_order(seed: int) -> None:
    shuffled = [*NAMES]
    random.Random(seed).shuffle(shuffled)
    sample = hash_sample(NAMES, 60, seed)
    assert sample == sorted(sample) and len(sample) == 60
    assert set(sample) == smallest_hashes(NAMES, 60, seed)
    assert hash_sample(shuffled, 60, seed) == sample
    assert hash_sample(NAMES, 60, seed) == sample
    assert hash_sample(NAMES, 10 * len(NAMES), seed) == sorted(NAMES)


def test_other_seeds_draw_other_samples() -> None:
    assert hash_sample(NAMES, 60, 19) != hash_sample(NAMES, 60, 20)


def test_one_mutant_more_or_less_changes_at_most_two_members() -> None:
    """Each of 30 names added alone, and each of 30 sample members removed alone: the sample
    gains the new name and loses its last member, or stays; it loses the removed member and
    takes the next one."""
    sample = set(hash_sample(NAMES, 60, 19))
    changed = 0
    for index in range(30):
        grown = set(hash_sample([*NAMES, f"allocsvc.m.x_new{index}__mutmut_1"], 60, 19))
        assert len(grown ^ sample) in (0, 2)
        changed += grown != sample
    assert changed < 30  # most new names fall outside a sample of 60 of some 600
    for removed in sorted(sample)[:30]:
        shrunk = set(hash_sample([n for n in NAMES if n != removed], 60, 19))
        assert len(shrunk ^ sample) == 2 and removed not in shrunk


def test_a_function_whose_mutants_are_renumbered_keeps_the_rest_of_the_sample() -> None:
    """One function gains three mutants (mutmut numbers them anew): the members drawn from the
    other functions all stay, and at most as many leave as the function's names changed."""
    edited = {**FUNCTIONS, "f3": FUNCTIONS["f3"] + 3}
    before = set(hash_sample(NAMES, 60, 19))
    after = set(hash_sample(names_of(edited), 60, 19))
    others = {name for name in before if "x_f3__" not in name}
    kept = others & after
    assert len(others) - len(kept) <= 3
    assert len(before ^ after) <= 2 * (FUNCTIONS["f3"] + 3)


def test_the_old_order_draws_as_the_recorded_runs_did() -> None:
    """`order_sample` is random.Random(seed).sample over the sorted names; adding one name
    early in the order redraws most of it (why the hash draw replaced it)."""
    expected = sorted(random.Random(19).sample(sorted(NAMES), 60))
    assert order_sample(reversed(NAMES), 60, 19) == expected
    grown = order_sample(["allocsvc.a.x_first__mutmut_1", *NAMES], 60, 19)
    assert len(set(grown) & set(expected)) < 30


def test_a_scratch_copy_keeps_the_sampler_it_started_with(tmp_path: Path) -> None:
    fresh = tmp_path / "fresh"
    fresh.mkdir()
    assert sampler_of(fresh, None) == "hash"
    assert (fresh / SAMPLER_RECORD).read_text(encoding="utf-8") == "hash"
    (fresh / "mutants").mkdir()
    assert sampler_of(fresh, None) == "hash"
    older = tmp_path / "older"
    (older / "mutants").mkdir(parents=True)
    assert sampler_of(older, None) == "order"
    assert sampler_of(older, None) == "order"
    assert sampler_of(older, "hash") == "hash"
    assert sampler_of(older, None) == "hash"
    assert sampler_of(tmp_path / "absent", None) == "hash"
    assert not (tmp_path / "absent").exists()


def test_updating_a_scratch_copy_keeps_its_sampler(tmp_path: Path) -> None:
    """The checkout copied in again (every run does so first): files the checkout lacks are
    removed, the sampler's record is not."""
    scratch = tmp_path / "scratch"
    scratch.mkdir()
    (scratch / "stale.txt").write_text("not in the checkout", encoding="utf-8")
    assert sampler_of(scratch, None) == "hash"
    (scratch / "mutants").mkdir()  # sampled since: without the record it would read as older
    sync_scratch_copy(scratch)
    assert not (scratch / "stale.txt").exists()
    assert (scratch / "pyproject.toml").is_file()
    assert sampler_of(scratch, None) == "hash"


def test_a_changed_mutated_module_drops_the_coverage_map(tmp_path: Path) -> None:
    """mutmut's map of tests to functions is dropped (collected again) when a module of the
    group was copied in changed, and kept when only other files were."""
    stats = tmp_path / "mutants" / "mutmut-stats.json"
    stats.parent.mkdir()
    stats.write_text("{}", encoding="utf-8")
    patterns = ["allocsvc/allocation/limits/*"]
    assert not forget_stale_coverage(tmp_path, ["tests/limits/test_x.py", "docs/a.md"], patterns)
    assert stats.is_file()
    assert forget_stale_coverage(tmp_path, ["allocsvc/allocation/limits/row_program.py"], patterns)
    assert not stats.exists()
    assert not forget_stale_coverage(tmp_path, ["allocsvc/allocation/limits/a.py"], patterns)
