"""Fault isolation across wheels: fault-propagation masking of per-wheel declarations.

A wheel that loses its torque hands its axis's momentum to the body; on the coupled body
the healthy wheels are then driven far from any state their detectors were designed on,
and a detector may declare a small fault on them (docs/envelope.md 6.3: the envelope ATDNN's
declarations on healthy wheels, each while another wheel's larger declaration stands). As
spacecraft FDIR isolation logic does, a declaration that can be the consequence of another
is held until that other has cleared.
"""

from __future__ import annotations

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, In, Out, Param, Rate, ShapeOf, StateVar
from acsflow.blocks.detection import NEVER


def _three(p) -> int:
    """3·N state elements: per wheel the time its flag was last up, its class then, raised."""
    return 3 * int(np.size(p.maskable))


@ops.kernel_function
def masking_advanced(x, flag, severity, maskable, t, release_s):
    """IsolationMask's state ``x`` (3n: time each wheel's flag was last up [s] (NEVER
    before), its class then, 1 while its declaration is raised) after the sample at ``t``
    [s] with the raw ``flag`` and ``severity`` per wheel. Wheel j's declaration is held
    while ``maskable[j]`` and some other wheel i's flag, of a higher class than j's
    present one, was up within the last ``release_s`` [s] (this sample included); once
    raised it stays raised until its own flag falls."""
    n = flag.shape[0]
    new = x.copy()
    for i in range(n):
        if flag[i] > 0.5:
            new[i] = t
            new[n + i] = severity[i]
    for j in range(n):
        masked = False
        if maskable[j] > 0.5:
            for i in range(n):
                if i != j and new[i] >= 0.0 and t - new[i] <= release_s + 1e-9 \
                        and new[n + i] > severity[j] + 0.5:
                    masked = True
        up = flag[j] > 0.5
        new[2 * n + j] = 1.0 if up and (x[2 * n + j] > 0.5 or not masked) else 0.0
    return new


class IsolationMask(Block):
    """Fault-propagation masking.  out_j = f_j·[raised_j or no i ≠ j: s_i > s_j, up ≤ release]

    Per sample and wheel j with the raw declaration flag f_j and class s_j (0 none, 1
    small, 2 medium, 3 large: the decision blocks' ``severity``): the declaration is
    **held** (not raised) while another wheel i's declaration of a higher class (s_i > s_j,
    its class at its flag's last sample up) stands or stood within the last
    ``release_min``; it is **raised** as soon as no such declaration masks it (the masking
    one cleared ``release_min`` ago, or j's class rose to the masker's), and stays raised
    until f_j falls. A held declaration is raised late, never lost while f_j persists
    past the mask. The wheel with the largest class is never held; ``maskable`` 0 for a
    wheel: its declarations are never held (its length is the number of wheels).

    **[R]** release_min = 30 min: the 25-min moving average of the 20-min rule has flushed
    the masked interval, and the body has settled after a lost axis comes back
    (docs/envelope.md 6.3: measured cost on the second wheel's real faults).

    Example
    -------
    ``isolation: {type: IsolationMask, params: {release_min: 30.0, maskable: [1, 1, 1]}}``
    fed by the wheels' ``flag`` and ``severity`` (Mux of the per-wheel decisions).
    """

    inputs = (In("flag", ShapeOf("maskable"), "1", doc="raw declaration per wheel"),
              In("severity", ShapeOf("maskable"), "1", doc="class per wheel, 0 none .. 3 large"))
    outputs = (Out("flag", ShapeOf("maskable"), "1", depends_on=("flag", "severity"),
                   doc="raised declarations"),
               Out("held", ShapeOf("maskable"), "1", depends_on=("flag", "severity"),
                   doc="1 while a wheel's declaration is held"))
    params = (
        Param("release_min", 30.0, unit="min", low=0.0,
              doc="the mask stands this long after the masking flag fell [R]"),
        Param("maskable", [1.0, 1.0, 1.0], unit="1", kind="array",
              doc="per wheel: 1 its declarations may be held, 0 never"),
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
    )
    states = (StateVar("memory", "1", lambda p: [NEVER] * int(np.size(p.maskable)) +
                       [0.0] * (2 * int(np.size(p.maskable))), size=_three,
                       doc="per wheel: time its flag was last up [s], its class then, raised"),)
    rate = Rate.discrete("period_s")
    vectorized = False  # per-wheel loops, one scenario per call

    @staticmethod
    def output(t, x, u, p):
        new = masking_advanced(x, u.flag, u.severity, p.maskable, t, p.release_min * 60.0)
        n = u.flag.shape[0]
        raised = new[2 * n:3 * n].copy()
        held = np.where(u.flag > 0.5, 1.0 - raised, 0.0)
        return raised, held

    @staticmethod
    def update(t, x, u, p, w):
        return masking_advanced(x, u.flag, u.severity, p.maskable, t, p.release_min * 60.0)


BLOCKS = (IsolationMask,)
