"""The run cache (runtime/runcache.py): keyed on the files the loader read, the build key
and the values. The diagrams are written as files on purpose: the key reads files (a
subsystem, a ``$detector``-style override's target) and these tests edit them."""

from __future__ import annotations

import numpy as np
import pytest

from acsflow.runtime import runcache
from acsflow.runtime.runcache import RunCache, data_dir, run_key
from acsflow.runtime.simulator import Simulator, Source

LAG = """schema: 1
diagram: lag
parameters: {tau: 0.1}
inports: {u: [lag.u]}
outports: {y: lag.y}
blocks:
  lag: {type: FirstOrderLag, params: {tau_s: $tau}}
"""
TOP = """schema: 1
diagram: top
parameters: {k: 2.0, sub: lag.yaml}
blocks:
  clock: {type: Clock}
  g: {type: Gain, params: {k: $k}}
  f: {type: $sub}
connections:
  - clock.y -> g.u
  - g.y -> f.u
simulation: {dt: 0.01, duration: 0.2}
log: {signals: [g.y, f.y]}
"""
KEEP = ("g.y", "f.y")


@pytest.fixture
def files(tmp_path, monkeypatch):
    (tmp_path / "lag.yaml").write_text(LAG)
    (tmp_path / "top.yaml").write_text(TOP)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "lag2.yaml").write_text(LAG)
    monkeypatch.chdir(tmp_path)  # an override's relative path is relative to here
    return tmp_path


def key(*scenarios, keep=KEEP) -> str:
    return run_key(Source("top.yaml", scenarios=scenarios or ({},)).plan(), keep)


def test_the_same_values_hit_however_they_are_spelt(files):
    assert key() == key({}) == key({"k": 2.0}) == key({"g.k": 2.0})
    assert key({"k": 3.0}) != key()
    assert key({"seed": 4}) != key()
    assert key({}, {}) != key()  # two scenarios
    assert key(keep=("g.y",)) != key()


def test_a_changed_subsystem_file_misses(files):
    before = key()
    with open(files / "lag.yaml", "a") as fh:
        fh.write("# an edit\n")
    assert key() != before


def test_the_same_files_in_another_folder_hit(files, monkeypatch):
    """A copy of the diagram's folder (another checkout) has the same key; the same
    text under another name does not."""
    before = key({"sub": "lag.yaml"})
    (files / "copy").mkdir()
    for name in ("top.yaml", "lag.yaml"):
        (files / "copy" / name).write_text((files / name).read_text())
    monkeypatch.chdir(files / "copy")
    assert key({"sub": "lag.yaml"}) == before
    assert key({"sub": "../other/lag2.yaml"}) != before


def test_a_relative_override_target_is_hashed(files):
    """``sub: other/lag2.yaml`` (relative to the working folder) names the file that is
    read: editing it misses, although no diagram text names it."""
    before = key({"sub": "other/lag2.yaml"})
    assert before == key({"sub": "other/lag2.yaml"})
    with open(files / "other" / "lag2.yaml", "a") as fh:
        fh.write("# an edit\n")
    assert key({"sub": "other/lag2.yaml"}) != before


def test_the_build_key_is_part_of_the_key(files, monkeypatch):
    before = key()
    monkeypatch.setattr(runcache, "build_key", lambda plan: "another kernel")
    assert key() != before


def test_a_cached_run_is_read_back_bit_for_bit(files):
    sim = Simulator(Source("top.yaml", scenarios=({"k": 1.5}, {"k": 3.0})), "interpreted")
    cache = RunCache(str(files / "cache"))
    ran = []

    def execute(s):
        ran.append(1)
        return s.run()

    first, path, hit = cache.run(sim, KEEP, "t", execute=execute)
    assert not hit and ran == [1] and path.startswith(str(files / "cache"))
    again, path2, hit = cache.run(sim, KEEP, "t", execute=execute)
    assert hit and ran == [1] and path2 == path
    np.testing.assert_array_equal(again.time, first.time)
    for k in KEEP:
        np.testing.assert_array_equal(again.signals[k], first.signals[k])
        assert again.signals[k].shape == (21, 2)
    np.testing.assert_array_equal(again.signals["g.y"][:, 1], 2.0 * again.signals["g.y"][:, 0])
    with open(path, "wb") as fh:  # damaged: run again
        fh.write(b"not a zip")
    _, _, hit = cache.run(sim, KEEP, "t", execute=execute)
    assert not hit and ran == [1, 1]
    _, _, hit = cache.run(sim, KEEP, "t", refresh=True, execute=execute)
    assert not hit and ran == [1, 1, 1]


def test_a_signal_not_logged_is_named(files):
    sim = Simulator(Source("top.yaml"), "interpreted")
    with pytest.raises(KeyError, match="no logged signal 'clock.y'"):
        RunCache(str(files / "cache")).run(sim, ("clock.y",))


def test_the_data_folder_is_per_user(monkeypatch, tmp_path):
    monkeypatch.setenv("ACSFLOW_DATA", str(tmp_path / "given"))
    assert data_dir() == str(tmp_path / "given")
    monkeypatch.delenv("ACSFLOW_DATA")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert data_dir() == str(tmp_path / "xdg" / "acsflow" / "data")
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert data_dir() == str(tmp_path / "home" / ".cache" / "acsflow" / "data")
