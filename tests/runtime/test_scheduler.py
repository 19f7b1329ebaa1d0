"""The interpreted scheduler: multi-rate ticks, batch, determinism,
results files and non-finite reporting."""

from __future__ import annotations

import os

import numpy as np
import pytest

from acsflow.blocks.registry import REGISTRY
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.graph import resolve
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.results import Results
from acsflow.runtime.scheduler import NonFiniteError, RunOptions, simulate

HERE = os.path.dirname(os.path.abspath(__file__))
OSCILLATOR = os.path.join(HERE, "diagrams", "oscillator.yaml")


def run(path, scenarios=None, options=None, **kw):
    return simulate(resolve(load_diagram(path, REGISTRY, scenarios, **kw)), options=options)


# ----- the oscillator (each integrator's order: test_integrators.py) -----------------
def test_oscillator_velocity_is_minus_sine():
    r = run(OSCILLATOR)
    np.testing.assert_allclose(r["vel.y"][:, 0], -np.sin(r.time), atol=1e-6)


# ----- multi-rate ---------------------------------------------------------------------
def multirate(every: float | None = None) -> DiagramBuilder:
    """A clock through a hold and a delay at 0.05 s, at dt = 0.01 s, logged every ``every``
    seconds (None: every step)."""
    b = DiagramBuilder("multirate")
    b.add("clock", "Clock")
    b.add("hold", "ZeroOrderHold", params={"period_s": 0.05})
    b.add("delay", "UnitDelay", params={"period_s": 0.05, "x0": -1.0})
    b.add("g", "Gain", params={"k": 2.0})
    b.connect("clock.y", "hold.u")
    b.connect("clock.y", "delay.u")
    b.connect("hold.y", "g.u")
    b.simulation(dt=0.01, duration=0.2)
    b.log("clock.y", "hold.y", "delay.y", "g.y", every=every)
    return b


def test_zero_order_hold_holds_between_hits(tmp_path):
    r = run(multirate())
    k = np.arange(21)
    np.testing.assert_array_equal(r.time, k * 0.01)
    np.testing.assert_array_equal(r["clock.y"][:, 0], k * 0.01)
    np.testing.assert_array_equal(r["hold.y"][:, 0], (k // 5 * 5) * 0.01)
    # an inherited block driven by the hold runs at its rate
    np.testing.assert_array_equal(r["g.y"][:, 0], 2.0 * ((k // 5 * 5) * 0.01))


def test_unit_delay_updates_at_hits_only(tmp_path):
    r = run(multirate())
    k = np.arange(21)
    # y = x0 until the first update at tick 0 takes effect at tick 5, then u(previous hit)
    expected = np.where(k < 5, -1.0, (k // 5 * 5 - 5) * 0.01)
    np.testing.assert_array_equal(r["delay.y"][:, 0], expected)


def test_log_every_decimates(tmp_path):
    r = run(multirate(every=0.05))
    np.testing.assert_allclose(r.time, [0.0, 0.05, 0.1, 0.15, 0.2], rtol=0, atol=1e-15)
    np.testing.assert_array_equal(r["hold.y"][:, 0], np.arange(5) * 5 * 0.01)


# ----- batch --------------------------------------------------------------------------
def noisy() -> DiagramBuilder:
    """Seeded noise (sigma a parameter) through a gain into a lag."""
    b = DiagramBuilder("noisy")
    b.parameter("sigma", 1.0)
    b.add("dist", "Disturbance", params={"sigma": "$sigma", "sample_s": 0.02})
    b.add("g", "Gain", params={"k": 1.0})
    b.add("lag", "FirstOrderLag", params={"tau_s": 0.05})
    b.connect("dist.disturbance", "g.u")
    b.connect("g.y", "lag.u")
    b.simulation(dt=0.01, duration=0.5, seed=3)
    b.log("all")
    return b

SCENARIOS = [{"seed": 1, "g.k": 1.0}, {"seed": 2, "g.k": 1.0}, {"seed": 1, "g.k": -3.0,
                                                                "sigma": 0.5}]


def test_batch_equals_separate_runs(tmp_path):
    path = noisy()
    batch = run(path, SCENARIOS)
    assert batch["lag.y"].shape == (51, 3)
    for b, scenario in enumerate(SCENARIOS):
        alone = run(path, [scenario])
        assert set(alone.signals) == set(batch.signals)
        for key in alone.signals:
            np.testing.assert_allclose(batch[key][:, b], alone[key][:, 0], rtol=0, atol=1e-12)
    # the seed and the parameters really change the scenario
    d = batch["dist.disturbance"]
    assert np.std(d[:, 0]) > 0.3
    assert not np.allclose(d[:, 0], d[:, 1])
    np.testing.assert_allclose(d[:, 2], 0.5 * d[:, 0], rtol=0, atol=1e-15)
    np.testing.assert_allclose(batch["g.y"][:, 2], -3.0 * d[:, 2], rtol=0, atol=1e-15)


def test_same_seed_is_byte_identical(tmp_path):
    path = noisy()
    a, b = run(path, [{"seed": 5}]), run(path, [{"seed": 5}])
    assert a.time.tobytes() == b.time.tobytes()
    for key in a.signals:
        assert a[key].tobytes() == b[key].tobytes()
    c = run(path, [{"seed": 6}])
    assert a["lag.y"].tobytes() != c["lag.y"].tobytes()


def test_diagram_seed_used_by_default(tmp_path):
    path = noisy()
    assert run(path).meta["seeds"] == [3]
    np.testing.assert_array_equal(run(path)["lag.y"], run(path, [{"seed": 3}])["lag.y"])


# ----- results files ------------------------------------------------------------------
def test_results_save_load_round_trip(tmp_path):
    sub = DiagramBuilder("sub")
    sub.inport("u", "amp.u")
    sub.outport("y", "amp.y")
    sub.add("amp", "Gain", params={"k": 2.0})
    path = DiagramBuilder("top")
    path.add("src", "Clock")
    path.add("sub", sub)
    path.connect("src.y", "sub.u")
    path.simulation(dt=0.01, duration=0.1)
    path.log("all")
    r = run(path, [{}, {"sub/amp.k": 3.0}])
    out = tmp_path / "r.npz"
    r.save(str(out))
    with np.load(out, allow_pickle=False) as raw:
        assert set(raw.files) == {"_manifest", "src.y", "sub/amp.y"}  # time: in the manifest
    back = Results.load(str(out))
    assert set(back.signals) == {"src.y", "sub/amp.y"}
    np.testing.assert_array_equal(back.time, r.time)
    for key in r.signals:
        np.testing.assert_array_equal(back[key], r[key])
    assert back.units == r.units == {"src.y": "s", "sub/amp.y": "s"}  # the Gain passes s on
    assert back.meta["seeds"] == [0, 0] and back.meta["batch"] == 2
    np.testing.assert_allclose(back["sub/amp.y"][:, 1], 3.0 * r.time, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(back.scenario(1)["sub/amp.y"][:, 0], r["sub/amp.y"][:, 1])


# ----- non-finite values --------------------------------------------------------------
def blowup() -> DiagramBuilder:
    """A clock through two gains (g2 overflows when both k are 1e300) and a lag."""
    b = DiagramBuilder("blowup")
    b.add("clock", "Clock")
    b.add("g1", "Gain", params={"k": 1.0})
    b.add("g2", "Gain", params={"k": 1.0})
    b.add("lag", "FirstOrderLag")
    b.connect("clock.y", "g1.u")
    b.connect("g1.y", "g2.u")
    b.connect("clock.y", "lag.u")
    b.simulation(dt=0.01, duration=0.1)
    b.log("g2.y", "lag.y")
    return b
HUGE = [{}, {"g1.k": 1e300, "g2.k": 1e300}, {}]


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_nonfinite_stops_with_block_port_scenario_time(tmp_path):
    path = blowup()
    with pytest.raises(NonFiniteError, match=r"non-finite value in g2\.y \(Gain\), "
                                             r"scenario 1, at t = 0\.01 s") as info:
        run(path, HUGE)
    partial = info.value.results
    np.testing.assert_array_equal(partial.time, [0.0])  # rows before the failure
    assert np.isfinite(partial["g2.y"]).all()


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")
def test_nonfinite_mark_lets_other_scenarios_finish(tmp_path):
    path = blowup()
    r = run(path, HUGE, RunOptions(on_nonfinite="mark"))
    assert r.meta["failed_scenarios"] == [1]
    assert r.meta["failures"] == ["non-finite value in g2.y (Gain), scenario 1, at t = 0.01 s"]
    assert len(r.time) == 11
    for b in (0, 2):
        np.testing.assert_allclose(r["g2.y"][:, b], r.time, rtol=0, atol=1e-15)
        assert np.isfinite(r["lag.y"][:, b]).all()
    assert not np.isfinite(r["g2.y"][1:, 1]).any()
