"""The envelope campaign: its scenarios, its generated diagram, and its scoring on hand-built
cases (fdi/scenarios/envelope_campaign.py, fdi/studies/campaign_diagram.py,
fdi/studies/campaign_table.py)."""

import math
import os

import numpy as np
import pytest

from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios import envelope, parameters
from acsflow.fdi.scenarios import envelope_campaign as ec
from acsflow.fdi.studies import campaign_diagram as cd
from acsflow.fdi.studies import campaign_table as ct
from acsflow.fdi.studies.envelope_campaign import FaultFate
from acsflow.fdi.vocabulary import Declaration, Fault, Scenario


def test_committed_diagram_runs_as_the_built_one():
    """diagrams/fdi/campaign.yaml (regenerate: python -m acsflow.fdi.studies.campaign_diagram)
    and campaign_diagram.builder(), alone and under the campaign's overrides: the same leaves
    with the same parameter values, wires, step, log and generated loop."""
    import pickle

    from acsflow.fdi.registry import REGISTRY
    from acsflow.runtime import codegen
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram

    cases = [{}, *ec.parameters_of(ec.draw(envelope.load(), 2, 5))]  # {}: the defaults
    built = cd.builder().build(REGISTRY, cases, 60.0)
    loaded = load_diagram(cd.DIAGRAM, REGISTRY, cases, 60.0)
    assert list(built.nodes) == list(loaded.nodes)
    assert pickle.dumps([n.params for n in built.nodes.values()]) == \
        pickle.dumps([n.params for n in loaded.nodes.values()])
    assert [(w.src, w.dst) for w in built.wires] == [(w.src, w.dst) for w in loaded.wires]
    assert (built.simulation, built.log) == (loaded.simulation, loaded.log)
    assert codegen.generate(resolve(built)) == codegen.generate(resolve(loaded))


def test_the_plant_diagram_resolves_and_logs_what_every_chain_reads():
    from acsflow.fdi.registry import REGISTRY
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram

    cases = ec.parameters_of(ec.draw(envelope.load(), 2, 5))
    plan = resolve(load_diagram(cd.DIAGRAM, REGISTRY, cases, 60.0))
    assert plan.batch == 2
    logged = {s.key for s in plan.logged}
    assert {f"acs.{src}" for src, _ in cd.INPUTS} <= logged
    assert {c.name for c in cd.CHAINS} >= {"atdnn", "linear", "baseline", "physics",
                                           "physics_cusum"}
    assert len(cd.CHAINS) == 12
    for c in cd.CHAINS:  # every chain's detector file is one of diagrams/fdi/detectors/
        assert os.path.isfile(c.spec.file) and c.rule in ("rule", "cusum")
    assert [c.name for c in cd.CHAINS] == [  # the tables' rows (docs/envelope.md)
        "atdnn", "linear", "baseline", "physics", "physics_cusum", "atdnn@env", "linear@env",
        "baseline@env", "linear@env_cusum", "atdnn@env_cusum", "atdnn_envelope",
        "atdnn_envelope_cusum"]
    assert [c.name for c in cd.SCORED] == [c.name for c in cd.CHAINS] + [
        "physics+iso", "physics_cusum+iso", "atdnn_envelope+iso"]


def test_draw_is_reproducible_and_faults_on_a_wheel_do_not_overlap():
    env = envelope.load()
    a, b = ec.draw(env, 12, 3), ec.draw(env, 12, 3)
    assert a == b and a != ec.draw(env, 12, 4)
    kinds = set()
    for case in a:
        assert [s.axis for s in case.axes] == list(AXES)
        for axis in AXES:
            mine = sorted((f for f in case.faults if f.axis == axis), key=lambda f: f.onset_min)
            assert len(mine) <= ec.MAX_FAULTS
            for f, g in zip(mine, mine[1:], strict=False):
                assert g.onset_min >= f.removal_min + 60.0 - 1e-6
            for f in mine:
                assert 60.0 <= f.onset_min and f.removal_min <= env.duration_min - 60.0
                kinds.add((f.kind, f.magnitude))
    assert len(kinds) == 6  # every kind x class drawn
    across = [(f, g) for c in a for f in c.faults for g in c.faults
              if f.axis < g.axis and f.onset_min < g.removal_min and g.onset_min < f.removal_min]
    assert across  # faults on different wheels overlap


def test_parameters_pad_schedules_and_fault_rows():
    env = envelope.load()
    cases = ec.draw(env, 3, 8)
    over = ec.parameters_of(cases)
    for key in ("acs.roll_changes_min", "acs.yaw_changes_deg", "acs.pitch_vbus_faults"):
        assert len({len(o[key]) for o in over}) == 1
    o, case = over[0], cases[0]
    assert o["seed"] == case.seed and "roll_temperature_c" in o
    rows = [r for a in AXES for k in ("vbus", "current") for r in o[f"acs.{a}_{k}_faults"]
            if r[0] < env.duration_min]
    assert len(rows) == len(case.faults)
    never = [r for a in AXES for k in ("vbus", "current") for r in o[f"acs.{a}_{k}_faults"]
             if r[0] >= env.duration_min]  # padding rows: after the run, nominal values
    assert len(never) == 3 * 2 * ec.MAX_FAULTS - len(case.faults)
    assert {(r[0], r[1]) for r in never} == {(env.duration_min + 1.0,) * 2}
    assert o["acs.disturbance_bias"] == [s.bias for s in case.axes]
    busy = next(c for c in cases if any(s.changes_min for s in c.axes))
    with pytest.raises(ValueError, match="setpoint changes, more than 0"):
        parameters.acs(busy, env.duration_min, "acs.", changes=0)


# ----- scoring on hand-built cases -----
def _case(*faults, duration_min=1000.0):
    return Scenario((), tuple(faults), 1, duration_min)


def _fate(acts_min=math.nan, samples=0, err=0.0):
    return FaultFate(acts_min, samples, err)


def test_fault_rows_and_summary_hand_built():
    f1 = Fault("roll", "vbus", 1.0, 100.0, 200.0)      # large, acts at 101, declared 103
    f2 = Fault("pitch", "current", 0.5, 100.0, 300.0)  # small, never acts, not declared
    f3 = Fault("yaw", "vbus", 3.0, 400.0, 500.0)       # medium, acts at 420, declared 450
    cases = [_case(f1, f2), _case(f3)]
    fates = [[_fate(101.0, 50, 5.0), _fate()], [_fate(420.0, 30, 0.2)]]
    declared = [[Declaration("roll", 103.0, 100.5, "large", 2e-2),
                 Declaration("yaw", 150.0, 140.0, "small", 1e-3)],
                [Declaration("yaw", 450.0, 421.0, "large", 9e-3),
                 Declaration("roll", 460.0, 440.0, "small", 2e-3)]]
    rows = ct.fault_rows("x", cases, declared, fates)
    assert [(r.axis, r.declared_min, r.acting_delay_min) for r in rows][0] == \
        ("roll", 103.0, pytest.approx(2.0))
    assert math.isnan(rows[1].declared_min) and not rows[1].acts
    assert rows[2].delay_min == 50.0 and rows[2].acting_delay_min == 30.0
    assert rows[0].severity == "large" and rows[2].severity == "large"
    assert not rows[0].compensable and rows[2].compensable
    s = ct.summarise("x", cases, declared, rows)
    assert s.by_class[("vbus", "large")] == (1, 1, 1, 1)
    assert s.by_class[("current", "small")] == (1, 0, 0, 0)
    assert s.by_class[("vbus", "medium")] == (1, 1, 1, 1)
    assert s.detected_acting == (2, 2)
    assert s.median_delay_min == pytest.approx(16.0)  # delays 2 and 30
    assert s.p90_delay_min == pytest.approx(27.2)
    # yaw at 150 and roll at 460: in another wheel's fault window -> isolation errors,
    # and false alarms (no fault on their own axis)
    assert s.score.false_alarms == 2 and s.score.isolation_errors == 2
    assert s.score.magnitude_accuracy == pytest.approx(0.5)  # large right, 3 V is medium
    free_h = (3 * 1000 - 160 - 260 + 3 * 1000 - 160) / 60.0
    assert s.score.false_alarms_per_1000h == pytest.approx(2000.0 / free_h)
    assert ct.confusion(rows) == {("large", "large"): 1, ("medium", "large"): 1}
    md = ct.markdown([s])
    assert "| x | 2/2 |" in md and "1/1: 2.0 / 2.0" in md and "- (1)" in md


def test_csv_of_rows(tmp_path):
    rows = ct.fault_rows("x", [_case(Fault("roll", "vbus", 1.0, 100.0, 200.0))],
                         [[Declaration("roll", 110.0, 101.0, "large", 1e-2)]], [[_fate(101.0, 20)]])
    ct.write_csv(rows, str(tmp_path / "f.csv"))
    head, line = (tmp_path / "f.csv").read_text().splitlines()
    assert head.startswith("chain,scenario,axis,kind,value,magnitude,onset_min")
    assert line.startswith("x,0,roll,vbus,1,large,100,200,101,True")
    assert line.endswith(",large,0.01")  # the deficit, N*m, not rounded away


@pytest.mark.slow
def test_a_two_scenario_short_campaign_runs_and_scores(tmp_path, monkeypatch):
    """Two 30-min scenarios of the campaign diagram (faults forced early), every chain.
    The chains' replays of 300 samples pick their engine (``auto``: the generated loop in
    Python, the same results bit for bit) instead of compiling structures of their own."""
    from acsflow.fdi.studies import envelope_campaign as study
    from acsflow.fdi.studies import replays

    monkeypatch.setattr(study, "RUN_DIR", str(tmp_path))
    monkeypatch.setattr(replays, "BACKEND", "auto")
    env = envelope.load()
    from dataclasses import replace

    cases = ec.draw(replace(env, duration_min=30.0), 2, 11, settle_min=2.0, tail_min=2.0,
                    length_min=(10.0, 12.0), counts=(1,), weights=(1.0,))
    res = study.run_batch(cases, "short", progress=False)
    summ, rows = study.summaries(cases, res)
    assert [s.chain for s in summ] == [c.name for c in cd.SCORED]
    assert len(rows) == len(cd.SCORED) * sum(len(c.faults) for c in cases)
    assert all(np.isfinite(s.score.fault_free_hours) for s in summ)
    assert [len(f) for f in res.fates] == [len(c.faults) for c in cases]


def test_severity_calibration_finds_the_separating_boundaries():
    faults = [Fault("roll", "vbus", v, 100.0, 200.0) for v in (4.5, 3.0, 1.0)]
    deficits = [5e-4, 3e-3, 2e-2]  # small, medium, large
    cases = [_case(f) for f in faults]
    declared = [[Declaration("roll", 120.0, 100.0, "small", d)] for d in deficits]
    rows = ct.fault_rows("x", cases, declared, [[_fate(100.0, 20)]] * 3)
    assert ct.agreement(rows, 1e-3, 8e-3) == 1.0
    assert ct.agreement(rows, 1e-4, 2e-4) == pytest.approx(1 / 3)  # all large
    m, big, a = ct.calibrate(rows)
    assert a == 1.0 and 5e-4 < m <= 3e-3 and 3e-3 < big <= 2e-2


def test_cli_envelope_bad_input_is_one_line(tmp_path, monkeypatch, capsys):
    from acsflow import cli
    from acsflow.fdi.studies import envelope_campaign as study

    monkeypatch.setattr(study, "RUN_DIR", str(tmp_path))
    assert cli.main(["fdi", "campaign", "--envelope", "--n", "0", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--n and --batch must be at least 1" in err[0]
    code = cli.main(["fdi", "campaign", "--envelope", "--n", "3", "--seed", "77", "--done-only",
                     "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "no batch of campaign seed 77" in err[0]
    for only, message in (("2,5", "--only: no scenario 5 among the campaign's 3 (0-2)"),
                          ("2,x", "--only 2,x: give scenario numbers")):
        code = cli.main(["fdi", "campaign", "--envelope", "--n", "3", "--only", only,
                         "--out", str(tmp_path)])
        err = capsys.readouterr().err.strip().splitlines()
        assert code == 2 and len(err) == 1 and message in err[0], err
