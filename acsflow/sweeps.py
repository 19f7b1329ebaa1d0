"""Sweeps: ``--batch KEY=V1,V2`` lists (zipped) and ``--grid KEY=V1,V2`` (cartesian product).

Values are YAML (never code): numbers, strings, lists. Items are split at the commas
outside brackets, so list values work: ``--batch 'vbus_faults=[[10,20,4]],[]'`` is two
scenarios. The scenarios are the zipped ``--batch`` lists times the product of the
``--grid`` lists (the last ``--grid`` key varies fastest); ``--set`` applies to all.
"""

from __future__ import annotations

import itertools
import json
import re
from typing import Any

import yaml


class SweepError(ValueError):
    """A bad --set/--batch/--grid item (one line naming the option and the key)."""


def split_items(text: str) -> list[str]:
    """``1,[2,3],x`` -> ``['1', '[2,3]', 'x']``: commas inside brackets/quotes stay."""
    items, depth, quote, start = [], 0, None, 0
    for i, c in enumerate(text):
        if quote:
            quote = None if c == quote else quote
        elif c in "'\"":
            quote = c
        elif c in "[{":
            depth += 1
        elif c in "]}":
            depth -= 1
        elif c == "," and depth == 0:
            items.append(text[start:i])
            start = i + 1
    items.append(text[start:])
    return items


def parse_value(text: str, option: str, key: str, item: str):
    from acsflow.runtime.yamlfile import load_value

    if not text.strip():
        raise SweepError(f"{option} {key}: {item} is empty")
    try:
        return load_value(text)
    except yaml.YAMLError:
        raise SweepError(f"{option} {key}: cannot read {item} {text.strip()!r} "
                         "(values are YAML: numbers, strings, [lists])") from None


def parse_assignment(entry: str, option: str) -> tuple[str, str]:
    key, eq, text = entry.partition("=")
    if not eq or not key.strip():
        raise SweepError(f"{option} {entry!r}: expected key=value")
    return key.strip(), text


def parse_sets(entries, option: str = "--set") -> dict[str, Any]:
    out = {}
    for entry in entries or []:
        key, text = parse_assignment(entry, option)
        out[key] = parse_value(text, option, key, "the value")
    return out


def parse_lists(entries, option: str) -> dict[str, list]:
    """``key=v1,v2,...`` entries -> {key: [values]}; a key given twice is an error."""
    out: dict[str, list] = {}
    for entry in entries or []:
        key, text = parse_assignment(entry, option)
        if key in out:
            raise SweepError(f"{option} {key}: given twice")
        items = split_items(text)
        out[key] = [parse_value(t, option, key, f"item {n} of {len(items)}")
                    for n, t in enumerate(items, 1)]
    return out


def scenarios(common: dict | None = None, batch: dict | None = None,
              grid: dict | None = None) -> list[dict[str, Any]]:
    """One override dict per scenario: ``common`` in all, ``batch`` lists zipped (all of
    one length), times the cartesian product of the ``grid`` lists."""
    common, batch, grid = dict(common or {}), dict(batch or {}), dict(grid or {})
    both = set(batch) & set(grid) | (set(common) & (set(batch) | set(grid)))
    if both:
        raise SweepError(f"{sorted(both)[0]}: given to more than one of --set/--batch/--grid")
    sizes = {k: len(v) for k, v in batch.items()}
    if len(set(sizes.values())) > 1:
        raise SweepError("--batch lists must all have the same length, got "
                         + ", ".join(f"{k}: {n}" for k, n in sizes.items()))
    for k, v in (*batch.items(), *grid.items()):
        if not v:
            raise SweepError(f"{k}: no values")
    n = next(iter(sizes.values()), 1)
    zipped = [{k: v[b] for k, v in batch.items()} for b in range(n)]
    combos = [dict(zip(grid, values, strict=True))
              for values in itertools.product(*grid.values())]
    return [dict(common, **z, **c) for z in zipped for c in combos]


def as_batch_entries(scenario_list: list[dict], keys) -> list[str]:
    """The ``--batch`` entries that give ``scenario_list``'s values of ``keys`` (for a
    manifest: a grid is stored as the zipped lists it expands to)."""
    return [f"{k}=" + ",".join(json.dumps(s.get(k)) for s in scenario_list) for k in keys]


def labels(scenario_list: list[dict], keys) -> list[dict[str, Any]]:
    """Per scenario, its values of the swept ``keys`` (what tells the scenarios apart)."""
    return [{k: s.get(k) for k in keys} for s in scenario_list]


def item_origin(message: str, scenario: dict, lists: dict[str, list[str] | None]) -> str:
    """``message`` with ``(value from --set KEY)`` told as ``(value from --batch KEY, item
    2 of 3)`` when KEY is swept (``lists``: option -> its raw entries) and ``scenario``
    holds that item."""
    def told(match):
        key = match.group(1)
        for option, entries in lists.items():
            try:
                values = parse_lists(entries, option).get(key)
            except SweepError:
                continue
            if values is not None and key in scenario:
                n = next((i for i, v in enumerate(values, 1) if v == scenario[key]), None)
                if n is not None:
                    return f"(value from {option} {key}, item {n} of {len(values)})"
        return match.group(0)

    return re.sub(r"\(value from --set ([^)\s]+)\)", told, message)
