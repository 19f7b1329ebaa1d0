"""The ATDNN model (plain numpy arrays) and its file: one ``.npz`` with a JSON manifest.

A model is the network's layout, its weights, delays (samples) and optional biases, the
min-max scaling of its inputs and target, the pre-history (u0, y0) and free-form training
metadata. The file holds every array plus a ``manifest`` (UTF-8 JSON as a uint8 array:
format version, layout, metadata, the ``axis`` and ``detector`` it is for), read with
``np.load(allow_pickle=False)`` so loading never runs code. Torch is not needed to load
or run a model.
"""

from __future__ import annotations

import json
import zipfile
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from acsflow.fdi.observers.inputs import KINDS
from acsflow.fdi.observers.normalise import MinMax

FORMAT = "acsflow-atdnn"
FORMAT_VERSION = 1


@dataclass
class ATDNNModel:
    """An ATDNN: layer l neuron i computes o_i = tanh(sum_j w_ij · x_j(n − lag_j − tau_ij) + b_i).

    Input channels of layer 1 are, in order: u (the command), y (the network's target,
    lag 1: measured in training, the network's own estimate in recall) when ``use_y``, then
    ``n_extra`` extra exogenous signals; ``exo_input`` names what they are
    (fdi/observers/inputs.py).
    Exogenous channels have lag ``u_lag`` (1 in the
    thesis: u(t−1); 0 feeds u(t)). Hidden outputs have lag 0. Before n = 0 every raw signal
    holds its initial value (u0, extras0, y0) and each layer holds its static response.
    """

    layers: tuple[int, ...] = (6, 3, 1)
    n_extra: int = 0
    exo_input: str = "command"
    u_lag: int = 1
    use_y: bool = True
    tau_max: float = 200.0
    weights: list[np.ndarray] = field(default_factory=list)
    delays: list[np.ndarray] = field(default_factory=list)
    biases: list[np.ndarray] | None = None
    in_norm: MinMax | None = None  # exogenous channels (u, extras...)
    out_norm: MinMax | None = None  # the target y
    u0: np.ndarray | None = None  # (1 + n_extra,) physical pre-history of the exogenous inputs
    y0: float = 0.0  # physical pre-history of y
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        self.layers = tuple(int(n) for n in self.layers)
        n_exo = 1 + self.n_extra
        if self.in_norm is None:
            self.in_norm = MinMax.identity(n_exo)
        if self.out_norm is None:
            self.out_norm = MinMax.identity(1)
        if self.u0 is None:
            self.u0 = np.zeros(n_exo)
        self.u0 = np.asarray(self.u0, np.float64).reshape(n_exo)
        self.y0 = float(self.y0)

    # ----- layout -----
    @property
    def n_exo(self) -> int:
        return 1 + self.n_extra

    @property
    def n_inputs(self) -> int:
        return self.n_exo + int(self.use_y)

    def fan_in(self) -> list[int]:
        """Inputs per neuron of each layer."""
        return [self.n_inputs, *self.layers[:-1]]

    def input_lags(self) -> np.ndarray:
        """Integer lag of each layer-1 input channel: u, [y,] extras."""
        lags = [self.u_lag] + ([1] if self.use_y else []) + [self.u_lag] * self.n_extra
        return np.asarray(lags, np.int64)

    def exo_index(self) -> np.ndarray:
        """Position of each exogenous signal (u, extras) among the layer-1 inputs."""
        return np.asarray([0] + [1 + int(self.use_y) + i for i in range(self.n_extra)], np.int64)

    def n_params(self) -> tuple[int, int]:
        """(weights, delays); 33 and 33 for the thesis's 6x3x1."""
        n = sum(a * b for a, b in zip(self.layers, self.fan_in(), strict=True))
        return n, n

    def check(self, name: str = "model") -> None:
        """Raise ValueError (one line) when the arrays do not fit the layout."""
        if self.layers[-1] != 1:
            raise ValueError(f"{name}: the output layer must have 1 neuron, got {self.layers}")
        if self.u_lag not in (0, 1):
            raise ValueError(f"{name}: u_lag must be 0 or 1, got {self.u_lag}")
        if KINDS.get(self.exo_input) != self.n_extra:
            raise ValueError(f"{name}: input {self.exo_input!r} does not fit n_extra "
                             f"{self.n_extra} (inputs: {', '.join(KINDS)})")
        shapes = [(n, m) for n, m in zip(self.layers, self.fan_in(), strict=True)]
        lists = {"weights": self.weights, "delays": self.delays}
        if self.biases is not None:
            lists["biases"] = self.biases
        for key, arrs in lists.items():
            want = shapes if key != "biases" else [(n,) for n, _ in shapes]
            got = [tuple(np.shape(a)) for a in arrs]
            if got != want:
                raise ValueError(f"{name}: {key} shapes {got} do not match layout {want}")
            if not all(np.all(np.isfinite(a)) for a in arrs):
                raise ValueError(f"{name}: {key} contain NaN or inf")
        if self.in_norm.channels != self.n_exo or self.out_norm.channels != 1:
            raise ValueError(f"{name}: normalisation does not match {self.n_exo} inputs")

    def describe(self) -> str:
        """A small readable listing of every weight and delay (66 numbers for 6x3x1)."""
        extra = f", +{self.n_extra} extra" if self.n_extra else ""
        lines = [f"ATDNN {'x'.join(map(str, self.layers))}, inputs u(t-{self.u_lag})"
                 f"{', y(t-1)' if self.use_y else ''}{extra}  (entries: weight, delay in samples)"]
        for li, (w, d) in enumerate(zip(self.weights, self.delays, strict=True), start=1):
            for i in range(w.shape[0]):
                pairs = "  ".join(f"{w[i, j]:+.4f}@{d[i, j]:.3f}" for j in range(w.shape[1]))
                b = "" if self.biases is None else f"  b={self.biases[li - 1][i]:+.4f}"
                lines.append(f"  L{li}.{i}: {pairs}{b}")
        return "\n".join(lines)

    def copy(self, **changes) -> ATDNNModel:
        new = replace(self, **changes)
        new.weights = [np.array(a, np.float64) for a in new.weights]
        new.delays = [np.array(a, np.float64) for a in new.delays]
        new.biases = None if new.biases is None else [np.array(a, np.float64) for a in new.biases]
        new.meta = json.loads(json.dumps(new.meta))
        return new


def _arrays(model: ATDNNModel) -> dict[str, np.ndarray]:
    out = {}
    for li in range(len(model.layers)):
        out[f"w{li + 1}"] = np.asarray(model.weights[li], np.float64)
        out[f"tau{li + 1}"] = np.asarray(model.delays[li], np.float64)
        if model.biases is not None:
            out[f"b{li + 1}"] = np.asarray(model.biases[li], np.float64)
    out["in_lo"], out["in_hi"] = model.in_norm.lo, model.in_norm.hi
    out["out_lo"], out["out_hi"] = model.out_norm.lo, model.out_norm.hi
    out["u0"], out["y0"] = model.u0, np.asarray([model.y0])
    return {k: np.ascontiguousarray(v, np.float64) for k, v in out.items()}


def save_model(model: ATDNNModel, path: str | Path) -> Path:
    """Write ``model`` to ``path`` (a .npz); returns the path."""
    path = Path(path)
    model.check(str(path))
    manifest = {
        "format": FORMAT, "format_version": FORMAT_VERSION,
        "layers": list(model.layers), "n_extra": model.n_extra, "u_lag": model.u_lag,
        "exo_input": model.exo_input,
        "use_y": model.use_y, "tau_max": model.tau_max, "bias": model.biases is not None,
        "meta": model.meta,
        # what the model is for (fdi/observers/identity.py checks it against its slot)
        "axis": str((model.meta.get("data_set") or {}).get("axis", "")),
        "detector": str(model.meta.get("detector", "atdnn")),
    }
    text = json.dumps(manifest, sort_keys=True, default=_jsonable)
    arrays = _arrays(model)
    arrays["manifest"] = np.frombuffer(text.encode("utf-8"), np.uint8)
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def _jsonable(obj):
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    raise TypeError(f"not JSON-serialisable: {type(obj).__name__}")


READ_ERRORS = (OSError, EOFError, ValueError, KeyError, zipfile.BadZipFile, UnicodeDecodeError)
"""What reading a damaged or foreign .npz with a manifest can raise."""


def read_npz(path: str | Path) -> tuple[dict, dict]:
    """(arrays, manifest) of an .npz holding a UTF-8 JSON ``manifest``; never runs code
    (``allow_pickle=False``); raises one of READ_ERRORS."""
    from acsflow.runtime.results import npz_problem

    problem = npz_problem(str(path))
    if problem:
        raise ValueError(problem)
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    return arrays, json.loads(bytes(arrays.pop("manifest")).decode("utf-8"))


def load_model(path: str | Path) -> ATDNNModel:
    """Read a model file; a missing, truncated, corrupt or mismatched file -> ValueError."""
    path = Path(path)
    try:
        arrays, man = read_npz(path)
    except READ_ERRORS as e:
        raise ValueError(f"{path}: not a readable ATDNN model file "
                         f"({' '.join(str(e).split()) or type(e).__name__})") from None
    if man.get("format") != FORMAT:
        raise ValueError(f"{path}: not an ATDNN model file (format {man.get('format')!r})")
    if man.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{path}: model format version {man.get('format_version')} "
                         f"is not supported (this reader: {FORMAT_VERSION})")
    try:
        n = len(man["layers"])
        model = ATDNNModel(
            layers=tuple(man["layers"]), n_extra=int(man["n_extra"]), u_lag=int(man["u_lag"]),
            exo_input=str(man.get("exo_input", "command")),
            use_y=bool(man["use_y"]), tau_max=float(man["tau_max"]),
            weights=[arrays[f"w{i + 1}"] for i in range(n)],
            delays=[arrays[f"tau{i + 1}"] for i in range(n)],
            biases=[arrays[f"b{i + 1}"] for i in range(n)] if man["bias"] else None,
            in_norm=MinMax(arrays["in_lo"], arrays["in_hi"]),
            out_norm=MinMax(arrays["out_lo"], arrays["out_hi"]),
            u0=arrays["u0"], y0=float(arrays["y0"][0]), meta=man.get("meta", {}),
        )
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise ValueError(f"{path}: incomplete ATDNN model file ({type(e).__name__}: {e})") from None
    model.check(str(path))
    check_bounds(model, man, str(path))
    return model


BOUNDS = {"tau_max": (0.0, 10_000.0), "neurons": (1, 256), "layers": (1, 8),
          "n_extra": (0, 8), "weight": (-1e6, 1e6)}
"""Sane ranges at load [R]: tau_max in samples (the recall history is tau_max + 2 samples
per neuron: 1e12 would allocate terabytes), neurons per layer, layer count, extra inputs,
|weights and biases|; the thesis's 6x3x1 uses tau_max = 200 and |w| < 10."""


def check_bounds(model: ATDNNModel, manifest: dict, name: str) -> None:
    """Raise ValueError (one line naming the file and the field) for a hyperparameter or
    array outside BOUNDS, delays outside [0, tau_max], or scaling with hi <= lo."""
    def bad(field, value, rule):
        raise ValueError(f"{name}: {field} = {value!r} is out of bounds ({rule})")

    lo, hi = BOUNDS["tau_max"]
    if not (np.isfinite(model.tau_max) and lo < model.tau_max <= hi):
        bad("tau_max", model.tau_max, f"{lo:g} < tau_max <= {hi:g} samples")
    lo, hi = BOUNDS["layers"]
    if not lo <= len(model.layers) <= hi:
        bad("layers", list(model.layers), f"{lo}-{hi} layers")
    lo, hi = BOUNDS["neurons"]
    for n in model.layers:
        if not lo <= n <= hi:
            bad("layers", list(model.layers), f"{lo}-{hi} neurons per layer")
    lo, hi = BOUNDS["n_extra"]
    if not lo <= model.n_extra <= hi:
        bad("n_extra", model.n_extra, f"{lo}-{hi}")
    if not isinstance(manifest.get("use_y"), bool):
        bad("use_y", manifest.get("use_y"), "true or false")
    lo, hi = BOUNDS["weight"]
    for key, arrs in (("weights", model.weights), ("biases", model.biases or [])):
        for li, a in enumerate(arrs, start=1):
            a = np.asarray(a, np.float64)
            if a.size and not (np.all(np.isfinite(a)) and lo <= a.min() and a.max() <= hi):
                bad(f"{key} of layer {li}", float(np.abs(a).max()), f"finite, |x| <= {hi:g}")
    for li, d in enumerate(model.delays, start=1):
        d = np.asarray(d, np.float64)
        if d.size and not (np.all(np.isfinite(d)) and d.min() >= 0 and d.max() <= model.tau_max):
            bad(f"delays of layer {li}", float(d.max()), f"0 <= delay <= tau_max {model.tau_max:g}")
    for key, norm in (("in_lo/in_hi", model.in_norm), ("out_lo/out_hi", model.out_norm)):
        lo_, hi_ = np.asarray(norm.lo, float), np.asarray(norm.hi, float)
        if not (np.all(np.isfinite(lo_)) and np.all(np.isfinite(hi_)) and np.all(hi_ > lo_)):
            bad(key, [lo_.tolist(), hi_.tolist()], "finite, hi > lo")
    for key, v in (("u0", model.u0), ("y0", model.y0)):
        if not np.all(np.isfinite(v)):
            bad(key, np.asarray(v).tolist(), "finite")
