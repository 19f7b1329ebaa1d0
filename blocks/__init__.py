"""Typed blocks: the contract (`Block`, `In`, `Out`, `Param`, `StateVar`, `Rate`) and the
library. Imports nothing from `acsflow.runtime` or `acsflow.fdi`."""

from acsflow.blocks._core import REQUIRED, Block, In, Out, Param, Rate, StateVar, depends

__all__ = ["REQUIRED", "Block", "In", "Out", "Param", "Rate", "StateVar", "depends"]
