"""The envelope campaign's diagram: the three-axis plant once, every detector x rule beside it.

:data:`CHAINS` is the one list of what the campaign scores: a name, the detector file
(diagrams/fdi/detectors/), the trained file and the threshold curves per axis (``{axis}``
is substituted; paths relative to diagrams/fdi/). Each chain is one detector subsystem
per wheel (``<name>_<axis>``, '@' -> '_') reading that axis of the same acs.yaml outputs
(split once), so the plant is simulated once per scenario and the diagram stays small
enough to compile (the fused numba loop grows with the blocks). Adding a detector is one
line here, then ``python -m acsflow.fdi.studies.campaign_diagram`` rewrites
diagrams/fdi/campaign.yaml (tests/fdi/test_envelope_campaign.py checks the file is this
module's text).

``@env`` chains are rivals decided with curves designed on the envelope's design runs
(fdi/studies/envelope_scores.envelope_curves; ``_cusum``: the CUSUM designed the same way,
envelope_scores.envelope_cusum).
"""

from __future__ import annotations

import os
from typing import NamedTuple

from acsflow.fdi.plant import AXES
from acsflow.runtime.manifest import REPO

DIAGRAM = os.path.join(REPO, "diagrams", "fdi", "campaign.yaml")


class Chain(NamedTuple):
    """One detector x decision rule: ``name``, detector file, trained file and curves per
    axis ({axis}), rule ('rule' or 'cusum'), the envelope-designed rival it is (None: its
    files as given)."""

    name: str
    detector: str
    model: str
    curves: str
    rule: str = "rule"
    env_of: str | None = None
    loop: bool = False


M = "../../models/"  # relative to diagrams/fdi/campaign.yaml
CHAINS = (
    Chain("atdnn", "detectors/atdnn.yaml", M + "{axis}.npz", M + "{axis}_thresholds.npz"),
    Chain("linear", "detectors/linear.yaml", "none", M + "{axis}_linear_thresholds.npz"),
    Chain("baseline", "detectors/baseline.yaml", "none", M + "{axis}_baseline_thresholds.npz"),
    Chain("physics", "detectors/physics.yaml", M + "physics.npz", M + "physics_thresholds.npz",
          loop=True),
    Chain("physics_cusum", "detectors/physics_cusum.yaml", M + "physics.npz",
          M + "physics_cusum_thresholds.npz", "cusum", loop=True),
    Chain("atdnn@env", "detectors/atdnn.yaml", M + "{axis}.npz", M + "{axis}_thresholds.npz",
          env_of="atdnn"),
    Chain("linear@env", "detectors/linear.yaml", "none", M + "{axis}_linear_thresholds.npz",
          env_of="linear"),
    Chain("baseline@env", "detectors/baseline.yaml", "none",
          M + "{axis}_baseline_thresholds.npz", env_of="baseline"),
    Chain("linear@env_cusum", "detectors/linear.yaml", "none", "", "cusum", env_of="linear"),
    Chain("atdnn@env_cusum", "detectors/atdnn.yaml", M + "{axis}.npz", "", "cusum",
          env_of="atdnn"),
    Chain("atdnn_envelope", "detectors/atdnn_envelope.yaml", M + "{axis}_envelope.npz",
          M + "{axis}_envelope_thresholds.npz"),
    Chain("atdnn_envelope_cusum", "detectors/atdnn_envelope.yaml", M + "{axis}_envelope.npz",
          "", "cusum", env_of="atdnn_envelope"),
)
"""Every detector x rule of the campaign, in the order of its tables. ``loop``: a block of
the diagram (its decision block's flag, onset and severity logged); else decided offline on
the logged telemetry with the blocks' record forms (fdi/studies/envelope_scores.py), because
numba's compile of the fused loop grows faster than linearly with the blocks: with all
eight chains in the loop (183 blocks, 184 kB of generated source) it had not finished
after 10 min of CPU (measured), the plant with two chains compiles like patterns/F1.yaml."""
LOOP = tuple(c for c in CHAINS if c.loop)
OFFLINE = tuple(c for c in CHAINS if not c.loop)

CHAIN_SIGNALS = ("flag", "onset_min", "severity", "filtered", "upper", "lower")
"""What each chain logs per wheel (scalars)."""
ACS_SIGNALS = ("angle", "setpoint", "wheel_speed", "wheel_current", "v_bus", "i_max",
               "command_avg", "clipped_avg", "torque_avg", "speed_avg")
"""What the plant logs: attitude (compensable or not), what tells when a fault acts, and
what the offline chains read."""
INPUTS = (("command_avg", "command"), ("clipped_avg", "clipped"), ("torque_avg", "torque"),
          ("wheel_speed", "speed"), ("speed_avg", "mean_speed"), ("setpoint", "setpoint"))
"""acs.yaml outport -> detector inport."""
SPLIT = dict(zip(AXES, "xyz", strict=True))
"""Demux outport of each axis."""


def block(chain: Chain, axis: str) -> str:
    """The detector subsystem of ``chain`` on ``axis``'s wheel."""
    return f"{chain.name.replace('@', '_')}_{axis}"


def signals() -> tuple[str, ...]:
    """Every logged signal of the diagram."""
    return tuple(f"acs.{s}" for s in ACS_SIGNALS) + tuple(
        f"{block(c, a)}.{s}" for c in LOOP for a in AXES for s in CHAIN_SIGNALS)


def text() -> str:
    """diagrams/fdi/campaign.yaml as this module writes it."""
    temps = ", ".join(f"{a}_temperature_c: ${a}_temperature_c" for a in AXES)
    lines = [
        "# GENERATED by `python -m acsflow.fdi.studies.campaign_diagram` from its CHAINS: edit",
        "# there. The envelope campaign (issue #15, docs/envelope.md): the coupled three-axis ACS",
        "# (../acs.yaml) once, and every detector x decision rule on every wheel",
        "# (detectors/*.yaml, as in acs.yaml here) reading the same telemetry: one run scores",
        "# them all. Schedules, disturbances, faults: acs.* parameters",
        "# (fdi/scenarios/envelope_campaign.py).",
        "schema: 1",
        "diagram: campaign",
        "description: three-axis ACS with every detector x rule on every wheel",
        "parameters:",
        *[f"  {a}_temperature_c: 23.0   # bearing temperature, degC (wheel and detectors)"
          for a in AXES],
        "  sample_s: 6.0               # FDI sample period, s",
        "blocks:",
        f"  acs: {{type: ../acs.yaml, params: {{{temps}}}}}",
        *[f"  {src}_split: {{type: Demux}}" for src, _ in INPUTS],
    ]
    for c in LOOP:
        lines.append(f"  # {c.name} ({c.rule})")
        for a in AXES:
            curves = c.curves.format(axis=a)
            lines.append(f"  {block(c, a)}: {{type: {c.detector}, params: {{model: "
                         f"{c.model.format(axis=a)}, curves: {curves},")
            lines.append(f"    temperature_c: ${a}_temperature_c, sample_s: $sample_s, "
                         "start_s: $sample_s}}")
    lines.append("connections:")
    lines += [f"  - acs.{src} -> {src}_split.u" for src, _ in INPUTS]
    for c in LOOP:
        for a in AXES:
            lines += [f"  - {src}_split.{SPLIT[a]} -> {block(c, a)}.{dst}" for src, dst in INPUTS]
    lines += ["simulation: {dt: 0.01, duration: 180000.0, integrator: rk4, seed: 1}   # 3000 min",
              "log:", "  every: 6.0", "  signals:"]
    lines += [f"    - {s}" for s in signals()]
    return "\n".join(lines) + "\n"


def main() -> int:
    with open(DIAGRAM, "w") as fh:
        fh.write(text())
    print(f"wrote {DIAGRAM} ({len(CHAINS)} chains)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
