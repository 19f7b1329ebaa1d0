"""The residual generators of the detector slot, by name: their diagram files and trained files.

Every study runs a detector inside the diagrams: ``NAME`` picks
diagrams/fdi/detectors/NAME.yaml for the ``detector`` parameter (the ``type:`` of the slot
in diagrams/fdi/axis.yaml and acs.yaml) and the generator's trained file per axis. A name
``A&B`` (e.g. ``atdnn&linear``) is generator A confirmed by B (detectors/confirmed.yaml):
each residual is filtered and compared with its own threshold curves, and a fault is
declared after 20 min outside *both* bands. Two residuals that fail differently are then
needed to agree: the ATDNN mis-estimates a sustained load on a healthy wheel (its
steady-state gain is 0.1-0.5), the linear wheel model a sample in which the wheel's speed
falls by tens of rad/s (coming off its 66.5-rad/s top speed at full braking torque).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from acsflow.fdi import plant
from acsflow.runtime.manifest import REPO

DETECTOR_DIR = os.path.join(REPO, "diagrams", "fdi", "detectors")
MODELS_DIR = os.path.join(REPO, "models")
GRU_DIR = os.path.join("out", "models")
"""Where ``acsflow fdi train-gru`` writes the GRU rivals (AXIS_gru.npz); not committed."""
DETECTORS = ("physics", "physics_cusum", "atdnn", "atdnn_envelope", "linear", "baseline", "gru")
RECOMMENDED = "physics_cusum"
"""The chain the project recommends (docs/envelope.md): no false alarm over the envelope."""
TRAINED = {"atdnn": "{axis}.npz", "atdnn_envelope": "{axis}_envelope.npz",
           "gru": "{axis}_gru.npz", "physics": "physics.npz", "physics_cusum": "physics.npz"}
"""The generators with a trained file, its name per axis: the thesis ATDNN (thesis data
set), the ATDNN trained over the operating envelope (docs/envelope.md section 8), the GRU,
the physics observer's correction (one for every wheel)."""
COMMITTED_CURVES = {"physics": "physics_thresholds.npz",
                    "physics_cusum": "physics_cusum_thresholds.npz",
                    "atdnn_envelope": "{axis}_envelope_thresholds.npz"}
"""The generators whose threshold curves were designed on the envelope's runs and are
committed in models/ (fdi/studies/physics_design.py, atdnn_envelope.py): their default
curves; the others get curves designed on the one-axis thesis runs (fdi/studies/one_axis.py)."""
COMMAND_INPUT = {"atdnn_envelope": "clipped"}
"""Which command a generator reads (its detector diagram's wiring): the 6-s average of the
raw command (default) or of the command as the wheel's ±5 V clip passes it."""
NO_FILE = "none"
"""The ``model`` of a generator without a trained file (never read)."""


def known(name: str) -> bool:
    """``name`` is one of DETECTORS, or two of them joined by '&'."""
    parts = name.split("&")
    return len(parts) <= 2 and all(p in DETECTORS for p in parts)


def of_file(path: str) -> str:
    """The generator a trained file belongs to, by its name: AXIS_gru.npz gru,
    AXIS_envelope.npz atdnn_envelope, any other .npz the thesis ATDNN."""
    base = os.path.basename(path)
    for name in ("gru", "atdnn_envelope"):
        if base.endswith(TRAINED[name].format(axis="")):
            return name
    return "atdnn"


@dataclass(frozen=True)
class Detector:
    """A filling of the slot: ``name`` (DETECTORS or ``A&B``), the folder of its trained
    files (``models_dir``; GRU: out/models) or one ``model`` file for every axis."""

    name: str
    models_dir: str = MODELS_DIR
    model: str | None = None

    @property
    def parts(self) -> tuple[str, ...]:
        return tuple(self.name.split("&"))

    @property
    def confirmed(self) -> bool:
        return len(self.parts) == 2

    @property
    def file(self) -> str:
        """The detector diagram (absolute path)."""
        return os.path.join(DETECTOR_DIR, "confirmed.yaml" if self.confirmed
                            else f"{self.name}.yaml")

    def part(self, i: int) -> Detector:
        """Generator ``i`` of a confirmed pair as a detector of its own."""
        return Detector(self.parts[i], self.models_dir, self.model)

    def committed_curves(self, axis: str) -> str | None:
        """The committed threshold curves of a single generator on ``axis`` (absolute), or
        None when its curves are designed on the one-axis runs; ValueError when missing."""
        if self.name not in COMMITTED_CURVES:
            return None
        path = os.path.join(self.models_dir, COMMITTED_CURVES[self.name].format(axis=axis))
        if not os.path.isfile(path):
            raise ValueError(f"{path}: no such threshold curves file ({self.name})")
        return os.path.abspath(path)

    def model_of(self, axis: str) -> str:
        """The trained file of a single generator on ``axis`` (NO_FILE when it has none);
        ValueError (one line) when it is missing."""
        name = self.name
        if name not in TRAINED:
            return NO_FILE
        folder = GRU_DIR if name == "gru" else self.models_dir
        path = self.model or os.path.join(folder, TRAINED[name].format(axis=axis))
        if not os.path.isfile(path):
            raise ValueError(f"{path}: no such model file ({name})")
        return os.path.abspath(path)

    def overrides(self, axis: str, curves, keys: dict | None = None,
                  slot: str = "detect") -> dict:
        """Parameters of the slot for ``axis``: detector file, trained file, threshold
        curves (a confirmed pair: a tuple of two, B's going to ``slot``'s b_* parameters).
        ``keys`` names the diagram's parameters (default diagrams/fdi/axis.yaml's)."""
        keys = keys or {"detector": "detector", "model": "model", "curves": "curves"}
        first = self.part(0)
        out = {keys["detector"]: self.file, keys["model"]: first.model_of(axis)}
        if not self.confirmed:
            return {**out, keys["curves"]: os.path.abspath(curves)}
        second = self.part(1)
        return {**out, keys["curves"]: os.path.abspath(curves[0]),
                f"{slot}.a_detector": first.file, f"{slot}.b_detector": second.file,
                f"{slot}.b_model": second.model_of(axis),
                f"{slot}.b_curves": os.path.abspath(curves[1])}


def three_axis_keys(axis: str) -> dict:
    """The slot parameters of ``axis`` in diagrams/fdi/acs.yaml (at ``fdi``)."""
    return {"detector": "fdi.detector", "model": f"fdi.{axis}_model",
            "curves": f"fdi.{axis}_curves"}


STEADY_LEVELS_V = (-0.01, -0.005, -0.002, 0.002, 0.005, 0.01)
"""Sustained referenced commands [V] for the steady-state gain (0.01 V = 5.5e-5 N·m)."""


def steady_gain(model, levels=STEADY_LEVELS_V, samples: int = 2000) -> np.ndarray:
    """A trained ATDNN's steady estimate for each level over the healthy wheel's torque,
    -k_t·G_d·level: its residual under a sustained load is (1 - gain) times that load. The
    command is the trim at 25 rad/s plus the level, the speed steady (training check)."""
    from acsflow.fdi.observers.inputs import exo
    from acsflow.fdi.observers.recall import recall

    k = float(plant.torque_per_volt())
    u = plant.friction_trim_v(25.0) + np.repeat(np.asarray(levels, float)[:, None], samples, 1)
    x = exo(model.exo_input, u, np.full_like(u, 25.0), np.full(u.shape[0], 23.0))
    return -recall(model, x, exo0=model.u0)[:, -1] / (k * np.asarray(levels))
