"""FromRecords: one recorded row per hit, held between hits, any batch; errors in one line."""

import json

import numpy as np
import pytest

from acsflow.blocks.playback import FromRecords
from acsflow.registry import REGISTRY
from acsflow.runtime.graph import resolve
from acsflow.runtime.harness import BlockHarness
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.scheduler import simulate


def _diagram(tmp_path, records, period_s=2.0, dt=0.5, duration=6.0, every=None):
    """FromRecords -> Gain (x10), logged every ``every`` (default dt)."""
    path = tmp_path / "play.yaml"
    path.write_text(json.dumps({
        "schema": 1, "diagram": "play", "parameters": {"records": records},
        "blocks": {"rec": {"type": "FromRecords",
                           "params": {"records": "$records", "period_s": period_s}},
                   "ten": {"type": "Gain", "params": {"k": 10.0}}},
        "connections": ["rec.y -> ten.u"],
        "simulation": {"dt": dt, "duration": duration, "integrator": "euler", "seed": 0},
        "log": {"every": every or dt, "signals": ["rec.y", "ten.y"]}}))
    return str(path)


def _run(path, scenarios=None):
    return simulate(resolve(load_diagram(path, REGISTRY, scenarios)))


def test_each_hit_plays_the_next_row():
    h = BlockHarness(FromRecords, records=[3.0, -1.0, 7.5], period_s=6.0)
    x = h.initial_state()
    played = []
    for k in range(3):
        played.append(h.outputs(t=6.0 * k, x=x)["y"])
        x = h.update(t=6.0 * k, x=x)
    assert played == [3.0, -1.0, 7.5]


def test_rows_are_held_between_hits_of_a_slower_rate(tmp_path):
    """period 2 s on a 0.5-s base step: each row for 4 steps, read by a base-rate Gain."""
    r = _run(_diagram(tmp_path, [1.0, 2.0, 3.0, 4.0]))
    np.testing.assert_array_equal(r["rec.y"][:, 0], np.repeat([1.0, 2.0, 3.0, 4.0], 4)[:13])
    np.testing.assert_array_equal(r["ten.y"], 10.0 * r["rec.y"])
    np.testing.assert_array_equal(r.time, np.arange(13) * 0.5)


def test_vector_records_and_one_record_per_scenario(tmp_path):
    path = _diagram(tmp_path, [[0.0, 0.0]] * 4, period_s=2.0, dt=2.0)
    a = [[1.0, -1.0], [2.0, -2.0], [3.0, -3.0], [4.0, -4.0]]
    b = [[5.0, 50.0], [6.0, 60.0], [7.0, 70.0], [8.0, 80.0]]
    r = _run(path, [{"records": a}, {"records": b}])
    assert r["rec.y"].shape == (4, 2, 2)  # (time, scenario, component)
    np.testing.assert_array_equal(r["rec.y"][:, 0], a)
    np.testing.assert_array_equal(r["rec.y"][:, 1], b)


@pytest.mark.parametrize(("records", "message"), [
    ([1.0, 2.0, 3.0], "records too short: 3 rows for 4 hits (a 6-s run at period_s = 2 s)"),
    ([[[1.0]]], "records must be (T,) or (T, n) per scenario with T >= 1, got shape (1, 1, 1)"),
])
def test_bad_records_are_one_line_naming_file_line_and_block(tmp_path, capsys, records, message):
    from acsflow import cli

    path = _diagram(tmp_path, records)
    assert cli.main(["run", path, "--out", str(tmp_path / "r.npz")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0] and "play.yaml" in err[0] and "rec" in err[0]


def test_records_of_different_lengths_across_the_batch_are_refused(tmp_path):
    from acsflow.runtime.errors import DiagramError

    path = _diagram(tmp_path, [0.0] * 4)
    with pytest.raises((DiagramError, ValueError), match="different shapes across the batch"):
        _run(path, [{"records": [1.0] * 4}, {"records": [1.0] * 5}])
