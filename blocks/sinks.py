"""Sink blocks: Scope."""

from __future__ import annotations

from acsflow.blocks._core import Block, In, Like, Rate


class Scope(Block):
    """Mark a signal to be logged.  (no output; the runtime logs u)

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
