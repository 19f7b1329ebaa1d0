"""The GRU rival's file (.npz + JSON manifest, like fdi/observers/model.py) and its block,
numpy only.

:class:`GRUModel` holds torch's GRU weights (gate order r, z, n) and the linear head
(:data:`GRU_ARRAYS`), min-max factors (fdi/observers/normalise.py) and the warm-up length;
:func:`save_gru`/:func:`load_gru` write and read it (fdi/observers/gru.py trains it, with torch);
the :class:`GRUObserver` block recalls it one sample at a time inside a diagram
(diagrams/fdi/detectors/gru.yaml), never importing torch.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from acsflow.blocks import ops
from acsflow.blocks._core import Block, FileParam, In, Out, Param, Rate, StateVar
from acsflow.blocks.detection import START
from acsflow.fdi.observers.model import READ_ERRORS, read_npz
from acsflow.fdi.observers.normalise import MinMax

FORMAT = "acsflow-gru"
FORMAT_VERSION = 1
GRU_ARRAYS = ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0", "head_w", "head_b")


@dataclass(frozen=True, eq=False)
class GRUModel:
    """A 1-layer GRU (hidden H) + linear head: normalised u_r [V] -> normalised τ_z [N·m].

    Before n = 0 the input holds its first value for ``warmup`` samples (h starts at 0).
    """

    name: str
    arrays: dict
    in_norm: MinMax
    out_norm: MinMax
    warmup: int = 50
    meta: dict = field(default_factory=dict)

    @property
    def hidden(self) -> int:
        return int(self.arrays["weight_hh_l0"].shape[1])


def save_gru(model: GRUModel, path: str | Path) -> Path:
    """Write ``model`` to ``path`` (.npz: arrays + a UTF-8 JSON manifest); returns the path."""
    path = Path(path)
    man = {"format": FORMAT, "format_version": FORMAT_VERSION, "name": model.name,
           "hidden": model.hidden, "warmup": model.warmup, "meta": model.meta}
    arrays = dict(model.arrays, in_lo=model.in_norm.lo, in_hi=model.in_norm.hi,
                  out_lo=model.out_norm.lo, out_hi=model.out_norm.hi,
                  manifest=np.frombuffer(json.dumps(man, sort_keys=True).encode(), np.uint8))
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def load_gru(path: str | Path) -> GRUModel:
    """Read a GRU file; a missing, truncated, corrupt or mismatched file -> ValueError."""
    path = Path(path)
    try:
        arrays, man = read_npz(path)
        if man.get("format") != FORMAT or man.get("format_version") != FORMAT_VERSION:
            raise ValueError(f"format {man.get('format')!r} v{man.get('format_version')}")
        h = int(man["hidden"])
        want = {"weight_ih_l0": (3 * h, 1), "weight_hh_l0": (3 * h, h), "bias_ih_l0": (3 * h,),
                "bias_hh_l0": (3 * h,), "head_w": (h,), "head_b": ()}
        got = {k: arrays[k].shape for k in want}
        if got != want:
            raise ValueError(f"array shapes {got} do not fit hidden {h}")
        norms = [MinMax(arrays[f"{s}_lo"], arrays[f"{s}_hi"]) for s in ("in", "out")]
    except (*READ_ERRORS, TypeError) as e:
        raise ValueError(f"{path}: not a readable GRU observer file "
                         f"({type(e).__name__}: {e})") from None
    return GRUModel(str(man["name"]), {k: arrays[k] for k in GRU_ARRAYS}, *norms,
                    int(man["warmup"]), man.get("meta", {}))


def gru_params(path) -> dict:
    """GRUObserver parameter values from a GRU file (ValueError, one line, if unreadable)."""
    m = load_gru(path)
    a = m.arrays
    return {"hidden": float(m.hidden), "w_ih": a["weight_ih_l0"].ravel().tolist(),
            "w_hh": a["weight_hh_l0"].ravel().tolist(), "b_ih": a["bias_ih_l0"].tolist(),
            "b_hh": a["bias_hh_l0"].tolist(), "head_w": a["head_w"].tolist(),
            "head_b": float(a["head_b"]), "in_lo": float(m.in_norm.lo.ravel()[0]),
            "in_hi": float(m.in_norm.hi.ravel()[0]), "out_lo": float(m.out_norm.lo.ravel()[0]),
            "out_hi": float(m.out_norm.hi.ravel()[0]), "warmup": float(m.warmup)}


class GRUObserver(Block):
    """Recurrent GRU torque estimate.  h' = (1 − z)·n + z·h,  ŷ = w·h' + b,  r = τ − ŷ

    torch's GRU cell (gates r, z, n: r = σ(W_ir·x + b_ir + W_hr·h + b_hr), z likewise,
    n = tanh(W_in·x + b_in + r·(W_hn·h + b_hn))) on the normalised referenced command x,
    one step per sample, h from 0 after ``warmup`` steps on the first sample; the head's
    output is scaled back to N·m.

    Example
    -------
    ``observer: {type: GRUObserver, params: {period_s: 6.0, start_s: 6.0}}`` (with
    ``model: ../../../models/yaw_gru.npz`` in a diagram file)
    """

    inputs = (In("command", (), "V", doc="referenced 6-s averaged command u_r"),
              In("torque", (), "N*m", doc="6-s averaged measured reaction torque τ"))
    outputs = (Out("estimate", (), "N*m", depends_on=("command",), doc="ŷ"),
               Out("residual", (), "N*m", depends_on=("command", "torque"), doc="τ − ŷ"))
    params = (
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        Param("hidden", 1.0, unit="1", low=1.0, doc="hidden units H"),
        Param("w_ih", [0.0, 0.0, 0.0], kind="array", doc="torch's weight_ih_l0 (3H)"),
        Param("w_hh", [0.0, 0.0, 0.0], kind="array",
              doc="torch's weight_hh_l0 (3H x H, row-major)"),
        Param("b_ih", [0.0, 0.0, 0.0], kind="array", doc="torch's bias_ih_l0 (3H)"),
        Param("b_hh", [0.0, 0.0, 0.0], kind="array", doc="torch's bias_hh_l0 (3H)"),
        Param("head_w", [0.0], kind="array", doc="the linear head's weights (H)"),
        Param("head_b", 0.0, doc="the linear head's bias"),
        Param("in_lo", -1.0, unit="V", doc="min-max scaling of u_r: lo -> −1"),
        Param("in_hi", 1.0, unit="V", doc="min-max scaling of u_r: hi -> +1"),
        Param("out_lo", -1.0, unit="N*m", doc="min-max scaling of the torque: lo -> −1"),
        Param("out_hi", 1.0, unit="N*m", doc="min-max scaling of the torque: hi -> +1"),
        Param("warmup", 50.0, unit="samples", low=0.0,
              doc="steps on the first sample before it counts"),
        START,
    )
    states = (StateVar("h", size=lambda p: np.size(p.head_w) + 1,
                       doc="the H hidden values, then the count of samples seen"),)
    files = (FileParam("model", gru_params,
                       doc="GRU .npz from acsflow fdi train-gru: sets all but period_s, start_s"),)
    rate = Rate.discrete("period_s")
    vectorized = False

    @classmethod
    def check_values(cls, values):
        h = int(values["hidden"])
        sizes = {"w_ih": 3 * h, "w_hh": 3 * h * h, "b_ih": 3 * h, "b_hh": 3 * h, "head_w": h}
        for key, want in sizes.items():
            if np.size(values[key]) != want:
                return f"{key} has {np.size(values[key])} elements, hidden {h} needs {want}"
        if float(values["in_hi"]) <= float(values["in_lo"]) or \
                float(values["out_hi"]) <= float(values["out_lo"]):
            return "in_hi must exceed in_lo and out_hi out_lo"
        return None

    @staticmethod
    def output(t, x, u, p):
        if t < p.start_s - 1e-9:
            return 0.0, u.torque
        h = _advance(x, u.command, p)
        est = 0.0
        for i in range(h.shape[0]):
            est += p.head_w[i] * h[i]
        est = (est + p.head_b + 1.0) * 0.5 * (p.out_hi - p.out_lo) + p.out_lo
        return est, u.torque - est

    @staticmethod
    def update(t, x, u, p, w):
        new = x.copy()
        if t < p.start_s - 1e-9:
            return new
        n = x.shape[0] - 1
        h = _advance(x, u.command, p)
        for i in range(n):
            new[i] = h[i]
        new[n] = x[n] + 1.0
        return new


@ops.kernel_function
def _advance(x, command, p):
    """The hidden state after this sample (the warm-up steps first on the first one)."""
    n = x.shape[0] - 1
    h = x[:n].copy()
    xn = 2.0 * (command - p.in_lo) / (p.in_hi - p.in_lo) - 1.0
    steps = 1 + (int(p.warmup) if x[n] < 0.5 else 0)
    for _ in range(steps):
        h = _cell(h, xn, p, n)
    return h


@ops.kernel_function
def _cell(h, xn, p, n):
    """torch's GRU cell, one step: gates r, z, n of rows [0, n), [n, 2n), [2n, 3n)."""
    g = np.empty(3 * n)
    for i in range(3 * n):
        acc = p.b_hh[i]
        for j in range(n):
            acc += p.w_hh[i * n + j] * h[j]
        g[i] = acc
    out = np.empty(n)
    for i in range(n):
        r = 1.0 / (1.0 + np.exp(-(p.w_ih[i] * xn + p.b_ih[i] + g[i])))
        z = 1.0 / (1.0 + np.exp(-(p.w_ih[n + i] * xn + p.b_ih[n + i] + g[n + i])))
        c = np.tanh(p.w_ih[2 * n + i] * xn + p.b_ih[2 * n + i] + r * g[2 * n + i])
        out[i] = (1.0 - z) * c + z * h[i]
    return out


BLOCKS = (GRUObserver,)
