"""Hypothesis strategies for hostile input: numbers at and past every edge, wrong types, text
mutated byte by byte and JSON documents with one node replaced.

Shared by test_fuzz_inputs.py (mission files, areas, bathymetry) and test_fuzz_missions.py
(.waypoints, .plan, .geojson).
"""

from __future__ import annotations

import json
import math
from typing import Any

from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

#: Settings of every fuzz test: deterministic (CI sees the same examples every run), no deadline
#: (the bound is the harness's), no example database.
FUZZ = settings(
    derandomize=True,
    deadline=None,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


def fuzz(examples: int) -> settings:
    """:data:`FUZZ` with a bounded number of examples."""
    return settings(FUZZ, max_examples=examples)


#: Numbers that broke, or could break, a reader: the ends of the float and int64 ranges,
#: subnormals, NaN, infinities and integers past any float.
EDGE_NUMBERS: list[float | int] = [
    0,
    -1,
    -0.0,
    5e-324,
    1e-308,
    1e-9,
    0.5,
    1e9,
    1e308,
    -1e308,
    math.inf,
    -math.inf,
    math.nan,
    2**31,
    2**53 + 1,
    2**63 - 1,
    2**63,
    -(2**63),
    10**30,
    10**400,
]

hostile_numbers = st.one_of(
    st.sampled_from(EDGE_NUMBERS),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(2**70), max_value=2**70),
)

hostile_scalars = st.one_of(
    hostile_numbers,
    st.booleans(),
    st.text(max_size=6),
    st.sampled_from(["", "auto", "nan", "inf", "1e999", "EPSG:4326", "\0", "é"]),
)

hostile_values = st.one_of(
    hostile_scalars,
    st.lists(hostile_numbers, max_size=3),
    st.lists(st.lists(hostile_numbers, min_size=2, max_size=2), max_size=3),
    st.just({}),
)

#: Tokens a careless edit or a wrong tool leaves in a text file.
HOSTILE_TOKENS = [
    "nan",
    "NaN",
    "inf",
    "-inf",
    "Infinity",
    "1e999",
    "-1",
    "1" * 5000,
    "0x1F",
    "true",
    "null",
    "",
    " ",
    "\t",
    "\n",
    ",",
    "[",
    "]",
    "{",
    "}",
    '"',
    "\\",
    "=",
    "#",
    "\0",
    "\ufeff",
    "é",
    "\u202e",
    "<",
    ">",
    "((",
    "[" * 200,
]


@st.composite
def mutated_text(draw: st.DrawFn, text: str, *, max_edits: int = 3) -> str:
    """``text`` with a few edits: spans deleted, tokens inserted or substituted, a line duplicated,
    digits changed, the end cut off."""
    for _ in range(draw(st.integers(1, max_edits))):
        if not text:
            text = draw(st.sampled_from(HOSTILE_TOKENS))
            continue
        at = draw(st.integers(0, len(text) - 1))
        op = draw(st.sampled_from(["delete", "insert", "replace", "digit", "duplicate", "truncate"]))
        if op == "delete":
            text = text[:at] + text[at + draw(st.integers(1, 20)) :]
        elif op == "insert":
            text = text[:at] + draw(st.sampled_from(HOSTILE_TOKENS)) + text[at:]
        elif op == "replace":
            end = at + draw(st.integers(1, 12))
            text = text[:at] + draw(st.sampled_from(HOSTILE_TOKENS)) + text[end:]
        elif op == "digit":
            digits = [i for i, c in enumerate(text) if c.isdigit()]
            if digits:
                i = digits[draw(st.integers(0, len(digits) - 1))]
                text = text[:i] + draw(st.sampled_from("0123456789-.e")) + text[i + 1 :]
        elif op == "duplicate":
            lines = text.splitlines(keepends=True)
            k = draw(st.integers(0, len(lines) - 1))
            lines.insert(k, lines[k] * draw(st.integers(1, 3)))
            text = "".join(lines)
        else:
            text = text[:at]
    return text


#: JSON values put in place of a node of a JSON document.
HOSTILE_JSON = st.one_of(
    st.sampled_from(
        [None, True, False, 0, -1, 1.5, 1e308, 10**30, "", "x", [], {}, [[]], [None], {"type": "Polygon"}]
    ),
    st.sampled_from([math.nan, math.inf, -math.inf]),
    hostile_numbers,
)


def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    out = [prefix]
    if isinstance(node, dict):
        for key, value in node.items():
            out += _paths(value, (*prefix, key))
    elif isinstance(node, list):
        for index, value in enumerate(node):
            out += _paths(value, (*prefix, index))
    return out


def _replace(node: Any, path: tuple[Any, ...], value: Any, *, delete: bool = False) -> Any:
    if not path:
        return value
    head, rest = path[0], path[1:]
    if isinstance(node, dict):
        copy = dict(node)
        if delete and not rest:
            copy.pop(head, None)
        else:
            copy[head] = _replace(node[head], rest, value, delete=delete)
        return copy
    copy_list = list(node)
    if delete and not rest:
        copy_list.pop(head)
    else:
        copy_list[head] = _replace(node[head], rest, value, delete=delete)
    return copy_list


@st.composite
def mutated_json(draw: st.DrawFn, doc: Any, *, max_edits: int = 2) -> str:
    """The JSON text of ``doc`` with a node or two replaced by a hostile value or deleted (NaN and
    Infinity are written as Python's json writes them, which JSON does not allow)."""
    for _ in range(draw(st.integers(1, max_edits))):
        paths = _paths(doc)
        path = paths[draw(st.integers(0, len(paths) - 1))]
        if path and draw(st.booleans()) and draw(st.booleans()):
            doc = _replace(doc, path, None, delete=True)
        else:
            doc = _replace(doc, path, draw(HOSTILE_JSON))
    return json.dumps(doc)
