"""acsflow: block-diagram dataflow simulation and reaction-wheel FDI.

Subpackages: ``acsflow.blocks`` (the block contract and library), ``acsflow.runtime``
(diagram files, resolution, scheduling, streaming) and ``acsflow.fdi`` (observers and the
fault detection and isolation pipeline). Import direction: blocks <- runtime <- fdi.
"""

__version__ = "0.1.0"
