"""The ATDNN observer as a block: recurrent recall of a trained network, one step per sample."""

from __future__ import annotations

import numpy as np

from acsflow.blocks._core import Block, FileParam, In, Out, Param, Rate, StateVar
from acsflow.blocks.detection import START
from acsflow.fdi.observers import recall as rc
from acsflow.fdi.observers.model import load_model


class ATDNNObserver(Block):
    """Recurrent ATDNN torque estimate.  ŷ(n) = net(u(n−lag−τ), ŷ(n−1−τ)),  r = sign·(torque − ŷ)

    The network (fdi/observers/atdnn.py, fdi/observers/recall.py) runs in parallel mode: its
    y(t−1) input is its
    own previous estimate, never the measurement. Inputs are scaled to [−1, 1] with the
    model's min-max factors and the estimate is scaled back to N·m.

    Ports
    -----
    command : in, float64, scalar, unit V (the period-averaged torque command voltage u)
    torque : in, float64, scalar, unit N*m (the period-averaged measured reaction torque)
    estimate : out, float64, scalar, unit N*m (the network's estimate ŷ)
    residual : out, float64, scalar, unit N*m (sign·(torque − estimate))

    State
    -----
    history : float64, 1 + H·(C + N_1 + ... + N_{L−1}) elements, H = ceil(tau_max) + 2: the
        step counter n, then ring buffers of the last H samples of every layer-1 input
        (u, ŷ) and of every hidden neuron's output. Initially every buffer holds the
        pre-history: u0, y0 and each layer's static response to them.

    Parameters
    ----------
    period_s : float, default 6.0, unit s, > 0 (sample period; 0.1 min in the thesis)
    sign : float, default 1.0, unit 1 (+1: residual = torque − estimate; −1: the opposite)
    layout : array, default [2, 1], unit 1, static (C inputs, then neurons per layer
        N_1 .. N_L = 1; static: one value per batch, a constant of the compiled loop)
    weights : array, default [0, 0], unit 1 (layer by layer, each (N_l, M_l) row-major)
    delays : array, default [0, 0], unit samples (same layout as weights; clamped to
        [0, tau_max])
    biases : array, default [0], unit 1 (one per neuron, layer by layer; zeros: none)
    input_lags : array, default [1, 1], unit samples (fixed lag of each layer-1 input:
        u's is 1 for u(t−1) or 0 for u(t); ŷ's is 1)
    exo_index : array, default [0], unit 1 (position of u among the layer-1 inputs)
    y_index : float, default 1, unit 1 (position of ŷ among the layer-1 inputs; −1: none)
    tau_max : float, default 200.0, unit samples, >= 1, static (largest delay)
    in_lo, in_hi : array, default [−1], [1], unit V (min-max scaling of u: lo -> −1, hi -> +1)
    out_lo, out_hi : float, default −1.0, 1.0, unit N*m (min-max scaling of the torque)
    u0 : float, default 0.0, unit V (the command before the first sample)
    y0 : float, default 0.0, unit N*m (ŷ before the first sample)
    start_s : float, default 0.0, unit s, >= 0 (samples before it are skipped: estimate y0)
    model : file (an ATDNN model .npz, fdi/observers/model.py): sets every parameter above from
        layout to y0 (:func:`observer_params`)

    Rate
    ----
    Discrete, every period_s: the output at a hit is the estimate for that sample, then the
    update pushes it into the history.

    Feedthrough
    -----------
    estimate depends on command when u's lag is 0 (u(t) input) and some path from u to the
    output has every delay below 1 sample, else on nothing (state only); residual depends
    on torque, and on command when estimate does.

    Example
    -------
    ``observer: {type: ATDNNObserver, params: {period_s: 6.0, layout: [2, 1],
    weights: [0.8, 0.5], delays: [1.5, 0.0], out_lo: -0.02, out_hi: 0.02}}``
    (from a model file: ``params: {model: ../../models/yaw.npz, start_s: 6.0}``).
    """

    inputs = (
        In("command", unit="V", doc="period-averaged torque command voltage"),
        In("torque", unit="N*m", doc="period-averaged measured reaction torque"),
    )
    outputs = (
        Out("estimate", unit="N*m", depends_on=("command",), doc="network estimate"),
        Out("residual", unit="N*m", depends_on=("command", "torque"), doc="sign*(torque - est)"),
    )
    params = (
        Param("period_s", 6.0, unit="s", low=0.0, low_open=True, doc="sample period"),
        Param("sign", 1.0, unit="1", doc="residual sign"),
        Param("layout", [2.0, 1.0], unit="1", kind="array", doc="inputs, neurons per layer",
              static=True),
        Param("weights", [0.0, 0.0], unit="1", kind="array", doc="flat weights"),
        Param("delays", [0.0, 0.0], unit="samples", kind="array", doc="flat delays"),
        Param("biases", [0.0], unit="1", kind="array", doc="flat biases"),
        Param("input_lags", [1.0, 1.0], unit="samples", kind="array", doc="layer-1 input lags"),
        Param("exo_index", [0.0], unit="1", kind="array", doc="position of u"),
        Param("y_index", 1.0, unit="1", doc="position of y-hat, -1 none"),
        Param("tau_max", 200.0, unit="samples", low=1.0, doc="largest delay", static=True),
        Param("in_lo", [-1.0], unit="V", kind="array", doc="u scaling low"),
        Param("in_hi", [1.0], unit="V", kind="array", doc="u scaling high"),
        Param("out_lo", -1.0, unit="N*m", doc="torque scaling low"),
        Param("out_hi", 1.0, unit="N*m", doc="torque scaling high"),
        Param("u0", 0.0, unit="V", doc="command before the first sample"),
        Param("y0", 0.0, unit="N*m", doc="estimate before the first sample"),
        START,
    )
    states = (StateVar("history"),)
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
    def state_size(cls, values):
        return rc.state_size(np.asarray(values["layout"], float).ravel(), float(values["tau_max"]))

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

    @classmethod
    def initial_state(cls, values, batch):
        rows = []
        for b in range(batch):
            lo, hi = values["in_lo"][b].ravel(), values["in_hi"][b].ravel()
            u0n = 2.0 * (np.atleast_1d(values["u0"][b]) - lo) / (hi - lo) - 1.0
            olo, ohi = float(values["out_lo"][b]), float(values["out_hi"][b])
            y0n = 2.0 * (float(values["y0"][b]) - olo) / (ohi - olo) - 1.0
            rows.append(rc.init_state(
                values["layout"][b].ravel(), values["weights"][b].ravel(),
                values["biases"][b].ravel(), values["input_lags"][b].ravel(),
                values["exo_index"][b].ravel(), float(values["y_index"][b]),
                float(values["tau_max"][b]), u0n, y0n))
        return np.stack(rows)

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


@rc.njit(cache=False)
def _step(state, command, p, cur):
    """One normalised forward step of one scenario (state unchanged; cur filled)."""
    un = np.empty(1)
    un[0] = 2.0 * (command - p.in_lo[0]) / (p.in_hi[0] - p.in_lo[0]) - 1.0
    return rc.forward_step(state, un, p.layout, p.weights, p.delays, p.biases,
                           p.input_lags, p.exo_index, p.y_index, p.tau_max, cur)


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


ATDNNObserver.files = (FileParam("model", observer_params, doc="ATDNN model file"),)

BLOCKS = (ATDNNObserver,)
"""The fdi blocks, for a registry built with acsflow.blocks.registry.build_registry."""
