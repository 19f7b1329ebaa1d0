"""The composed build (runtime/compose*.py: one compiled function set per subsystem
structure, a glue calling them) agrees with the interpreted scheduler bit for bit: multirate,
noise, chunk edges, batches, the single-axis loop with its wheel subsystem, non-finite stop
and mark, checkpoint resume; logging other signals compiles nothing; ``auto`` composes only
where a compile must come first. The diagrams are test_compiled's and test_checkpoint's."""

from __future__ import annotations

import os

import numpy as np
import pytest
import test_checkpoint as tck
import test_compiled as tc
from scratch_blocks import Blow

from acsflow.blocks.registry import REGISTRY
from acsflow.runtime import backends, codegen, compose_build, partition
from acsflow.runtime.compose_build import plan_build
from acsflow.runtime.compose_engine import simulate_composed
from acsflow.runtime.scheduler import NonFiniteError, RunOptions, simulate

pytest.importorskip("numba")


def assert_bits(a, b):
    assert list(a.signals) == list(b.signals)
    np.testing.assert_array_equal(a.time, b.time)
    for key in a.signals:
        assert a[key].tobytes() == b[key].tobytes(), key  # bit for bit, NaNs included


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_multirate_noise_batch_and_chunks_agree_bit_for_bit(tmp_path, integrator):
    path = tc.mixed_diagram(integrator)
    plan = tc.plan_of(path, [{"seed": 4}, {"seed": 9, "gain.k": 1.5, "lag.tau_s": 0.3},
                             {"seed": 5, "abs.scale": 2.0}], registry=tc.TREG)
    reference = simulate(plan)
    for chunk in (0, 7, 1):  # chunk edges between discrete hits and noise draws
        result = simulate_composed(plan, options=RunOptions(chunk_steps=chunk))
        assert result.meta["backend"] == "composed" and result.meta["engine"] == "composed"
        assert_bits(reference, result)
    assert not np.array_equal(result["dist.disturbance"][:, 0], result["dist.disturbance"][:, 1])


def test_axis_with_its_wheel_subsystem_agrees_and_shares_structures():
    scen = [{"seed": 1}, {"seed": 7, "inertia": 15.0, "kd": -700.0}, {"seed": 3, "omega0": -20.0}]
    plan = tc.plan_of(os.path.join(tc.DIAGRAMS, "axis.yaml"), scen, duration=30.0)
    assert_bits(simulate(plan), simulate_composed(plan))
    b = plan_build(plan)
    assert sorted(inst.path for inst in b.layout.instances) == ["", "wheel"]
    # the three wheels of acs.yaml: three instances, one structure (one build)
    acs = plan_build(tc.plan_of(os.path.join(tc.DIAGRAMS, "acs.yaml"), duration=1.0))
    wheels = [k for k, inst in zip(acs.keys, acs.layout.instances, strict=True)
              if inst.path.split("/")[-1].startswith("wheel")]
    assert len(wheels) == 3 and len(set(wheels)) == 1


def test_logging_other_signals_is_data_not_code(tmp_path):
    plan = tc.plan_of(tc.mixed_diagram("rk4"), registry=tc.TREG)
    simulate_composed(plan)
    other = tc.mixed_diagram("rk4")
    other.log("sum.y", "gain.y")  # two more signals logged
    replan = tc.plan_of(other, registry=tc.TREG)
    assert plan_build(replan).key == plan_build(plan).key
    functions, glue = dict(compose_build._CFUNCS), plan_build(plan).entry
    result = simulate_composed(replan)
    assert plan_build(replan).entry is glue and len(glue.overloads) == 1  # no new compile
    assert compose_build._CFUNCS == functions
    assert result.meta["plan_key"] == plan_build(plan).key[:12]
    assert_bits(simulate(replan), result)


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the NaN is injected
@pytest.mark.parametrize("on_nonfinite", ["stop", "mark"])
def test_nonfinite_stop_and_mark_match(tmp_path, on_nonfinite):
    plan = tc.plan_of(tc.blow(), [{"blow.k": 1.0}, {"blow.k": 1.0e300}],
                      registry=dict(REGISTRY, Blow=Blow))
    options = RunOptions(on_nonfinite=on_nonfinite)
    outcomes = []
    for run in (simulate, simulate_composed):
        try:
            outcomes.append((None, run(plan, options=options)))
        except NonFiniteError as exc:
            outcomes.append((str(exc), exc.results))
    (said_i, ri), (said_c, rc) = outcomes
    assert said_i == said_c and (said_c is None) == (on_nonfinite == "mark")
    assert ri.meta.get("failures") == rc.meta.get("failures")
    assert_bits(ri, rc)


@pytest.mark.parametrize("fraction", [0.5, 0.95])
def test_interrupt_and_resume_is_bit_identical(tmp_path, fraction):
    plan = tck.plan_of(tck.noisy(tmp_path), [{"seed": 3}, {"seed": 8, "lag.tau_s": 0.2}])
    chunk = 250
    full = simulate_composed(plan, (), RunOptions(chunk_steps=chunk))
    ckpt = os.path.join(str(tmp_path), "composed.ckpt")
    part = simulate_composed(plan, (tck.Interrupt(int(fraction * len(full.time))),),
                             RunOptions(chunk_steps=chunk, checkpoint=ckpt,
                                        checkpoint_every_s=3600))
    assert part.meta["interrupted"] and 0 < part.meta["checkpoint"]["tick"] < plan.n_steps
    # auto resumes on the backend that wrote the checkpoint
    run = backends.runner(plan, "auto", resume=ckpt)[0]
    resumed = run(plan, (), RunOptions(chunk_steps=chunk, resume=ckpt))
    assert resumed.meta["backend"] == "composed"
    assert_bits(full, resumed)
    assert_bits(simulate(plan), full)


def test_auto_composes_only_where_a_compile_must_come_first(tmp_path, monkeypatch):
    long_axis = tc.plan_of(os.path.join(tc.DIAGRAMS, "axis.yaml"), duration=18000.0)
    longer = tc.plan_of(os.path.join(tc.DIAGRAMS, "axis.yaml"), duration=3.6e6)
    short = tc.plan_of(tc.tiny())
    monkeypatch.setattr(backends, "build_cached", lambda plan: False)
    monkeypatch.setenv("ACSFLOW_BACKGROUND_BUILD", "1")
    assert backends.choose(long_axis)[0] == "composed"
    assert backends.choose(longer)[0] == "compiled"  # slower steps would cost more
    assert backends.choose(short)[0] == "python"  # no compile at all
    monkeypatch.setenv("ACSFLOW_BACKGROUND_BUILD", "0")  # no build may outlive the run:
    assert backends.choose(long_axis)[0] == "composed"   # composing costs this run less,
    assert backends.choose(longer)[0] == "compiled"      # unless its steps would cost more
    monkeypatch.setenv("ACSFLOW_BACKGROUND_BUILD", "1")
    monkeypatch.setattr(backends, "build_cached", lambda plan: True)
    monkeypatch.setattr(backends, "_choose", lambda plan: ("compiled", "cached build"))
    assert backends.choose(long_axis) == ("compiled", "cached build")


def test_the_bit_for_bit_diagram_goes_through_every_shortcut():
    """The multirate diagram of the first test (rk4) has outputs no block reads (both loops
    compute them at log ticks only), time-only outputs its stages read (the composed
    stage pieces keep them at RK4's repeated stage time) and derivatives that follow a piece
    instead of a call of their own, in phase 1 and in the stages: the bit-for-bit tests
    above and test_compiled's cover each of these paths."""
    plan = tc.plan_of(tc.mixed_diagram("rk4"), registry=tc.TREG)
    names = lambda pairs: {f"{plan.nodes[i].path}.{plan.nodes[i].block.outputs[j].name}"  # noqa: E731
                           for i, j in pairs}
    assert {"sat.y", "prod.y"} <= names(codegen.deferred_outputs(plan))
    assert {"clock.y", "step.y"} <= names(codegen.time_only(plan) & partition.stage_reads(plan))
    assert codegen.repeated_stages(plan) == (1,)
    insts = plan_build(plan).layout.instances
    assert any(p.der for inst in insts for p in inst.pieces)
    assert any(p.der for inst in insts for p in inst.stages)
    assert any(inst.logs for inst in insts)


LOOP = """
schema: 1
parameters:
  tau_s: 0.2
inports:
  u: [sum.a]
outports:
  y: lag.y
blocks:
  sum: {type: Sum, params: {sign_b: -1.0}}
  gain: {type: Gain, params: {k: 3.0}}
  lag: {type: FirstOrderLag, params: {tau_s: $tau_s, x0: 0.5}}
  pos: {type: Integrator}
connections:
  - sum.y -> gain.u
  - gain.y -> lag.u
  - lag.y -> sum.b
  - lag.y -> pos.u
"""

TWO = """
schema: 1
diagram: two
blocks:
  clock: {type: Clock}
  hold: {type: ZeroOrderHold, params: {period_s: 0.03}}
  held: {type: Integrator}
  left: {type: loop.yaml}
  right: {type: loop.yaml, params: {tau_s: 0.7}}
  amp: {type: amp.yaml}
  back: {type: Integrator, params: {x0: 1.0}}
connections:
  - clock.y -> hold.u
  - hold.y -> left.u
  - hold.y -> right.u
  - hold.y -> held.u
  - back.y -> amp.u
  - amp.y -> back.u
simulation: {dt: 0.01, duration: 2.0, integrator: rk4}
log: {signals: [left/lag.y, right/pos.y, held.y, hold.y, back.y], every: 0.02}
"""

AMP = """
schema: 1
inports:
  u: [gain.u]
outports:
  y: gain.y
blocks:
  gain: {type: Gain, params: {k: -0.5}}
"""


def test_coupled_sets_run_the_later_stages_in_one_function_and_share_structures(tmp_path):
    """Two uncoupled loops of one subsystem file: two coupled sets of one structure. The
    top level's integrators form a set with ``amp`` (``back`` integrates amp's output of its
    own output, so its derivatives follow amp's stage piece, not its own); ``held`` reads a
    held signal, re-evaluated at no stage. No stage piece is a function of its own, and the
    run is the interpreter's bit for bit."""
    for name, text in (("loop.yaml", LOOP), ("amp.yaml", AMP), ("two.yaml", TWO)):
        (tmp_path / name).write_text(text)
    plan = tc.plan_of(str(tmp_path / "two.yaml"), [{"seed": 1}, {"right/gain.k": 1.5}])
    assert_bits(simulate(plan), simulate_composed(plan))
    b = plan_build(plan)
    insts = b.layout.instances
    assert sorted(sorted(insts[r].path for r in s.members) for s in b.layout.sets) == [
        ["", "amp"], ["left"], ["right"]]
    top = next(s for s in b.layout.sets if 0 in s.members)
    assert not any(p.der for p in insts[0].stages) and insts[0].has_derivatives
    assert [insts[top.members[m]].path for m, _ in top.calls] == ["", "amp"]
    left, right = (b.set_keys[i] for i, s in enumerate(b.layout.sets) if 0 not in s.members)
    assert left == right  # one structure, one build
    assert not [(r, n) for r, n in b.layout.functions if n.startswith("s") or n == "upd"
                and r < len(insts) and insts[r].has_derivatives]


PAIR = """
schema: 1
diagram: pair
blocks:
  a: {type: loop.yaml}
  b: {type: loop.yaml, params: {tau_s: 0.5}}
  mix: {type: Sum, params: {sign_b: -1.0}}
connections:
  - a.y -> mix.a
  - b.y -> mix.b
  - mix.y -> a.u
  - mix.y -> b.u
simulation: {dt: 0.01, duration: 2.0, integrator: rk4}
log: {signals: [a/lag.y, b/lag.y, a/pos.y, b/pos.y, mix.y], every: 0.02}
"""


def test_members_of_one_structure_run_in_a_loop_of_their_set(tmp_path):
    """Two loops of one file coupled through the top level's Sum: one coupled set, the two
    loops' pieces written once in a loop over them (their own states, parameters and
    slots each), bit for bit the interpreter's."""
    (tmp_path / "loop.yaml").write_text(LOOP)
    (tmp_path / "pair.yaml").write_text(PAIR)
    plan = tc.plan_of(str(tmp_path / "pair.yaml"), [{"seed": 1}, {"a/gain.k": 1.5}])
    reference = simulate(plan)
    assert_bits(reference, simulate_composed(plan))
    assert not np.array_equal(reference["a/lag.y"], reference["b/lag.y"])
    b = plan_build(plan)
    (cset,) = b.layout.sets
    assert len(cset.members) == 3
    source = b.structures[b.set_keys[0]]["source"]
    assert source.count("for w in range(2):") >= 2  # in phase 1 and in the stages
