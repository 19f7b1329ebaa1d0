"""Units with algebra (pint): parse, compare and combine the units on wires.

Blocks declare units as strings (blocks/ imports no runtime). A port's ``unit`` is:

* a unit, ``"rad/s"``, ``"N*m"``, ``"1"``: parsed by pint, so ``V/(rad/s)`` equals
  ``V*s/rad``; a string pint does not know (``"samples"``) is compared as written;
* None: any unit (an input accepts whatever drives it; an output's is unknown, unchecked);
* ``"like:<input>"``: an output carries that input's unit; an input must carry it (the
  Sum's ``b`` must be in ``a``'s unit: rad + rad/s is an error);
* ``"of:<expr>"`` (outputs): a product/quotient of the block's inputs, parameters and
  literal units, ``"of:u*k"`` (Gain), ``"of:a*b"`` (Product), ``"of:u*s"`` (Integrator),
  ``"of:u/s"`` (DiscreteDerivative);
* ``"given:<param>"`` (outputs): the unit that parameter is given in, any when a plain
  number (Constant: ``value: "8 V"`` is in V, ``value: 8`` in any unit).

A parameter's declared unit may be relative to the inputs too, ``"like:u"`` (Saturation's
limits) or ``"of:u*s"`` (Integrator's x0): a plain number is then in that unit, a quantity
(``--set rl.upper='3 V'``) is checked against it once the input's unit is known and
converted (``'3000 mV'`` on a V input is 3.0), an error naming the parameter otherwise.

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
import sys
from typing import Any

NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class UnitError(ValueError):
    """A parameter quantity that does not fit its parameter (one line)."""


@functools.cache
def registry():
    """pint's default definitions with the radian as the base unit of an [angle].

    pint is imported without dask (:func:`_import_pint`), and the parse of the definitions
    (0.15 s of a run's start) is kept in the cache (:func:`_parsed_definitions`)."""
    pint = _import_pint()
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
    parser = ureg._def_parser
    for definition in parser.iter_parsed_project(_parsed_definitions(parser, lines, pint)):
        ureg._helper_dispatch_adder(definition)  # what ureg.load_definitions(lines) does
    ureg.formatter.default_sort_func = None  # units in the order written: V*s, N*m
    return ureg


def _import_pint():
    """``import pint`` with dask hidden: pint.compat imports dask.base whenever dask is
    installed (0.13 s), and no quantity here is a dask array. dask itself stays importable
    (``--executor dask``): only pint's check sees it missing."""
    if "pint" in sys.modules or "dask" in sys.modules:
        import pint

        return pint
    sys.modules["dask"] = None  # importlib.util.find_spec("dask") -> None
    try:
        import pint
    finally:
        if sys.modules.get("dask", 0) is None:
            del sys.modules["dask"]
    return pint


def _parsed_definitions(parser, lines: list[str], pint):
    """pint's parse of ``lines``, kept as a pickle in the cache directory under the hash of
    the text, pint's and Python's versions (written atomically: another process reads a
    whole file or none); parsed again when missing or unreadable."""
    import hashlib
    import pickle

    from acsflow.runtime.cachedir import cache_root
    from acsflow.runtime.results import atomic_write

    text = "\n".join(lines)
    key = hashlib.sha256(f"{pint.__version__}|{sys.version}|{text}".encode()).hexdigest()[:16]
    path = os.path.join(cache_root(), "units", f"definitions-{key}.pickle")
    try:
        with open(path, "rb") as fh:
            return pickle.load(fh)
    except Exception:  # noqa: BLE001 - missing, unreadable or stale: parse again
        pass
    project = parser.parse_string(text)
    try:
        atomic_write(path, lambda fh: pickle.dump(project, fh, protocol=pickle.HIGHEST_PROTOCOL))
    except OSError:
        pass  # a read-only cache: parse every time
    return project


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
    """The names in an ``of:`` or ``given:`` declaration (inputs, parameters, units)."""
    if spec is None or not spec.startswith(("of:", "given:")):
        return []
    return NAME.findall(spec.partition(":")[2])


def relative(spec: str | None) -> bool:
    """Is a parameter's declared unit relative to the block's inputs (like:, of:)?"""
    return spec is not None and spec.startswith(("like:", "of:"))


def output_unit(spec: str | None, inputs: dict[str, str | None],
                params: dict[str, str], block=None) -> str | None:
    """The unit an output (or relative parameter) declaration gives, from the input units
    (every input of the block, None where unknown) and the parameter units given (None
    when one it needs is unknown). With ``block``, a name in an ``of:`` expression that is
    neither an input nor a parameter of it is a literal unit (``of:u*s``)."""
    if spec is None:
        return None
    if spec.startswith("like:"):
        return inputs.get(spec[5:])
    if spec.startswith("given:"):
        return params.get(spec[6:])
    if not spec.startswith("of:"):
        return spec
    names = {q.name for q in block.params} if block is not None else None
    expr = spec[3:].replace(" ", "")
    unit = registry().dimensionless
    op = "*"
    for token in re.split(r"([*/])", expr):
        if token in ("*", "/"):
            op = token
            continue
        if token in inputs:
            given = inputs[token]
        elif token in params or names is None or token in names:
            given = params.get(token, "1")
        else:
            given = token
        u = parse(given)
        if u is None or isinstance(u, str):
            return None
        unit = unit * u if op == "*" else unit / u
    return text(unit)


def free_params(block) -> set[str]:
    """Parameters whose unit is what they are given (named in an ``of:`` or ``given:``
    output, or declared relative to the inputs: checked once those are known)."""
    names = {p.name for p in block.params}
    return ({n for o in block.outputs for n in expression_names(o.unit) if n in names}
            | {p.name for p in block.params if relative(p.unit)})


def relative_factors(block, inputs: dict[str, str | None], params: dict[str, str]
                     ) -> tuple[dict[str, float], dict[str, str]]:
    """For the parameters declared relative to the inputs (``like:u``, ``of:u*s``) and
    given as quantities: (factor into the unit they must be in, by parameter; one-line
    complaints, by parameter). A plain number, or an input of unknown unit, needs none."""
    factors, bad = {}, {}
    for q in block.params:
        if not relative(q.unit) or q.name not in params:
            continue
        want = output_unit(q.unit, inputs, {}, block)
        given = params[q.name]
        if want is None or same(given, want):
            continue
        ug, uw = parse(given), parse(want)
        f = None if isinstance(ug, str) or isinstance(uw, str) else _factor(ug, uw)
        if f is None:
            ref = q.unit.partition(":")[2]
            bad[q.name] = (f"parameter {q.name!r}: {given} is not in the unit of "
                           f"{ref} ({want})")
        else:
            factors[q.name] = f
    return factors, bad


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
