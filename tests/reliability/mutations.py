"""Malformed and mutated requests, shared by the fuzz tests: seeded, plain `random`.

Structure-aware mutations start from the shared vectors (`schemas/vectors/`) and replace,
delete, wrap, repeat or add fields; `json_value` draws arbitrary JSON with extreme numbers.
Each function takes a `random.Random`, so a seed gives the same payloads on every run.

Plain `random` rather than hypothesis strategies: the fuzz tests want many payloads, not
shrinking (a failing payload is reported whole), and hypothesis' engine cost far more a drawn
request than the codec's answer to it — most of each fuzz test's time — where these functions
cost next to nothing.
"""

from __future__ import annotations

import random
import struct
from typing import Any

from allocsvc.codec.operations import OPERATIONS

from ..vector_cases import load_cases

SEEDS = [
    c
    for c in load_cases()
    if "request" in c.case
    and isinstance(c.case["request"], dict)
    and "reply" in c.case["expect"]
    and c.key in OPERATIONS
]
"""Vector cases whose request is a valid object: the starting points of mutations."""

SPECIAL_FLOATS = (0.0, -0.0, 1e-308, 5e-324, 1e308, -1e308, 1e-12, 1e12)
"""Numbers at the edges of float64: zero of both signs, the smallest normal and subnormal, the
largest magnitudes, and scales far from the vectors' own."""

TEXT_ALPHABET = (
    "abcxyzAZ019 _-./~:{}[]\"'\\\t\n\r\x00\x1f\x7féπ€\u200b\u2028\U0001f600"
    "forcetorquearmsloadnamemass"
)
"""Characters of drawn strings: letters and digits, JSON's and JSON Pointer's special
characters, control characters, non-ASCII (two-, three- and four-byte UTF-8), and the letters
of field names, so drawn keys sometimes resemble real ones."""

MAX_WIDTH = 6
"""Entries of a drawn list or object, at most."""


def finite_float(rng: random.Random) -> float:
    """A finite float: an edge value, a random bit pattern (any exponent, subnormals too), a
    magnitude 10^±308, or a small number."""
    kind = rng.randrange(4)
    if kind == 0:
        return rng.choice(SPECIAL_FLOATS)
    if kind == 1:
        while True:
            value: float = struct.unpack("<d", rng.randbytes(8))[0]
            if value - value == 0.0:  # finite: inf - inf and nan - nan are nan
                return value
    if kind == 2:
        return rng.choice((-1.0, 1.0)) * 10.0 ** rng.uniform(-308.0, 308.0)
    return rng.uniform(-1000.0, 1000.0)


def text(rng: random.Random, max_size: int) -> str:
    return "".join(rng.choice(TEXT_ALPHABET) for _ in range(rng.randint(0, max_size)))


def scalar(rng: random.Random) -> Any:
    """null, a boolean, an integer up to ±2⁷⁰ (beyond int64), a finite float, or a short string."""
    kind = rng.randrange(6)
    if kind == 0:
        return None
    if kind == 1:
        return rng.random() < 0.5
    if kind == 2:
        return rng.randint(-(2**70), 2**70) if rng.random() < 0.5 else rng.randint(-10, 10)
    if kind in (3, 4):
        return finite_float(rng)
    return text(rng, 8)


def json_value(rng: random.Random, max_leaves: int = 20) -> Any:
    """Arbitrary JSON: scalars nested in lists and objects of up to `MAX_WIDTH` entries, with
    at most `max_leaves` scalars in all."""
    budget = rng.randint(1, max_leaves)

    def node() -> Any:
        nonlocal budget
        if budget <= 1 or rng.random() < 0.4:
            budget -= 1
            return scalar(rng)
        width = rng.randint(0, MAX_WIDTH)
        if rng.random() < 0.5:
            return [node() for _ in range(width) if budget > 0]
        return {text(rng, 6): node() for _ in range(width) if budget > 0}

    return node()


def _paths(value: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(value, dict):
        for key, child in value.items():
            out.extend(_paths(child, (*prefix, key)))
    elif isinstance(value, list):
        for index, child in enumerate(value):
            out.extend(_paths(child, (*prefix, index)))
    return out


def _replace(value: Any, path: tuple[Any, ...], new: Any) -> Any:
    if not path:
        return new
    copy = list(value) if isinstance(value, list) else dict(value)
    copy[path[0]] = _replace(value[path[0]], path[1:], new)
    return copy


def _delete(value: Any, path: tuple[Any, ...]) -> Any:
    if len(path) == 1:
        copy = list(value) if isinstance(value, list) else dict(value)
        del copy[path[0]]
        return copy
    copy = list(value) if isinstance(value, list) else dict(value)
    copy[path[0]] = _delete(value[path[0]], path[1:])
    return copy


def _node(value: Any, path: tuple[Any, ...]) -> Any:
    for part in path:
        value = value[part]
    return value


def mutated_request(rng: random.Random) -> tuple[str, Any]:
    """(operation, request): a shared vector's request after 1–3 mutations, each at a random
    node — replaced by arbitrary JSON, deleted, given an extra field, wrapped in a list, or (a
    list) repeated 2–40 times."""
    case = rng.choice(SEEDS)
    request: Any = case.case["request"]
    for _ in range(rng.randint(1, 3)):
        path = rng.choice(_paths(request))
        action = rng.choice(("replace", "delete", "add_field", "wrap", "grow"))
        if action == "replace":
            request = _replace(request, path, json_value(rng))
        elif action == "delete" and path:
            request = _delete(request, path)
        elif action == "add_field":
            target = _node(request, path)
            if isinstance(target, dict):
                request = _replace(request, path, {**target, text(rng, 5): 1})
        elif action == "wrap":
            request = _replace(request, path, [_node(request, path)])
        elif action == "grow":
            node = _node(request, path)
            if isinstance(node, list) and node:
                request = _replace(request, path, node * rng.randint(2, 40))
    return case.key, request


SCALED_QUANTITIES: dict[str, frozenset[str]] = {
    "mass": frozenset({"mass", "inertia"}),
    "cost": frozenset({"weight", "diagonal", "matrix"}),
    "length": frozenset({"position", "com"}),
    "wrench": frozenset({"force", "torque", "internal_wrench"}),
}
"""Which fields a change of unit rescales: masses (and with them inertias), costs, lengths,
wrenches (given h, task wrenches, measured wrenches, squeezes)."""


def scaled(value: Any, keys: frozenset[str], factor: float, inside: bool = False) -> Any:
    """`value` with every number under one of `keys` multiplied by `factor`."""
    if isinstance(value, dict):
        return {k: scaled(v, keys, factor, inside or k in keys) for k, v in value.items()}
    if isinstance(value, list):
        return [scaled(v, keys, factor, inside) for v in value]
    if inside and isinstance(value, (int, float)) and not isinstance(value, bool):
        return value * factor
    return value


def scaled_request(rng: random.Random) -> tuple[str, Any, str, float]:
    """A valid vector request with masses, costs, lengths or wrenches ×1e±k (k ≤ 12)."""
    case = rng.choice(SEEDS)
    quantity = rng.choice(sorted(SCALED_QUANTITIES))
    factor = 10.0 ** rng.randint(-12, 12)
    request = scaled(case.case["request"], SCALED_QUANTITIES[quantity], factor)
    return case.key, request, quantity, factor
