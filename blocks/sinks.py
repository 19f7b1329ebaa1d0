"""Sink blocks: Scope."""

from __future__ import annotations

from acsflow.blocks._core import Block, In, Like, Rate


class Scope(Block):
    """Mark a signal to be logged.  (no output; the runtime logs u)

    Ports
    -----
    u : in, float64, any shape, any unit

    State
    -----
    None.

    Parameters
    ----------
    None. Logging (which run, which file, how often) is configured by the diagram's ``log``
    section; a Scope only marks its input: the runtime logs every Scope input, under the
    Scope's block name. The block itself computes nothing.

    Rate
    ----
    Inherited.

    Feedthrough
    -----------
    None (no outputs).

    Example
    -------
    ``attitude_scope: {type: Scope, params: {}}``
    """

    inputs = (In("u", shape=Like("u")),)
    outputs = ()
    params = ()
    rate = Rate.inherited()

    @staticmethod
    def output(t, x, u, p):
        return ()


BLOCKS = (Scope,)
"""The sink blocks, for the registry."""
