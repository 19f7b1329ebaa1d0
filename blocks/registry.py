"""The explicit registry of block types: name in diagram files -> class.

Each family module lists its blocks in ``BLOCKS`` (the registry contract, also for modules
of one's own); nothing is discovered at import time. This is the library alone: every block
the CLI and the Python API know (the FDI blocks too) is ``acsflow.registry.REGISTRY``.
"""

from __future__ import annotations

from acsflow.blocks import (
    array,
    array_accommodation,
    array_allocation,
    array_momentum,
    array_pointing,
    array_recovery,
    body,
    continuous,
    control,
    detection,
    discrete,
    environment,
    isolation,
    math,
    momentum,
    playback,
    routing,
    sequential,
    sinks,
    sources,
    wheel,
)
from acsflow.blocks._core import Block

FAMILIES = (sources, math, continuous, discrete, routing, sinks, wheel, body, control, environment,
            detection, sequential, isolation, momentum, playback, array, array_allocation,
            array_momentum, array_pointing, array_recovery, array_accommodation)


def build_registry(*families) -> dict[str, type[Block]]:
    """Name -> class for the blocks of ``families``; duplicate names are an error."""
    out: dict[str, type[Block]] = {}
    for family in families:
        for block in family.BLOCKS:
            if block.__name__ in out:
                raise ValueError(f"block type {block.__name__} registered twice")
            out[block.__name__] = block
    return out


REGISTRY = build_registry(*FAMILIES)
