"""Sweeps: --batch (zipped), --grid (cartesian product), list values, errors naming the key."""

from __future__ import annotations

import numpy as np
import pytest

from acsflow.cli import main
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.results import Results
from acsflow.sweeps import SweepError, parse_lists, scenarios, split_items


def small() -> DiagramBuilder:
    """A clock through a gain (k) plus a bias (c); rows: a parameter nothing uses."""
    b = DiagramBuilder("small")
    b.parameter("k", 2.0)
    b.parameter("c", 0.0)
    b.parameter("rows", [])
    b.add("clock", "Clock")
    b.add("g", "Gain", params={"k": "$k"})
    b.add("bias", "Constant", params={"value": "$c"})
    b.add("s", "Sum")
    b.connect("clock.y", "g.u")
    b.connect("g.y", "s.a")
    b.connect("bias.y", "s.b")
    b.simulation(dt=0.1, duration=1.0)
    b.log("s.y")
    return b


def test_split_keeps_brackets_together():
    assert split_items("[[10,20,4]],[]") == ["[[10,20,4]]", "[]"]
    assert split_items("1,'a,b',[1,[2,3]]") == ["1", "'a,b'", "[1,[2,3]]"]


def test_list_values():
    assert parse_lists(["vbus_faults=[[10,20,4]],[]"], "--batch") == {
        "vbus_faults": [[[10, 20, 4]], []]}


def test_grid_is_the_cartesian_product_times_the_zipped_batch():
    got = scenarios({"x": 0}, {"a": [1, 2], "b": [3, 4]}, {"c": [5, 6, 7], "d": [8, 9]})
    assert len(got) == 2 * 3 * 2
    assert got[0] == {"x": 0, "a": 1, "b": 3, "c": 5, "d": 8}
    assert got[1] == {"x": 0, "a": 1, "b": 3, "c": 5, "d": 9}  # the last grid key fastest
    assert got[-1] == {"x": 0, "a": 2, "b": 4, "c": 7, "d": 9}
    assert {(s["c"], s["d"]) for s in got} == {(c, d) for c in (5, 6, 7) for d in (8, 9)}


@pytest.mark.parametrize("entries, message", [
    (["setpoint_deg=2.5,,5"], "--batch setpoint_deg: item 2 of 3 is empty"),
    (["x=[[10"], "--batch x: cannot read item 1 of 1 '[[10'"),
    (["=1,2"], "--batch '=1,2': expected key=value"),
])
def test_errors_name_the_key_and_the_item(entries, message):
    with pytest.raises(SweepError) as info:
        parse_lists(entries, "--batch")
    assert str(info.value).startswith(message)


def test_batch_lists_of_different_lengths():
    with pytest.raises(SweepError, match="a: 2, b: 3"):
        scenarios({}, {"a": [1, 2], "b": [1, 2, 3]}, {})


def test_cli_grid_runs_every_combination(tmp_path, capsys):
    d = tmp_path / "d.yaml"
    small().save(str(d))
    out = tmp_path / "r.npz"
    code = main(["run", str(d), "--quiet", "--backend", "interpreted", "--out", str(out),
                 "--grid", "k=1,3", "--grid", "c=0,10,20"])
    assert code == 0, capsys.readouterr().err
    r = Results.load(str(out))
    ks = np.repeat([1.0, 3.0], 3)
    cs = np.tile([0.0, 10.0, 20.0], 2)
    np.testing.assert_allclose(r["s.y"], np.outer(r.time, ks) + cs, atol=1e-12)
    assert r.meta["scenarios"][4] == {"k": 3, "c": 10}
    # the manifest stores the grid as the zipped lists it expands to: rerun repeats it
    assert r.meta["manifest"]["overrides"]["batch"] == ["k=1,1,1,3,3,3", "c=0,10,20,0,10,20"]
    assert main(["rerun", str(out)]) == 0


def test_cli_batch_error_is_one_line_naming_the_item(tmp_path, capsys):
    d = tmp_path / "d.yaml"
    small().save(str(d))
    assert main(["check", str(d), "--batch", "k=2.5,,5"]) == 2
    assert capsys.readouterr().err == "acsflow: error: --batch k: item 2 of 3 is empty\n"


def test_cli_list_valued_batch(tmp_path, capsys):
    d = tmp_path / "d.yaml"
    small().save(str(d))
    assert main(["check", str(d), "--batch", "rows=[[10,20,4]],[]"]) == 0
    assert "batch 2" in capsys.readouterr().out
