"""``acsflow fdi campaign``: a tiny campaign (2 scenarios, a reduced design grid), bad input."""

from acsflow import cli
from acsflow.fdi.studies import one_axis

SMALL = one_axis.Grid(setpoints=(5.0,), speeds=(25.0,), design_seeds=(1, 2), check_seeds=(4,))
"""A reduced design and check grid (passed in: the thesis's is the default)."""


def test_campaign_scores_every_detector(tmp_path, monkeypatch):
    from acsflow.fdi.observers.detectors import MODELS_DIR
    from acsflow.fdi_commands.campaign import markdown, run_campaign

    monkeypatch.setattr("acsflow.fdi.scenarios.sweep.CACHE_DIR", str(tmp_path / "data"))
    names = ["atdnn", "linear", "baseline"]
    scores, scenarios, checks = run_campaign(2, 3, names, MODELS_DIR, False, grid=SMALL)
    text = markdown(scores, scenarios, checks, 3 * len(one_axis.check_cases("yaw", SMALL)))
    for name in names:
        assert f"| {name} | " in text and f"| {checks[name]} / 3 |" in text
    assert "Detection rate by kind and magnitude class" in text
    assert len(scenarios) == 2 and set(scores) == set(names)


def test_unknown_detector_is_one_line_exit_2(tmp_path, capsys):
    code = cli.main(["fdi", "campaign", "--detectors", "atdnn,svm", "--out", str(tmp_path)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "unknown detector 'svm'" in err[0]
