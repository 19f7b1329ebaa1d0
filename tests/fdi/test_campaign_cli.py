"""``acsflow fdi campaign`` end to end on a tiny campaign (2 scenarios, reduced design set)."""

import pytest

from acsflow import cli
from acsflow.fdi.studies import one_axis


@pytest.fixture
def small_grid(monkeypatch):
    monkeypatch.setattr(one_axis, "SETPOINTS", (5.0,))
    monkeypatch.setattr(one_axis, "SPEEDS", (25.0,))
    monkeypatch.setattr(one_axis, "DESIGN_SEEDS", (1, 2))
    monkeypatch.setattr(one_axis, "CHECK_SEEDS", (4,))


def test_campaign_scores_every_detector(tmp_path, small_grid, monkeypatch, capsys):
    monkeypatch.setattr("acsflow.fdi.scenarios.sweep.CACHE_DIR", str(tmp_path / "data"))
    code = cli.main(["fdi", "campaign", "--n", "2", "--seed", "3", "--quiet",
                     "--detectors", "atdnn,linear,baseline", "--out", str(tmp_path)])
    assert code == 0
    out = capsys.readouterr().out
    for name in ("atdnn", "linear", "baseline"):
        assert f"| {name} | " in out
    text = (tmp_path / "campaign_3.md").read_text()
    assert "Detection rate by kind and magnitude class" in text


def test_unknown_detector_is_one_line_exit_2(tmp_path, capsys):
    code = cli.main(["fdi", "campaign", "--detectors", "atdnn,svm", "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown detector 'svm'" in err[0]
