"""Executors (runtime/executors.py): a sweep gives the same results bit for bit in one
batched run, in chunks, on a process pool and on a Dask LocalCluster."""

from __future__ import annotations

import os

import numpy as np
import pytest

from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.executors import (
    Batch,
    BatchedExecutor,
    ProcessExecutor,
    make_executor,
)
from acsflow.runtime.results import Results
from acsflow.runtime.scheduler import NonFiniteError

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AXIS = os.path.join(ROOT, "diagrams", "axis.yaml")
SWEEP = Batch(AXIS, [{"seed": 1, "setpoint_deg": 5.0}, {"seed": 2, "setpoint_deg": 5.0},
                     {"seed": 1, "setpoint_deg": 6.0}, {"seed": 7, "setpoint_deg": 4.0}],
              duration=60.0)

# Not compilable (TransferFunction): the workers fall back to the interpreter.
def fallback(path: str, gain: bool = False) -> str:
    """Noise through a transfer function (not compilable: the interpreter) into a lag
    (tau a parameter), written by the builder to ``path``; ``gain``: a Gain (k a parameter)
    instead of the transfer function."""
    b = DiagramBuilder("fallback")
    tau = b.parameter("tau", 0.2)
    b.add("noise", "Disturbance", params={"sigma": 1.0, "sample_s": 0.05})
    if gain:
        b.add("tf", "Gain", params={"k": b.parameter("k", 1.0)})
    else:
        b.add("tf", "TransferFunction", params={"num": [1.0], "den": [0.5, 1.0]})
    b.add("lag", "FirstOrderLag", params={"tau_s": tau})
    b.connect("noise.disturbance", "tf.u")
    b.connect("tf.y", "lag.u")
    b.simulation(dt=0.01, duration=2.0, seed=0)
    b.log("tf.y", "lag.y", "noise.disturbance", every=0.1)
    return b.save(path)


def assert_same(a: Results, b: Results):
    assert list(a.signals) == list(b.signals)
    assert a.time.tobytes() == b.time.tobytes()
    for key in a.signals:
        assert a[key].shape == b[key].shape, key
        assert a[key].tobytes() == b[key].tobytes(), key


@pytest.fixture(scope="module")
def reference():
    pytest.importorskip("numba")
    with BatchedExecutor() as ex:
        (res,) = ex.run([SWEEP])
    assert res.meta["backend"] == "compiled" and res.meta["batch"] == 4
    assert len(res.meta["executor"]["chunks"]) == 1
    return res


def test_chunks_in_process_equal_one_batched_run(reference):
    with BatchedExecutor() as ex:
        one, three = ex.run([SWEEP, Batch(AXIS, SWEEP.scenarios[1:], 60.0)], chunk=1)
    assert len(one.meta["executor"]["chunks"]) == 4 and len(three.meta["executor"]["chunks"]) == 3
    assert_same(reference, one)
    assert_same(reference.scenario(2), three.scenario(1))
    assert one.meta["seeds"] == [1, 2, 1, 7]


def test_process_pool_equals_batched(reference):
    with ProcessExecutor(workers=2) as ex:
        (res,) = ex.run([SWEEP])
    chunks = res.meta["executor"]["chunks"]
    assert [c["first"] for c in chunks] == [0, 2] and all(c["compile_cached"] for c in chunks)
    assert_same(reference, res)


def test_dask_local_cluster_equals_batched(reference):
    pytest.importorskip("distributed")
    with make_executor("dask", workers=2) as ex:
        assert ex.workers == 2 and ex.cluster is not None
        (res,) = ex.run([SWEEP], chunk=1)
    chunks = res.meta["executor"]["chunks"]
    assert len(chunks) == 4 and all(c["backend"] == "compiled" for c in chunks)
    first = {}  # a worker's first chunk loads the compiled loop from the on-disk cache
    for c in chunks:
        first.setdefault(c["worker"], c)
    assert all(c["compile_cached"] for c in first.values())
    assert_same(reference, res)


def test_interpreter_fallback_on_a_process_pool(tmp_path):
    path = fallback(os.path.join(str(tmp_path), "fallback.yaml"))
    sweep = Batch(path, [{"seed": s, "tau": 0.1 * (s + 1)} for s in range(3)])
    with BatchedExecutor() as ex:
        (ref,) = ex.run([sweep])
    with ProcessExecutor(workers=2) as ex:
        (res,) = ex.run([sweep], chunk=2)
    assert ref.meta["backend"] == res.meta["backend"] == "interpreted"
    assert [c["scenarios"] for c in res.meta["executor"]["chunks"]] == [2, 1]
    assert_same(ref, res)


def test_nonfinite_stop_is_cut_where_the_batched_run_stops(tmp_path):
    """Scenario 2 blows up (division by a zero time constant is refused, so: a huge
    gain); chunked, the error names scenario 2 and every chunk is cut at its row."""
    path = fallback(os.path.join(str(tmp_path), "nan.yaml"), gain=True)
    sweep = Batch(path, [{"seed": 0}, {"seed": 1}, {"seed": 2, "k": 1e308},
                         {"seed": 3}], backend="interpreted")
    errors = []
    for chunk in (None, 1):
        with pytest.raises(NonFiniteError) as info:
            BatchedExecutor().run([sweep], chunk=chunk)
        errors.append(info.value)
    assert str(errors[0]) == str(errors[1]) and "scenario 2" in str(errors[1])
    assert_same(errors[0].results, errors[1].results)


def test_cli_executor_option(tmp_path, capsys):
    pytest.importorskip("numba")
    from acsflow.cli import main

    a, b = (os.path.join(str(tmp_path), f"{n}.npz") for n in "ab")
    common = ["run", AXIS, "--duration", "60", "--quiet", "--batch", "seed=1,2,1,7",
              "--batch", "setpoint_deg=5,5,6,4"]
    assert main([*common, "--out", a]) == 0
    assert main([*common, "--out", b, "--executor", "processes", "--chunk", "2"]) == 0
    assert_same(Results.load(a), Results.load(b))
    assert "processes" in capsys.readouterr().out
    assert main([*common, "--executor", "processes", "--checkpoint",
                 os.path.join(str(tmp_path), "c.ckpt")]) == 2
    assert np.asarray(Results.load(b).meta["executor"]["workers"]) >= 1
