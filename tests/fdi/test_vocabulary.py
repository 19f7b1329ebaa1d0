"""The FDI vocabulary (fdi/vocabulary.py) and its one conversion to parameters per diagram
family (fdi/scenarios/parameters.py): "never" is a number only where a block needs one."""

import math

import numpy as np
import pytest

from acsflow.blocks.environment import FaultSchedule
from acsflow.fdi.plant import AXES
from acsflow.fdi.scenarios import parameters
from acsflow.fdi.vocabulary import (
    Conditions,
    Declaration,
    Fault,
    Match,
    Scenario,
    match,
    never_min,
)
from acsflow.runtime.harness import BlockHarness


def test_a_fault_never_removed_covers_every_later_time():
    f = Fault("yaw", "vbus", 3.0, 100.0)
    assert f.removal_min is None and f.until_min() == math.inf and f.until_min(600.0) == 600.0
    assert f.covers(1e12, 0.0) and not f.covers(99.9, 60.0)
    assert Fault("yaw", "current", 0.3, 100.0, 200.0).covers(260.0, 60.0)
    assert not Fault("yaw", "current", 0.3, 100.0, 200.0).covers(260.1, 60.0)
    for bad in (("yaw", "bus", 3.0, 1.0), ("yaw", "vbus", -1.0, 1.0),
                ("yaw", "vbus", 3.0, 5.0, 5.0)):
        with pytest.raises(ValueError):
            Fault(*bad)
    assert Fault("w2", "loss", 0.0, 30.0).magnitude == "large"


def test_match_pairs_the_first_declaration_in_each_window():
    f = Fault("roll", "vbus", 1.0, 100.0, 200.0)
    d = [Declaration("roll", 150.0, 120.0), Declaration("roll", 110.0, 100.0, "large"),
         Declaration("pitch", 120.0, 100.0)]
    pairs, extra = match(d, [f], grace_min=60.0)
    assert pairs == [Match(f, d[1])] and pairs[0].delay_min == 10.0 and extra == [d[2]]
    assert math.isnan(match([], [f])[0][0].delay_min)


def test_fault_rows_write_never_as_a_time_after_the_run():
    sc = Scenario((Conditions("yaw"),), (Fault("yaw", "vbus", 3.0, 10.0),
                                        Fault("yaw", "loss", 0.0, 20.0)))
    assert never_min(60.0) == 61.0
    rows = parameters.fault_rows(sc, "yaw", "vbus", 60.0, rows=3)
    assert rows == [[10.0, 61.0, 3.0], [20.0, 61.0, 0.0], [61.0, 61.0, 8.0]]
    assert parameters.fault_rows(sc, "yaw", "current", 60.0, rows=1) == [[61.0, 61.0, 1.0]]
    with pytest.raises(ValueError, match="2 vbus faults, more than 1"):
        parameters.fault_rows(sc, "yaw", "vbus", 60.0, rows=1)
    # the block: the faults act from their onsets to the last sample, the padding row never
    h = BlockHarness(FaultSchedule, scenarios=[{"vbus_faults": rows}])
    assert [float(np.ravel(h.outputs(60.0 * t)["v_bus"])[0]) for t in (5.0, 15.0, 30.0, 60.0)] == \
        [8.0, 3.0, 0.0, 0.0]


def test_faults_of_reads_back_what_fault_rows_wrote():
    faults = (Fault("roll", "vbus", 3.0, 80.0), Fault("pitch", "current", 0.3, 120.0, 200.0))
    sc = Scenario(tuple(Conditions(a) for a in AXES), faults)
    p = parameters.acs(sc, 240.0)
    assert set(p) == {f"{a}_{k}_faults" for a in AXES for k in ("vbus", "current")}
    assert parameters.faults_of(p, AXES, 240.0) == list(faults)


def test_batch_pads_per_wheel_and_kind_and_schedules_to_the_longest():
    a = Scenario((Conditions("yaw", 5.0, (10.0, 20.0), (2.0, 3.0)),),
                 (Fault("yaw", "vbus", 3.0, 10.0),))
    b = Scenario((Conditions("yaw", 4.0, (), ()),))
    pa, pb = parameters.batch([a, b], parameters.one_axis, 100.0)
    assert pb["changes_min"] == [101.0, 102.0] and pb["changes_deg"] == [4.0, 4.0]
    assert pa["changes_min"] == [10.0, 20.0]
    assert pb["vbus_faults"] == [[101.0, 101.0, 8.0]] and pa["current_faults"] == []
    assert "seed" not in pa and pa["inertia"] == 22.0  # None: the diagram's own value
