"""Hypothesis strategies for malformed and mutated requests, shared by the fuzz tests.

Structure-aware mutations start from the shared vectors (`schemas/vectors/`) and replace,
delete, wrap, repeat or add fields; `JSON_VALUES` draws arbitrary JSON with extreme numbers.
"""

from __future__ import annotations

from typing import Any

from hypothesis import strategies as st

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

SCALARS = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(2**70), 2**70),
    st.floats(allow_nan=False, allow_infinity=False),
    st.sampled_from([0.0, -0.0, 1e-308, 5e-324, 1e308, -1e308, 1e-12, 1e12]),
    st.text(max_size=8),
)
JSON_VALUES = st.recursive(
    SCALARS,
    lambda children: st.one_of(
        st.lists(children, max_size=6), st.dictionaries(st.text(max_size=6), children, max_size=6)
    ),
    max_leaves=20,
)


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


@st.composite
def mutated_requests(draw: st.DrawFn) -> tuple[str, Any]:
    case = draw(st.sampled_from(SEEDS))
    request: Any = case.case["request"]
    for _ in range(draw(st.integers(1, 3))):
        paths = _paths(request)
        path = draw(st.sampled_from(paths))
        action = draw(st.sampled_from(["replace", "delete", "add_field", "wrap", "grow"]))
        if action == "replace":
            request = _replace(request, path, draw(JSON_VALUES))
        elif action == "delete" and path:
            request = _delete(request, path)
        elif action == "add_field":
            target = request
            for part in path:
                target = target[part]
            if isinstance(target, dict):
                request = _replace(request, path, {**target, draw(st.text(max_size=5)): 1})
        elif action == "wrap":
            node = request
            for part in path:
                node = node[part]
            request = _replace(request, path, [node])
        elif action == "grow":
            node = request
            for part in path:
                node = node[part]
            if isinstance(node, list) and node:
                request = _replace(request, path, node * draw(st.integers(2, 40)))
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


@st.composite
def scaled_requests(draw: st.DrawFn) -> tuple[str, Any, str, float]:
    """A valid vector request with masses, costs, lengths or wrenches ×1e±k (k ≤ 12)."""
    case = draw(st.sampled_from(SEEDS))
    quantity = draw(st.sampled_from(sorted(SCALED_QUANTITIES)))
    factor = 10.0 ** draw(st.integers(-12, 12))
    request = scaled(case.case["request"], SCALED_QUANTITIES[quantity], factor)
    return case.key, request, quantity, factor
