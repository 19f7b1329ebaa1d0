"""The run driver's log buffers (runtime/driver.py): allocated, not NaN-filled, so a run
that stops early must keep exactly the rows its engine wrote; the time axis of a run is
(0, log step, T) and its array is k * step, bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from acsflow.blocks.registry import REGISTRY
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.compiled import simulate_compiled
from acsflow.runtime.graph import resolve
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.results import TimeAxis
from acsflow.runtime.scheduler import NonFiniteError, RunOptions, simulate

pytestmark = pytest.mark.filterwarnings("ignore:overflow encountered")

ENGINES = {"interpreted": simulate,
           "python": lambda plan, sinks=(), options=None: simulate_compiled(
               plan, sinks, options, tier="python")}


def overflow(tmp_path, dt=0.1, duration=4.0, every=None):
    """y = k * t: inf once k * t > 1.8e308; scenario 0 (k = 1) never fails, scenario 1
    (k = 1e308) does at t = 1.8 s (tick 18 at dt = 0.1)."""
    b = DiagramBuilder("overflow")
    b.add("clock", "Clock")
    b.add("g", "Gain", params={"k": 1.0})
    b.connect("clock.y", "g.u")
    b.simulation(dt=dt, duration=duration)
    b.log("g.y", every=every)
    path = tmp_path / "overflow.yaml"
    b.save(str(path))
    return resolve(load_diagram(str(path), REGISTRY, [{}, {"g.k": 1e308}]))


@pytest.mark.parametrize("engine", sorted(ENGINES))
def test_a_stopped_run_keeps_only_the_rows_before_the_failure(tmp_path, engine):
    plan = overflow(tmp_path)
    with pytest.raises(NonFiniteError, match=r"g\.y .*scenario 1, at t = 1\.8 s") as err:
        ENGINES[engine](plan)
    r = err.value.results
    assert r.samples == len(r.time) == 18 == len(r["g.y"])  # ticks 0 .. 17, nothing after
    t = np.arange(18) * 0.1
    np.testing.assert_array_equal(r.time, t)
    np.testing.assert_array_equal(r["g.y"][:, 0], t)  # every kept row written, no garbage
    np.testing.assert_array_equal(r["g.y"][:, 1], 1e308 * t)
    assert np.isfinite(r["g.y"]).all()


@pytest.mark.parametrize("engine", sorted(ENGINES))
def test_marked_failure_runs_on_and_every_row_is_written(tmp_path, engine):
    plan = overflow(tmp_path)
    r = ENGINES[engine](plan, options=RunOptions(on_nonfinite="mark"))
    assert r.meta["failed_scenarios"] == [1] and r.samples == 41
    np.testing.assert_array_equal(r["g.y"][:, 0], np.arange(41) * 0.1)
    assert np.isinf(r["g.y"][18:, 1]).all() and np.isfinite(r["g.y"][:18, 1]).all()


def test_a_sink_sees_only_filled_rows(tmp_path):
    """Every ``write(results, filled)``: its rows below ``filled`` are final (already the
    values of the finished run), whatever the chunk."""
    seen = []

    class Sink:
        def write(self, results, filled):
            seen.append((filled, results["g.y"][:filled, 0].copy()))

        def close(self, results):
            pass

    plan = overflow(tmp_path, duration=2.0)
    r = simulate_compiled(plan, [Sink()], RunOptions(on_nonfinite="mark", chunk_steps=7),
                          tier="python")
    assert [f for f, _ in seen][:3] == [7, 14, 21]
    for filled, rows in seen:
        np.testing.assert_array_equal(rows, r["g.y"][:filled, 0])


def test_the_time_axis_is_start_plus_step_k(tmp_path):
    """Logged every 0.3 s at dt = 0.1: T = 40 // 3 + 1 rows at k * 0.3 s, the same bits as
    np.arange(T) * (3 * 0.1); the array is made only when asked for."""
    plan = overflow(tmp_path, every=0.3)
    r = simulate(plan, options=RunOptions(on_nonfinite="mark"))
    assert r.axis == TimeAxis(0.0, 3 * 0.1, 14) and r.samples == 14
    assert r._time is None  # not made by the run
    assert r.time.tobytes() == (np.arange(14) * (3 * 0.1)).tobytes()
    np.testing.assert_array_equal(r["g.y"][:, 0], np.arange(0, 41, 3) * 0.1)  # ticks 0, 3, ..


def test_the_partial_file_of_a_stopped_run_holds_only_its_filled_rows(tmp_path, capsys):
    from acsflow.cli import main
    from acsflow.runtime.results import Results

    overflow(tmp_path)  # writes overflow.yaml
    out = str(tmp_path / "r.npz")
    assert main(["run", str(tmp_path / "overflow.yaml"), "--batch", "g.k=1,1e308", "--quiet",
                 "--backend", "interpreted", "--out", out]) == 2
    assert "partial results up to the failure written to" in capsys.readouterr().err
    with np.load(str(tmp_path / "r.partial.npz")) as raw:
        assert "time" not in raw.files and raw["g.y"].shape == (18, 2)
    r = Results.load(str(tmp_path / "r.partial.npz"))
    assert r.axis == TimeAxis(0.0, 0.1, 18) and r.meta["partial"] == "non-finite"
    np.testing.assert_array_equal(r["g.y"][:, 1], 1e308 * (np.arange(18) * 0.1))
