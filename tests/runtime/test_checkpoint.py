"""Checkpoint and resume (runtime/checkpoint.py): an interrupted run, resumed, gives the
uninterrupted run's results bit for bit, on both backends and through the CLI."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from acsflow.blocks._core import Block, Out, Param
from acsflow.blocks.registry import REGISTRY
from acsflow.runtime import checkpoint
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.checkpoint import CheckpointError
from acsflow.runtime.graph import resolve
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.results import Results
from acsflow.runtime.scheduler import RunOptions, simulate

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
AXIS = os.path.join(ROOT, "diagrams", "axis.yaml")
ACSFLOW = os.path.join(os.path.dirname(sys.executable), "acsflow")

# Noise drawn every tick (so the interpreter's 4096-row noise buffer is refilled during the
# run), noise at a slower rate, a held discrete output, continuous states, two scenarios.
def noisy(tmp_path, name="noisy.yaml", tau_s=0.3, boom=False) -> str:
    """Two noise rates through a lag, a 0.1-s hold and a spring-mass loop, 45 s, written by
    the builder; ``boom``: a Boom block drives the sum instead of the lag."""
    b = DiagramBuilder("noisy")
    b.add("fast", "Disturbance", params={"sigma": 1.0, "sample_s": 0.01})
    b.add("slow", "Disturbance", params={"sigma": 0.5, "sample_s": 0.05})
    b.add("lag", "FirstOrderLag", params={"tau_s": tau_s})
    b.add("add", "Sum")
    if boom:
        b.add("boom", "Boom")
    b.add("hold", "UnitDelay", params={"period_s": 0.1})
    b.add("pos", "Integrator", params={"x0": 1.0})
    b.add("vel", "Integrator")
    b.add("minus", "Gain", params={"k": -1.0})
    b.add("push", "Sum")
    b.connect("fast.disturbance", "lag.u")
    b.connect("boom.y" if boom else "lag.y", "add.a")
    b.connect("slow.disturbance", "add.b")
    b.connect("add.y", "hold.u")
    b.connect("pos.y", "minus.u")
    b.connect("minus.y", "push.a")
    b.connect("hold.y", "push.b")
    b.connect("push.y", "vel.u")
    b.connect("vel.y", "pos.u")
    b.simulation(dt=0.01, duration=45.0, integrator="rk4", seed=3)
    b.log("lag.y", "add.y", "hold.y", "pos.y", "vel.y", every=0.05)
    return b.save(os.path.join(str(tmp_path), name))


def plan_of(path, scenarios=None, duration=None):
    return resolve(load_diagram(path, REGISTRY, scenarios, duration))


class Interrupt:
    """A sink that raises KeyboardInterrupt (as Ctrl-C would) once ``rows`` rows are in."""

    def __init__(self, rows):
        self.rows = rows
        self.fired = False

    def write(self, results, filled):
        if filled >= self.rows and not self.fired:
            self.fired = True
            raise KeyboardInterrupt

    def close(self, results):
        pass


def assert_same(a: Results, b: Results):
    assert list(a.signals) == list(b.signals)
    np.testing.assert_array_equal(a.time, b.time)
    for key in a.signals:
        assert a[key].tobytes() == b[key].tobytes(), key  # bit for bit, NaNs included


def backends():
    out = [("interpreted", simulate)]
    try:
        from acsflow.runtime.compiled import simulate_compiled
    except ImportError:  # pragma: no cover
        return out
    return out + [("compiled", simulate_compiled)]


@pytest.mark.parametrize("fraction", [0.5, 0.95])  # before, after a noise refill
@pytest.mark.parametrize("name,fn", backends())
def test_interrupt_and_resume_is_bit_identical(tmp_path, name, fn, fraction):
    if name == "compiled":
        pytest.importorskip("numba")
    plan = plan_of(noisy(tmp_path), [{"seed": 3}, {"seed": 8, "lag.tau_s": 0.2}])
    chunk = 250  # sinks (and compiled chunks) every 2.5 s of simulated time
    full = fn(plan, (), RunOptions(chunk_steps=chunk))
    ckpt = os.path.join(str(tmp_path), f"{name}.ckpt")
    rows = int(fraction * len(full.time))
    part = fn(plan, (Interrupt(rows),),
              RunOptions(chunk_steps=chunk, checkpoint=ckpt, checkpoint_every_s=3600))
    assert part.meta["interrupted"] and os.path.isfile(ckpt)
    tick = part.meta["checkpoint"]["tick"]
    assert 0 < tick < plan.n_steps
    resumed = fn(plan, (), RunOptions(chunk_steps=chunk, resume=ckpt))
    assert resumed.meta["resumed_from_s"] == pytest.approx(tick * plan.dt)
    assert not resumed.meta.get("interrupted")
    assert_same(full, resumed)


def test_periodic_checkpoints_and_resume_twice(tmp_path):
    """checkpoint_every_s = 0: a checkpoint at every tick boundary; interrupting a resumed
    run and resuming again still gives the same numbers."""
    plan = plan_of(noisy(tmp_path), duration=8.0)
    full = simulate(plan, (), RunOptions(chunk_steps=100))
    ckpt = os.path.join(str(tmp_path), "p.ckpt")
    n_log = len(full.time)
    simulate(plan, (Interrupt(n_log // 3),),
             RunOptions(chunk_steps=100, checkpoint=ckpt, checkpoint_every_s=0.0))
    first = checkpoint.load(ckpt, plan, "interpreted")["info"]["tick"]
    simulate(plan, (Interrupt(2 * n_log // 3),),
             RunOptions(chunk_steps=100, resume=ckpt, checkpoint_every_s=0.0))
    second = checkpoint.load(ckpt, plan, "interpreted")["info"]
    assert first < second["tick"] < plan.n_steps and second["reason"] == "interrupted"
    assert_same(full, simulate(plan, (), RunOptions(resume=ckpt)))


class Boom(Block):
    """Raises (a bug in a block, say) from ``at_s`` on."""

    outputs = (Out("y", (), depends_on=()),)
    params = (Param("at_s", 5.004),)  # tick 500 (5 s) fails at its first RK4 stage

    @staticmethod
    def output(t, x, u, p):
        if t >= p.at_s:
            raise RuntimeError("boom")
        return (0.0,)


def test_exception_in_a_block_writes_a_checkpoint(tmp_path):
    """An exception raised mid-tick leaves a checkpoint of the tick boundary before it."""
    plan = resolve(load_diagram(noisy(tmp_path, boom=True), dict(REGISTRY, Boom=Boom), None,
                                8.0))
    ckpt = os.path.join(str(tmp_path), "e.ckpt")
    with pytest.raises(RuntimeError, match="boom"):
        simulate(plan, (), RunOptions(checkpoint=ckpt, checkpoint_every_s=3600))
    info = checkpoint.load(ckpt, plan, "interpreted")["info"]
    assert info["reason"] == "error" and info["time_s"] == pytest.approx(5.0)


def test_checkpoint_of_another_run_is_refused(tmp_path):
    plan = plan_of(noisy(tmp_path), duration=2.0)
    ckpt = os.path.join(str(tmp_path), "x.ckpt")
    simulate(plan, (Interrupt(5),), RunOptions(chunk_steps=50, checkpoint=ckpt))
    other = plan_of(noisy(tmp_path, "other.yaml", tau_s=0.4),
                    duration=2.0)
    for wrong in (other, plan_of(noisy(tmp_path), [{"seed": 4}], duration=2.0),
                  plan_of(noisy(tmp_path), duration=3.0)):
        with pytest.raises(CheckpointError, match="refusing to resume"):
            simulate(wrong, (), RunOptions(resume=ckpt))
    with pytest.raises(CheckpointError, match="interpreted backend"):
        checkpoint.Checkpointer(plan, "compiled", None, resume=ckpt)
    with open(os.path.join(str(tmp_path), "junk.ckpt"), "w") as fh:
        fh.write("not a checkpoint")
    with pytest.raises(CheckpointError, match="not a checkpoint file"):
        simulate(plan, (), RunOptions(resume=os.path.join(str(tmp_path), "junk.ckpt")))


def test_generator_state_round_trip():
    g = np.random.Generator(np.random.PCG64([7, 11]))
    g.standard_normal(5)
    g.integers(0, 2**32, dtype=np.uint32)  # sets has_uint32
    state = g.bit_generator.state
    assert checkpoint.rng_from_array(checkpoint.rng_to_array([state])) == [state]


# ----- the command line: SIGTERM half-way, then --resume -------------------------------
def test_cli_sigterm_then_resume_gives_the_uninterrupted_file(tmp_path):
    pytest.importorskip("numba")
    from acsflow.cli import main

    # 32 scenarios on one numba thread: a few seconds, long enough to be stopped half-way
    # (the first checkpoint is written after 1 s).
    seeds = ",".join(str(s) for s in range(1, 33))
    duration = 12000.0
    args = ["run", AXIS, "--duration", f"{duration:g}", "--batch", f"seed={seeds}", "--quiet"]
    ref = os.path.join(str(tmp_path), "ref.npz")
    out = os.path.join(str(tmp_path), "a.npz")
    ckpt = os.path.join(str(tmp_path), "a.ckpt")
    env = dict(os.environ, NUMBA_NUM_THREADS="1")
    proc = subprocess.Popen([ACSFLOW, *args, "--out", out, "--checkpoint", ckpt,
                             "--checkpoint-every", "1"], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while not os.path.exists(ckpt) and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "--resume" in err
    info = checkpoint.load(ckpt, plan_of(AXIS, [{"seed": s} for s in range(1, 33)], duration),
                           "compiled")["info"]
    assert 0 < info["tick"] < info["n_steps"] and info["reason"] == "interrupted"
    assert not os.path.exists(out)  # never a partial file under the final name
    assert len(Results.load(out[:-4] + ".partial.npz").time) < duration / 6.0 + 1
    done = subprocess.run([ACSFLOW, *args, "--out", out, "--resume", ckpt], env=env,
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert not os.path.exists(ckpt)  # finished: the checkpoint is no longer needed
    assert main([*args, "--out", ref]) == 0
    assert_same(Results.load(ref), Results.load(out))


def test_cli_refuses_a_checkpoint_of_another_diagram(tmp_path, capsys):
    from acsflow.cli import main

    ckpt = os.path.join(str(tmp_path), "n.ckpt")
    plan = plan_of(noisy(tmp_path), duration=2.0)
    simulate(plan, (Interrupt(5),), RunOptions(chunk_steps=50, checkpoint=ckpt))
    code = main(["run", AXIS, "--duration", "2", "--backend", "interpreted", "--quiet",
                 "--resume", ckpt])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "refusing to resume" in err[0], err
