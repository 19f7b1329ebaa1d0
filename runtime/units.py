"""Units with algebra (pint): parse, compare and combine the units on wires.

Blocks declare units as strings (blocks/ imports no runtime). A port's ``unit`` is:

* a unit, ``"rad/s"``, ``"N*m"``, ``"1"``: parsed by pint, so ``V/(rad/s)`` equals
  ``V*s/rad``; a string pint does not know (``"samples"``) is compared as written;
* None: any unit (an input accepts whatever drives it; an output's is unknown, unchecked);
* ``"like:<input>"``: an output carries that input's unit; an input must carry it (the
  Sum's ``b`` must be in ``a``'s unit: rad + rad/s is an error);
* ``"of:<expr>"`` (outputs): a product/quotient of the block's inputs and parameters,
  ``"of:u*k"`` (Gain), ``"of:a*b"`` (Product).

A parameter value may carry a unit as a quantity string, ``k: "-1320 V*s/rad"``: a
parameter named in an ``of:`` expression takes the unit it is given (a plain number is
unitless, 1), so a Gain with k in V/rad turns rad into V; any other parameter is
converted into its declared unit (``omega0: "250 rpm"`` -> 26.18 rad/s).

Angles are a dimension here ([R]: pint's default makes the radian dimensionless; an angle
fed where a unitless value is expected would then pass), and two units agree only when
they convert with factor 1 (rad and deg do not: no wire converts).
"""

from __future__ import annotations

import functools
import math
import os
import re
from typing import Any

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class UnitError(ValueError):
    """A parameter quantity that does not fit its parameter (one line)."""


@functools.cache
def registry():
    """pint's default definitions with the radian as the base unit of an [angle]."""
    import pint

    folder = os.path.dirname(pint.__file__)

    def read(name):
        with open(os.path.join(folder, name), encoding="utf-8") as fh:
            return fh.read().splitlines()

    lines = []
    for line in read("default_en.txt"):
        if line.startswith("@import"):
            lines += read(line.split()[1])
        elif line.startswith("radian = [] = rad"):
            lines.append("radian = [angle] = rad")
        else:
            lines.append(line)
    ureg = pint.UnitRegistry(None)
    ureg.load_definitions(lines)
    return ureg


@functools.cache
def parse(text: str | None):
    """A pint Unit, or the text itself when pint does not know it, or None (any)."""
    if text is None:
        return None
    try:
        return registry().parse_units(str(text).strip() or "1")
    except Exception:  # noqa: BLE001 - any unit pint cannot read is kept as text
        return str(text).strip()


def _factor(a, b) -> float | None:
    """How many ``b`` one ``a`` is, None when they are of different dimensions."""
    ureg = registry()
    qa = ureg.Quantity(1.0, a)
    if qa.dimensionality != ureg.Quantity(1.0, b).dimensionality:
        return None
    return float(qa.to(b).magnitude)


def same(a: str | None, b: str | None) -> bool:
    """Do units ``a`` and ``b`` agree (None agrees with anything)?"""
    if a is None or b is None:
        return True
    ua, ub = parse(a), parse(b)
    if isinstance(ua, str) or isinstance(ub, str):
        return str(ua) == str(ub)
    f = _factor(ua, ub)
    return f is not None and math.isclose(f, 1.0, rel_tol=1e-12)


def text(unit) -> str:
    """A pint Unit as short text (``V*s/rad``; ``1`` for dimensionless)."""
    if unit.dimensionless and _factor(unit, registry().dimensionless) == 1.0:
        return "1"
    return format(unit, "~C").replace("**", "^")


def expression_names(spec: str | None) -> list[str]:
    """The names in an ``of:`` declaration (inputs and parameters)."""
    if spec is None or not spec.startswith("of:"):
        return []
    return NAME.findall(spec[3:])


def output_unit(spec: str | None, inputs: dict[str, str | None],
                params: dict[str, str]) -> str | None:
    """The unit an output declaration gives, from the input units (every input of the
    block, None where unknown) and the parameter units (None when one it needs is
    unknown)."""
    if spec is None:
        return None
    if spec.startswith("like:"):
        return inputs.get(spec[5:])
    if not spec.startswith("of:"):
        return spec
    expr = spec[3:].replace(" ", "")
    unit = registry().dimensionless
    op = "*"
    for token in re.split(r"([*/])", expr):
        if token in ("*", "/"):
            op = token
            continue
        given = inputs[token] if token in inputs else params.get(token, "1")
        u = parse(given)
        if u is None or isinstance(u, str):
            return None
        unit = unit * u if op == "*" else unit / u
    return text(unit)


def free_params(block) -> set[str]:
    """Parameters whose unit is what they are given (named in an ``of:`` output)."""
    names = {p.name for p in block.params}
    return {n for o in block.outputs for n in expression_names(o.unit) if n in names}


def split_quantities(block, values: dict[str, Any]) -> tuple[dict[str, Any], dict[str, str],
                                                              dict[str, str]]:
    """Quantity strings among ``values`` -> (plain values, parameter units, complaints by
    parameter). Non-quantity strings are left for the parameter checks to refuse."""
    declared = {p.name: p for p in block.params}
    free = free_params(block)
    out, units, bad = dict(values), {}, {}
    for name, value in values.items():
        if name not in declared or not isinstance(value, str):
            continue
        try:
            q = registry().Quantity(value)
        except Exception:  # noqa: BLE001 - not a quantity: the parameter check says so
            continue
        if not isinstance(q.magnitude, int | float):
            continue
        unit = parse(declared[name].unit)
        if name in free:
            out[name], units[name] = float(q.magnitude), text(q.units)
        elif not isinstance(unit, str) and (f := _factor(q.units, unit)) is not None:
            out[name] = float(q.magnitude) * f
        else:
            bad[name] = (f"parameter {name!r}: {value!r} is not in its unit "
                         f"{declared[name].unit}")
    return out, units, bad
