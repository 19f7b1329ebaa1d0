"""The residual generators of the detector slot: one :class:`DetectorSpec` line each.

Every study runs a detector inside the diagrams: a spec names its detector diagram
(diagrams/fdi/detectors/, the ``detector`` parameter: the ``type:`` of the slot in
diagrams/fdi/axis.yaml and acs.yaml), its trained file and threshold curves per axis, the
command it reads and the decision rules it is scored with. A :class:`Detector` fills the
slot with one spec, or a spec confirmed by another (detectors/confirmed.yaml): each
residual is filtered and compared with its own threshold curves, and a fault is declared
after 20 min outside *both* bands. Two residuals that fail differently are then needed to
agree: the ATDNN mis-estimates a sustained load on a healthy wheel (its steady-state gain
is 0.1-0.5), the linear wheel model a sample in which the wheel's speed falls by tens of
rad/s (coming off its 66.5-rad/s top speed at full braking torque). The command line
writes a confirmed pair ``A&B`` (:meth:`Detector.named`, the one place that reads it).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from acsflow.fdi import plant
from acsflow.runtime.manifest import REPO
from acsflow.runtime.runcache import user_folder

DETECTOR_DIR = os.path.join(REPO, "diagrams", "fdi", "detectors")
MODELS_DIR = os.path.join(REPO, "models")
"""The committed trained files and threshold curves (the default of ``models_dir``)."""


def gru_dir() -> str:
    """Where ``acsflow fdi train-gru`` writes the GRU rivals (AXIS_gru.npz, not committed)
    and detectors read them by default: ``$ACSFLOW_GRU_DIR``, else the user's cache
    (``~/.cache/acsflow/models``); ``make results`` sets out/models."""
    return user_folder("ACSFLOW_GRU_DIR", "models")

NO_FILE = "none"
"""The ``model`` of a generator without a trained file (never read)."""


@dataclass(frozen=True)
class DetectorSpec:
    """One residual generator: its ``name``, detector ``diagram`` (in detectors/), its
    ``trained`` file per axis (``{axis}``; None: none; in models/, ``gru_folder``: in the
    GRU rivals' folder, :func:`gru_dir`), its threshold ``curves`` per axis in models/,
    whether those curves are committed (designed on the envelope's runs:
    fdi/studies/physics_detector.py, atdnn_envelope.py) or designed on the one-axis thesis
    runs (fdi/studies/one_axis.py), the ``command`` it reads (its diagram's wiring: the 6-s
    average of the raw command, or ``clipped``: of the command as the wheel's ±5 V clip
    passes it) and the decision ``rules`` it is scored with, its diagram's own first
    ('rule': 20-min persistence, 'cusum')."""

    name: str
    diagram: str
    trained: str | None
    curves: str
    committed: bool = False
    command: str = "raw"
    rules: tuple = ("rule",)
    gru_folder: bool = False

    @property
    def file(self) -> str:
        """The detector diagram (absolute path)."""
        return os.path.join(DETECTOR_DIR, self.diagram)


SPECS = (
    DetectorSpec("physics", "physics.yaml", "physics.npz", "physics_thresholds.npz", True,
                 "clipped", ("rule", "cusum")),
    DetectorSpec("physics_cusum", "physics_cusum.yaml", "physics.npz",
                 "physics_cusum_thresholds.npz", True, "clipped", ("cusum",)),
    DetectorSpec("atdnn", "atdnn.yaml", "{axis}.npz", "{axis}_thresholds.npz"),
    DetectorSpec("atdnn_envelope", "atdnn_envelope.yaml", "{axis}_envelope.npz",
                 "{axis}_envelope_thresholds.npz", True, "clipped", ("rule", "cusum")),
    DetectorSpec("linear", "linear.yaml", None, "{axis}_linear_thresholds.npz",
                 command="clipped"),
    DetectorSpec("baseline", "baseline.yaml", None, "{axis}_baseline_thresholds.npz"),
    DetectorSpec("baseline_median", "baseline_median.yaml", None,
                 "{axis}_baseline_median_thresholds.npz"),
    DetectorSpec("gru", "gru.yaml", "{axis}_gru.npz", "{axis}_gru_thresholds.npz",
                 gru_folder=True),
)
"""Every residual generator, the one table (adding one: its diagram and a line here)."""
SPEC = {s.name: s for s in SPECS}


class Chain(NamedTuple):
    """One detector x decision rule, as the campaign and envelope tables name it: the
    generator ``spec`` (a line of SPECS), the ``rule`` ('rule' or
    'cusum'), and whether its curves (a CUSUM: curves and h) are ``redesigned`` on the
    envelope's design runs (fdi/studies/envelope_detectors.py) rather than its own."""

    spec: DetectorSpec
    rule: str = "rule"
    redesigned: bool = False

    @property
    def name(self) -> str:
        """The tables' name: the generator's, ``@env`` for a rival redesigned on the envelope,
        ``_cusum`` for a CUSUM its own diagram does not decide with."""
        env = "@env" if self.redesigned and not self.spec.committed else ""
        return self.spec.name + env + ("_cusum" if self.rule != self.spec.rules[0] else "")


RECOMMENDED = "physics_cusum"
"""The chain the project recommends (docs/envelope.md): no false alarm over the envelope."""


def known(name: str) -> bool:
    """``name`` is a spec's, or two of them joined by '&' (the command line's pair)."""
    parts = name.split("&")
    return len(parts) <= 2 and all(p in SPEC for p in parts)


def of_file(path: str) -> str:
    """The generator a trained file belongs to, by its name (the spec whose per-axis file
    name ends it, the longest first: AXIS_gru.npz gru, AXIS_envelope.npz atdnn_envelope);
    any other .npz the thesis ATDNN."""
    base = os.path.basename(path)
    ends = sorted(((s.trained.format(axis=""), s.name) for s in SPECS
                   if s.trained and "{axis}" in s.trained), key=lambda e: -len(e[0]))
    return next((name for end, name in ends if end != ".npz" and base.endswith(end)), "atdnn")


@dataclass(frozen=True)
class Detector:
    """A filling of the slot: one generator ``spec``, or ``spec`` confirmed by ``by`` (a
    pair); the folder of the trained files (``models_dir``; a GRU's: ``gru_models``, default
    :func:`gru_dir`) or one ``model`` file for every axis."""

    spec: DetectorSpec
    by: DetectorSpec | None = None
    models_dir: str = MODELS_DIR
    model: str | None = None
    gru_models: str | None = None

    @staticmethod
    def named(name: str, models_dir: str = MODELS_DIR, model: str | None = None,
              gru_models: str | None = None) -> Detector:
        """The detector the command line names: a spec's name, or ``A&B`` (A confirmed by
        B); KeyError for an unknown name."""
        parts = name.split("&")
        if len(parts) > 2:
            raise KeyError(name)
        return Detector(SPEC[parts[0]], SPEC[parts[1]] if len(parts) == 2 else None,
                        models_dir, model, gru_models)

    @property
    def name(self) -> str:
        """Its command-line name (a pair: ``A&B``), its runs' cache label."""
        return self.spec.name if self.by is None else f"{self.spec.name}&{self.by.name}"

    @property
    def confirmed(self) -> bool:
        return self.by is not None

    @property
    def file(self) -> str:
        """The detector diagram (absolute path)."""
        return os.path.join(DETECTOR_DIR, "confirmed.yaml") if self.confirmed \
            else self.spec.file

    def part(self, i: int) -> Detector:
        """Generator ``i`` of a confirmed pair as a detector of its own."""
        return Detector((self.spec, self.by)[i], None, self.models_dir, self.model,
                        self.gru_models)

    def committed_curves(self, axis: str) -> str | None:
        """The committed threshold curves of a single generator on ``axis`` (absolute), or
        None when its curves are designed on the one-axis runs; ValueError when missing."""
        if not self.spec.committed:
            return None
        path = os.path.join(self.models_dir, self.spec.curves.format(axis=axis))
        if not os.path.isfile(path):
            raise ValueError(f"{path}: no such threshold curves file ({self.name})")
        return os.path.abspath(path)

    def model_of(self, axis: str) -> str:
        """The trained file of a single generator on ``axis`` (NO_FILE when it has none);
        ValueError (one line) when it is missing."""
        spec = self.spec
        if spec.trained is None:
            return NO_FILE
        folder = (self.gru_models or gru_dir()) if spec.gru_folder else self.models_dir
        path = self.model or os.path.join(folder, spec.trained.format(axis=axis))
        if not os.path.isfile(path):
            raise ValueError(f"{path}: no such model file ({spec.name})")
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
