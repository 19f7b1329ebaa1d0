"""Recurrent (parallel-mode) recall of a trained ATDNN in numpy/numba, without torch.

y(t−1) is replaced by the network's own estimate ŷ(t−1). Each signal that a layer reads
(layer-1 inputs u, ŷ, extras; every hidden layer's outputs) keeps a ring buffer of its last
H = ceil(tau_max) + 2 samples, so a step costs O(connections) whatever the delays. The
state of one scenario is a flat vector ``[n, buffer_0 (H·C), buffer_1 (H·N_1), ...]``,
the same layout the ATDNNObserver block carries; the step kernels here are shared by both,
so the block and :func:`recall` agree exactly.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from acsflow.fdi.observers.model import ATDNNModel

KERNELS = ("init_state", "forward_step", "push", "_run")
"""Compiled with numba (``cache=True``) on first use (:func:`__getattr__`): importing this
module (every run's block registry does) imports no numba."""
_PLAIN: dict = {}


class Packed(NamedTuple):
    """A model as flat float64 arrays (what the kernels and the block's params hold)."""

    layout: np.ndarray  # (L+1,) C, N_1, ..., N_L
    weights: np.ndarray  # layer by layer, each (N_l, M_l) row-major
    delays: np.ndarray  # same layout, samples
    biases: np.ndarray  # (sum N_l,), zeros without biases
    input_lags: np.ndarray  # (C,) 0 or 1
    exo_index: np.ndarray  # (E,) positions of u, extras among the C inputs
    y_index: float  # position of ŷ among the inputs, −1 without it
    tau_max: float
    in_lo: np.ndarray
    in_hi: np.ndarray
    out_lo: float
    out_hi: float


def pack(model: ATDNNModel) -> Packed:
    f = np.float64
    return Packed(
        layout=np.asarray([model.n_inputs, *model.layers], f),
        weights=np.concatenate([np.asarray(w, f).ravel() for w in model.weights]),
        delays=np.concatenate([np.clip(np.asarray(d, f), 0, model.tau_max).ravel()
                               for d in model.delays]),
        biases=(np.zeros(sum(model.layers)) if model.biases is None
                else np.concatenate([np.asarray(b, f).ravel() for b in model.biases])),
        input_lags=model.input_lags().astype(f),
        exo_index=model.exo_index().astype(f),
        y_index=float(1 if model.use_y else -1),
        tau_max=float(model.tau_max),
        in_lo=np.asarray(model.in_norm.lo, f), in_hi=np.asarray(model.in_norm.hi, f),
        out_lo=float(model.out_norm.lo[0]), out_hi=float(model.out_norm.hi[0]),
    )


def history_len(tau_max: float) -> int:
    return int(np.ceil(tau_max)) + 2


def state_size(layout: np.ndarray, tau_max: float) -> int:
    """1 (the step counter) + H · (C + N_1 + ... + N_{L−1})."""
    return 1 + history_len(tau_max) * int(np.sum(layout[:-1]))


def init_state(layout, weights, biases, input_lags, exo_index, y_index, tau_max, x0_exo, y0n):
    """State at n = 0: every buffer holds the pre-history (normalised x0_exo, y0n and the
    static response of each layer to them)."""
    H = int(np.ceil(tau_max)) + 2
    L = layout.shape[0] - 1
    state = np.zeros(1 + H * int(np.sum(layout[:-1])))
    C = int(layout[0])
    pre = np.zeros(C)
    for e in range(exo_index.shape[0]):
        pre[int(exo_index[e])] = x0_exo[e]
    if y_index >= 0:
        pre[int(y_index)] = y0n
    goff, wp, bp = 1, 0, 0
    for g in range(L):
        M = int(layout[g])
        for r in range(H):
            state[goff + r * M:goff + (r + 1) * M] = pre
        if g == L - 1:
            break
        N = int(layout[g + 1])
        nxt = np.zeros(N)
        for i in range(N):
            s = 0.0
            for j in range(M):
                s += weights[wp + i * M + j] * pre[j]
            nxt[i] = np.tanh(s + biases[bp + i])
        goff += H * M
        wp += N * M
        bp += N
        pre = nxt
    return state


def forward_step(state, exo_n, layout, weights, delays, biases, input_lags, exo_index,
                 y_index, tau_max, cur):
    """ŷ(n) (normalised) from the state (history up to n−1) and exo_n (normalised).

    ``cur`` (sum of layout) receives the current row of every buffered signal (the input
    row with ŷ(n) in place, then each hidden layer's outputs); ``state`` is not changed.
    """
    H = int(np.ceil(tau_max)) + 2
    L = layout.shape[0] - 1
    n = int(state[0])
    C = int(layout[0])
    for c in range(C):
        cur[c] = 0.0
    for e in range(exo_index.shape[0]):
        cur[int(exo_index[e])] = exo_n[e]
    goff, coff, wp, bp = 1, 0, 0, 0
    yhat = 0.0
    for g in range(L):
        M = int(layout[g])
        N = int(layout[g + 1])
        for i in range(N):
            s = 0.0
            for j in range(M):
                q = wp + i * M + j
                tc = min(max(delays[q], 0.0), tau_max)
                kf = np.floor(tc)
                if kf > tau_max - 1:
                    kf = tau_max - 1
                a = tc - kf
                lag = int(input_lags[j]) if g == 0 else 0
                d0 = lag + int(kf)
                if d0 == 0:
                    x0 = cur[coff + j]
                else:
                    x0 = state[goff + ((n - d0) % H) * M + j]
                x1 = state[goff + ((n - d0 - 1) % H) * M + j]
                s += weights[q] * (x0 + a * (x1 - x0))
            o = np.tanh(s + biases[bp + i])
            if g < L - 1:
                cur[coff + M + i] = o
            else:
                yhat = o
        goff += H * M
        coff += M
        wp += N * M
        bp += N
    if y_index >= 0:
        cur[int(y_index)] = yhat
    return yhat


def push(state, cur, layout, tau_max):
    """Write the current rows into the ring buffers and advance n (in place)."""
    H = int(np.ceil(tau_max)) + 2
    n = int(state[0])
    goff, coff = 1, 0
    for g in range(layout.shape[0] - 1):
        M = int(layout[g])
        r = n % H
        for j in range(M):
            state[goff + r * M + j] = cur[coff + j]
        goff += H * M
        coff += M
    state[0] = n + 1


def _run(states, exo, layout, weights, delays, biases, input_lags, exo_index, y_index, tau_max):
    B, T = exo.shape[0], exo.shape[1]
    out = np.empty((B, T))
    cur = np.zeros(int(np.sum(layout)))
    for b in range(B):
        st = states[b]
        for n in range(T):
            out[b, n] = forward_step(st, exo[b, n], layout, weights, delays, biases,
                                     input_lags, exo_index, y_index, tau_max, cur)
            push(st, cur, layout, tau_max)
    return out


_PLAIN.update((name, globals().pop(name)) for name in KERNELS)


def _compiled() -> None:
    """Put the numba-compiled kernels in this module's namespace (once)."""
    if "_run" in globals():
        return
    try:  # numba is a project dependency; the plain-Python fallback is slow but correct.
        from numba import njit
    except ImportError:  # pragma: no cover
        def njit(**_):
            return lambda f: f
    globals().update((name, njit(cache=True)(fn)) for name, fn in _PLAIN.items())


def __getattr__(name: str):
    """``recall.forward_step`` and the other kernels: compiled on first access (PEP 562)."""
    if name in _PLAIN:
        _compiled()
        return globals()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def recall(model: ATDNNModel, exo, y0=None, exo0=None, normalised: bool = False,
           packed: Packed | None = None) -> np.ndarray:
    """Recurrent estimate ŷ (B, T) of a whole sequence, batched over scenarios.

    ``exo``: (T,), (B, T) or (B, T, 1 + n_extra): the command u (and extras), physical
    units unless ``normalised``. ``y0`` (B,) or scalar: ŷ(−1), the pre-history of the
    output (default the model's y0); ``exo0``: the exogenous pre-history (default: the
    first sample). Returns ŷ in the target's units (normalised when ``normalised``).
    """
    _compiled()
    pk = packed or pack(model)
    exo = np.asarray(exo, np.float64)
    if exo.ndim == 1:
        exo = exo[None]
    if exo.ndim == 2:
        exo = exo[..., None]
    B = exo.shape[0]
    lo, hi, olo, ohi = pk.in_lo, pk.in_hi, pk.out_lo, pk.out_hi
    exo_n = exo if normalised else 2.0 * (exo - lo) / (hi - lo) - 1.0
    if exo0 is None:
        exo0_n = exo_n[:, 0]
    else:
        e0 = np.asarray(exo0, np.float64).reshape(-1, exo.shape[2])
        e0 = np.broadcast_to(e0, (B, exo.shape[2]))
        exo0_n = e0 if normalised else 2.0 * (e0 - lo) / (hi - lo) - 1.0
    y0 = np.broadcast_to(np.asarray(model.y0 if y0 is None else y0, np.float64), (B,))
    y0n = y0 if normalised else 2.0 * (y0 - olo) / (ohi - olo) - 1.0
    states = np.stack([init_state(pk.layout, pk.weights, pk.biases, pk.input_lags, pk.exo_index,
                                  pk.y_index, pk.tau_max, np.ascontiguousarray(exo0_n[b]),
                                  float(y0n[b])) for b in range(B)])
    yn = _run(states, np.ascontiguousarray(exo_n), pk.layout, pk.weights, pk.delays, pk.biases,
              pk.input_lags, pk.exo_index, pk.y_index, pk.tau_max)
    return yn if normalised else (yn + 1.0) * 0.5 * (ohi - olo) + olo
