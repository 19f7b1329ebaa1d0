"""Result files (runtime/results.py): format 2 keeps an even time axis as three numbers in
the manifest; format-1 files (a ``time`` array) still load; every array reads back as
np.load reads np.savez's file of it; the acsflow commands read both formats."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

from acsflow.cli import main
from acsflow.runtime.results import MANIFEST_KEY, Results, TimeAxis, write_npz


def sample() -> Results:
    rng = np.random.default_rng(3)
    block = rng.standard_normal((9, 2, 5))  # one (T, B, slots) buffer, as the composed glue's
    signals = {"a.y": block[:, :, 0],  # strided views of it: not C-ordered
               "v.y": block[:, :, 1:4],
               "flag.y": block[:, :, 4] > 0,
               "c.y": np.ascontiguousarray(block[:, :, 0])}
    units = {"a.y": "rad", "v.y": None, "flag.y": "1", "c.y": "s"}
    return Results(TimeAxis(0.0, 0.25, 9), signals, units, {"diagram": "sample", "dt": 0.25})


def test_format_2_keeps_the_time_axis_in_the_manifest(tmp_path):
    r = sample()
    r.save(str(tmp_path / "r.npz"))
    with np.load(tmp_path / "r.npz", allow_pickle=False) as raw:
        assert "time" not in raw.files
        manifest = json.loads(str(raw[MANIFEST_KEY]))
    assert manifest["format"] == 2 and manifest["time_axis"] == [0.0, 0.25, 9]
    back = Results.load(str(tmp_path / "r.npz"))
    assert back.axis == r.axis and back.time.tobytes() == (np.arange(9) * 0.25).tobytes()
    for key, value in r.signals.items():
        assert back[key].dtype == value.dtype
        np.testing.assert_array_equal(back[key], value)
    assert back.units == r.units and back.meta == r.meta


def test_an_uneven_time_is_written_as_an_array(tmp_path):
    t = np.array([0.0, 0.1, 0.35, 1.0])
    Results(t, {"a.y": np.arange(4.0).reshape(4, 1)}, {"a.y": None}).save(str(tmp_path / "u.npz"))
    back = Results.load(str(tmp_path / "u.npz"))
    assert back.axis is None and back.time.tobytes() == t.tobytes()


def test_a_format_1_file_still_loads(tmp_path):
    """A file as np.savez wrote it before format 2: time array, manifest without format."""
    t = np.arange(5) * 0.5
    manifest = json.dumps({"units": {"a.y": "rad"}, "meta": {"diagram": "old"}})
    np.savez(tmp_path / "old.npz", time=t, **{"a.y": np.ones((5, 1))},
             **{MANIFEST_KEY: np.array(manifest)})
    back = Results.load(str(tmp_path / "old.npz"))
    assert back.samples == 5 and back.time.tobytes() == t.tobytes()
    assert back.units == {"a.y": "rad"} and back.meta == {"diagram": "old"}


def test_write_npz_reads_back_as_numpys_savez(tmp_path):
    arrays = {**sample().signals, "time": np.arange(9) * 0.25, "text": np.array("a json"),
              "empty": np.zeros((0, 2)), "big_endian": np.arange(4, dtype=">f8")}
    with open(tmp_path / "ours.npz", "wb") as fh:
        write_npz(fh, arrays)
    np.savez(tmp_path / "numpy.npz", **arrays)
    with np.load(tmp_path / "ours.npz") as ours, np.load(tmp_path / "numpy.npz") as ref:
        assert ours.files == ref.files
        for key in ref.files:
            assert ours[key].dtype == ref[key].dtype and ours[key].shape == ref[key].shape
            np.testing.assert_array_equal(ours[key], ref[key])
    with zipfile.ZipFile(tmp_path / "ours.npz") as z:
        assert z.testzip() is None  # every member's CRC checks
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_STORED}


def test_compressed_save_reads_back(tmp_path):
    r = sample()
    r.save(str(tmp_path / "z.npz"), compress=True)
    back = Results.load(str(tmp_path / "z.npz"))
    assert back.axis == r.axis
    np.testing.assert_array_equal(back["v.y"], r["v.y"])


def test_head_and_scenario_keep_the_axis():
    r = sample()
    one = r.scenario(1)
    assert one.axis == r.axis and one["v.y"].shape == (9, 1, 3)
    r.head(4)
    assert r.axis == TimeAxis(0.0, 0.25, 4) and r.samples == 4 == len(r.time)
    assert all(len(v) == 4 for v in r.signals.values())
    r.head(10)  # never more rows than there are
    assert r.samples == 4


@pytest.mark.parametrize("fmt", [1, 2])
def test_acsflow_info_and_export_read_both_formats(tmp_path, capsys, fmt):
    r = sample()
    path = str(tmp_path / f"f{fmt}.npz")
    if fmt == 2:
        r.save(path)
    else:
        manifest = json.dumps({"units": r.units, "meta": r.meta})
        np.savez(path, time=r.time, **r.signals, **{MANIFEST_KEY: np.array(manifest)})
    assert main(["info", path]) == 0
    out = capsys.readouterr().out
    assert "9 samples t = 0-2 s every 0.25 s, 2 scenario(s)" in out
    assert main(["export", path, "--out", str(tmp_path / "f.csv")]) == 0
    rows = (tmp_path / "f.csv").read_text().splitlines()
    assert rows[0].startswith("time [s],a.y [rad] {s0},a.y [rad] {s1},")
    np.testing.assert_array_equal([float(row.split(",")[0]) for row in rows[1:]],
                                  np.arange(9) * 0.25)


def test_times_is_the_slice_of_time_without_making_it():
    axis = TimeAxis(0.0, 0.01 * 3, 1000)
    whole = axis.values()
    for first, stop in ((0, 1000), (0, 10), (7, 513), (999, 1000), (400, 2000), (5, 5)):
        r = Results(axis, {}, {})
        assert r.times(first, stop).tobytes() == whole[first:stop].tobytes()
        assert r._time is None  # never made
    shifted = TimeAxis(2.5, 0.1, 20)
    assert shifted.values(3, 9).tobytes() == (2.5 + np.arange(20) * 0.1)[3:9].tobytes()
