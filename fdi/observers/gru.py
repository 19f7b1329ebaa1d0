"""Training the GRU rival residual generator (torch; the only module of it that imports torch).

:func:`train_gru` fits a small torch GRU on the ATDNN's data and returns a
fdi/gru_model.GRUModel (saved with ``save_gru``, recalled inside the diagrams by the
numpy GRUObserver block, diagrams/fdi/detectors/gru.yaml). :func:`estimate` is torch's
own recall, the reference the block is tested against.
"""

from __future__ import annotations

import copy
import time

import numpy as np
import torch

from acsflow.fdi.observers.gru_model import GRU_ARRAYS, GRUModel
from acsflow.fdi.observers.normalise import MinMax


def estimate(model: GRUModel, referenced) -> np.ndarray:
    """(B, T) τ_z [N·m] from u_r (B, T) [V] by torch, in float64."""
    net = _Net(model.hidden)
    net.load(model.arrays)
    x = torch.as_tensor(model.in_norm.apply(np.asarray(referenced, float)[..., None]))
    with torch.no_grad():
        y = net(_hold(x, model.warmup))[:, model.warmup:].numpy()
    return model.out_norm.invert(y[..., None])[..., 0]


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
              window: int | None = None, warmup: int = 50, name: str = "gru") -> GRUModel:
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
    return GRUModel(name, net.arrays(), in_norm, out_norm, warmup, meta)
