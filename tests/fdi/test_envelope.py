"""The operating envelope file (fdi/scenarios/envelope.yaml): what it covers, its validation errors
(one line each, naming file, line and key), and the seeded sampler."""

import numpy as np
import pytest

from acsflow.fdi.scenarios import envelope, parameters
from acsflow.fdi.studies import envelope_runs
from acsflow.fdi.vocabulary import Scenario
from acsflow.runtime.errors import DiagramError

ENV = envelope.load()


def test_committed_envelope_covers_the_issue():
    assert ENV.setpoint_deg[0] <= -10 and ENV.setpoint_deg[1] >= 10
    assert ENV.wheel_speed[0] <= 5 and ENV.wheel_speed[1] >= 60
    assert ENV.torque_bias[0] <= -1e-4 and ENV.torque_bias[1] >= 1e-4
    assert ENV.temperature_c[0] <= 0 and ENV.temperature_c[1] >= 40
    assert ENV.sigma_factor[1] >= 2 and ENV.momentum_dump
    assert set(ENV.axes) == {"roll", "pitch", "yaw"}


def _write(tmp_path, **changes):
    """The committed file with ``changes`` (key: new YAML text, None: dropped)."""
    lines = []
    with open(envelope.ENVELOPE_FILE) as fh:
        for line in fh:
            key = line.split(":", 1)[0]
            if key in changes:
                if changes[key] is not None:
                    lines.append(f"{key}: {changes.pop(key)}\n")
                else:
                    changes.pop(key)
                continue
            lines.append(line)
    lines += [f"{k}: {v}\n" for k, v in changes.items()]
    path = tmp_path / "env.yaml"
    path.write_text("".join(lines))
    return str(path), "".join(lines).splitlines()


def _line_of(lines, key):
    return next(i for i, s in enumerate(lines, 1) if s.startswith(f"{key}:"))


@pytest.mark.parametrize("key,value,message", [
    ("wheel_speed", "[60.0, 5.0]", "low 60 exceeds high 5"),
    ("wheel_speed", "[5.0, 90.0]", "leaves the plant's valid range"),
    ("torque_bias", "1e-4", "must be a range [low, high] in N*m"),
    ("axes", "[roll, spin]", "must be a non-empty list of roll, pitch, yaw"),
    ("momentum_dump", "maybe", "must be true or false"),
    ("duration_min", "-5", "must be a number > 0"),
])
def test_a_bad_value_is_one_line_with_file_line_and_key(tmp_path, key, value, message):
    path, lines = _write(tmp_path, **{key: value})
    with pytest.raises(DiagramError) as e:
        envelope.load(path)
    text = str(e.value)
    assert "\n" not in text
    assert text.startswith(f"{path}:{_line_of(lines, key)}: {key}: ")
    assert message in text


def test_every_problem_is_reported_at_once(tmp_path):
    path, lines = _write(tmp_path, temperature_c=None, sigma_factor="[3, 1]", colour="red")
    with pytest.raises(DiagramError) as e:
        envelope.load(path)
    problems = str(e.value).splitlines()
    assert len(problems) == 3
    assert any("colour: unknown key" in p for p in problems)
    assert any("temperature_c: missing" in p for p in problems)
    assert any(f":{_line_of(lines, 'sigma_factor')}: sigma_factor: low 3 exceeds" in p
               for p in problems)


def test_sustained_torques_need_dumping(tmp_path):
    path, lines = _write(tmp_path, momentum_dump="false")
    with pytest.raises(DiagramError, match="momentum_dump: sustained torques need momentum"):
        envelope.load(path)


def test_sampler_is_seeded_and_stays_inside():
    a, b = envelope.sample(ENV, 60, seed=5), envelope.sample(ENV, 60, seed=5)
    assert a == b and a != envelope.sample(ENV, 60, seed=6)
    speeds = np.array([s.omega0 for s in a])
    assert np.all((np.abs(speeds) >= 5) & (np.abs(speeds) <= 60))
    assert (speeds > 0).any() and (speeds < 0).any()
    for s in a:
        assert ENV.temperature_c[0] <= s.temperature_c <= ENV.temperature_c[1]
        assert abs(s.bias) + s.amplitude <= 1e-4 + 1e-18
        assert 0 <= s.sigma_factor <= 2
        angles = np.array((s.setpoint_deg, *s.changes_deg))
        assert np.all(np.abs(angles) <= 10)
        assert np.all(np.abs(np.diff(angles)) >= ENV.min_slew_deg)
        assert np.all(np.diff((0.0, *s.changes_min)) >= ENV.dwell_min[0] - 0.1)
        assert all(t < ENV.duration_min for t in s.changes_min)
    slews = np.concatenate([np.diff((s.setpoint_deg, *s.changes_deg)) for s in a])
    assert (slews > 0).any() and (slews < 0).any()
    assert {s.axis for s in a} == set(ENV.axes)


def test_batch_pads_schedules_beyond_the_run():
    sc = envelope_runs.healthy(envelope.sample(ENV, 4, seed=1))
    cases = parameters.batch(sc, parameters.one_axis, ENV.duration_min)
    n = {len(c["changes_min"]) for c in cases}
    assert len(n) == 1
    for s, c in zip(sc, cases, strict=True):
        k = len(s.axes[0].changes_min)
        assert c["changes_min"][:k] == list(s.axes[0].changes_min)
        assert c["changes_min"][k:] == [ENV.duration_min + 1.0 + i for i in range(len(
            c["changes_min"]) - k)]  # vocabulary.never_min: after the run, increasing
        assert c["changes_deg"][k:] == [(s.axes[0].changes_deg or (s.axes[0].setpoint_deg,))[-1]
                                       ] * (len(c["changes_min"]) - k)
        assert c["disturbance_sigma"] == pytest.approx(s.axes[0].sigma_factor
                                                       * envelope.NOMINAL_SIGMA)


def test_three_axis_parameters_merge_three_axes():
    sc = Scenario(tuple(envelope.sample(ENV, 3, seed=2)))
    o = parameters.acs(sc, ENV.duration_min)
    assert o["disturbance_bias"] == [c.bias for c in sorted(sc.axes, key=lambda c: (
        "roll", "pitch", "yaw").index(c.axis))]
    assert o["yaw_omega0"] == sc.axis("yaw").omega0
    with pytest.raises(ValueError, match="one axis each"):
        parameters.acs(Scenario(sc.axes[:2]), ENV.duration_min)


def test_envelope_diagram_refuses_a_huge_speed_in_one_line_per_problem():
    """omega0 reaches MomentumDump's speed_ref as a list of $names; a YAML int beyond
    float64 there is a one-line error naming the file, not an OverflowError."""
    import os

    import acsflow.api as af
    from acsflow.runtime.manifest import REPO

    d = af.load(os.path.join(REPO, "diagrams", "fdi", "envelope_axis.yaml")).set(omega0=10**400)
    with pytest.raises(DiagramError) as e:
        d.plan()
    assert "too large for a float64" in str(e.value)
    assert all("envelope_axis.yaml" in line or "wheel.yaml" in line
               for line in str(e.value).splitlines())


def test_envelope_commands_refuse_bad_input_in_one_line(capsys):
    from acsflow import cli

    for argv, what in ((["--detectors", "physics,svm"], "--detectors: unknown svm"),
                       (["--seeds", "2,x"], "--seeds: comma-separated integers")):
        assert cli.main(["fdi", "envelope-detectors", *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and what in err[0], err
