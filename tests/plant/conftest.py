"""Fixtures of the plant tests (helpers are in plant_helpers.py)."""

from __future__ import annotations

import pytest
from plant_helpers import held_wheel_diagram


@pytest.fixture
def held_wheel(tmp_path):
    """A diagram file: wheel.yaml driven by trim + step, faults from rows; noise off.

    Override ``wheel/rotor.wheel_inertia`` with a huge J to hold the wheel speed.
    """
    return held_wheel_diagram().save(str(tmp_path / "held_wheel.yaml"))
