"""The block registry with the FDI blocks added (the CLI loads diagrams with this one)."""

from __future__ import annotations

from acsflow.blocks.registry import FAMILIES, build_registry
from acsflow.fdi.observers import gru_model, identification, linear, observer, physics, reference

REGISTRY = build_registry(*FAMILIES, observer, reference, linear, gru_model, physics,
                          identification)
