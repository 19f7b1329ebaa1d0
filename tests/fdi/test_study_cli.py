"""``acsflow fdi thresholds|table|robustness`` on a reduced grid (real runs), bad input."""

import pytest

from acsflow import cli
from acsflow.fdi.studies import one_axis
from acsflow.runtime.streaming import read_rrd

SMALL = one_axis.Grid(setpoints=(5.0,), speeds=(25.0,), design_seeds=(1, 2), check_seeds=(4,),
                      noise_steps=(50,), noise_setpoints=(5.0,))
"""A reduced grid, passed to the commands (``args.grid``; the CLI's is the thesis's)."""


@pytest.fixture
def small(monkeypatch, tmp_path):
    monkeypatch.setattr("acsflow.fdi.scenarios.sweep.CACHE_DIR", str(tmp_path / "data"))
    return tmp_path


def command(argv) -> int:
    """``acsflow ARGV`` on the reduced grid (the parser and command functions of the CLI)."""
    args = cli.build_parser().parse_args(argv)
    args.grid = SMALL
    return args.func(args)


def test_table_thresholds_and_robustness_write_their_files(small, capsys):
    out = str(small / "fdi")
    assert command(["fdi", "thresholds", "--quiet", "--out", out]) == 0
    assert "false alarms on 1 unseen fault-free runs" in capsys.readouterr().out
    assert command(["fdi", "table", "vbus", "--quiet", "--out", out]) == 0
    text = capsys.readouterr().out
    row = next(line for line in text.splitlines() if line.startswith("| 5 deg | SS |"))
    cells = [c.strip() for c in row.split("|")[3:-1]]
    assert cells[:5] == ["D"] * 5 and cells[5] == "UD"  # 8 -> 0 .. 4 V seen, 5 V not
    for ext in ("md", "csv", "png", "rrd"):
        assert (small / "fdi" / f"table_vbus_recall_yaw.{ext}").stat().st_size > 0
    recorded = read_rrd(str(small / "fdi" / "table_vbus_recall_yaw.rrd"))
    assert "/table_vbus/vbus_4V/yaw/fdi/residual/filtered" in recorded
    assert command(["fdi", "robustness", "--quiet", "--out", out]) == 0
    row = next(x for x in capsys.readouterr().out.splitlines() if x.startswith("| +50 % |"))
    assert row.endswith("| no |")  # no false alarm (2 design runs: a short excursion at most)
    assert (small / "fdi" / "robustness_yaw.png").stat().st_size > 0


def test_missing_model_is_one_line_exit_2(tmp_path, capsys):
    code = cli.main(["fdi", "table", "vbus", "--model", str(tmp_path / "none.npz")])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no such model file" in err[0]


def test_model_out_of_bounds_is_one_line_naming_file_and_field(tmp_path, capsys):
    from acsflow.fdi.observers.model import load_model, save_model

    model = load_model(cli_root("models", "yaw.npz"))
    model.tau_max = 1e12  # recall would try to allocate terabytes
    bad = str(tmp_path / "big.npz")
    save_model(model, bad)
    assert cli.main(["fdi", "table", "vbus", "--model", bad]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{bad}: tau_max = " in err[0] and "out of bounds" in err[0], err


def cli_root(*parts):
    import os

    return os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__)))), *parts)
