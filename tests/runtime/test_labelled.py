"""Results without code: acsflow info/plot/export, the Python API, xarray/NetCDF/CSV."""

from __future__ import annotations

import csv

import numpy as np
import pytest

import acsflow.api as af
from acsflow.cli import main
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.labelled import Result
from acsflow.runtime.plots import time_unit


def small() -> DiagramBuilder:
    """A clock through a gain (k) plus a bias (c), and the three in a vector."""
    b = DiagramBuilder("small")
    b.parameter("k", 2.0)
    b.parameter("c", 0.0)
    b.add("clock", "Clock")
    b.add("g", "Gain", params={"k": "$k"})
    b.add("bias", "Constant", params={"value": "$c"})
    b.add("s", "Sum")
    b.add("mux", "Mux")
    b.connect("clock.y", "g.u")
    b.connect("g.y", "s.a")
    b.connect("bias.y", "s.b")
    b.connect("clock.y", "mux.a")
    b.connect("g.y", "mux.b")
    b.connect("bias.y", "mux.c")
    b.simulation(dt=0.1, duration=1.0)
    b.log("s.y", "mux.y", "clock.y")
    return b


@pytest.fixture
def grid_result(tmp_path, capsys):
    d = tmp_path / "d.yaml"
    small().save(str(d))
    out = tmp_path / "r.npz"
    code = main(["run", str(d), "--quiet", "--backend", "interpreted", "--out", str(out),
                 "--grid", "k=1,3", "--grid", "c=0,10,20"])
    assert code == 0, capsys.readouterr().err
    capsys.readouterr()
    return out


KS = np.repeat([1.0, 3.0], 3)
CS = np.tile([0.0, 10.0, 20.0], 2)


def test_info_lists_signals_units_shapes_scenarios_and_manifest(grid_result, capsys):
    assert main(["info", str(grid_result)]) == 0
    out = capsys.readouterr().out
    assert "11 samples t = 0-1 s every 0.1 s, 6 scenario(s)" in out
    assert any(line.split()[:3] == ["mux.y", "[s]", "3"] for line in out.splitlines())
    assert any(line.split()[:3] == ["clock.y", "[s]", "scalar"] for line in out.splitlines())
    assert "    4  k=3 c=10" in out
    assert "backend interpreted, dt 0.1 s, 10 steps, rk4" in out
    assert "--batch k=1,1,1,3,3,3" in out


def test_export_csv_and_netcdf_read_back(grid_result, tmp_path, capsys):
    import xarray as xr

    r = Result.load(str(grid_result))
    assert main(["export", str(grid_result), "--out", str(tmp_path / "r.csv")]) == 0
    with open(tmp_path / "r.csv") as fh:
        rows = list(csv.reader(fh))
    head = rows[0]
    table = np.array(rows[1:], dtype=float)
    assert head[0] == "time [s]" and len(head) == 1 + 6 * (1 + 3 + 1)
    unit = f" [{r.units['s.y']}]" if r.units["s.y"] else ""
    col = head.index(f"s.y{unit} {{k=3 c=20}}")
    np.testing.assert_array_equal(table[:, col], 3.0 * r.time + 20.0)
    assert head.index("mux.y[1] [s] {k=1 c=10}") > 0

    nc = tmp_path / "r.nc"
    assert main(["export", str(grid_result), "--out", str(nc)]) == 0
    ds = xr.open_dataset(nc, engine="scipy")
    assert ds["mux.y"].dims == ("time", "scenario", "component")
    assert ds["clock.y"].attrs["units"] == "s"
    np.testing.assert_array_equal(ds["k"].values, KS)
    one = ds["s.y"].where((ds.k == 3) & (ds.c == 10), drop=True)
    np.testing.assert_array_equal(one.values[:, 0], 3.0 * r.time + 10.0)
    np.testing.assert_array_equal(ds["mux.y"].values[:, :, 1], np.outer(r.time, KS))
    assert "'--grid'" not in ds.attrs["manifest"] and '"--grid"' in ds.attrs["manifest"]


def test_export_needs_a_known_format(grid_result, tmp_path, capsys):
    assert main(["export", str(grid_result), "--out", str(tmp_path / "r.xlsx")]) == 2
    assert "FILE.csv or FILE.nc" in capsys.readouterr().err


def test_plot_lines_per_selected_scenario_with_labels(grid_result, tmp_path, capsys):
    png = tmp_path / "p.png"
    assert main(["plot", str(grid_result), "s.y", "mux.y", "--scenario", "c=10",
                 "--out", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG"
    fig = Result.load(str(grid_result)).plot("s.y", "mux.*", scenarios=["c=10"])
    top, bottom = fig.axes
    assert [line.get_label() for line in top.lines] == ["k=1 c=10", "k=3 c=10"]
    assert len(bottom.lines) == 2 * 3  # two scenarios x three components
    np.testing.assert_array_equal(top.lines[1].get_ydata(), 3.0 * top.lines[1].get_xdata()
                                  + 10.0)
    assert bottom.get_xlabel() == "time [s]" and bottom.get_ylabel() == "mux.y\n[s]"


def test_plot_errors_name_the_signal_or_scenario(grid_result, capsys):
    assert main(["plot", str(grid_result), "s.z"]) == 2
    assert "no signal 's.z' (did you mean 's.y'?)" in capsys.readouterr().err
    assert main(["plot", str(grid_result), "s.y", "--scenario", "k=7"]) == 2
    assert "--scenario 'k=7': no scenario has it (swept: c, k)" in capsys.readouterr().err


def test_time_unit_follows_the_run_length():
    assert time_unit(np.array([0.0, 600.0])) == ("s", 1.0)
    assert time_unit(np.array([0.0, 3000 * 60.0])) == ("h", 3600.0)
    assert time_unit(np.array([0.0, 7200.0])) == ("min", 60.0)


def test_run_warns_when_results_go_nowhere(tmp_path, capsys):
    d = tmp_path / "d.yaml"
    small().save(str(d))
    assert main(["run", str(d), "--quiet", "--backend", "interpreted"]) == 0
    assert "warning: the results were not kept (give --out" in capsys.readouterr().err


def test_python_api_grid_to_xarray(tmp_path):
    d = tmp_path / "d.yaml"
    small().save(str(d))
    diagram = af.load(str(d)).set({"simulation.dt": 0.05}).grid(k=[1, 3]).batch(c=[5.0])
    assert diagram.scenarios() == [{"simulation.dt": 0.05, "c": 5.0, "k": 1},
                                   {"simulation.dt": 0.05, "c": 5.0, "k": 3}]
    r = diagram.simulate(backend="interpreted")
    assert r.units["clock.y"] == "s" and r["s.y"].shape == (21, 2)
    assert r.scenarios == [{"c": 5.0, "k": 1}, {"c": 5.0, "k": 3}]
    assert r.manifest["run"]["dt"] == 0.05
    ds = r.to_xarray()
    np.testing.assert_allclose(ds["s.y"].sel(scenario=1).values, 3.0 * r.time + 5.0,
                               atol=1e-12)
    r.save(str(tmp_path / "api.npz"))
    back = af.open_result(str(tmp_path / "api.npz"))
    assert back.labels() == ["c=5.0 k=1", "c=5.0 k=3"]
