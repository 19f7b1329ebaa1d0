"""Recovery: from per-wheel fault declarations to allocation weights (reconfiguration)."""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, ColsOf, In, Out, Param, Rate, RowsParam, ShapeOf, StateVar
from acsflow.blocks.array import axes_param
from acsflow.blocks.array_allocation import lost_direction, weighted_gram


def _wheels(p) -> int:
    """N, the number of wheels (columns of the spin-axis matrix)."""
    return p.axes.shape[1]


@ops.kernel_function
def advanced(x, flag, capability, n, period_s, confirm_s, restore_s):
    """Reconfiguration's state ``x`` (4n: declared, time up, time down since the
    declaration [s], capability held) after a sample with the flags ``flag`` and the
    identified ``capability``: each sample counts as its ``period_s``; a flag up for
    ``confirm_s`` declares the wheel, a declared wheel's flag down for ``restore_s``
    restores it; while a flag is up the capability is held (clipped to [0, 1]), so a wheel
    whose flag fell keeps the capability it was declared with until it is restored."""
    new = x.copy()
    for i in range(n):
        if flag[i] > 0.5:
            new[n + i] = x[n + i] + period_s
            new[2 * n + i] = 0.0
            new[3 * n + i] = ops.clip(capability[i], 0.0, 1.0)
            if new[n + i] >= confirm_s - 1e-9:
                new[i] = 1.0
        else:
            new[n + i] = 0.0
            if x[i] > 0.5:
                new[2 * n + i] = x[2 * n + i] + period_s
                if new[2 * n + i] >= restore_s - 1e-9:
                    new[i] = 0.0
                    new[2 * n + i] = 0.0
    return new


class Reconfiguration(Block):
    """Reconfigure the array on declarations.  w_i = 1, or c_i (c_i >= c_min), or 0 (out)

    Per wheel i, each ``period_s``: a flag (the detector's declaration, 1 = fault) that has
    been up for ``confirm_s`` confirms the declaration; from then on the wheel is derated to
    its identified capability c_i (the ``capability`` input: the fraction of its nominal
    torque it can still deliver, from an identification block; wire zeros for "take it
    out") when c_i >= c_min, and taken out (w_i = 0) otherwise; once its flag has been down
    for ``restore_s`` the wheel is restored (w_i = 1). The weights go to TorqueAllocation and
    NullSpaceSteering. ``lost`` is the unit body direction the wheels in use cannot torque
    (3 orthogonal wheels with one out: that wheel's axis), or zeros; it goes to
    PointingError (the healthy axes stop chasing the lost one) and ArrayMomentumDump (the
    dump stops pushing along it and despins it at low bandwidth). ``enabled: false`` is the
    recovery off: w = 1 and lost = 0 whatever the flags.

    **[R]** confirm_s = 0: the detectors' own decisions (20-min persistence, CUSUM) already
    confirm a declaration. **[R]** restore_s = 300 s: a flag down for 5 min (50 FDI samples)
    is taken as the fault gone. **[R]** c_min = 0.25: below a quarter of its torque a wheel
    is worth less than the disturbance it adds. The weights act in the sample of the flag
    (feedthrough: the output is taken from the state advanced by this sample's flags, the
    state the update stores), so a wheel goes out at its declaration; with the
    identification's capability 0 until it has identified the fault (FaultIdentifier), it
    is out at the declaration and re-admitted at its identified capability once known.
    While its flag is down (the restore_s wait) a declared wheel keeps the capability of
    its flag's last sample: the identification reports the nominal capability once the
    flag falls, which must not restore the wheel before restore_s.

    Example
    -------
    ``recovery: {type: Reconfiguration, params: {restore_s: 300.0, capability_min: 0.25}}``
    """

    inputs = (In("flag", ColsOf("axes"), "1", doc="declarations per wheel"),
              In("capability", ColsOf("axes"), "1", doc="identified capability per wheel"))
    outputs = (
        Out("weight", ColsOf("axes"), "1", depends_on=("flag", "capability"),
            doc="allocation weights"),
        Out("lost", (3,), "1", depends_on=("flag", "capability"), doc="lost direction"),
        Out("reconfigured", ColsOf("axes"), "1", depends_on=("flag", "capability"),
            doc="1 while derated or out"),
    )
    params = (
        axes_param(),
        Param("enabled", True, unit="1", kind="bool", doc="recovery on"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        Param("confirm_s", 0.0, unit="s", low=0.0, doc="flag up this long to act [R]"),
        Param("restore_s", 300.0, unit="s", low=0.0, doc="flag down this long to restore [R]"),
        Param("capability_min", 0.25, unit="1", low=0.0, high=1.0, doc="below it: out [R]"),
    )
    states = (StateVar("declared", "1", size=_wheels, doc="per wheel, 0/1"),
              StateVar("up_s", "s", size=_wheels, doc="per wheel, time its flag has been up"),
              StateVar("down_s", "s", size=_wheels,
                       doc="per wheel, time its flag has been down since the declaration"),
              StateVar("held", "1", size=_wheels,
                       doc="per wheel, the capability at its flag's last sample up"))
    rate = Rate.discrete("period_s")
    vectorized = False  # per-wheel branches, one scenario per call

    @staticmethod
    def output(t, x, u, p):
        n = p.axes.shape[1]
        new = advanced(x, u.flag, u.capability, n, p.period_s, p.confirm_s, p.restore_s)
        weight, marked = np.ones(n), np.zeros(n)
        for i in range(n):
            if p.enabled > 0.5 and new[i] > 0.5:
                marked[i] = 1.0
                c = new[3 * n + i]  # this sample's capability while flagged, else the held one
                weight[i] = c if c >= p.capability_min else 0.0
        return (weight, lost_direction(weighted_gram(p.axes, weight)), marked)

    @staticmethod
    def update(t, x, u, p, w):
        return advanced(x, u.flag, u.capability, p.axes.shape[1], p.period_s, p.confirm_s,
                        p.restore_s)


class FlagSchedule(Block):
    """Declarations by schedule.  flag_i = 1 while a row [onset_min, removal_min, i] is active

    A stand-in for the detectors (their flags are per wheel, diagrams/fdi/): wheel i (from 1)
    is declared for onset ≤ t/60 < removal of each of its rows; rows may overlap.

    Example
    -------
    ``flags: {type: FlagSchedule, params: {declarations: [[10.3, 60.5, 2]]}}``
    """

    inputs = ()
    outputs = (Out("flag", ShapeOf("baseline"), "1", depends_on=(), doc="declarations"),)
    params = (
        Param("baseline", [0.0, 0.0, 0.0, 0.0], unit="1", kind="array",
              doc="flags outside every row"),
        RowsParam("declarations", [], unit="1", kind="array",
                  doc="[onset_min, removal_min, wheel]"),
    )
    rate = Rate.inherited()
    vectorized = False  # loops over the rows, one scenario at a time

    @classmethod
    def check_values(cls, values):
        n = np.size(values["baseline"])
        wheels = np.asarray(values["declarations"], float).reshape(-1, 3)[:, 2]
        bad = wheels[(wheels < 1) | (wheels > n) | (wheels != np.round(wheels))]
        if bad.size:
            return f"declarations: wheel {bad[0]:g} is not one of the {n} wheels (1..{n})"
        return None

    @staticmethod
    def output(t, x, u, p):
        t_min = t / 60.0
        flag = p.baseline.copy()
        rows = p.declarations
        for k in range(rows.shape[0]):
            if rows[k, 0] <= t_min and t_min < rows[k, 1]:
                flag[int(rows[k, 2]) - 1] = 1.0
        return (flag,)


BLOCKS = (Reconfiguration, FlagSchedule)
"""The recovery blocks, for the registry."""
