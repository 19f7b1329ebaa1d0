"""Units with algebra (runtime/units.py): pint compares units on every wire; Gain, Product
and Sum propagate them; a Gain's k may carry a unit; parameter quantities convert."""

from __future__ import annotations

import math
import os
import textwrap

import pytest

from acsflow.cli import main
from acsflow.registry import REGISTRY
from acsflow.runtime.errors import DiagramError
from acsflow.runtime.graph import resolve
from acsflow.runtime.loader import load_diagram
from acsflow.runtime.units import output_unit, same

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
WHEEL = os.path.join(ROOT, "diagrams", "wheel.yaml")

LOOP = """\
schema: 1
diagram: loop
blocks:
  body: {{type: Body1Axis, params: {{inertia: 22.0}}}}
  sensor: {{type: Sensor}}
  kp: {{type: Gain, params: {{k: {k}}}}}
  wheel: {{type: {wheel}}}
  zero: {{type: Constant, params: {{value: 0.0}}}}
  vbus: {{type: Constant, params: {{value: 8.0}}}}
  imax: {{type: Constant, params: {{value: 1.0}}}}
connections:
  - body.angle -> sensor.u
  - sensor.y -> kp.u
  - kp.y -> wheel.command
  - vbus.y -> wheel.v_bus
  - imax.y -> wheel.i_max
  - wheel.torque -> body.torque
  - zero.y -> body.disturbance
simulation: {{dt: 0.01, duration: 1.0}}
"""

SUM = """\
schema: 1
diagram: add
blocks:
  body: {type: Body1Axis}
  zero: {type: Constant, params: {value: 0.0}}
  add: {type: Sum}
  sq: {type: Product}
connections:
  - zero.y -> body.torque
  - zero.y -> body.disturbance
  - body.angle -> add.a
  - B -> add.b
  - body.rate -> sq.a
  - body.rate -> sq.b
simulation: {dt: 0.01, duration: 1.0}
log: {signals: [add.y, sq.y]}
"""


def write(tmp_path, text) -> str:
    path = tmp_path / "d.yaml"
    path.write_text(textwrap.dedent(text))
    return str(path)


def test_pint_compares_units_not_strings():
    assert same("V/(rad/s)", "V*s/rad") and same("N*m", "m*N") and same("kg*m^2", "m^2*kg")
    assert not same("rad", "deg")  # same dimension, but no wire converts
    assert not same("rad", "1")  # angles are a dimension here
    assert not same("rad", "rad/s")
    assert same("samples", "samples") and not same("samples", "it")  # unknown: as written
    assert same(None, "V") and same("V", None)


def test_output_units_follow_inputs_and_parameters():
    assert output_unit("of:u*k", {"u": "rad"}, {"k": "V/rad"}) == "V"
    assert output_unit("of:u*k", {"u": "rad"}, {}) == "rad"  # a plain k is unitless
    assert output_unit("of:a*b", {"a": "A", "b": "V"}, {}) == "A*V"
    assert same(output_unit("of:a*b", {"a": "N*m", "b": "rad/s"}, {}), "N*m*rad/s")
    assert output_unit("of:a/b", {"a": "rad", "b": "s"}, {}) == "rad/s"
    assert output_unit("of:u*k", {"u": None}, {}) is None  # unknown stays unchecked
    assert output_unit("like:a", {"a": "V"}, {}) == "V"


def test_gain_without_a_unit_cannot_drive_a_volt_input(tmp_path, capsys):
    """sensor.y [rad] -> Gain (k a plain number) -> wheel.command [V] is caught."""
    path = write(tmp_path, LOOP.format(k=-60.0, wheel=WHEEL))
    assert main(["check", path]) == 2
    err = capsys.readouterr().err
    assert err == (f"acsflow: error: {path}:14: connections[2]: unit mismatch: kp.y is in rad, "
                   "wheel/motor.command expects V\n")


def test_gain_with_k_in_volts_per_radian_turns_rad_into_volts(tmp_path):
    plan = resolve(load_diagram(write(tmp_path, LOOP.format(k='"-60 V/rad"', wheel=WHEEL)),
                                REGISTRY))
    kp = plan.node("kp")
    assert kp.output_units == ("V",)
    assert kp.values["k"] == -60.0  # the number the kernel multiplies by


def test_sum_of_rad_and_rad_per_second_is_an_error(tmp_path, capsys):
    path = write(tmp_path, SUM.replace("B -> add.b", "body.rate -> add.b"))
    assert main(["check", path]) == 2
    err = capsys.readouterr().err
    assert err == (f"acsflow: error: {path}:12: connections[3]: unit mismatch: body.rate is in "
                   "rad/s, but Sum 'add' needs b in the unit of a (rad)\n")


def test_sum_of_like_units_and_product_units(tmp_path):
    plan = resolve(load_diagram(write(tmp_path, SUM.replace("B -> add.b", "body.angle -> add.b")),
                                REGISTRY))
    assert {s.key: s.unit for s in plan.logged} == {"add.y": "rad", "sq.y": "rad^2/s^2"}


def test_parameter_quantities_convert_into_the_declared_unit(tmp_path, capsys):
    text = LOOP.format(k='"-60 V/rad"', wheel=WHEEL).replace(
        "  wheel: {type: " + WHEEL + "}", "  wheel: {type: " + WHEEL + ", params: {omega0: $w}}"
    ).replace("diagram: loop\n", "diagram: loop\nparameters: {w: 250 rpm}\n")
    plan = resolve(load_diagram(write(tmp_path, text), REGISTRY))
    assert math.isclose(plan.node("wheel/rotor").values["omega0"], 250 * 2 * math.pi / 60,
                        rel_tol=1e-12)
    bad = write(tmp_path, text.replace("250 rpm", "5 V"))
    with pytest.raises(DiagramError, match=r"wheel/rotor|omega0.*'5 V' is not in its unit "
                                           r"rad/s"):
        load_diagram(bad, REGISTRY)
    assert main(["check", bad, "--set", "w=30 rad/s"]) == 0
    capsys.readouterr()
    assert main(["check", bad, "--set", "w=30 rad/s", "--set", "kp.k=1 V/deg"]) == 2
    assert "unit mismatch: kp.y is in rad*V/deg" in capsys.readouterr().err  # no conversion
    assert main(["check", bad, "--set", "w=30 rad/s", "--set", "kp.k=2"]) == 2
    assert "unit mismatch: kp.y is in rad," in capsys.readouterr().err


CLIP = """\
schema: 1
diagram: clip
blocks:
  volts: {type: Constant, params: {value: "7 V"}}
  rl: {type: Saturation, params: {lower: -5.0, upper: 5.0}}
  int: {type: Integrator, params: {x0: X0}}
  rate: {type: DiscreteDerivative, params: {period_s: 0.5}}
connections:
  - volts.y -> rl.u
  - rl.y -> int.u
  - int.y -> rate.u
simulation: {dt: 0.5, duration: 2.0, integrator: euler}
log: {signals: [rl.y, int.y, rate.y]}
"""


def test_integrator_multiplies_and_derivative_divides_by_seconds(tmp_path):
    plan = resolve(load_diagram(write(tmp_path, CLIP.replace("X0", "0.0")), REGISTRY))
    assert {s.key: s.unit for s in plan.logged} == {"rl.y": "V", "int.y": "V*s", "rate.y": "V"}
    assert plan.node("volts").output_units == ("V",)  # a Constant's quantity gives its unit


def test_limits_and_initial_states_take_their_inputs_unit(tmp_path, capsys):
    """Saturation's limits in u's unit (converted), Integrator's x0 in u*s."""
    path = write(tmp_path, CLIP.replace("X0", '"2 V*s"'))
    assert main(["run", path, "--set", "rl.upper=3 V", "--set", "rl.lower=-3000 mV",
                 "--backend", "interpreted", "--quiet", "--out", str(tmp_path / "r.npz")]) == 0
    capsys.readouterr()
    from acsflow.runtime.labelled import Result

    r = Result.load(str(tmp_path / "r.npz"))
    assert r["rl.y"][:, 0].tolist() == [3.0] * 5  # clipped at 3 V
    assert r["int.y"][:, 0].tolist() == [2.0, 3.5, 5.0, 6.5, 8.0]  # x0 = 2 V*s, euler
    plan = resolve(load_diagram(path, REGISTRY, [{"rl.lower": "-3000 mV"}]))
    assert plan.node("rl").values["lower"] == -3000.0  # as given; the kernel gets volts:
    assert float(plan.node("rl").arrays["lower"][0]) == -3.0
    assert main(["check", path, "--set", "rl.upper=3 rad"]) == 2
    err = capsys.readouterr().err
    assert err == (f"acsflow: error: {path}:5: blocks.rl.params.upper: parameter 'upper': rad "
                   "is not in the unit of u (V)\n")
    assert main(["check", write(tmp_path, CLIP.replace("X0", '"2 V"'))]) == 2
    assert "parameter 'x0': V is not in the unit of u*s (V*s)" in capsys.readouterr().err


def test_no_logged_signal_of_any_diagram_is_in_any_unit():
    """Every diagram file of the repository (resolved, not simulated): every logged signal
    has a unit."""
    import glob

    from acsflow.runtime.yamlfile import load_yaml

    files = [f for f in sorted(glob.glob(os.path.join(ROOT, "diagrams", "**", "*.yaml"),
                                         recursive=True)) if "blocks" in load_yaml(f)]
    assert len(files) >= 25
    anyunit = {}
    for f in files:
        plan = resolve(load_diagram(f, REGISTRY, [{}], 1.0))
        assert plan.logged, f
        anyunit[os.path.relpath(f, ROOT)] = [s.key for s in plan.logged if s.unit is None]
    assert {f: keys for f, keys in anyunit.items() if keys} == {}
