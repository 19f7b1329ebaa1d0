"""The GRU rival residual generator, with the interface of study.Observer.

:class:`GRUObserver`: a small torch GRU trained on the ATDNN's data (:func:`train_gru`),
saved as ``.npz`` + JSON manifest like fdi/model.py (:func:`save_gru`, :func:`load_gru`).
It reads the referenced command (fdi/inputs.py) and returns measured − estimated 6-s
averaged reaction torque [N·m], (B, T). Torch is imported here only, so the blocks and
the linear rival load without it.
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from acsflow.fdi.model import READ_ERRORS, read_npz
from acsflow.fdi.normalise import MinMax
from acsflow.fdi.rivals import _referenced
from acsflow.fdi.study import sweep_residual

FORMAT = "acsflow-gru"
FORMAT_VERSION = 1
GRU_ARRAYS = ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0", "head_w", "head_b")



@dataclass(frozen=True, eq=False)
class GRUObserver:
    """A 1-layer GRU (hidden H) + linear head: normalised u_r [V] -> normalised τ_z [N·m].

    ``arrays``: torch's GRU weights (gate order r, z, n) and the head (H,), ()
    (:data:`GRU_ARRAYS`); ``in_norm``/``out_norm`` min-max to [-1, 1] (fdi/normalise.py).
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

    def estimate(self, referenced) -> np.ndarray:
        """(B, T) τ_z [N·m] from u_r (B, T) [V], in float64."""
        net = _Net(self.hidden)
        net.load(self.arrays)
        x = torch.as_tensor(self.in_norm.apply(np.asarray(referenced, float)[..., None]))
        with torch.no_grad():
            y = net(_hold(x, self.warmup))[:, self.warmup:].numpy()
        return self.out_norm.invert(y[..., None])[..., 0]

    def residual(self, sw, prefix: str = "axis/") -> np.ndarray:
        return sweep_residual(self, sw, prefix)

    def residual_of(self, command, torque, speed, temperature_c=23.0,
                    sample_s: float = 6.0, clipped=None) -> np.ndarray:
        """Measured − estimated torque [N·m] from (B, T) records (study.Observer's form)."""
        return torque - self.estimate(_referenced(command, speed, temperature_c))


def _hold(x, n: int):
    """x (B, T, 1) preceded by n copies of its first sample."""
    return torch.cat([x[:, :1].expand(-1, n, -1), x], 1)


class _Net(torch.nn.Module):
    def __init__(self, hidden: int):
        super().__init__()
        self.gru = torch.nn.GRU(1, hidden, batch_first=True, dtype=torch.float64)
        self.head = torch.nn.Linear(hidden, 1, dtype=torch.float64)

    def forward(self, x):
        """x (B, L, 1) -> (B, L), h starting at 0."""
        return self.head(self.gru(x)[0])[..., 0]

    def load(self, arrays: dict) -> None:
        with torch.no_grad():
            for k in GRU_ARRAYS[:4]:
                getattr(self.gru, k).copy_(torch.as_tensor(arrays[k]))
            self.head.weight.copy_(torch.as_tensor(arrays["head_w"])[None])
            self.head.bias.copy_(torch.as_tensor(arrays["head_b"]).reshape(1))

    def arrays(self) -> dict:
        out = {k: getattr(self.gru, k).detach().numpy().copy() for k in GRU_ARRAYS[:4]}
        out["head_w"] = self.head.weight.detach().numpy()[0].copy()
        out["head_b"] = np.asarray(self.head.bias.detach().numpy()[0])
        return out


def train_gru(records, seed: int = 0, iters: int = 1000, hidden: int = 8, lr: float = 1e-2,
              window: int | None = None, warmup: int = 50, name: str = "gru") -> GRUObserver:
    """Adam on ``records`` (fdi/datasets.Records: input ``exo("referenced")``, target
    ``torque``), MSE in normalised units, torch's default init under ``seed``; keeps the
    parameters of the lowest loss seen. ``window`` (samples) truncates back-propagation:
    the sequences are cut into windows, each preceded by its ``warmup`` previous samples
    (outside the loss) and run as one batch; None trains on whole sequences."""
    u, y = records.exo("referenced")[..., 0], np.asarray(records.torque, float)
    in_norm, out_norm = MinMax.fit(u, axis_channels=False), MinMax.fit(y, axis_channels=False)
    x = _hold(torch.as_tensor(in_norm.apply(u[..., None])), warmup)
    target = torch.as_tensor(out_norm.apply(y[..., None])[..., 0])
    n = y.shape[1] if window is None else min(int(window), y.shape[1])
    starts = sorted(set(range(0, y.shape[1] - n + 1, n)) | {y.shape[1] - n})
    xs = torch.cat([x[:, s:s + warmup + n] for s in starts])
    ys = torch.cat([target[:, s:s + n] for s in starts])
    with torch.random.fork_rng():
        torch.manual_seed(seed)
        net = _Net(hidden)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    best, state, t0 = np.inf, None, time.perf_counter()
    for _ in range(iters):
        opt.zero_grad()
        loss = torch.mean((net(xs)[:, warmup:] - ys) ** 2)
        if loss.item() < best:
            best, state = loss.item(), copy.deepcopy(net.state_dict())
        loss.backward()
        opt.step()
    net.load_state_dict(state)
    meta = {"seed": seed, "iters": iters, "lr": lr, "window": window, "train_mse": best,
            "seconds": round(time.perf_counter() - t0, 2), "exo_input": "referenced"}
    return GRUObserver(name, net.arrays(), in_norm, out_norm, warmup, meta)


def save_gru(obs: GRUObserver, path: str | Path) -> Path:
    """Write ``obs`` to ``path`` (.npz: arrays + a UTF-8 JSON manifest); returns the path."""
    path = Path(path)
    man = {"format": FORMAT, "format_version": FORMAT_VERSION, "name": obs.name,
           "hidden": obs.hidden, "warmup": obs.warmup, "meta": obs.meta}
    arrays = dict(obs.arrays, in_lo=obs.in_norm.lo, in_hi=obs.in_norm.hi,
                  out_lo=obs.out_norm.lo, out_hi=obs.out_norm.hi,
                  manifest=np.frombuffer(json.dumps(man, sort_keys=True).encode(), np.uint8))
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)
    return path


def load_gru(path: str | Path) -> GRUObserver:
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
    return GRUObserver(str(man["name"]), {k: arrays[k] for k in GRU_ARRAYS}, *norms,
                       int(man["warmup"]), man.get("meta", {}))
