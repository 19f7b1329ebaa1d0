"""Block modules of one's own: a Python file or an installed module that lists ``BLOCKS``.

The contract: a module-level ``BLOCKS`` tuple of :class:`~acsflow.blocks.Block` subclasses;
each is registered under its class name (the ``type:`` of diagram files). Diagram files
name such modules under ``imports:`` (a ``.py`` path relative to the diagram file, or a
dotted module name importable from ``sys.path``); the CLI takes them with ``--blocks``.
Problems are raised as :class:`BlockModuleError`, one line each.

Importing a module runs its code. So a diagram file's ``imports:`` are confined
(``confine_to``): a ``.py`` file must lie under the folder of the file that names it, a
dotted name must be installed (under the Python prefix) or lie under that folder;
anything else is refused unless the user says ``--allow-imports`` (``confine_to=None``).
Modules given with ``--blocks`` are the user's own choice and are not confined.
"""

from __future__ import annotations

import hashlib
import importlib
import importlib.util
import os
import sys
import traceback

from acsflow.blocks._core import Block


class BlockModuleError(Exception):
    """A block module that cannot be used (one line)."""


def _is_path(spec: str, base: str | None = None) -> bool:
    """``spec`` names a file (``x.py``, ``a/b``, or a file that exists: ``d.yaml``)."""
    return (spec.endswith(".py") or os.sep in spec or "/" in spec
            or os.path.isfile(os.path.join(base or os.getcwd(), spec)))


def _inside(path: str, folder: str) -> bool:
    folder = os.path.realpath(folder)
    return os.path.commonpath([os.path.realpath(path), folder]) == folder


def _installed(path: str) -> bool:
    """``path`` is part of the Python installation (stdlib or site-packages)."""
    return any(_inside(path, p) for p in {sys.prefix, sys.base_prefix, sys.exec_prefix})


def module_file(spec: str, base: str | None = None) -> str | None:
    """The file ``spec`` would import, without running any code (None: not found)."""
    if _is_path(spec, base):
        path = os.path.realpath(os.path.join(base or os.getcwd(), spec))
        return path if os.path.isfile(path) else None
    try:  # the top-level package only: finding a submodule would import its parents
        found = importlib.util.find_spec(spec.partition(".")[0])
    except (ImportError, ValueError):
        return None
    if found is None:
        return None
    return found.origin if found.origin not in (None, "built-in", "frozen") else (
        next(iter(found.submodule_search_locations or []), None))


def confinement_problem(spec: str, base: str) -> str | None:
    """Why ``spec`` (named by a diagram file in folder ``base``) may not be imported
    without ``--allow-imports``, or None."""
    path = module_file(spec, base)
    if path is None or _inside(path, base):
        return None  # not found: import_module says so
    if not _is_path(spec, base) and _installed(path):
        return None
    return (f"{spec}: {path} is outside the diagram's folder {base}; importing it would run "
            "its code: give --allow-imports to allow it (or --blocks FILE.py)")


def _where(exc: BaseException) -> str:
    """``file:line`` of the innermost frame of ``exc`` (or of a SyntaxError's text)."""
    if isinstance(exc, SyntaxError) and exc.filename:
        return f"{os.path.basename(exc.filename)}:{exc.lineno}"
    frames = traceback.extract_tb(exc.__traceback__)
    if frames:
        return f"{os.path.basename(frames[-1].filename)}:{frames[-1].lineno}"
    return ""


def import_module(spec: str, base: str | None = None):
    """The module ``spec`` names: a ``.py`` file (relative to ``base``) or a dotted name."""
    if not isinstance(spec, str) or not spec.strip():
        raise BlockModuleError(f"expected a .py file or a module name, got {spec!r}")
    try:
        if _is_path(spec, base):
            path = os.path.realpath(os.path.join(base or os.getcwd(), spec))
            if not os.path.isfile(path):
                raise BlockModuleError(f"{spec}: no such file ({path})")
            if not path.endswith(".py"):
                raise BlockModuleError(f"{spec}: not a Python file (imports name block "
                                       "modules: FILE.py or a dotted module name)")
            stem = os.path.splitext(os.path.basename(path))[0]
            name = f"acsflow_blocks_{stem}_{hashlib.sha1(path.encode()).hexdigest()[:8]}"
            if name in sys.modules:
                return sys.modules[name]
            loader = importlib.util.spec_from_file_location(name, path)
            module = importlib.util.module_from_spec(loader)
            sys.modules[name] = module
            try:
                loader.loader.exec_module(module)
            except BaseException:
                del sys.modules[name]
                raise
            return module
        return importlib.import_module(spec)
    except BlockModuleError:
        raise
    except ModuleNotFoundError as exc:
        raise BlockModuleError(f"{spec}: no module named {exc.name!r}") from None
    except Exception as exc:  # noqa: BLE001 - whatever the module raises: one line
        at = _where(exc)
        msg = " ".join(str(exc).split())
        raise BlockModuleError(f"{spec}: {type(exc).__name__} while importing"
                               + (f" ({at})" if at else "") + f": {msg}") from None


def module_blocks(spec: str, base: str | None = None) -> dict[str, type[Block]]:
    """Name -> class for the ``BLOCKS`` of the module ``spec`` names."""
    module = import_module(spec, base)
    blocks = getattr(module, "BLOCKS", None)
    if blocks is None:
        raise BlockModuleError(f"{spec}: has no BLOCKS (a module-level tuple of Block "
                               "classes is the registry contract)")
    if not isinstance(blocks, tuple | list):
        raise BlockModuleError(f"{spec}: BLOCKS must be a tuple of Block classes, "
                               f"got {type(blocks).__name__}")
    out: dict[str, type[Block]] = {}
    for i, block in enumerate(blocks):
        if not (isinstance(block, type) and issubclass(block, Block)):
            raise BlockModuleError(f"{spec}: BLOCKS[{i}] is not a Block class ({block!r})")
        if block.__name__ in out:
            raise BlockModuleError(f"{spec}: block type {block.__name__} listed twice")
        out[block.__name__] = block
    return out


def add_blocks(registry: dict, spec: str, base: str | None = None,
               confine_to: str | None = None) -> str | None:
    """Add the blocks of module ``spec`` to ``registry`` (a name taken by another class is
    an error; the same class again is not); the module's file. ``confine_to``: refuse
    (before importing) a module outside that folder (:func:`confinement_problem`)."""
    if confine_to is not None and isinstance(spec, str) and spec.strip():
        problem = confinement_problem(spec, confine_to)
        if problem:
            raise BlockModuleError(problem)
    blocks = module_blocks(spec, base)
    for name, block in blocks.items():
        known = registry.get(name)
        if known is not None and known is not block:
            raise BlockModuleError(f"{spec}: block type {name} is already registered "
                                   f"(from {known.__module__})")
        registry[name] = block
    return getattr(import_module(spec, base), "__file__", None)
