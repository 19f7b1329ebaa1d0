"""Helpers of the plant tests: load a diagram with batched scenarios and simulate it."""

from __future__ import annotations

import os

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
DIAGRAMS = os.path.join(ROOT, "diagrams")
TAU_V, TAU_C, GD, KT, J = 3.84e-4, 0.002, 0.19, 0.029, 0.0077


def trim(omega: float) -> float:
    """The friction trim command at wheel speed omega, V."""
    return (TAU_V * omega + TAU_C) / (KT * GD)


def run_diagram(path, scenarios, duration=None, backend="interpreted"):
    """Simulate ``path`` (batched over ``scenarios``); Results with (T, B, ...) signals."""
    from acsflow.blocks.registry import REGISTRY
    from acsflow.runtime.graph import resolve
    from acsflow.runtime.loader import load_diagram
    from acsflow.runtime.scheduler import RunOptions, simulate

    plan = resolve(load_diagram(path, REGISTRY, scenarios, duration))
    if backend == "compiled":
        from acsflow.runtime.compiled import compiled_support, simulate_compiled

        if not compiled_support(plan):
            return simulate_compiled(plan, (), RunOptions(progress=False))
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return simulate(plan, (), RunOptions(progress=False))


def held_wheel_diagram():
    """The wheel alone (wheel.yaml, ripple off): a fixed command plus a step, bus voltage and
    current limit from fault rows."""
    from acsflow.runtime.builder import DiagramBuilder

    b = DiagramBuilder("held_wheel", "the wheel alone, fixed command, bus voltage and current "
                       "limit from a schedule")
    command = b.parameter("command", 2.105)
    vbus = b.parameter("vbus", [[0, 1e9, 8.0]])
    imax = b.parameter("imax", [[0, 1e9, 1.0]])
    omega0 = b.parameter("omega0", 25.0)
    step_time = b.parameter("step_time", 1.0e9)
    step = b.parameter("step", 0.0)
    b.add("trim", "Constant", params={"value": command})
    b.add("step", "Step", params={"step_time_s": step_time, "final": step})
    b.add("cmd", "Sum")
    b.add("faults", "FaultSchedule", params={"vbus_faults": vbus, "current_faults": imax})
    b.add("wheel", os.path.join(DIAGRAMS, "wheel.yaml"),
          params={"omega0": omega0, "ripple_scale": 0.0})
    b.connect("trim.y", "cmd.a")
    b.connect("step.y", "cmd.b")
    b.connect("cmd.y", "wheel.command")
    b.connect("faults.v_bus", "wheel.v_bus")
    b.connect("faults.i_max", "wheel.i_max")
    b.simulation(dt=0.01, duration=60.0, integrator="rk4", seed=1)
    b.log("wheel.torque", "wheel.speed", "wheel.current", "cmd.y", every=0.1)
    return b
