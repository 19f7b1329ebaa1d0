"""The ATDNN observer as a block: recurrent recall of a trained network, one step per sample."""

from __future__ import annotations

import numpy as np

from acsflow.blocks._core import Block, FileParam, In, Out, Param, Rate, StateVar
from acsflow.blocks.detection import START
from acsflow.blocks.ops import kernel_function
from acsflow.fdi.observers import recall as rc
from acsflow.fdi.observers.model import load_model


def observer_params(model_path) -> dict:
    """ATDNNObserver parameter values (without period_s and sign) from a model file.

    Raises ValueError (one line, naming the file) for an unreadable file or a model with
    extra inputs, which this block does not take. A ``referenced`` model's command port
    takes the TrimReference block's output (fdi/observers/reference.py).
    """
    model = load_model(model_path)
    if model.n_extra:
        raise ValueError(f"{model_path}: the model has {model.n_extra} extra inputs; "
                         "ATDNNObserver takes only the command")
    pk = rc.pack(model)
    return {
        "layout": pk.layout.tolist(), "weights": pk.weights.tolist(),
        "delays": pk.delays.tolist(), "biases": pk.biases.tolist(),
        "input_lags": pk.input_lags.tolist(), "exo_index": pk.exo_index.tolist(),
        "y_index": pk.y_index, "tau_max": pk.tau_max,
        "in_lo": pk.in_lo.tolist(), "in_hi": pk.in_hi.tolist(),
        "out_lo": pk.out_lo, "out_hi": pk.out_hi,
        "u0": float(model.u0[0]), "y0": float(model.y0),
    }


def _pre_history(p):
    """The initial history of one scenario's parameters ``p``: every buffer holds the
    normalised u0, y0 and each layer's static response to them."""
    u0n = 2.0 * (np.atleast_1d(p.u0) - p.in_lo) / (p.in_hi - p.in_lo) - 1.0
    y0n = 2.0 * (p.y0 - p.out_lo) / (p.out_hi - p.out_lo) - 1.0
    return rc.init_state(p.layout, p.weights, p.biases, p.input_lags, p.exo_index,
                         p.y_index, p.tau_max, u0n, y0n)


class ATDNNObserver(Block):
    """Recurrent ATDNN torque estimate.  ŷ(n) = net(u(n−lag−τ), ŷ(n−1−τ)),  r = sign·(torque − ŷ)

    The network (fdi/observers/atdnn.py, fdi/observers/recall.py) runs in parallel mode: its
    y(t−1) input is its own previous estimate, never the measurement. Inputs are scaled to
    [−1, 1] with the model's min-max factors and the estimate is scaled back to N·m.

    At a hit of period_s the output is the estimate for that sample, then the update
    pushes it into the history; before start_s the estimate is y0. The estimate depends on
    the command within its sample only when u's lag is 0 (a u(t) input) and some path from
    u to the output has every delay below 1 sample (:meth:`feedthrough_for`); else on the
    state only.

    Example
    -------
    ``observer: {type: ATDNNObserver, params: {period_s: 6.0, layout: [2, 1],
    weights: [0.8, 0.5], delays: [1.5, 0.0], out_lo: -0.02, out_hi: 0.02}}``
    (from a model file: ``params: {model: ../../models/yaw.npz, start_s: 6.0}``).
    """

    inputs = (
        In("command", unit="V", doc="the period-averaged torque command voltage u"),
        In("torque", unit="N*m", doc="the period-averaged measured reaction torque"),
    )
    outputs = (
        Out("estimate", unit="N*m", depends_on=("command",), doc="the network's estimate ŷ"),
        Out("residual", unit="N*m", depends_on=("command", "torque"),
            doc="sign·(torque − estimate)"),
    )
    params = (
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True,
              doc="sample period; 0.1 min in the thesis"),
        Param("sign", 1.0, unit="1",
              doc="+1: residual = torque − estimate; −1: the opposite"),
        Param("layout", [2.0, 1.0], unit="1", kind="array", static=True,
              doc="C inputs, then neurons per layer N_1 .. N_L = 1"),
        Param("weights", [0.0, 0.0], unit="1", kind="array",
              doc="layer by layer, each (N_l, M_l) row-major"),
        Param("delays", [0.0, 0.0], unit="samples", kind="array",
              doc="same layout as weights; clamped to [0, tau_max]"),
        Param("biases", [0.0], unit="1", kind="array",
              doc="one per neuron, layer by layer; zeros: none"),
        Param("input_lags", [1.0, 1.0], unit="samples", kind="array",
              doc="fixed lag of each layer-1 input: u's is 1 for u(t−1) or 0 for u(t); ŷ's 1"),
        Param("exo_index", [0.0], unit="1", kind="array",
              doc="position of u among the layer-1 inputs"),
        Param("y_index", 1.0, unit="1", doc="position of ŷ among the layer-1 inputs; −1: none"),
        Param("tau_max", 200.0, unit="samples", low=1.0, static=True, doc="largest delay"),
        Param("in_lo", [-1.0], unit="V", kind="array", doc="min-max scaling of u: lo -> −1"),
        Param("in_hi", [1.0], unit="V", kind="array", doc="min-max scaling of u: hi -> +1"),
        Param("out_lo", -1.0, unit="N*m", doc="min-max scaling of the torque: lo -> −1"),
        Param("out_hi", 1.0, unit="N*m", doc="min-max scaling of the torque: hi -> +1"),
        Param("u0", 0.0, unit="V", doc="the command before the first sample"),
        Param("y0", 0.0, unit="N*m", doc="ŷ before the first sample"),
        START,
    )
    states = (StateVar(
        "history", size=lambda p: rc.state_size(p.layout, p.tau_max), initial=_pre_history,
        doc="1 + H·(C + N_1 + ... + N_{L−1}) elements, H = ceil(tau_max) + 2: the step "
            "counter n, then ring buffers of the last H samples of every layer-1 input (u, ŷ) "
            "and of every hidden neuron's output; initially each holds the pre-history: u0, "
            "y0 and each layer's static response to them"),)
    files = (FileParam("model", observer_params,
                       doc="an ATDNN model .npz, fdi/observers/model.py: sets layout to y0 "
                           "(observer_params)"),)
    rate = Rate.discrete("period_s")
    vectorized = False  # ring buffers and a recurrent network: one scenario per call

    @classmethod
    def check_values(cls, values):
        lay = np.asarray(values["layout"], float).ravel()
        if lay.size < 2 or np.any(lay < 1) or np.any(lay != np.round(lay)) or lay[-1] != 1:
            return f"layout must be integers >= 1 ending in 1, got {lay.tolist()}"
        nw = int(np.sum(lay[1:] * lay[:-1]))
        for key, want in (("weights", nw), ("delays", nw), ("biases", int(lay[1:].sum())),
                          ("input_lags", int(lay[0]))):
            if np.size(values[key]) != want:
                return (f"{key} has {np.size(values[key])} elements, "
                        f"layout {lay.tolist()} needs {want}")
        if np.size(values["exo_index"]) != 1 or np.size(values["in_lo"]) != 1:
            return "ATDNNObserver takes one exogenous input (the command)"
        if float(values["out_hi"]) <= float(values["out_lo"]):
            return "out_hi must exceed out_lo"
        if np.any(np.asarray(values["in_hi"]) <= np.asarray(values["in_lo"])):
            return "in_hi must exceed in_lo"
        return None

    @classmethod
    def feedthrough_for(cls, values):
        lay = np.asarray(values["layout"], float).ravel().astype(int)
        lags = np.asarray(values["input_lags"], float).ravel()
        tau = np.clip(np.asarray(values["delays"], float).ravel(), 0.0, float(values["tau_max"]))
        exo = np.asarray(values["exo_index"], float).ravel().astype(int)
        live = np.zeros(lay[0], bool)  # signals that u(n) reaches within the same sample
        live[exo[lags[exo] == 0]] = True
        q = 0
        for m, n in zip(lay[:-1], lay[1:], strict=True):
            k = np.floor(tau[q:q + n * m].reshape(n, m))
            live = np.any((k == 0) & live[None, :], axis=1)
            q += n * m
        direct = ("command",) if live[0] else ()
        return {"estimate": direct, "residual": (*direct, "torque")}

    @staticmethod
    def output(t, x, u, p):
        if t < p.start_s - 1e-9:  # before the first sample: the pre-history's estimate
            return p.y0, p.sign * (u.torque - p.y0)
        cur = np.zeros(int(np.sum(p.layout)))
        yn = _step(x, u.command, p, cur)
        est = (yn + 1.0) * 0.5 * (p.out_hi - p.out_lo) + p.out_lo
        return est, p.sign * (u.torque - est)

    @staticmethod
    def update(t, x, u, p, w):
        xn = x.copy()
        if t < p.start_s - 1e-9:
            return xn
        cur = np.zeros(int(np.sum(p.layout)))
        _step(xn, u.command, p, cur)
        rc.push(xn, cur, p.layout, p.tau_max)
        return xn


@kernel_function
def _step(state, command, p, cur):
    """One normalised forward step of one scenario (state unchanged; cur filled); compiled
    with the kernels that call it (``kernel_function``), numba's ``forward_step`` in Python."""
    un = np.empty(1)
    un[0] = 2.0 * (command - p.in_lo[0]) / (p.in_hi[0] - p.in_lo[0]) - 1.0
    return rc.forward_step(state, un, p.layout, p.weights, p.delays, p.biases,
                           p.input_lags, p.exo_index, p.y_index, p.tau_max, cur)


BLOCKS = (ATDNNObserver,)
"""The fdi blocks, for a registry built with acsflow.blocks.registry.build_registry."""
