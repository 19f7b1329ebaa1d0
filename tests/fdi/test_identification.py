"""FaultIdentifier against the wheel model's closed forms: the steady state of the real
MotorTorqueControl + EMFTorqueLimiting blocks at a held speed and command under a bus
voltage or current-limit fault gives the deficit r = k_t·(G_d·ū − I); the block must
return the fault's value from it, say "not identifiable" where the fault does not bind,
and tell the two kinds apart where the sign rules do."""

import numpy as np
import pytest

from acsflow.blocks.wheel import (
    EMFTorqueLimiting,
    MotorTorqueControl,
    bus_current,
    bus_voltage_for_headroom,
    emf_headroom,
)
from acsflow.fdi.observers.identification import FaultIdentifier
from acsflow.runtime.harness import BlockHarness

KT, GD = 0.029, 0.19
EMF = {q.name: q.default for q in EMFTorqueLimiting.params}


def steady_current(command, speed, v_bus, i_max, steps=3000):
    """The motor current the real blocks settle to at a held command, speed and V_bus."""
    motor, emf = BlockHarness(MotorTorqueControl), BlockHarness(EMFTorqueLimiting)
    x = motor.initial_state()
    for k in range(steps):
        current = float(np.ravel(x)[0])   # the motor's state is its current
        v_emf = emf.outputs(0.01 * k, None, speed=speed, current=current, v_bus=v_bus)["v_emf"]
        x = motor.update(0.01 * k, x, command=command, v_speed=0.0, v_emf=v_emf, i_max=i_max)
    return float(np.ravel(x)[0])


def identify(samples, **pars):
    """The block's outputs after a sequence of (residual, command, speed) samples, flag up."""
    h = BlockHarness(FaultIdentifier, **pars)
    x = h.initial_state()
    for k, (r, u, w) in enumerate(samples):
        out = h.outputs(6.0 * k, x, residual=r, command=u, speed=w, flag=1.0)
        x = h.update(6.0 * k, x, residual=r, command=u, speed=w, flag=1.0)
    return {k: float(np.ravel(v)[0]) for k, v in out.items()}


def test_headroom_inverse_is_the_inverse():
    """bus_voltage_for_headroom(emf_headroom(V)) = V on both branches (drops on above the
    diode, off below it), over speeds and currents of either sign."""
    for v_bus in (0.0, 0.5, 1.8, 2.0, 3.0, 4.0, 6.0):
        for speed in (-60.0, -25.0, 5.0, 40.0):
            for current in (-0.9, -0.2, 0.1, 0.6):
                i_bus = bus_current(speed, current, v_bus, EMF["r_b"], EMF["p_q"], EMF["ke"],
                                    EMF["v_diode"], EMF["bus_coeff"])
                v_h = emf_headroom(speed, i_bus, v_bus, EMF["r_in"], EMF["ke"], EMF["v_diode"])
                on = bool(i_bus > 0.0)
                back = bus_voltage_for_headroom(v_h, speed, current, on, EMF["r_b"],
                                                EMF["r_in"], EMF["p_q"], EMF["ke"],
                                                EMF["v_diode"], EMF["bus_coeff"])
                assert abs(back - v_bus) < 1e-9, (v_bus, speed, current, back)


@pytest.mark.parametrize("v_bus", [0.0, 0.5, 2.0, 3.0, 4.0])
def test_bus_voltage_from_the_steady_deficit(v_bus):
    """A wheel at 25 or 40 rad/s (either sign) commanded to accelerate at 4 V under 8 -> v_bus:
    the identified V_bus equals the fault's value (1e-6 V) and the kind is 'bus voltage'
    once a decelerating sample (command against the speed) has ruled the current limit out."""
    samples = []
    for speed, command in ((25.0, 4.0), (-40.0, -4.5), (40.0, -3.0), (-25.0, 2.0)):
        current = steady_current(command, speed, v_bus, 1.0)
        residual = KT * (GD * command - current)
        if abs(residual) / KT >= 0.02:
            samples += [(residual, command, speed)] * 3
    assert len(samples) >= 6
    out = identify(samples, min_samples=5)
    assert out["identifiable"] == 1.0
    assert abs(out["v_bus"] - v_bus) < 1e-6, out
    assert out["kind"] == 1.0, out


@pytest.mark.parametrize("i_max", [0.1, 0.2, 0.3, 0.4])
def test_current_limit_from_the_steady_deficit(i_max):
    """Under 1 -> i_max A a wheel commanded beyond it (G_d·ū > i_max) delivers i_max: the
    identified limit equals it; with the command at both signs while the speed keeps its
    sign, a sample against the speed rules the bus voltage out."""
    samples = []
    for speed, command in ((25.0, 4.0), (30.0, -4.0), (25.0, 3.0)):
        current = steady_current(command, speed, 8.0, i_max)
        assert abs(abs(current) - i_max) < 1e-12
        samples += [(KT * (GD * command - current), command, speed)] * 3
    out = identify(samples)
    assert out["identifiable"] == 1.0
    assert abs(out["i_max"] - i_max) < 1e-9, out
    assert out["kind"] == 2.0, out


def test_a_fault_that_does_not_bind_is_not_identifiable():
    """1 -> 0.6 A on a wheel asked for 0.40 A (2.105 V trim at 25 rad/s) and 8 -> 5 V at
    the same point deliver the commanded current: no deficit, identifiable 0, the outputs
    at their nominal values."""
    for v_bus, i_max in ((8.0, 0.6), (5.0, 1.0)):
        current = steady_current(2.105, 25.0, v_bus, i_max)
        residual = KT * (GD * 2.105 - current)
        assert abs(residual) < 1e-9
        out = identify([(residual, 2.105, 25.0)] * 20)
        assert out["identifiable"] == 0.0
        assert (out["v_bus"], out["i_max"], out["v_bus_sigma"]) == (8.0, 1.0, 0.0)


def test_estimates_clear_while_the_flag_is_down():
    """Samples taken while the detector's flag is down do not count; a falling flag clears
    what was accumulated (the next fault starts afresh)."""
    h = BlockHarness(FaultIdentifier)
    x = h.initial_state()
    r = KT * (GD * 4.0 - 0.2)
    for k in range(10):
        x = h.update(6.0 * k, x, residual=r, command=4.0, speed=25.0, flag=1.0)
    out = h.outputs(60.0, x, residual=0.0, command=2.0, speed=25.0, flag=0.0)
    assert float(np.ravel(out["identifiable"])[0]) == 0.0
    x = h.update(60.0, x, residual=0.0, command=2.0, speed=25.0, flag=0.0)
    assert np.all(np.asarray(x) == 0.0)


def test_uncertainty_is_the_standard_error():
    """Noisy deficits around a 0.3 A limit: the estimate's sigma is the standard error of
    the per-sample estimates (their spread over sqrt(n)), and the truth lies within 3 sigma."""
    rng = np.random.default_rng(1)
    noise = rng.normal(0.0, 3e-4, 400)          # N*m per sample, above the 1e-4 floor
    samples = [(KT * (GD * 4.0 - 0.3) + e, 4.0, 25.0) for e in noise]
    out = identify(samples)
    per_sample = GD * 4.0 - np.array([s[0] for s in samples]) / KT
    assert abs(out["i_max_sigma"] - per_sample.std() / np.sqrt(400)) < 1e-9
    assert abs(out["i_max"] - 0.3) < 3 * out["i_max_sigma"]


def test_capability_is_the_full_command_current_under_the_identified_fault():
    """Under 1 -> 0.3 A the wheel delivers 0.3 of G_d·5 V = 0.95 A at full command: the
    capability is 0.3/0.95; under 8 -> 3 V it is the real blocks' steady current at full
    command at that speed over 0.95 A."""
    r = KT * (GD * 4.0 - 0.3)
    out = identify([(r, 4.0, 25.0), (KT * (GD * -4.0 + 0.3), -4.0, 25.0)] * 3)
    assert out["kind"] == 2.0
    assert abs(out["capability"] - 0.3 / 0.95) < 1e-12
    samples = []
    for speed, command in ((25.0, 4.0), (30.0, -3.0)):
        current = steady_current(command, speed, 3.0, 1.0)
        samples += [(KT * (GD * command - current), command, speed)] * 3
    out = identify(samples)
    assert out["kind"] == 1.0
    want = steady_current(5.0, 30.0, 3.0, 1.0) / 0.95
    assert abs(out["capability"] - want) < 1e-6, (out["capability"], want)


@pytest.mark.parametrize("v_bus", [0.0, 0.5])
def test_a_bus_below_v_bus_min_leaves_no_capability(v_bus):
    """8 -> 0 V (a total loss) and 0.5 V: the thesis's law still lets the wheel deliver most
    of its full-command current there (the drops switch off below the diode: > 0.85 of
    0.95 A at 25 rad/s), yet the identified bus is below v_bus_min (1.6 V): capability 0, so
    Reconfiguration takes the wheel out. Above it (2 V) the capability is the blocks'."""
    samples = []
    for speed, command in ((25.0, 4.0), (-40.0, -4.5), (40.0, -3.0)):
        current = steady_current(command, speed, v_bus, 1.0)
        samples += [(KT * (GD * command - current), command, speed)] * 3
    out = identify(samples)
    assert out["identifiable"] == 1.0 and abs(out["v_bus"] - v_bus) < 1e-6, out
    assert steady_current(5.0, 40.0, v_bus, 1.0) / 0.95 > 0.85
    assert out["capability"] == 0.0
    assert identify(samples, v_bus_min=v_bus - 0.1 if v_bus else 0.0)["capability"] > 0.85
