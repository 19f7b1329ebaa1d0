"""Import direction: blocks <- runtime <- fdi <- acsflow (the command line), checked on
the source (ast), not at run time.

blocks/ imports nothing from acsflow.runtime, acsflow.fdi or the command line, and neither
torch nor rerun; runtime/ imports nothing from acsflow.fdi or the command line; fdi/
imports nothing from the command line (acsflow.cli, acsflow.fdi_commands, acsflow.demo,
acsflow.results_doc). Inside fdi/ the sub-packages are layered (``FDI_LAYERS``):
observers and decision import no other sub-package, scenarios only observers, studies
not reports. Imports inside functions count too (a lazy import is still a dependency).

No import circles among the project's modules (acsflow/, blocks/, runtime/, fdi/): the
graph of who imports whom (networkx) has no cycle; a circle is reported in one line,
``a -> b -> a``.
"""

from __future__ import annotations

import ast
import os
import tomllib

import networkx as nx
import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PACKAGES = {"blocks": "acsflow.blocks", "runtime": "acsflow.runtime", "fdi": "acsflow.fdi"}
COMMAND_LINE = ("acsflow.cli", "acsflow.fdi_commands", "acsflow.demo", "acsflow.results_doc",
                "acsflow.design_pid")
FORBIDDEN = {
    "blocks": ("acsflow.runtime", "acsflow.fdi", *COMMAND_LINE, "torch", "rerun"),
    "runtime": ("acsflow.fdi", *COMMAND_LINE),
    "fdi": COMMAND_LINE,
}
FDI_LAYERS = {  # sub-package -> the fdi sub-packages it may not import
    "observers": ("decision", "scenarios", "studies", "reports"),
    "decision": ("observers", "scenarios", "studies", "reports"),
    "scenarios": ("decision", "studies", "reports"),
    "studies": ("reports",),
    "reports": (),
}


def forbidden_for(package: str) -> tuple[str, ...]:
    """What a module of ``package`` (e.g. acsflow.fdi.studies) may not import."""
    parts = package.split(".")
    folder = parts[1]
    extra = ()
    if folder == "fdi" and len(parts) > 2:
        extra = tuple(f"acsflow.fdi.{p}" for p in FDI_LAYERS[parts[2]])
    return FORBIDDEN.get(folder, ()) + extra


def imported_modules(source: str, package: str) -> set[str]:
    """Absolute names of every module ``source`` (a module of ``package``) imports."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                parts = package.split(".")
                base = ".".join(parts[: len(parts) - node.level + 1])
                module = f"{base}.{node.module}" if node.module else base
            else:
                module = node.module or ""
            found.add(module)
            # ``from acsflow import runtime`` imports the subpackage
            found |= {f"{module}.{alias.name}" for alias in node.names}
    return found


def violations(names: set[str], forbidden: tuple[str, ...]) -> list[str]:
    return sorted(n for n in names for f in forbidden if n == f or n.startswith(f + "."))


def sources(folder: str) -> list[tuple[str, str]]:
    """(path, package) of every .py under ``folder`` (subpackages included)."""
    out = []
    base = os.path.join(ROOT, folder)
    for here, _, names in os.walk(base):
        rel = os.path.relpath(here, base)
        package = PACKAGES[folder] + ("" if rel == "." else "." + rel.replace(os.sep, "."))
        out += [(os.path.join(here, n), package) for n in sorted(names) if n.endswith(".py")]
    return out


ALL = [(folder, path, pkg) for folder in PACKAGES for path, pkg in sources(folder)]


def project_modules() -> dict[str, tuple[str, str]]:
    """module name -> (source, package) of every .py of acsflow/, blocks/, runtime/, fdi/."""
    out = {}
    for folder, top in {"acsflow": "acsflow", **PACKAGES}.items():
        for here, _, names in os.walk(os.path.join(ROOT, folder)):
            rel = os.path.relpath(here, os.path.join(ROOT, folder))
            package = top + ("" if rel == "." else "." + rel.replace(os.sep, "."))
            for n in names:
                if n.endswith(".py"):
                    with open(os.path.join(here, n), encoding="utf-8") as fh:
                        module = package if n == "__init__.py" else f"{package}.{n[:-3]}"
                        out[module] = (fh.read(), package)
    return out


def import_graph(modules: dict[str, tuple[str, str]]) -> nx.DiGraph:
    """module -> each project module it imports (``from m import f``: m; ``from p import m``:
    p.m and p). A parent package that Python runs first is no edge unless named."""
    graph = nx.DiGraph()
    graph.add_nodes_from(modules)
    for module, (source, package) in modules.items():
        for name in imported_modules(source, package):
            while name and name not in modules:
                name = name.rpartition(".")[0]
            if name and name != module:
                graph.add_edge(module, name)
    return graph


def circles(graph: nx.DiGraph) -> list[str]:
    """One circle per strongly connected group of modules, as ``a -> b -> a``."""
    out = []
    for group in sorted(map(sorted, nx.strongly_connected_components(graph))):
        if len(group) > 1:
            hops = [a for a, _ in nx.find_cycle(graph.subgraph(group), source=group[0])]
            out.append(" -> ".join([*hops, hops[0]]))
    return out


def test_no_import_circles():
    modules = project_modules()
    assert {"acsflow.cli", "acsflow.errors", "acsflow.runtime.graph"} <= set(modules)
    found = circles(import_graph(modules))
    assert not found, "import circles: " + "; ".join(found)


def test_circle_checker_finds_a_lazy_circle():
    modules = {"acsflow.cli": ("from acsflow.fdi_commands import main\n", "acsflow"),
               "acsflow.fdi_commands": ("", "acsflow.fdi_commands"),
               "acsflow.fdi_commands.main": ("def f():\n    from ..cli import CLIError\n",
                                             "acsflow.fdi_commands"),
               "acsflow.errors": ("import os\n", "acsflow")}
    assert circles(import_graph(modules)) == [
        "acsflow.cli -> acsflow.fdi_commands.main -> acsflow.cli"]
    modules["acsflow.fdi_commands.main"] = ("from acsflow.errors import CLIError\n",
                                            "acsflow.fdi_commands")
    assert circles(import_graph(modules)) == []


def installed_packages() -> set[str]:
    """The packages pyproject.toml installs ([tool.setuptools] packages)."""
    with open(os.path.join(ROOT, "pyproject.toml"), "rb") as fh:
        return set(tomllib.load(fh)["tool"]["setuptools"]["packages"])


def test_the_checks_walk_every_installed_package_and_nothing_else():
    """Every folder of sources is a package pyproject.toml installs (else ``pip install``
    leaves it out) and the import checks read each of them: a new sub-package is checked
    the day it is added."""
    walked = {pkg for _, _, pkg in ALL} | {pkg for _, pkg in project_modules().values()}
    assert walked == installed_packages()
    assert {f for f, _, _ in ALL} == set(PACKAGES)


@pytest.mark.parametrize("folder,path,package", ALL,
                         ids=[os.path.relpath(p, ROOT) for _, p, _ in ALL])
def test_import_direction(folder, path, package):
    with open(path, encoding="utf-8") as fh:
        names = imported_modules(fh.read(), package)
    bad = violations(names, forbidden_for(package))
    assert not bad, f"{os.path.relpath(path, ROOT)} imports {bad}"


# ----- the checker itself catches what it must ---------------------------------------
@pytest.mark.parametrize("source", [
    "from acsflow.runtime.graph import resolve",
    "import acsflow.runtime.loader",
    "from acsflow import runtime",
    "from ..runtime import graph",
    "from .. import fdi",
    "def f():\n    import rerun as rr\n",
    "import torch.nn",
    "from acsflow.cli import main",
])
def test_checker_finds_forbidden_imports_in_blocks(source):
    names = imported_modules(source, "acsflow.blocks")
    assert violations(names, FORBIDDEN["blocks"])


@pytest.mark.parametrize("source", [
    "from acsflow.blocks._core import Block",
    "from . import _core",
    "from ._core import Block",
    "import numpy as np",
    "import torchvision_like_name_but_not_torch",
])
def test_checker_allows_the_rest_in_blocks(source):
    assert not violations(imported_modules(source, "acsflow.blocks"), FORBIDDEN["blocks"])


@pytest.mark.parametrize("source", [
    "from acsflow.cli import CLIError",
    "def f():\n    from acsflow.fdi_commands.threeaxis import match\n",
    "import acsflow.results_doc",
])
def test_checker_finds_the_command_line_in_fdi(source):
    assert violations(imported_modules(source, "acsflow.fdi"), FORBIDDEN["fdi"])


def test_checker_relative_import_in_subpackage():
    names = imported_modules("from ...fdi import x", "acsflow.runtime.integrators")
    assert violations(names, FORBIDDEN["runtime"]) == ["acsflow.fdi", "acsflow.fdi.x"]


def test_every_fdi_subpackage_is_layered():
    subs = {pkg.split(".")[2] for f, _, pkg in ALL if f == "fdi" and pkg.count(".") >= 2}
    assert subs == set(FDI_LAYERS)


@pytest.mark.parametrize("package,source", [
    ("acsflow.fdi.observers", "from acsflow.fdi.scenarios import sweep"),
    ("acsflow.fdi.decision", "def f():\n    from acsflow.fdi.studies import one_axis\n"),
    ("acsflow.fdi.studies", "from acsflow.fdi.reports.tables import UNIT"),
    ("acsflow.fdi.scenarios", "from ..studies import three_axis"),
])
def test_checker_finds_a_layer_violation_in_fdi(package, source):
    assert violations(imported_modules(source, package), forbidden_for(package))


def test_checker_allows_downward_imports_in_fdi():
    names = imported_modules("from acsflow.fdi.observers import physics", "acsflow.fdi.studies")
    assert not violations(names, forbidden_for("acsflow.fdi.studies"))
