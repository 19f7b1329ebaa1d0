"""Parameter resolution: defaults, unknown names, bounds, and the batch axis.

A diagram gives each block a value per parameter, either one value for every scenario or
(through ``--batch``) one value per scenario. The runtime stores them as arrays with a
leading batch axis and hands blocks a namedtuple of those arrays. A ``static`` parameter
(``Param(static=True)``) fixes the structure: it has one value for the whole batch.
"""

from __future__ import annotations

import difflib
from typing import Any

import numpy as np

from acsflow.blocks._core import REQUIRED, Block


class ParamError(ValueError):
    """A parameter value that a block cannot take (unknown, missing or out of bounds)."""


def suggest(name: str, choices) -> str:
    """' (did you mean X?)' for the nearest of ``choices``, or ''."""
    # Keys read from YAML may be numbers or booleans: compare their text.
    near = difflib.get_close_matches(str(name), [str(c) for c in choices], n=1, cutoff=0.6)
    return f" (did you mean {near[0]!r}?)" if near else ""


def resolve_params(block: type[Block], given: dict[str, Any]) -> dict[str, Any]:
    """Complete ``given`` with defaults; raise ParamError naming the first bad parameter.

    A value may be a list with one entry per scenario when its key is batched; that is
    handled by :func:`batch_params`, here only single values are checked.
    """
    names = [q.name for q in block.params]
    for key in given:
        if key not in names:
            raise ParamError(f"unknown parameter {key!r} of {block.__name__}{suggest(key, names)}")
    values = {}
    for q in block.params:
        if q.name in given:
            value = given[q.name]
        elif q.default is REQUIRED:
            raise ParamError(f"missing parameter {q.name!r} of {block.__name__}")
        else:
            value = q.default
        problem = q.check(value)
        if problem:
            raise ParamError(f"parameter {q.name!r} of {block.__name__} {problem}")
        values[q.name] = value
    problem = block.check_values(values)
    if problem:
        raise ParamError(f"parameters of {block.__name__}: {problem}")
    return values


def batch_params(block: type[Block], scenarios: list[dict[str, Any]]):
    """Stack per-scenario parameter dicts into the block's ParamTuple of (B, ...) arrays."""
    arrays = {}
    for q in block.params:
        stacked = q.stack([q.as_array(s[q.name]) for s in scenarios])
        if stacked is None:
            raise ParamError(
                f"parameter {q.name!r} of {block.__name__} has different shapes across the batch"
            )
        if q.static and any(not np.array_equal(r, stacked[0]) for r in stacked[1:]):
            raise ParamError(f"parameter {q.name!r} of {block.__name__} is static (it fixes "
                             "the structure): one value for every scenario of the batch")
        arrays[q.name] = np.ascontiguousarray(stacked.astype(np.float64))
    return block.ParamTuple(**arrays), arrays
