"""Rerun streaming: an .rrd written during `acsflow run` reads back equal to --out."""

from __future__ import annotations

import os
import textwrap

import numpy as np

from acsflow.cli import main
from acsflow.runtime.results import Results
from acsflow.runtime.streaming import entity_path, read_rrd

SUB = """
schema: 1
inports: {u: [amp.u]}
outports: {y: amp.y}
blocks:
  amp: {type: Gain, params: {k: 2.0}}
"""

TOP = """
schema: 1
diagram: stream
blocks:
  clock: {type: Clock}
  inner: {type: sub.yaml}
  dist: {type: Disturbance, params: {sigma: 1.0, sample_s: 0.05}}
  vec: {type: Mux}
  lag: {type: FirstOrderLag, params: {tau_s: 0.2}}
connections:
  - clock.y -> inner.u
  - inner.y -> vec.a
  - dist.disturbance -> vec.b
  - lag.y -> vec.c
  - dist.disturbance -> lag.u
simulation: {dt: 0.01, duration: 1.5, seed: 4}
log: {signals: all}
"""


def files(tmp_path) -> str:
    for name, text in (("sub.yaml", SUB), ("top.yaml", TOP)):
        (tmp_path / name).write_text(textwrap.dedent(text).lstrip())
    return str(tmp_path / "top.yaml")


def run_cli(tmp_path, *extra) -> tuple[Results, dict]:
    rrd, npz = str(tmp_path / "r.rrd"), str(tmp_path / "r.npz")
    assert main(["run", files(tmp_path), "--quiet", "--rerun", rrd, "--out", npz, *extra]) == 0
    assert os.path.getsize(rrd) > 0
    return Results.load(npz), read_rrd(rrd)


def test_entity_path_mirrors_hierarchy():
    assert entity_path("axis", "wheel/rotor.speed", None) == "/axis/wheel/rotor/speed"
    assert entity_path("axis", "body.angle", 1) == "/axis/s1/body/angle"


def test_rrd_equals_out_signal_by_signal(tmp_path, capsys):
    results, streamed = run_cli(tmp_path)
    assert len(results.time) == 151
    expected = {f"/stream/{k.replace('.', '/')}": k for k in results.signals}
    assert "/stream/inner/amp/y" in expected  # subsystem path in the entity path
    assert set(streamed) == set(expected)
    for path, key in expected.items():
        t, values = streamed[path]
        np.testing.assert_allclose(t, results.time, rtol=0, atol=1e-9)
        want = results[key][:, 0].reshape(len(results.time), -1)
        np.testing.assert_array_equal(values, want)
    assert streamed["/stream/vec/y"][1].shape == (151, 3)


def test_batch_of_two_gives_scenario_paths(tmp_path, capsys):
    results, streamed = run_cli(tmp_path, "--batch", "seed=1,2")
    assert results["lag.y"].shape == (151, 2)
    for b in (0, 1):
        for key in results.signals:
            path = f"/stream/s{b}/{key.replace('.', '/')}"
            t, values = streamed[path]
            np.testing.assert_allclose(t, results.time, rtol=0, atol=1e-9)
            np.testing.assert_array_equal(
                values, results[key][:, b].reshape(len(results.time), -1))
    assert not any(p.startswith("/stream/inner") for p in streamed)
    assert not np.array_equal(streamed["/stream/s0/dist/disturbance"][1],
                              streamed["/stream/s1/dist/disturbance"][1])
