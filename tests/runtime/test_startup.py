"""What a run imports and parses before its first step: no numba for a run in Python, no
dask for pint, the parsed unit definitions kept in the cache (runtime/units.py,
fdi/observers/recall.py, runtime/build.numba_version)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from acsflow.runtime import units

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _python(code: str, cache) -> dict:
    """Run ``code`` in a new interpreter (a fresh ``ACSFLOW_CACHE``); its last stdout line
    as JSON."""
    env = dict(os.environ, ACSFLOW_CACHE=str(cache), ACSFLOW_BACKGROUND_BUILD="0")
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=ROOT, check=True,
                         capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def test_a_run_in_python_imports_no_numba_and_no_dask(tmp_path):
    got = _python(
        "import json, sys\n"
        "from acsflow.cli import main\n"
        f"code = main(['run', 'diagrams/axis.yaml', '--duration', '12', '--quiet', "
        f"'--out', {str(tmp_path / 'r.npz')!r}])\n"
        "print(json.dumps({'code': code, 'numba': 'numba' in sys.modules, "
        "'dask': 'dask' in sys.modules, 'pint': 'pint' in sys.modules, "
        "'fdi_parsers': 'acsflow.fdi_commands.main' in sys.modules}))", tmp_path / "c")
    assert got == {"code": 0, "numba": False, "dask": False, "pint": True,
                   "fdi_parsers": False}


def test_the_fdi_parsers_are_built_for_fdi_help_and_unknown_words(capsys):
    from acsflow.cli import _other_command, main

    assert _other_command(["run", "diagrams/axis.yaml"]) and _other_command(["blocks"])
    assert not any(_other_command(a) for a in (["fdi", "train"], ["-h"], [], ["runn"]))
    with pytest.raises(SystemExit) as done:
        main(["fdi", "--help"])
    assert done.value.code == 0 and "train" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "fdi" in capsys.readouterr().out


def test_pint_without_dask_leaves_dask_importable(tmp_path):
    got = _python(
        "import json, sys\n"
        "from acsflow.runtime import units\n"
        "units.registry()\n"
        "import pint.compat\n"
        "hidden = 'dask' in sys.modules\n"
        "import dask\n"
        "print(json.dumps({'hidden': hidden, 'has_dask': pint.compat.HAS_DASK, "
        "'dask': dask.__name__}))", tmp_path / "c")
    assert got == {"hidden": False, "has_dask": False, "dask": "dask"}


def test_numba_version_without_importing_it(tmp_path):
    got = _python(
        "import json, sys\n"
        "from acsflow.runtime.build import numba_version\n"
        "v = numba_version()\n"
        "before = 'numba' in sys.modules\n"
        "import numba\n"
        "print(json.dumps({'before': before, 'same': v == numba.__version__}))", tmp_path / "c")
    assert got == {"before": False, "same": True}


def test_recall_compiles_its_kernels_on_first_use(tmp_path):
    got = _python(
        "import json, sys\n"
        "from acsflow.fdi.observers import recall as rc\n"
        "before = 'numba' in sys.modules\n"
        "step = rc.forward_step\n"
        "print(json.dumps({'before': before, 'kind': type(step).__name__, "
        "'same': step is rc.forward_step, 'run': type(rc._run).__name__}))", tmp_path / "c")
    assert got == {"before": False, "kind": "CPUDispatcher", "same": True,
                   "run": "CPUDispatcher"}


WORDS = ["V*s/rad", "rpm", "N*m", "kg*m^2", "degC", "mV", "1", "rad/s^2", "deg", "min"]


def test_parsed_definitions_come_from_the_cache(tmp_path, monkeypatch):
    """The first registry parses and writes the pickle; the next one reads it and knows the
    same units; an unreadable pickle is parsed again and replaced."""
    monkeypatch.setenv("ACSFLOW_CACHE", str(tmp_path))

    def fresh():
        units.registry.cache_clear()
        units.parse.cache_clear()
        try:
            ureg = units.registry()
            return ureg, [(units.text(units.parse(w)), str(units.parse(w).dimensionality))
                          for w in WORDS]
        finally:
            units.registry.cache_clear()
            units.parse.cache_clear()

    _, parsed = fresh()
    folder = tmp_path / "units"
    (pickle_file,) = folder.iterdir()
    assert pickle_file.name.startswith("definitions-") and pickle_file.stat().st_size > 10_000
    stamp = pickle_file.stat().st_mtime_ns
    _, cached = fresh()
    assert cached == parsed and pickle_file.stat().st_mtime_ns == stamp  # read, not rewritten
    assert parsed[0] == ("V*s/rad", "[mass] * [length] ** 2 / [time] ** 2 / [current] / [angle]")
    assert parsed[7] == ("rad/s^2", "[angle] / [time] ** 2")  # the radian is an [angle] here
    pickle_file.write_bytes(b"not a pickle")
    _, again = fresh()
    assert again == parsed and pickle_file.stat().st_size > 10_000
