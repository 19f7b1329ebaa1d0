"""Where acsflow keeps what it builds and parses once: ``$ACSFLOW_CACHE``, else
``~/.cache/acsflow`` (compiled loops under ``compiled/``, parsed unit definitions under
``units/``)."""

from __future__ import annotations

import os


def cache_root() -> str:
    """The cache folder (read at each call: executors set ``ACSFLOW_CACHE`` for workers)."""
    return os.environ.get("ACSFLOW_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "acsflow")
