"""Training data sets: cases, overrides with the friction trim, shapes and the cache."""

import os

import numpy as np
import pytest

from acsflow.fdi import plant
from acsflow.fdi.scenarios import datasets


def test_envelope_cases_cover_speeds_temperatures_and_seeds():
    cs = datasets.cases("envelope")
    assert len(cs) == 3 * 3 * len(datasets.SETS["envelope"]["seeds"])
    assert {c["omega0"] for c in cs} == {20.0, 25.0, 30.0}
    assert {c["temperature_c"] for c in cs} == {0.0, 23.0, 40.0}
    assert len(datasets.cases("thesis")) == 1


def test_overrides_use_axis_gains_and_trim():
    o = datasets.overrides("roll", {"omega0": 20.0, "temperature_c": 0.0, "seed": 3})
    assert o["inertia"] == 17.0 and o["kd"] == plant.kd("roll") == -1020.0
    assert o[datasets.TEMPERATURE_KEY] == 0.0 and o["seed"] == 3
    with pytest.raises(ValueError, match="unknown axis"):
        datasets.overrides("spin", {"omega0": 20.0, "temperature_c": 0.0, "seed": 3})
    with pytest.raises(ValueError, match="unknown data set"):
        datasets.cases("nope")


def test_short_simulation_shapes_and_cache(tmp_path, monkeypatch):
    # an 18-s run of the thesis set (interpreted: no compile time) -> 3 samples of 6 s
    rec = datasets.records("thesis", "pitch", duration=18.0, cache_dir=str(tmp_path),
                           backend="interpreted")
    assert rec.command.shape == rec.torque.shape == rec.speed.shape == (1, 3)
    assert np.all((rec.speed > 10.0) & (rec.speed < 40.0))  # rad/s, around omega0 = 25
    seqs = rec.sequences("speed")
    assert seqs[0][0].shape == (3, 2) and seqs[0][1].shape == (3,)
    assert rec.sequences()[0][0].shape == (3, 1)
    # referenced: the command minus the trim at each sample interval's mean speed (the
    # trapezoid of the logged speeds; the case's 23 degC)
    ref = rec.sequences("referenced")[0][0][:, 0]
    mean = np.concatenate([rec.speed[0, :1], 0.5 * (rec.speed[0, 1:] + rec.speed[0, :-1])])
    want = rec.command[0] - plant.friction_trim_v(mean, 23.0)
    np.testing.assert_allclose(ref, want, rtol=0, atol=1e-15)
    files = list(tmp_path.glob("thesis_pitch_*.npz"))
    assert len(files) == 1

    def boom(*a, **k):
        raise AssertionError("simulated again instead of reading the cache")

    monkeypatch.setattr(datasets, "simulate", boom)
    again = datasets.dataset("pitch", "thesis", exo_input="speed", duration=18.0,
                             cache_dir=str(tmp_path))
    np.testing.assert_array_equal(again[0][0], seqs[0][0])
    # another duration is another key
    assert datasets.cache_path("thesis", "pitch", 60.0, None, str(tmp_path)) != str(files[0])


def test_cache_key_follows_every_file_the_loader_reads(tmp_path, monkeypatch):
    """An edit to a subsystem (wheel.yaml, read through axis.yaml) or to a block source
    (the build key, runtime/runcache.py) is a new cache key."""
    import shutil

    from acsflow.runtime import runcache

    folder = tmp_path / "diagrams"
    shutil.copytree(datasets.DIAGRAMS, folder)
    monkeypatch.setattr(datasets, "DIAGRAMS", str(folder))
    before = datasets.cache_path("thesis", "yaw", None, None, "c")
    with open(folder / "wheel.yaml", "a") as fh:
        fh.write("# an edit\n")
    after = datasets.cache_path("thesis", "yaw", None, None, "c")
    assert before != after
    monkeypatch.setattr(runcache, "build_key", lambda plan: "another kernel")
    assert datasets.cache_path("thesis", "yaw", None, None, "c") not in (before, after)


def test_data_cache_folder_is_acsflow_data(tmp_path):
    import subprocess
    import sys

    code = "from acsflow.fdi.scenarios import sweep; print(sweep.CACHE_DIR)"
    env = {**__import__("os").environ, "ACSFLOW_DATA": str(tmp_path)}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout.strip()
    assert out == str(tmp_path)


def test_code_hash_covers_every_registered_block():
    """The simulation caches are keyed on CODE_FOLDERS: every block a diagram can name
    (fdi/registry.py) must be defined there, or editing it would reuse stale runs."""
    import inspect

    from acsflow.fdi.registry import REGISTRY
    from acsflow.fdi.scenarios import sweep
    from acsflow.runtime.manifest import REPO

    roots = [os.path.join(REPO, f) + os.sep for f in sweep.CODE_FOLDERS]
    outside = [name for name, cls in REGISTRY.items()
               if not any(os.path.abspath(inspect.getsourcefile(cls)).startswith(r)
                          for r in roots)]
    assert not outside, outside
    assert any("observers" in r for r in roots)
