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


def test_campaign_runs_on_a_local_dask_cluster_equal_the_in_process_ones(tmp_path):
    """``--executor dask``: the campaign's one-axis runs (fdi/scenarios/campaign.py
    scenarios, the baseline detector with its committed curves in the loop) on a local
    Dask cluster of 2 workers, in chunks, equal the in-process batched run bit for bit
    (each simulated: separate cache folders)."""
    import os

    import numpy as np

    from acsflow.fdi.observers.detectors import MODELS_DIR, Detector
    from acsflow.fdi.scenarios import campaign
    from acsflow.runtime.executors import make_executor
    from acsflow.runtime.simulator import executing

    scenarios = campaign.draw_scenarios(3, 5, duration_min=60.0, settle_min=10.0,
                                        tail_min=5.0, fault_len_min=(5.0, 15.0))
    cases = [campaign.axis_scenario(s, "yaw") for s in scenarios]
    det = Detector("baseline", MODELS_DIR)
    curves = os.path.join(MODELS_DIR, "yaw_baseline_thresholds.npz")

    def runs(folder):
        return one_axis.run(cases, "dask_check", det, "yaw", curves, duration_s=3600.0,
                            cache_dir=str(tmp_path / folder), progress=False)

    here = runs("here")
    with make_executor("dask", workers=2) as ex:
        sent = []
        run = ex.run
        ex.run = lambda batches, chunk=None: sent.append(len(batches)) or run(batches, chunk)
        with executing(ex):
            there = runs("there")
    assert sent == [1]  # the sweep went to the cluster
    assert set(there.signals) == set(here.signals) == set(one_axis.SIGNALS)
    for k in here.signals:
        np.testing.assert_array_equal(there[k], here[k])
    assert here["axis.setpoint"].shape[0] == 3


def test_campaign_and_case_take_the_executor_options(monkeypatch, capsys):
    """The executor given is the one the study's sweeps see (runtime/simulator.py)."""
    from acsflow.fdi_commands import campaign as command
    from acsflow.fdi_commands import threeaxis
    from acsflow.runtime.simulator import current_executor

    seen = []

    def spy(*args, **kwargs):
        seen.append(current_executor())
        raise RuntimeError("stop here")

    monkeypatch.setattr(command, "run_campaign", spy)
    monkeypatch.setattr(threeaxis, "_errors", spy)
    assert cli.main(["fdi", "campaign", "--executor", "processes", "--workers", "1",
                     "--detectors", "baseline"]) == 2
    assert cli.main(["fdi", "case", "F1", "--executor", "processes", "--workers", "1"]) == 2
    assert cli.main(["fdi", "campaign", "--detectors", "baseline"]) == 2
    assert [getattr(e, "kind", None) for e in seen] == ["processes", "processes", None]
    assert current_executor() is None
    err = capsys.readouterr().err
    assert err.count("stop here") == 3
    assert cli.main(["fdi", "campaign", "--workers", "0"]) == 2
    assert "--workers must be >= 1" in capsys.readouterr().err
