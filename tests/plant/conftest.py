"""Fixtures of the plant tests (helpers are in plant_helpers.py)."""

from __future__ import annotations

import os

import pytest
from plant_helpers import DIAGRAMS, HELD_WHEEL


@pytest.fixture
def held_wheel(tmp_path):
    """A diagram file: wheel.yaml driven by trim + step, faults from rows; noise off.

    Override ``wheel/rotor.wheel_inertia`` with a huge J to hold the wheel speed.
    """
    text = HELD_WHEEL.replace("WHEEL", os.path.join(DIAGRAMS, "wheel.yaml"))
    path = tmp_path / "held_wheel.yaml"
    path.write_text(text)
    return str(path)
