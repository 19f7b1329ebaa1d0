"""Shared pytest configuration."""

import os

# `--backend auto` compiles in the foreground under pytest: no background build (a process
# of its own, runtime/build.py) outlives the test that started it.
os.environ.setdefault("ACSFLOW_BACKGROUND_BUILD", "0")
