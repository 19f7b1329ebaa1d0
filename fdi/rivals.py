"""Rival residual generators for the FDI pipeline, with the interface of study.Observer.

* :class:`LinearObserver`: the linear wheel model (reaction_wheel.md 1.2, eq 2.13 with the
  driver lag), no training.
* :class:`GRUObserver`: a small torch GRU trained on the ATDNN's data (:func:`train_gru`),
  saved as ``.npz`` + JSON manifest like fdi/model.py (:func:`save_gru`, :func:`load_gru`).

Both read the referenced command (fdi/inputs.py) and return measured − estimated 6-s
averaged reaction torque [N·m], (B, T).
"""

from __future__ import annotations

import copy
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import control
import numpy as np
import torch
from scipy.signal import lfilter

from acsflow.blocks.wheel import BearingFriction, MotorTorqueControl, Rotor, viscous_coefficient
from acsflow.fdi import inputs
from acsflow.fdi.model import READ_ERRORS, read_npz
from acsflow.fdi.normalise import MinMax
from acsflow.fdi.study import sweep_residual

FORMAT = "acsflow-gru"
FORMAT_VERSION = 1
GRU_ARRAYS = ("weight_ih_l0", "weight_hh_l0", "bias_ih_l0", "bias_hh_l0", "head_w", "head_b")


def _defaults(block) -> dict:
    return {p.name: p.default for p in block.params}


def _referenced(command, speed, temperature_c) -> np.ndarray:
    """Referenced command (B, T) [V] from sampled speeds (fdi/inputs.py)."""
    return inputs.exo("referenced", command, speed, temperature_c)[..., 0]


@dataclass(frozen=True)
class LinearObserver:
    """Linear wheel: driver lag G_d·ω_d/(s + ω_d) [A/V], k_t, rotor J·ω' = k_t·I_m − τ_v·ω,
    reaction torque τ_z = −(k_t·I_m − τ_v·ω) [N·m] (eq 2.13 with the lag), block defaults
    at 23 degC. Its input, the referenced command u_r = u − (τ_v·ω + τ_c·sgn ω)/(G_d·k_t) [V],
    feeds the friction back at the measured speed, which cancels the rotor pole of eq 2.13:
    τ_z/u_r = −G_d·k_t·ω_d·J/(J·s + J·ω_d + τ_v), a 0.5 ms lag of DC gain −5.51e-3 N·m/V.

    The 6-s average of the output is exact for u_r held over each sample (ZOH). The data's
    u_r is the 6-s average of the command clipped to ±v_limit (``clipped_avg`` of axis.yaml
    and acs.yaml) minus the trim at the sample's mean speed (fdi/inputs.py): exact in
    steady speed and under a steady acceleration, approximate within a sample where the
    command varies fast (after a setpoint step) or the speed falls by tens of rad/s within
    a sample (the wheel coming off its 66.5-rad/s top speed at full braking torque leaves
    a residual of ~1e-3 N·m there).
    """

    name: str = "linear"

    def system(self) -> control.TransferFunction:
        """Continuous τ_z/u_r [N·m/V] from the wheel's state space and the referencing loop."""
        m, j = _defaults(MotorTorqueControl), _defaults(Rotor)["wheel_inertia"]
        f = _defaults(BearingFriction)
        tv = viscous_coefficient(f["temperature_c"], f["viscous_factor"])
        a = [[-m["omega_d"], 0.0], [m["kt"] / j, -tv / j]]  # x = (I_m [A], ω [rad/s])
        wheel = control.ss(a, [[m["omega_d"] * m["gd"]], [0.0]],
                           [[-m["kt"], tv], [0.0, 1.0]], [[0.0], [0.0]])  # u -> (τ_z, ω)
        loop = control.feedback(wheel, np.array([[0.0, tv / (m["gd"] * m["kt"])]]), sign=1)
        return control.tf(loop[0, 0]).minreal()

    def averaged(self, sample_s: float) -> control.StateSpace:
        """Discrete u_r[k] -> mean of τ_z over sample k (u_r held over it), period sample_s."""
        c = control.ss(self.system())
        n = c.nstates
        aug = control.ss(np.block([[c.A, np.zeros((n, 1))], [c.C, np.zeros((1, 1))]]),
                         np.vstack([c.B, c.D]), np.eye(n + 1), np.zeros((n + 1, 1)))
        d = control.c2d(aug, sample_s, "zoh")  # last state: ∫τ_z dt
        return control.ss(d.A[:n, :n], d.B[:n], d.A[n:, :n] / sample_s, d.B[n:] / sample_s,
                          sample_s)

    def estimate(self, referenced, sample_s: float) -> np.ndarray:
        """(B, T) 6-s averaged τ_z [N·m] from u_r (B, T) [V], at rest (u_r = 0) before."""
        tf = control.tf(self.averaged(sample_s))
        num, den = (np.asarray(v[0][0], float) for v in (tf.num, tf.den))
        return lfilter(num, den, np.asarray(referenced, float), axis=-1)

    def residual(self, sw, prefix: str = "axis/") -> np.ndarray:
        return sweep_residual(self, sw, prefix)

    def residual_of(self, command, torque, speed, temperature_c=23.0,
                    sample_s: float = 6.0, clipped=None) -> np.ndarray:
        """Measured − estimated torque [N·m] from (B, T) records (study.Observer's form).
        ``clipped``: the 6-s average of the command as the wheel's ±v_limit clip passes it;
        without it, the average clipped instead (wrong where the command crosses the clip
        within a sample)."""
        if clipped is None:
            limit = _defaults(MotorTorqueControl)["v_limit"]
            clipped = np.clip(command, -limit, limit)
        return torque - self.estimate(_referenced(clipped, speed, temperature_c), sample_s)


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
