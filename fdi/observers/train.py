"""Training the ATDNN: the thesis's online recipe and a modern Adam trainer, with restarts.

Both train the series-parallel network (y(t−1) measured) on normalised data and select by
the *recurrent* validation error (parallel mode, fdi/observers/recall.py), since a good one-step
predictor can still limit-cycle in recall (reference/atdnn.md §2.5). Errors are MSEs in
normalised units ([-1, 1]). Restarts run in separate processes when ``n_jobs`` > 1.

    result = train(data, val=val, method="adam", restarts=4, n_jobs=2, progress=cb)
    result.model  # an ATDNNModel, ready for save_model / observer_params
"""

from __future__ import annotations

import copy
import os
import platform
import queue as queue_mod
import time
from collections import deque
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field, replace

import numpy as np
import torch

from acsflow.fdi.observers.atdnn import ATDNN
from acsflow.fdi.observers.model import ATDNNModel
from acsflow.fdi.observers.normalise import MinMax
from acsflow.fdi.observers.recall import recall


@dataclass
class NetConfig:
    """Network layout (see fdi/observers/model.py)."""

    layers: tuple[int, ...] = (6, 3, 1)
    exo_input: str = "command"  # fdi/observers/inputs.py
    u_lag: int = 1
    use_y: bool = True
    tau_max: float = 200.0
    bias: bool = False


@dataclass
class ThesisConfig:
    """The thesis recipe (§3.3.2): online updates every P samples, traingda weight rate."""

    epochs: int = 100
    P: int = 2
    lr_w: float = 0.85  # initial weight learning rate
    lr_tau: float = 0.001  # fixed delay learning rate [samples per unit gradient]
    lr_inc: float = 1.05
    lr_dec: float = 0.7
    max_perf_inc: float = 1.04
    goal: float = 1e-5  # stop at this epoch MSE
    tail: int = 300  # final parameters: mean of the last `tail` update intervals
    w_range: float = 0.5
    tau_init: tuple[float, float] = (0.0, 5.0)


@dataclass
class AdamConfig:
    """Adam on whole sequences; optionally adds the recurrent loss with truncated BPTT."""

    iters: int = 3000
    lr_w: float = 1e-2
    lr_tau: float = 5e-2  # delays need a larger step than weights
    parallel_weight: float = 0.0  # weight of the recurrent (parallel-mode) MSE in the loss
    detach_every: int = 50  # truncated BPTT length for the recurrent loss [samples]
    val_every: int = 100  # recurrent validation (and checkpoint) interval [iterations]
    steady: tuple = ()  # steady points ((u..., y), ...) in physical units: the known law
    steady_weight: float = 0.0  # weight of their static MSE in the loss (0: off)
    goal: float = 0.0
    w_range: float = 0.5
    tau_init: tuple[float, float] = (0.0, 5.0)


@dataclass
class RunResult:
    seed: int
    params: np.ndarray  # flat parameter vector (ATDNN.flat order) the run hands on
    train_mse: float
    val_mse: float
    curve: list[float]  # training MSE per epoch (thesis) or per iteration (Adam)
    seconds: float
    info: dict = field(default_factory=dict)


@dataclass
class TrainResult:
    model: ATDNNModel
    runs: list[RunResult]
    choice: str  # "average", "best" (thesis) or "best" (Adam)
    val_mse: float  # of the chosen network
    val_average: float | None = None  # of the run-averaged network (thesis recipe)
    val_best: float | None = None  # of the best single run


# ----- data -----
def as_sequences(data) -> list[tuple[np.ndarray, np.ndarray]]:
    """[(exo (T, E), y (T,)), ...] from one (exo, y) pair or a list of them."""
    if isinstance(data, tuple) and len(data) == 2 and np.ndim(data[1]) == 1:
        data = [data]
    out = []
    for exo, y in data:
        exo = np.asarray(exo, np.float64)
        out.append((exo[:, None] if exo.ndim == 1 else exo, np.asarray(y, np.float64)))
    return out


SCALINGS = ("minmax", "symmetric")


def fit_norms(seqs, normalise: bool | str = True) -> tuple[MinMax, MinMax]:
    """Scaling factors over all training sequences: min-max (``True`` or 'minmax'),
    'symmetric' (±max|x|, zero stays zero: MinMax.fit_symmetric), identity when False."""
    E = seqs[0][0].shape[1]
    if not normalise:
        return MinMax.identity(E), MinMax.identity(1)
    if normalise not in (True, *SCALINGS):
        raise ValueError(f"unknown scaling {normalise!r} (choose from {', '.join(SCALINGS)})")
    fit = MinMax.fit_symmetric if normalise == "symmetric" else MinMax.fit
    return (fit(np.concatenate([e for e, _ in seqs])),
            fit(np.concatenate([y for _, y in seqs]), axis_channels=False))


def scale(seqs, in_norm: MinMax, out_norm: MinMax):
    return [(in_norm.apply(e), out_norm.apply(y[:, None])[:, 0]) for e, y in seqs]


def _tensors(seqs_n):
    return [(torch.as_tensor(e)[None], torch.as_tensor(y)[None]) for e, y in seqs_n]


def series_mse(net: ATDNN, tens) -> float:
    """Series-parallel MSE over all samples of all sequences."""
    with torch.no_grad():
        se = sum(float(((net(e, y) - y) ** 2).sum()) for e, y in tens)
    return se / sum(y.numel() for _, y in tens)


def recurrent_mse(model: ATDNNModel, seqs_n) -> float:
    """Parallel-mode (recall) MSE on normalised sequences; ŷ(−1) = y(0) measured."""
    se, n = 0.0, 0
    for e, y in seqs_n:
        yh = recall(model, e[None], y0=y[0], normalised=True)[0]
        se += float(((yh - y) ** 2).sum()) if np.all(np.isfinite(yh)) else np.inf
        n += y.size
    return se / n


# ----- the thesis recipe -----
def traingda(lr: float, old: float, new: float, inc: float = 1.05, dec: float = 0.7,
             max_perf_inc: float = 1.04) -> tuple[float, bool]:
    """MATLAB traingda's rule: (new lr, accept the step).

    new > max_perf_inc · old: lr · dec, step discarded; new < old: lr · inc; else lr kept.
    """
    if new > max_perf_inc * old:
        return lr * dec, False
    return (lr * inc if new < old else lr), True


class ThesisTrainer:
    """One run of the thesis's online training (series-parallel, update every P samples)."""

    def __init__(self, net: ATDNN, tens, cfg: ThesisConfig):
        self.net, self.cfg, self.tens = net, cfg, tens
        self.inputs = [net.inputs(e, y) for e, y in tens]
        self.lr = cfg.lr_w
        self.tail: deque = deque(maxlen=cfg.tail)
        self.mse = series_mse(net, tens)
        self.curve = [self.mse]

    def _online_pass(self) -> None:
        net, P = self.net, self.cfg.P
        wparams, dparams = net.weight_params(), list(net.delays)
        for (xin, x0), (_, y) in zip(self.inputs, self.tens, strict=True):
            T = y.shape[1]
            for n in range(0, T, P):
                hi = min(n + P, T)
                err = net.series(xin, x0, (n, hi)) - y[:, n:hi]
                loss = 0.5 * (err ** 2).mean()  # delta rule averaged over the P samples
                grads = torch.autograd.grad(loss, wparams + dparams, allow_unused=True)
                rates = [self.lr] * len(wparams) + [self.cfg.lr_tau] * len(dparams)
                with torch.no_grad():
                    for p, g, lr in zip(wparams + dparams, grads, rates, strict=True):
                        if g is not None:
                            p -= lr * g
                net.clamp_delays_()
                self.tail.append(net.flat())

    def epoch(self) -> dict:
        """One pass over the data, then traingda's accept/discard on the epoch MSE."""
        saved, tail = self.net.flat(), copy.copy(self.tail)
        self._online_pass()
        new = series_mse(self.net, self.tens)
        lr_before = self.lr
        self.lr, accept = traingda(self.lr, self.mse, new, self.cfg.lr_inc, self.cfg.lr_dec,
                                   self.cfg.max_perf_inc)
        if not accept or not np.isfinite(new):
            self.net.set_flat_(saved)
            self.tail = tail
            accept = False
        else:
            self.mse = new
        self.curve.append(self.mse)
        return {"mse": self.mse, "tried": new, "accepted": accept, "lr": lr_before,
                "next_lr": self.lr}

    def tail_mean(self) -> torch.Tensor:
        return torch.stack(list(self.tail)).mean(0) if self.tail else self.net.flat()


def _run_thesis(net_cfg: NetConfig, cfg: ThesisConfig, seqs_n, val_n, seed, report):
    t0 = time.perf_counter()
    net = _new_net(net_cfg).init_(seed, cfg.w_range, cfg.tau_init)
    tr = ThesisTrainer(net, _tensors(seqs_n), cfg)
    for ep in range(cfg.epochs):
        info = tr.epoch()
        report(seed, ep + 1, cfg.epochs, info["mse"])
        if tr.mse <= cfg.goal:
            break
    net.set_flat_(tr.tail_mean())
    model = net.to_model()
    return RunResult(seed, net.flat().numpy(), series_mse(net, _tensors(seqs_n)),
                     recurrent_mse(model, val_n), tr.curve, time.perf_counter() - t0,
                     {"epochs": len(tr.curve) - 1, "final_lr": tr.lr})


# ----- the modern trainer -----
def _run_adam(net_cfg: NetConfig, cfg: AdamConfig, seqs_n, val_n, seed, report):
    t0 = time.perf_counter()
    net = _new_net(net_cfg).init_(seed, cfg.w_range, cfg.tau_init)
    tens = _tensors(seqs_n)
    ins = [net.inputs(e, y) for e, y in tens]
    n_all = sum(y.numel() for _, y in tens)
    opt = torch.optim.Adam([{"params": net.weight_params(), "lr": cfg.lr_w},
                            {"params": list(net.delays), "lr": cfg.lr_tau}])
    curve, best = [], (np.inf, net.flat(), 0)
    steady = torch.as_tensor(np.asarray(cfg.steady, np.float64).reshape(-1, 2 + net.spec.n_extra))
    for it in range(1, cfg.iters + 1):
        opt.zero_grad()
        loss = sum(((net.series(x, x0) - y) ** 2).sum()
                   for (x, x0), (_, y) in zip(ins, tens, strict=True)) / n_all
        if cfg.steady_weight > 0:
            loss = loss + cfg.steady_weight * steady_mse(net, steady)
        if cfg.parallel_weight > 0:
            rec = sum(((net.parallel(e, y0=y[:, 0], detach_every=cfg.detach_every) - y) ** 2).sum()
                      for e, y in tens) / n_all
            (loss + cfg.parallel_weight * rec).backward()
        else:
            loss.backward()
        opt.step()
        net.clamp_delays_()
        curve.append(loss.item())
        if it % cfg.val_every == 0 or it == cfg.iters:
            v = recurrent_mse(net.to_model(), val_n)
            if v < best[0]:
                best = (v, net.flat(), it)
            report(seed, it, cfg.iters, curve[-1])
        if curve[-1] <= cfg.goal:
            break
    net.set_flat_(best[1])
    return RunResult(seed, best[1].numpy(), series_mse(net, tens), best[0], curve,
                     time.perf_counter() - t0, {"best_iter": best[2]})


STEADY_ITERATIONS = 50
"""Fixed-point iterations of :func:`steady_mse` (the recall's steady state, unrolled)."""


def steady_mse(net: ATDNN, points: torch.Tensor,
               iterations: int = STEADY_ITERATIONS) -> torch.Tensor:
    """MSE of the recurrent network's steady state at steady points (P, E + 1), normalised
    rows (exogenous inputs..., y). An input held for ever makes every delay irrelevant: the
    network is the static map y ↦ f(u, y) (its layers' static responses), and the recall
    settles at its fixed point, found here by ``iterations`` steps from y (differentiable).
    Zero: the recurrent steady-state gain is the law the points come from (the healthy
    wheel's k_t·G_d under a sustained load). The static error f(u, y) − y alone is not
    enough: the fixed point moves by it over 1 − ∂f/∂y, ~5x for a lag of 0.8 per sample."""
    exo, target = points[:, :-1], points[:, -1]
    y = target
    for _ in range(iterations):
        x0 = net._row(exo, y)
        y = net._act(len(net.weights) - 1, net.pre_history(x0)[-1] @ net.weights[-1].T)[:, 0]
    return ((y - target) ** 2).mean()


def wheel_law_points(loads, torque_per_volt: float) -> tuple:
    """Steady points ((u, y), ...) of the 'referenced' input for sustained loads [N·m] on a
    healthy wheel: u = load / (k_t·G_d) [V] above the trim, y = −load [N·m]."""
    return tuple((float(load) / torque_per_volt, -float(load)) for load in loads)


def _new_net(c: NetConfig) -> ATDNN:
    return ATDNN(c.layers, c.exo_input, c.u_lag, c.use_y, c.tau_max, c.bias)


# ----- restarts, in processes -----
_QUEUE = None


def _init_worker(q):
    global _QUEUE
    _QUEUE = q
    torch.set_num_threads(1)


def _worker(method, net_cfg, cfg, seqs_n, val_n, seed):
    def report(*a):
        _QUEUE.put(a)
    return (_run_thesis if method == "thesis" else _run_adam)(net_cfg, cfg, seqs_n, val_n, seed,
                                                             report)


def _restarts(method, net_cfg, cfg, seqs_n, val_n, seeds, n_jobs, progress) -> list[RunResult]:
    def cb(seed, step, total, mse):
        if progress is not None:
            progress({"seed": seed, "step": step, "total": total, "mse": mse})

    n_jobs = max(1, min(n_jobs or 1, len(seeds), os.cpu_count() or 1))
    if n_jobs == 1:
        fn = _run_thesis if method == "thesis" else _run_adam
        threads = torch.get_num_threads()
        torch.set_num_threads(1)  # tiny tensors: threads only add overhead
        try:
            return [fn(net_cfg, cfg, seqs_n, val_n, s, cb) for s in seeds]
        finally:
            torch.set_num_threads(threads)
    import multiprocessing as mp
    ctx = mp.get_context("spawn")  # scripts calling this need an ``if __name__ == "__main__"``
    q = ctx.Queue()
    with ProcessPoolExecutor(n_jobs, mp_context=ctx, initializer=_init_worker,
                             initargs=(q,)) as ex:
        futs = [ex.submit(_worker, method, net_cfg, cfg, seqs_n, val_n, s) for s in seeds]
        while not all(f.done() for f in futs):
            try:
                cb(*q.get(timeout=0.2))
            except queue_mod.Empty:
                pass
        results = [f.result() for f in futs]
    while True:
        try:
            cb(*q.get(timeout=0.05))
        except queue_mod.Empty:
            break
    q.close()
    return results


def choose_final(net_cfg: NetConfig, runs: list[RunResult], val_n, fields: dict,
                 average: bool = True) -> tuple[ATDNNModel, str, float, float | None, float]:
    """Mean-over-runs network vs the best single run, by recurrent validation MSE.

    Returns (model, choice, its val MSE, val of the average or None, val of the best run).
    Averaging independently initialised nets is not permutation-invariant, so it can
    destroy them; the better of the two is kept.
    """
    net = _new_net(net_cfg)
    best = min(runs, key=lambda r: r.val_mse)
    net.set_flat_(torch.as_tensor(best.params))
    best_model = net.to_model(**fields)
    if not average or len(runs) < 2:
        return best_model, "best", best.val_mse, None, best.val_mse
    net.set_flat_(torch.as_tensor(np.mean([r.params for r in runs], axis=0)))
    avg_model = net.to_model(**fields)
    v_avg = recurrent_mse(avg_model, val_n)
    if v_avg <= best.val_mse:
        return avg_model, "average", v_avg, v_avg, best.val_mse
    return best_model, "best", best.val_mse, v_avg, best.val_mse


def train(data, val=None, method: str = "adam", net: NetConfig | None = None,
          config: ThesisConfig | AdamConfig | None = None, restarts: int = 20, seed: int = 0,
          n_jobs: int = 2, normalise: bool | str = True, progress=None,
          data_description: str = "") -> TrainResult:
    """Train ``restarts`` networks (seeds seed..seed+restarts−1) and return the chosen one.

    ``data``/``val``: (exo, y) or a list of them, physical units; exo (T,) or (T, E) holds
    the command u [V] (and extras), y (T,) the measured torque [N·m]. ``val`` defaults to
    the training data. ``progress`` gets dicts {seed, step, total, mse} (epochs for the
    thesis recipe, validation checkpoints for Adam).
    """
    net = net or NetConfig()
    config = config or (ThesisConfig() if method == "thesis" else AdamConfig())
    seqs = as_sequences(data)
    in_norm, out_norm = fit_norms(seqs, normalise)
    seqs_n = scale(seqs, in_norm, out_norm)
    val_n = scale(as_sequences(val), in_norm, out_norm) if val is not None else seqs_n
    seeds = list(range(seed, seed + restarts))
    run_cfg = config
    if isinstance(config, AdamConfig) and config.steady:  # the points, normalised
        pts = np.asarray(config.steady, np.float64)
        pts = np.column_stack([in_norm.apply(pts[:, :-1]), out_norm.apply(pts[:, -1:])])
        run_cfg = replace(config, steady=tuple(map(tuple, pts)))
    runs = _restarts(method, net, run_cfg, seqs_n, val_n, seeds, n_jobs, progress)
    meta = {
        "method": method, "config": asdict(config), "net": asdict(net), "seeds": seeds,
        "data": data_description, "samples": int(sum(y.size for _, y in seqs)),
        "scaling": "none" if not normalise else ("minmax" if normalise is True else normalise),
        "validation": "held-out" if val is not None else "training data",
        "runs": [{"seed": r.seed, "train_mse": r.train_mse, "val_mse": r.val_mse,
                  "seconds": round(r.seconds, 3), **r.info} for r in runs],
        "versions": {"torch": torch.__version__, "numpy": np.__version__,
                     "python": platform.python_version()},
        "created": time.strftime("%Y-%m-%dT%H:%M:%S"),
    }
    fields = {"in_norm": in_norm, "out_norm": out_norm, "u0": seqs[0][0][0],
              "y0": float(seqs[0][1][0]), "meta": meta}
    model, choice, v, v_avg, v_best = choose_final(net, runs, val_n, fields,
                                                   average=method == "thesis")
    meta.update(choice=choice, val_mse=v, val_average=v_avg, val_best=v_best,
                train_mse=series_mse(ATDNN.from_model(model), _tensors(seqs_n)))
    return TrainResult(model, runs, choice, v, v_avg, v_best)
