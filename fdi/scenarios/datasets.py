"""ATDNN training data sets per axis, simulated once and cached (runtime/runcache.py keys).

Two sets, each a list of sequences ``(exo (T, E), y (T,))`` for
:func:`acsflow.fdi.observers.train.train`:

* ``thesis``: diagrams/training.yaml (section 3.3.2.1: 0 -> 2 -> 6 deg over 400 min,
  wheel at 25 rad/s, 23 degC), one sequence per seed.
* ``envelope``: diagrams/training_envelope.yaml (setpoint steps up and down between 2.5
  and 7.5 deg, 600 min) for every initial wheel speed in {20, 25, 30} rad/s and bearing
  temperature in {0, 23, 40} degC, each with its friction trim, for a few seeds.
* ``envelope_sampled``: scenarios drawn from the operating envelope
  (fdi/scenarios/envelope.yaml, its seeded sampler) on diagrams/fdi/envelope_axis.yaml:
  slews both ways over -10..+10 deg, wheel speeds of either sign 5-60 rad/s, sustained
  external torques up to +-1e-4 N*m plus the orbital part (momentum dumping on), 0-40 degC,
  sigma 0-2x; 1000-min runs, the set's own seeds (never the studies' 1-4). Its command is
  the 6-s average of the command as the wheel's +-5 V clip passes it (slews of up to 20 deg
  drive the PID's raw command to 80 V).

``exo`` holds the observer's input kind (fdi/observers/inputs.py: the 6-s averaged command [V], the
command minus the friction trim at the sample's mean wheel speed and the case's temperature, or
command and speed); ``y`` is the 6-s averaged reaction torque [N*m].
The axis (roll, pitch, yaw) sets the inertia and K_d (fdi/plant.py).

    seqs = dataset("yaw", "envelope", exo_input="referenced")
    result = train(seqs, method="adam", restarts=4)
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass

import numpy as np

from acsflow.fdi import plant
from acsflow.fdi.observers import inputs
from acsflow.runtime.manifest import REPO

DIAGRAMS = os.path.join(REPO, "diagrams")

SETS = {
    "thesis": {"diagram": "training.yaml", "omega0": (25.0,), "temperature_c": (23.0,),
               "seeds": (1,)},
    "loaded": {"diagram": "training.yaml", "omega0": (25.0,), "temperature_c": (23.0,),
               "seeds": (1,), "bias": (0.0, 1e-5, -0.6e-5)},
    "envelope": {"diagram": "training_envelope.yaml", "omega0": (20.0, 25.0, 30.0),
                 "temperature_c": (0.0, 23.0, 40.0), "seeds": (11, 12)},
    "envelope_sampled": {"diagram": "fdi/envelope_axis.yaml", "sampled": True,
                         "runs_per_axis": 6, "duration_min": 1000.0, "seeds": (5, 6)},
}
"""Each set: its diagram, the grid of initial wheel speeds x temperatures x steady loads
(``bias``, N·m, default none), the noise seeds. ``loaded`` is the thesis's set run also
under a steady external torque of +1e-5 and -0.6e-5 N·m: the wheel then accelerates
steadily (25 -> 56 and 25 -> 6 rad/s over the 400 min), so the network sees a sustained
torque demand, which the thesis's set (steady torque ~0) never shows. A ``sampled`` set
draws ``runs_per_axis`` scenarios per axis and seed from fdi/scenarios/envelope.yaml
(its duration replaced by ``duration_min``); the envelope studies design on seed 1 and
evaluate on seeds 2-4 (docs/envelope.md), so its seeds are others."""
SAMPLED_SIGNALS = ("clipped_avg.y", "torque_avg.y", "wheel.speed", "setpoint.angle")

TEMPERATURE_KEY = "temperature_c"  # of the wheel and its derived trim, in both diagrams
BIAS_KEY = "axis/disturbance.bias"  # the external disturbance's steady part


@dataclass(frozen=True)
class Records:
    """Simulated records (B, T) of one data set, one row per case (omega0, temperature, seed)."""

    command: np.ndarray
    torque: np.ndarray
    speed: np.ndarray
    setpoint: np.ndarray
    cases: list[dict]
    sample_s: float

    def exo(self, exo_input: str = "command") -> np.ndarray:
        """(B, T, E) observer inputs of kind ``exo_input`` (fdi/observers/inputs.py)."""
        temps = [c.get("temperature_c", 23.0) for c in self.cases]
        return inputs.exo(exo_input, self.command, self.speed, np.asarray(temps))

    def sequences(self, exo_input: str = "command") -> list[tuple[np.ndarray, np.ndarray]]:
        """[(exo (T, E), y (T,)), ...], one per case."""
        exo = self.exo(exo_input)
        return [(exo[b], self.torque[b].copy()) for b in range(exo.shape[0])]


def cases(name: str, seeds=None) -> list[dict]:
    """The scenario overrides of data set ``name`` (without the axis; a sampled set: every
    axis's scenarios, each with its ``axis``)."""
    spec = _spec(name)
    seeds = spec["seeds"] if seeds is None else tuple(seeds)
    if spec.get("sampled"):
        return [_sampled_case(seed, sc) for seed, sc in sampled_scenarios(name, seeds)]
    out = []
    for w in spec["omega0"]:
        for temp in spec["temperature_c"]:
            for bias in spec.get("bias", (0.0,)):
                for seed in seeds:
                    case = {"omega0": float(w), "temperature_c": float(temp), "seed": int(seed)}
                    if bias:
                        case["bias"] = float(bias)
                    out.append(case)
    return out


def sampled_scenarios(name: str, seeds=None, duration_min: float | None = None):
    """[(seed, Scenario), ...] of a sampled set: ``runs_per_axis`` per axis and seed from
    fdi/scenarios/envelope.yaml with its duration set to the set's (or ``duration_min``)."""
    from dataclasses import replace

    from acsflow.fdi.scenarios import envelope

    spec = _spec(name)
    seeds = spec["seeds"] if seeds is None else tuple(seeds)
    env = envelope.load()
    env = replace(env, duration_min=float(duration_min or spec["duration_min"]))
    n = spec["runs_per_axis"] * len(env.axes)
    return [(int(seed), sc) for seed in seeds for sc in envelope.sample(env, n, int(seed))]


def _sampled_case(seed: int, sc) -> dict:
    return {"axis": sc.axis, "seed": seed, "omega0": sc.omega0,
            "temperature_c": sc.temperature_c, "bias": sc.bias}


def _spec(name: str) -> dict:
    if name not in SETS:
        raise ValueError(f"unknown data set {name!r} (choose from {', '.join(SETS)})")
    return SETS[name]


def overrides(axis: str, case: dict) -> dict:
    """Diagram overrides of one case on ``axis``: inertia, K_d, omega0 with its trim, temp."""
    if axis not in plant.AXES:
        raise ValueError(f"unknown axis {axis!r} (choose from {', '.join(plant.AXES)})")
    w, temp = case["omega0"], case["temperature_c"]
    out = {"inertia": plant.INERTIA[axis], "kd": plant.kd(axis), "omega0": w, TEMPERATURE_KEY: temp,
           "seed": case["seed"]}
    if case.get("bias"):
        out[BIAS_KEY] = case["bias"]
    return out


KEEP = ("axis/command_avg.y", "axis/torque_avg.y", "axis/setpoint.angle", "axis/wheel.speed")
"""The logged signals a data set keeps (fdi/signals.py axis_signals, and the wheel speed)."""


def simulator(name: str, axis: str, duration: float | None = None, seeds=None,
              backend: str = "compiled"):
    """The Simulator (runtime/simulator.py) of every case of data set ``name`` on ``axis``."""
    from acsflow.fdi.scenarios.sweep import REGISTRY_NAME
    from acsflow.runtime.simulator import Simulator, Source

    diagram = os.path.join(DIAGRAMS, _spec(name)["diagram"])
    cs = [overrides(axis, c) for c in cases(name, seeds)]
    return Simulator(Source(diagram, REGISTRY_NAME, cs, duration), backend)


def cache_path(name: str, axis: str, duration: float | None, seeds, cache_dir: str,
               sim=None) -> str:
    """The cache file of a data set (runtime/runcache.py): keyed by every file the loader
    reads for it (training.yaml, its subsystems, data files), the build key, the values of
    every case and the signals kept, so editing any of them simulates again."""
    from acsflow.runtime.runcache import RunCache

    sim = sim or simulator(name, axis, duration, seeds)
    return RunCache(cache_dir).path(sim.plan, KEEP, f"{name}_{axis}")


def simulate(name: str, axis: str, duration: float | None = None, seeds=None,
             backend: str = "compiled", sim=None) -> Records:
    """Simulate every case of data set ``name`` on ``axis`` in one batched run."""
    from acsflow.fdi.signals import axis_signals

    results = (sim or simulator(name, axis, duration, seeds, backend)).run()
    sig = axis_signals(results)
    speed = np.asarray(results.signals["axis/wheel.speed"], np.float64)[1:].T
    return Records(sig.command, sig.torque, speed, sig.setpoint, cases(name, seeds),
                   sig.sample_s)


def records(name: str, axis: str, duration: float | None = None, seeds=None,
            cache_dir: str | None = None, refresh: bool = False,
            backend: str = "compiled") -> Records:
    """The records of data set ``name`` on ``axis``, from the cache when present.

    The cache file (:func:`cache_path`, in ``cache_dir``, default sweep.CACHE_DIR:
    $ACSFLOW_DATA or the user's cache) is keyed by everything that defines the
    simulation; ``refresh`` simulates again.
    """
    from acsflow.fdi.scenarios import sweep
    from acsflow.runtime.results import atomic_write

    if _spec(name).get("sampled"):
        return sampled_records(name, axis, duration, seeds, cache_dir, refresh)
    cache_dir = sweep.CACHE_DIR if cache_dir is None else cache_dir
    sim = simulator(name, axis, duration, seeds, backend)
    path = cache_path(name, axis, duration, seeds, cache_dir, sim)
    if not refresh and os.path.isfile(path):
        try:
            with np.load(path, allow_pickle=False) as z:
                meta = json.loads(str(z["meta"]))
                return Records(z["command"], z["torque"], z["speed"], z["setpoint"],
                               meta["cases"], float(meta["sample_s"]))
        except (OSError, ValueError, KeyError, EOFError):
            pass  # a damaged cache file: simulate again
    rec = simulate(name, axis, duration, seeds, backend, sim)
    os.makedirs(cache_dir, exist_ok=True)
    meta = json.dumps({"set": name, "axis": axis, "duration": duration, "cases": rec.cases,
                       "sample_s": rec.sample_s})
    atomic_write(path, lambda fh: np.savez(fh, command=rec.command, torque=rec.torque,
                                           speed=rec.speed, setpoint=rec.setpoint,
                                           meta=np.array(meta)))
    return rec


def sampled_records(name: str, axis: str, duration: float | None = None, seeds=None,
                    cache_dir: str | None = None, refresh: bool = False) -> Records:
    """The ``axis`` rows of a sampled set: every axis's scenarios simulated as one batched,
    cached sweep (fdi/scenarios/sweep.py), ``duration`` [s] overriding the set's."""
    from acsflow.fdi.scenarios import envelope, parameters, sweep
    from acsflow.fdi.vocabulary import Scenario

    if axis not in plant.AXES:
        raise ValueError(f"unknown axis {axis!r} (choose from {', '.join(plant.AXES)})")
    pairs = sampled_scenarios(name, seeds, duration / 60.0 if duration else None)
    duration_min = float(duration / 60.0 if duration else _spec(name)["duration_min"])
    cases = parameters.batch([Scenario((s,)) for _, s in pairs], parameters.one_axis,
                             duration_min)
    sw = sweep.simulate(envelope.AXIS_DIAGRAM, cases, duration_min * 60.0,
                        signals=SAMPLED_SIGNALS, cache_dir=cache_dir, label=f"training_{name}",
                        refresh=refresh)
    rows = np.array([s.axis == axis for _, s in pairs])
    cs = [_sampled_case(seed, s) for seed, s in pairs if s.axis == axis]
    return Records(sw["clipped_avg.y"][rows], sw["torque_avg.y"][rows], sw["wheel.speed"][rows],
                   sw["setpoint.angle"][rows], cs, sw.sample_s)


def dataset(axis: str, name: str = "thesis", exo_input: str = "command",
            duration: float | None = None,
            seeds=None, cache_dir: str | None = None,
            backend: str = "compiled") -> list[tuple[np.ndarray, np.ndarray]]:
    """Training sequences [(exo (T, E), y (T,)), ...] of data set ``name`` on ``axis``."""
    return records(name, axis, duration, seeds, cache_dir, backend=backend).sequences(exo_input)


def describe(name: str, axis: str, exo_input: str, duration: float | None = None,
             seeds=None) -> str:
    cs = cases(name, seeds)
    spec = _spec(name)
    if spec.get("sampled"):
        mine = [c for c in cs if c["axis"] == axis]
        return (f"{name} (fdi/scenarios/envelope.yaml sampled on {spec['diagram']}, axis "
                f"{axis}, {len(mine)} runs of "
                f"{(duration / 60.0 if duration else spec['duration_min']):g} min, seeds "
                f"{sorted({c['seed'] for c in mine})}; observer input {exo_input})")
    return (f"{name} ({spec['diagram']}, axis {axis}, {len(cs)} runs: omega0 "
            f"{list(spec['omega0'])} rad/s x {list(spec['temperature_c'])} degC x seeds "
            f"{sorted({c['seed'] for c in cs})}"
            + (f" x steady loads {list(spec['bias'])} N*m" if "bias" in spec else "")
            + (f", duration {duration:g} s" if duration else "")
            + f"; observer input {exo_input})")
