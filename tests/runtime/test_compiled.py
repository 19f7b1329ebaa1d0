"""The compiled backend agrees with the interpreted scheduler (bit for bit where possible).

Compiled code is cached (``$ACSFLOW_CACHE`` or ~/.cache/acsflow), so only the first run of
this file pays numba's compile time. The scratch blocks live in scratch_blocks.py: a
structure's cache key hashes its blocks' module, so editing this file recompiles nothing.
The tests that need a cold cache of their own compile tiny() (3 blocks), nothing larger.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scratch_blocks import Blow, NotNumba, TAbs, TTerms

from acsflow.blocks import ops
from acsflow.blocks.registry import REGISTRY
from acsflow.runtime.builder import DiagramBuilder
from acsflow.runtime.compiled import compiled_support, simulate_compiled
from acsflow.runtime.graph import resolve
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.scheduler import NonFiniteError, RunOptions, simulate

pytest.importorskip("numba")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DIAGRAMS = os.path.join(ROOT, "diagrams")
RTOL = 1e-12


def plan_of(path, scenarios=None, duration=None, registry=REGISTRY):
    return resolve(load_diagram(path, registry, scenarios, duration))


def write(folder, text: str) -> str:
    path = os.path.join(str(folder), "d.yaml")
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(textwrap.dedent(text).lstrip("\n"))
    return path


def assert_agree(a, b):
    assert list(a.signals) == list(b.signals)
    np.testing.assert_array_equal(a.time, b.time)
    for key in a.signals:
        x, y = a[key], b[key]
        np.testing.assert_allclose(y, x, rtol=RTOL, atol=0.0, err_msg=key)  # NaNs must match


def both(plan, options=None, sinks_i=(), sinks_c=()):
    ri = simulate(plan, sinks_i, options)
    rc = simulate_compiled(plan, sinks_c, options)
    assert rc.meta["backend"] == "compiled" and ri.meta["backend"] == "interpreted"
    return ri, rc


TREG = dict(REGISTRY, TAbs=TAbs)


def _families(b: DiagramBuilder) -> None:
    """What mixed_diagram and small share: a step into a lag loop, a clock and a vector
    integrator through Mux/Demux, a hold."""
    b.add("clock", "Clock")
    b.add("step", "Step", params={"step_time_s": 0.13, "final": 2.0})
    b.add("sum", "Sum", params={"sign_b": -1.0})
    b.add("gain", "Gain", params={"k": 3.0})
    b.add("lag", "FirstOrderLag", params={"tau_s": 0.2, "x0": 0.5})
    b.add("integ", "Integrator", params={"x0": [0.0, 1.0, 2.0]})
    b.add("mux", "Mux")
    b.add("demux", "Demux")
    b.add("zoh", "ZeroOrderHold", params={"period_s": 0.03})
    b.connect("step.y", "sum.a")
    b.connect("lag.y", "sum.b")
    b.connect("sum.y", "gain.u")
    b.connect("gain.y", "lag.u")
    b.connect("clock.y", "mux.a")


def mixed_diagram(integrator: str) -> DiagramBuilder:
    """Every library family, multirate, noise and a block of one's own (TAbs)."""
    b = DiagramBuilder("mixed")
    _families(b)
    b.add("zgain", "Gain", params={"k": -2.0})
    b.add("delay", "UnitDelay", params={"period_s": 0.05, "x0": 0.1})
    b.add("deriv", "DiscreteDerivative", params={"period_s": 0.02})
    b.add("sat", "Saturation", params={"lower": -0.5, "upper": 0.7})
    b.add("abs", "TAbs")
    b.add("dist", "Disturbance", params={"sigma": [1.0, 2.0, 0.5], "sample_s": 0.03})
    b.add("dist2", "Disturbance", params={"sigma": 0.3, "sample_s": 0.01})
    b.add("prod", "Product")
    b.connect("zgain.y", "mux.b")
    b.connect("delay.y", "mux.c")
    b.connect("mux.y", "integ.u")
    b.connect("integ.y", "demux.u")
    b.connect("demux.x", "zoh.u")
    b.connect("zoh.y", "zgain.u")
    b.connect("demux.y", "deriv.u")
    b.connect("deriv.y", "delay.u")
    b.connect("lag.y", "sat.u")
    b.connect("demux.z", "abs.u")
    b.connect("abs.y", "prod.a")
    b.connect("dist2.disturbance", "prod.b")
    b.simulation(dt=0.01, duration=1.0, integrator=integrator, seed=4)
    b.log("lag.y", "integ.y", "zoh.y", "zgain.y", "delay.y", "deriv.y", "sat.y", "dist.disturbance",
          "clock.y", "prod.y", every=0.02)
    return b


@pytest.mark.parametrize("integrator", ["rk4", "euler"])
def test_library_and_per_scenario_blocks_agree_multirate_noise_and_chunks(tmp_path, integrator):
    path = mixed_diagram(integrator)
    plan = plan_of(path, [{"seed": 4}, {"seed": 9, "gain.k": 1.5, "lag.tau_s": 0.3},
                          {"seed": 5, "abs.scale": 2.0}], registry=TREG)
    assert compiled_support(plan) == []
    reference = simulate(plan)
    for chunk in (0, 7, 1):  # chunk edges between discrete hits and noise draws
        result = simulate_compiled(plan, options=RunOptions(chunk_steps=chunk))
        assert_agree(reference, result)
        np.testing.assert_array_equal(reference["dist.disturbance"], result["dist.disturbance"])
        np.testing.assert_array_equal(reference["integ.y"], result["integ.y"])
    assert not np.array_equal(result["dist.disturbance"][:, 0], result["dist.disturbance"][:, 1])


def vectors() -> DiagramBuilder:
    """Vector signals through a loop with a unit-carrying gain."""
    b = DiagramBuilder("vectors")
    b.add("dist", "Disturbance", params={"sigma": [1.0, 2.0, 0.5], "sample_s": 0.03})
    b.add("integ", "Integrator", params={"x0": [0.0, 1.0, -2.0]})
    b.add("sum", "Sum", params={"sign_b": -0.5})
    b.add("sat", "Saturation", params={"lower": -0.4, "upper": 0.3})
    b.add("gain", "Gain", params={"k": "2.0 1/s"})
    b.add("prod", "Product")
    b.add("sense", "Sensor", params={"ks": 0.9})
    b.connect("dist.disturbance", "sum.a")
    b.connect("integ.y", "sum.b")
    b.connect("sum.y", "sat.u")
    b.connect("sat.y", "gain.u")
    b.connect("gain.y", "integ.u")
    b.connect("integ.y", "prod.a")
    b.connect("sat.y", "prod.b")
    b.connect("prod.y", "sense.u")
    b.simulation(dt=0.01, duration=2.0, integrator="rk4", seed=2)
    b.log("integ.y", "sum.y", "sat.y", "prod.y", "sense.y", every=0.05)
    return b


def test_vector_pointwise_blocks_agree_bit_for_bit(tmp_path):
    # Sum, Saturation, Gain, Product and Sensor on 3-vectors: the fused loop calls them per
    # element on floats; prod and sense feed no stage (logged only), so the stages skip them
    path = vectors()
    plan = plan_of(path, [{"seed": 2}, {"seed": 3, "sat.upper": 0.1, "gain.k": -1.0}])
    ri, rc = both(plan)
    for key in ri.signals:
        np.testing.assert_array_equal(rc[key], ri[key], err_msg=key)
    assert (np.abs(rc["sat.y"]) > 0.29).any() and not np.allclose(rc["prod.y"], 0.0)


def test_scenario_alone_matches_its_batch_row(tmp_path):
    path = mixed_diagram("rk4")
    batch = simulate_compiled(plan_of(path, [{"seed": 4}, {"seed": 9, "gain.k": 1.5}],
                                      registry=TREG))
    one = simulate_compiled(plan_of(path, [{"seed": 9, "gain.k": 1.5}], registry=TREG))
    for key in batch.signals:
        np.testing.assert_array_equal(one[key][:, 0], batch[key][:, 1], err_msg=key)


def test_register_ops_scalar_and_array():
    import numba

    from acsflow.runtime.jitops import register_ops

    register_ops()
    register_ops()  # idempotent

    @numba.njit
    def f(c, a, b, v, lo, hi):
        return ops.where(c, a, b), ops.clip(v, lo, hi)

    assert f(True, 1.0, 2.0, 3.0, -1.0, 1.0) == (1.0, 1.0)
    assert f(False, 1.0, 2.0, -3.0, -1.0, 1.0) == (2.0, -1.0)
    w, c = f(np.array([True, False]), np.array([1.0, 1.0]), np.array([2.0, 2.0]),
             np.array([np.nan, 5.0]), -1.0, 1.0)
    np.testing.assert_array_equal(w, [1.0, 2.0])
    np.testing.assert_array_equal(c, [np.nan, 1.0])
    assert np.isnan(f(True, 1.0, 2.0, np.nan, -1.0, 1.0)[1])  # NaN passes through


def test_axis_batch_agrees():
    scen = [{"seed": 1}, {"seed": 7, "inertia": 15.0, "kd": -700.0}, {"seed": 3, "omega0": -20.0}]
    plan = plan_of(os.path.join(DIAGRAMS, "axis.yaml"), scen, duration=30.0)
    assert compiled_support(plan) == []
    ri, rc = both(plan)
    assert_agree(ri, rc)
    assert not np.array_equal(rc["body.angle"][:, 0], rc["body.angle"][:, 1])


def test_wheel_agrees_and_batch_size_reuses_code():
    path = os.path.join(DIAGRAMS, "wheel.yaml")
    plan = plan_of(path, [{"omega0": 25.0}, {"omega0": 10.0, "temperature_c": -5.0}], 20.0)
    ri, rc = both(plan)
    assert_agree(ri, rc)
    one = simulate_compiled(plan_of(path, [{"omega0": 10.0, "temperature_c": -5.0}], 20.0))
    assert one.meta["compile_time_s"] < 5.0  # same structure: no new compile
    np.testing.assert_array_equal(one["rotor.speed"][:, 0], rc["rotor.speed"][:, 1])


def small(integrator: str) -> DiagramBuilder:
    """The library families without a block of one's own."""
    b = DiagramBuilder("small")
    _families(b)
    b.add("delay", "UnitDelay", params={"period_s": 0.05, "x0": 0.1})
    b.add("deriv", "DiscreteDerivative", params={"period_s": 0.02})
    b.add("sat", "Saturation", params={"lower": -0.5, "upper": 0.7})
    b.add("dist", "Disturbance", params={"sigma": [1.0, 2.0, 0.5], "sample_s": 0.03})
    b.add("scope", "Scope")
    b.connect("zoh.y", "mux.b")
    b.connect("delay.y", "mux.c")
    b.connect("mux.y", "integ.u")
    b.connect("integ.y", "demux.u")
    b.connect("demux.x", "zoh.u")
    b.connect("demux.y", "deriv.u")
    b.connect("deriv.y", "delay.u")
    b.connect("dist.disturbance", "scope.u")
    b.connect("lag.y", "sat.u")
    b.simulation(dt=0.01, duration=1.0, integrator=integrator, seed=4)
    b.log("lag.y", "integ.y", "zoh.y", "delay.y", "deriv.y", "sat.y", "dist.disturbance", "clock.y",
          every=0.02)
    return b


def blow() -> DiagramBuilder:
    """A block that overflows to inf (k = 1e300) into an integrator."""
    b = DiagramBuilder("blow")
    b.add("clock", "Clock")
    b.add("blow", "Blow", params={"k": 1e+300})
    b.add("integ", "Integrator")
    b.add("sq", "Product")
    b.connect("clock.y", "blow.u")
    b.connect("blow.y", "integ.u")
    b.connect("integ.y", "sq.a")
    b.connect("integ.y", "sq.b")
    b.simulation(dt=0.01, duration=3.0, integrator="rk4")
    b.log("integ.y", "sq.y", every=0.1)
    return b


@pytest.mark.filterwarnings("ignore:overflow encountered:RuntimeWarning")  # the NaN is injected
def test_nonfinite_stop_and_mark_match(tmp_path):
    registry = dict(REGISTRY, Blow=Blow)
    path = blow()
    plan = plan_of(path, [{"blow.k": 1.0}, {"blow.k": 1.0e300}], registry=registry)
    errors = []
    for run in (simulate, simulate_compiled):
        with pytest.raises(NonFiniteError) as exc:
            run(plan)
        errors.append(exc.value)
    assert str(errors[0]) == str(errors[1])
    assert_agree(errors[0].results, errors[1].results)
    ri, rc = both(plan, RunOptions(on_nonfinite="mark"))
    assert ri.meta["failures"] == rc.meta["failures"]
    assert rc.meta["failed_scenarios"] == [1]
    assert_agree(ri, rc)


def test_compiled_support_names_blocks(tmp_path):
    path = DiagramBuilder("d")
    path.add("step", "Step")
    path.add("tf", "TransferFunction", params={"num": [1.0], "den": [1.0, 1.0]})
    path.add("odd", NotNumba)
    path.connect("step.y", "tf.u")
    path.connect("tf.y", "odd.u")
    path.simulation(dt=0.01, duration=0.1)
    plan = plan_of(path, registry=dict(REGISTRY, NotNumba=NotNumba))
    problems = compiled_support(plan)
    assert any(p.startswith("tf (TransferFunction)") for p in problems)
    assert not any(p.startswith("odd") for p in problems)  # declarations first
    tf_free = DiagramBuilder("d")
    tf_free.add("step", "Step")
    tf_free.add("odd", NotNumba)
    tf_free.connect("step.y", "odd.u")
    tf_free.simulation(dt=0.01, duration=0.1)
    problems = compiled_support(plan_of(tf_free, registry=dict(REGISTRY, NotNumba=NotNumba)))
    assert len(problems) == 1 and problems[0].startswith("odd (NotNumba.output")


def test_cli_falls_back_and_reports_backend(tmp_path, capsys):
    from acsflow.cli import main

    b = DiagramBuilder("d")
    b.add("step", "Step")
    b.add("tf", "TransferFunction", params={"num": [1.0], "den": [1.0, 1.0]})
    b.connect("step.y", "tf.u")
    b.simulation(dt=0.01, duration=0.1)
    b.log("tf.y")
    path = b.save(str(tmp_path / "d.yaml"))
    assert main(["run", path, "--quiet", "--backend", "compiled"]) == 0
    out, err = capsys.readouterr()
    assert "interpreted" in out and "tf (TransferFunction)" in err
    assert main(["run", path, "--out", str(tmp_path / "a.npz")]) == 0  # auto says why
    out, err = capsys.readouterr()
    assert "(interpreted" in out
    assert err.splitlines()[0] == ("acsflow: backend auto: interpreted "
                                   "(not compilable: tf (TransferFunction))")
    assert main(["run", path, "--quiet", "--backend", "interpreted",
                 "--out", str(tmp_path / "r.npz")]) == 0
    out, err = capsys.readouterr()
    assert "(interpreted" in out and err == ""


class Interrupt:
    """A sink that presses Ctrl-C at its second write."""

    def __init__(self):
        self.calls = 0

    def write(self, results, filled):
        self.calls += 1
        if self.calls == 2:
            raise KeyboardInterrupt

    def close(self, results):
        pass


def test_interrupt_returns_partial_results(tmp_path):
    path = small("rk4")
    plan = plan_of(path)
    full = simulate(plan)
    rc = simulate_compiled(plan, [Interrupt()], RunOptions(chunk_steps=10))
    assert rc.meta["interrupted"]
    rows = len(rc.time)
    assert 0 < rows < len(full.time)
    for key in full.signals:
        np.testing.assert_array_equal(rc[key], full[key][:rows])


def tiny() -> DiagramBuilder:
    """Three blocks: what the tests with a cold cache of their own compile."""
    b = DiagramBuilder("tiny")
    b.add("clock", "Clock")
    b.add("gain", "Gain", params={"k": 2.0})
    b.add("integ", "Integrator")
    b.connect("clock.y", "gain.u")
    b.connect("gain.y", "integ.u")
    b.simulation(dt=0.01, duration=0.6, integrator="euler")
    b.log("gain.y", "integ.y")
    return b


def test_cache_serves_a_new_process(tmp_path):
    path = tiny().save(str(tmp_path / "d.yaml"))
    script = textwrap.dedent(f"""
        from acsflow.blocks.registry import REGISTRY
        from acsflow.runtime.compiled import simulate_compiled
        from acsflow.runtime.graph import resolve
        from acsflow.runtime.loader import load_diagram
        r = simulate_compiled(resolve(load_diagram({path!r}, REGISTRY)))
        print(r.meta["compile_cached"], r.meta["compile_time_s"])
    """)
    env = dict(os.environ, ACSFLOW_CACHE=str(tmp_path / "cache"))
    # Two processes meet the cold structure at once (pytest-xdist workers, say): one
    # compiles, the other waits for its build (runtime/build.py's lock) and loads it.
    both = [subprocess.Popen([sys.executable, "-c", script], env=env, stdout=subprocess.PIPE,
                             text=True) for _ in range(2)]
    first = sorted(p.communicate()[0].split() for p in both)
    assert [p.returncode for p in both] == [0, 0]
    assert [r[0] for r in first] == ["False", "True"], first
    runs = [first[0], subprocess.run([sys.executable, "-c", script], env=env,
                                     capture_output=True, text=True, check=True).stdout.split()]
    assert runs[0][0] == "False" and runs[1][0] == "True"
    assert float(runs[1][1]) < float(runs[0][1])
    assert any(f.endswith(".py") for f in os.listdir(tmp_path / "cache" / "compiled"))
    # The CLI (which imports the FDI modules and their kernel functions too) runs the same
    # build: the structure key counts only the kernel functions the diagram's kernels call.
    out = tmp_path / "cli.npz"
    subprocess.run([sys.executable, "-c", "import sys; from acsflow.cli import main; "
                    "sys.exit(main(sys.argv[1:]))", "run", path, "--backend", "compiled",
                    "--quiet", "--out", str(out)], env=env, check=True, capture_output=True)
    builds = [f for f in os.listdir(tmp_path / "cache" / "compiled") if f.startswith("plan_")
              and f.endswith(".ok")]
    assert len(builds) == 1, builds
    from acsflow.runtime.results import Results

    meta = Results.load(str(out)).meta
    assert meta["backend"] == "compiled" and meta["compile_cached"] is True, meta


# ----- the Python tier and the tiered run (runtime/build.py) -----
def test_python_tier_runs_the_same_loop(tmp_path):
    """The generated loop run by Python: no compile, the numba build's results (bit for bit
    here: SMALL's kernels are arithmetic only; libm/SIMD functions may differ in the last
    ulp between numpy and numba, hence assert_agree for the mixed diagram)."""
    plan = plan_of(small("rk4"))
    python = simulate_compiled(plan, options=RunOptions(chunk_steps=7), tier="python")
    numba_build = simulate_compiled(plan, options=RunOptions(chunk_steps=7))
    assert python.meta["engine"] == "python" and numba_build.meta["engine"] == "compiled"
    for key in plan_keys(plan):
        np.testing.assert_array_equal(python[key], numba_build[key], err_msg=key)
    mixed = plan_of(mixed_diagram("rk4"),
                    [{"seed": 4}, {"seed": 9, "gain.k": 1.5}], registry=TREG)
    assert_agree(simulate(mixed), simulate_compiled(mixed, tier="python"))


def plan_keys(plan):
    return [s.key for s in plan.logged]


class WaitForBuild:
    """A sink that holds the run at its first write until the background build is done."""

    def __init__(self, plan):
        self.plan = plan

    def write(self, results, filled):
        from acsflow.runtime import build

        base = build.paths(self.plan)[1]
        while not build.cached(self.plan) and build._builder(base) is not None:
            import time

            time.sleep(0.1)

    def close(self, results):
        pass


def test_tiered_run_switches_to_the_build_and_agrees(tmp_path, monkeypatch):
    monkeypatch.setenv("ACSFLOW_CACHE", str(tmp_path / "cache"))  # cold
    plan = plan_of(tiny())
    from acsflow.runtime import backends, build

    assert backends.choose(plan)[0] == "python"  # 60 steps: no compile is worth it
    tiered = simulate_compiled(plan, [WaitForBuild(plan)], RunOptions(chunk_steps=10),
                               tier="tiered")
    assert tiered.meta["engine"] == "python, then compiled from t = 0.1 s"
    assert build.cached(plan) and backends.choose(plan) == ("compiled", "cached build")
    again = simulate_compiled(plan, options=RunOptions(chunk_steps=10), tier="tiered")
    assert again.meta["engine"] == "compiled" and again.meta["compile_cached"]
    for key in plan_keys(plan):
        np.testing.assert_array_equal(tiered[key], again[key], err_msg=key)


# ----- static parameters: constants of the generated source -----
STATIC = """
schema: 1
blocks:
  clock: {type: Clock}
  terms: {type: TTerms, params: {n: 4}}
  integ: {type: Integrator}
connections:
  - clock.y -> terms.u
  - terms.y -> integ.u
simulation: {dt: 0.01, duration: 0.5, integrator: rk4}
log: {signals: [terms.y, integ.y]}
"""


def test_static_parameters_are_constants_of_the_structure(tmp_path):
    from acsflow.runtime import build, codegen
    from acsflow.runtime.errors import DiagramError

    registry = dict(REGISTRY, TTerms=TTerms)
    path = write(tmp_path, STATIC)
    plan = plan_of(path, [{"terms.k": 1.0}, {"terms.k": -0.5}], registry=registry)
    names = [a.name for a in codegen.arguments(plan)]
    i = plan.node("terms").index
    assert f"P{i}_k" in names and f"P{i}_n" not in names and f"P{i}_w" not in names
    source = codegen.generate(plan)
    assert "np.float64(4.0)" in source and f"S{i}_w = np.array([2.0, 0.5]" in source
    ri, rc = both(plan)
    for key in plan_keys(plan):
        np.testing.assert_array_equal(ri[key], rc[key], err_msg=key)
    # another value of k: the same structure; another n: another structure
    key = build.paths(plan)[0]
    assert build.paths(plan_of(path, [{"terms.k": 3.0}], registry=registry))[0] == key
    assert build.paths(plan_of(path, [{"terms.n": 2}], registry=registry))[0] != key
    with pytest.raises(DiagramError, match=r"d.yaml:4: .*'n' of TTerms is static"):
        plan_of(path, [{"terms.n": 2}, {"terms.n": 3}], registry=registry)


def test_structure_key_follows_the_kernel_functions_the_kernels_call(monkeypatch):
    """The key hashes the helpers (``ops.kernel_function``) that the plan's kernels reach,
    directly or through other helpers (an edited helper is a new build), and no other: a
    helper registered by a module the diagram does not use leaves it alone (the CLI imports
    the FDI modules, an in-process run need not). No compile here."""
    from acsflow.blocks import detection, wheel
    from acsflow.runtime import build, codegen

    plan = plan_of(os.path.join(DIAGRAMS, "wheel.yaml"))
    kernels = [getattr(nd.block, name) for nd in plan.nodes for name in codegen.kernels_used(nd)]
    reached = build.reached_kernel_functions(kernels)
    assert {wheel.friction_torque, wheel.viscous_coefficient} <= set(reached)  # via a helper
    assert detection.outside_band not in reached
    key = build.paths(plan)[0]

    def unrelated(x):
        return x + 1.0

    monkeypatch.setattr(ops, "KERNEL_FUNCTIONS", [*ops.KERNEL_FUNCTIONS, unrelated])
    assert build.paths(plan)[0] == key
    # viscous_coefficient is reached only through friction_torque: editing it is a new key
    monkeypatch.setattr(wheel.viscous_coefficient, "__code__", (lambda t, v: 0.0 * t).__code__)
    assert build.paths(plan)[0] != key


def test_auto_steps_in_python_beside_a_compile_only_when_it_pays(tmp_path, monkeypatch):
    from acsflow.runtime import backends

    monkeypatch.setenv("ACSFLOW_CACHE", str(tmp_path / "cache"))  # no cached build
    monkeypatch.delenv("ACSFLOW_BACKGROUND_BUILD", raising=False)
    path = tiny()
    picks = [backends.choose(plan_of(path, duration=d))[0] for d in (60.0, 1000.0, 1e5)]
    assert picks == ["python", "tiered", "compiled"]
    assert "compiling first" in backends.choose(plan_of(path, duration=1e5))[1]
