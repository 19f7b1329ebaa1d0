"""The adaptive time-delay neural network in torch: dynamic neurons with learnable delays.

Neuron i of layer l:  o_i(n) = tansig(sum_j w_ij · x_j(n − lag_j − tau_ij) [+ b_i]),
tansig = tanh. A real delay tau (samples) is read by linear interpolation on the sample
grid: with k = floor(tau), a = tau − k,  x(n − tau) = (1 − a)·x[n−k] + a·x[n−k−1], so
autograd gives ∂/∂tau = x[n−k−1] − x[n−k] (a backward difference). Delays are clamped
to [0, tau_max]; k is capped at tau_max − 1 (a = 1 at tau_max), as in fdi/observers/recall.py.

``forward`` is series-parallel (training: y(t−1) is the measured target) and vectorised
over time, layer by layer. ``parallel`` is the recurrent network (recall: y(t−1) is its
own estimate), stepped in time, optionally with truncated back-propagation.
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

from acsflow.fdi.observers.inputs import KINDS, check
from acsflow.fdi.observers.model import ATDNNModel


def split_delay(tau: torch.Tensor, tau_max: float) -> tuple[torch.Tensor, torch.Tensor]:
    """(k, a): integer part (long, no gradient) and fraction (differentiable) of clamped tau."""
    tc = tau.clamp(0.0, tau_max)
    k = torch.floor(tc.detach()).clamp(max=tau_max - 1).long()
    return k, tc - k.to(tc.dtype)


class ATDNN(nn.Module):
    """An L-layer ATDNN (default the thesis's 6x3x1: 33 weights + 33 delays, no biases).

    Inputs: ``exo`` (B, T, 1 + n_extra) normalised exogenous signals (u, extras; a (B, T)
    tensor when there are no extras) and, series-parallel, ``y`` (B, T) the normalised
    target. ``exo0`` (B, E) and ``y0`` (B,) are the pre-history (default: first samples).
    """

    def __init__(self, layers=(6, 3, 1), exo_input: str = "command", u_lag: int = 1,
                 use_y: bool = True, tau_max: float = 200.0, bias: bool = False,
                 dtype=torch.float64):
        super().__init__()
        self.spec = ATDNNModel(layers=tuple(layers), n_extra=KINDS[check(exo_input)],
                               exo_input=exo_input, u_lag=u_lag, use_y=use_y,
                               tau_max=float(tau_max))
        shapes = list(zip(self.spec.layers, self.spec.fan_in(), strict=True))
        self.weights = nn.ParameterList([nn.Parameter(torch.zeros(n, m, dtype=dtype))
                                         for n, m in shapes])
        self.delays = nn.ParameterList([nn.Parameter(torch.zeros(n, m, dtype=dtype))
                                        for n, m in shapes])
        self.biases = (nn.ParameterList([nn.Parameter(torch.zeros(n, dtype=dtype))
                                         for n, _ in shapes]) if bias else None)
        self.lags = [torch.as_tensor(self.spec.input_lags())] + [
            torch.zeros(m, dtype=torch.long) for _, m in shapes[1:]]
        self.tau_max = float(tau_max)
        self.pad = int(np.ceil(tau_max)) + 2

    # ----- parameters -----
    def init_(self, seed: int, w_range: float = 0.5, tau_range=(0.0, 5.0)) -> ATDNN:
        """Thesis initialisation: weights U[−w_range, w_range], delays U[tau_range]."""
        g = torch.Generator().manual_seed(int(seed))
        with torch.no_grad():
            for w, d in zip(self.weights, self.delays, strict=True):
                w.copy_((torch.rand(w.shape, generator=g, dtype=w.dtype) * 2 - 1) * w_range)
                lo, hi = tau_range
                d.copy_(lo + torch.rand(d.shape, generator=g, dtype=d.dtype) * (hi - lo))
            if self.biases is not None:
                for b in self.biases:
                    b.zero_()
        return self

    def clamp_delays_(self) -> None:
        """Project the delays onto [0, tau_max] (after an optimiser step)."""
        with torch.no_grad():
            for d in self.delays:
                d.clamp_(0.0, self.tau_max)

    def weight_params(self) -> list[nn.Parameter]:
        return list(self.weights) + (list(self.biases) if self.biases is not None else [])

    def flat(self) -> torch.Tensor:
        """All parameters as one detached vector (weights, delays, biases)."""
        return torch.cat([p.detach().reshape(-1) for p in self._all()])

    def set_flat_(self, vec: torch.Tensor) -> None:
        with torch.no_grad():
            i = 0
            for p in self._all():
                p.copy_(vec[i:i + p.numel()].reshape(p.shape))
                i += p.numel()

    def _all(self):
        return [*self.weights, *self.delays, *(self.biases if self.biases is not None else [])]

    def to_model(self, **fields) -> ATDNNModel:
        """The numpy model (delays clamped); ``fields`` set in_norm, out_norm, u0, y0, meta."""
        s = self.spec
        return ATDNNModel(
            layers=s.layers, n_extra=s.n_extra, exo_input=s.exo_input, u_lag=s.u_lag,
            use_y=s.use_y, tau_max=s.tau_max,
            weights=[w.detach().cpu().numpy().astype(np.float64).copy() for w in self.weights],
            delays=[d.detach().clamp(0, self.tau_max).cpu().numpy().astype(np.float64).copy()
                    for d in self.delays],
            biases=None if self.biases is None else [
                b.detach().cpu().numpy().astype(np.float64).copy() for b in self.biases],
            **fields)

    @classmethod
    def from_model(cls, model: ATDNNModel, dtype=torch.float64) -> ATDNN:
        net = cls(model.layers, model.exo_input, model.u_lag, model.use_y, model.tau_max,
                  bias=model.biases is not None, dtype=dtype)
        with torch.no_grad():
            for li in range(len(model.layers)):
                net.weights[li].copy_(torch.as_tensor(model.weights[li]))
                net.delays[li].copy_(torch.as_tensor(model.delays[li]))
                if model.biases is not None:
                    net.biases[li].copy_(torch.as_tensor(model.biases[li]))
        return net

    # ----- helpers -----
    def _exo(self, exo: torch.Tensor) -> torch.Tensor:
        return exo[..., None] if exo.dim() == 2 else exo

    def _row(self, exo: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        """Layer-1 input channels (..., C) in order u, [y,] extras."""
        parts = [exo[..., :1]] + ([y[..., None]] if self.spec.use_y else []) + [exo[..., 1:]]
        return torch.cat(parts, dim=-1)

    def _act(self, li: int, net: torch.Tensor) -> torch.Tensor:
        """tanh(net + b); net (..., N) with neurons last."""
        return torch.tanh(net if self.biases is None else net + self.biases[li])

    def pre_history(self, x0: torch.Tensor) -> list[torch.Tensor]:
        """Values before n = 0: inputs x0 (B, C), then each layer's static response."""
        pres = [x0]
        for li, w in enumerate(self.weights[:-1]):
            pres.append(self._act(li, pres[-1] @ w.T))
        return pres

    def _start(self, exo, exo0, y0):
        exo = self._exo(exo)
        exo0 = exo[:, 0] if exo0 is None else self._exo(exo0[:, None])[:, 0]
        return exo, exo0, y0

    # ----- series-parallel (vectorised over time) -----
    def forward(self, exo: torch.Tensor, y: torch.Tensor, exo0=None, y0=None,
                times: tuple[int, int] | None = None) -> torch.Tensor:
        """Series-parallel estimate ŷ(n) (B, n) for n in ``times`` = [lo, hi) (default all)."""
        xin, x0 = self.inputs(exo, y, exo0, y0)
        return self.series(xin, x0, times)

    def inputs(self, exo, y, exo0=None, y0=None) -> tuple[torch.Tensor, torch.Tensor]:
        """(xin, x0): the padded layer-1 input sequence (B, pad + T, C) and its pre-history."""
        exo, exo0, y0 = self._start(exo, exo0, y0)
        y0 = y[:, 0] if y0 is None else y0
        x0 = self._row(exo0, y0)
        pad = x0[:, None].expand(x0.shape[0], self.pad, x0.shape[-1])
        return torch.cat([pad, self._row(exo, y)], 1), x0

    def series(self, xin: torch.Tensor, x0: torch.Tensor,
               times: tuple[int, int] | None = None) -> torch.Tensor:
        """Series-parallel forward from :meth:`inputs`; only the samples ``times`` need."""
        B = xin.shape[0]
        lo, hi = times if times is not None else (0, xin.shape[1] - self.pad)
        pres = self.pre_history(x0)
        # time ranges each layer is needed on, from the output layer down
        ks = [split_delay(d, self.tau_max) for d in self.delays]
        need = [(lo, hi)]
        for li in range(len(self.weights) - 1, 0, -1):
            off = int((ks[li][0] + self.lags[li]).max()) + 1
            need.insert(0, (need[0][0] - off, hi))
        src, t0 = xin, -self.pad
        for li, w in enumerate(self.weights):
            a_lo, a_hi = need[li]
            first, count = max(a_lo, 0), a_hi - max(a_lo, 0)
            (k, a), (N, M) = ks[li], w.shape
            off = (k + self.lags[li][None, :]).tolist()
            # column (i, j): x_j at times first−off−1 .. first−off+count−1 (one slice each)
            cols = [src[:, first - off[i][j] - 1 - t0:first - off[i][j] + count - t0, j]
                    for i in range(N) for j in range(M)]
            x = torch.stack(cols, -1).reshape(B, count + 1, N, M)
            x_0, x_1 = x[:, 1:], x[:, :-1]
            out = self._act(li, (w * (x_0 + a * (x_1 - x_0))).sum(-1))  # (B, n, N)
            if a_lo < 0:
                npre = min(a_hi, 0) - a_lo
                out = torch.cat([pres[li + 1][:, None].expand(B, npre, N), out], 1)
            src, t0 = out, a_lo
        return src[..., 0]

    # ----- parallel / recurrent (stepped in time) -----
    def parallel(self, exo: torch.Tensor, exo0=None, y0=None,
                 detach_every: int | None = None) -> torch.Tensor:
        """Recurrent estimate ŷ (B, T): y(t−1) is the network's own ŷ(t−1); ŷ(−1) = y0.

        ``detach_every`` K truncates back-propagation: the history is detached every K steps.
        """
        exo, exo0, _ = self._start(exo, exo0, None)
        B, T, _ = exo.shape
        y0 = torch.zeros(B, dtype=exo.dtype) if y0 is None else y0
        pres = self.pre_history(self._row(exo0, y0))
        plans = []
        for li, d in enumerate(self.delays):
            k, a = split_delay(d, self.tau_max)
            off = (k + self.lags[li][None, :]).numpy()
            uniq = np.unique(np.concatenate([off.ravel(), off.ravel() + 1]))
            pos = {int(v): i for i, v in enumerate(uniq)}
            p0 = torch.as_tensor(np.vectorize(pos.get)(off))
            p1 = torch.as_tensor(np.vectorize(pos.get)(off + 1))
            plans.append((uniq.tolist(), p0, p1, a, torch.arange(off.shape[1])[None, :]))
        hist: list[list[torch.Tensor]] = [[] for _ in self.weights]  # inputs, hidden outputs
        yhat = []
        for n in range(T):
            if detach_every and n > 0 and n % detach_every == 0:
                for h in hist:
                    for m in range(max(0, n - self.pad), n):
                        h[m] = h[m].detach()
            prev = yhat[-1] if yhat else y0
            hist[0].append(self._row(exo[:, n], prev * 0))  # y(n) not yet known, never read
            out = None
            for li, w in enumerate(self.weights):
                uniq, p0, p1, a, j = plans[li]
                h, pre = hist[li], pres[li]
                rows = torch.stack([h[n - d] if n - d >= 0 else pre for d in uniq], 1)
                x_0, x_1 = rows[:, p0, j], rows[:, p1, j]  # (B, N, M)
                out = self._act(li, (w * (x_0 + a * (x_1 - x_0))).sum(-1))
                if li + 1 < len(self.weights):
                    hist[li + 1].append(out)
            yhat.append(out[:, 0])
            hist[0][n] = self._row(exo[:, n], yhat[-1])
        return torch.stack(yhat, 1)
