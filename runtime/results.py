"""Simulation results: logged signals with time and units, batch axis kept; npz files;
step-response metrics of a logged signal (python-control ``step_info``)."""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field
from typing import Any

import numpy as np

MANIFEST_KEY = "_manifest"


@dataclass
class Results:
    """``time`` (T,) in s; ``signals[key]`` (T, B, *shape); ``units[key]``; ``meta`` dict."""

    time: np.ndarray
    signals: dict[str, np.ndarray]
    units: dict[str, str | None]
    meta: dict[str, Any] = field(default_factory=dict)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.signals[key]

    def step_info(self, key: str, scenario: int = 0, component: int | None = None,
                  **kw) -> dict[str, float]:
        """Step-response metrics of signal ``key`` in ``scenario`` (:func:`step_metrics`;
        ``component`` of a vector signal; keywords as step_metrics's)."""
        v = self.signals[key][:, scenario]
        if v.ndim > 1:
            if component is None:
                raise ValueError(f"{key} has {v[0].size} components: name one")
            v = v.reshape(len(v), -1)[:, component]
        return step_metrics(self.time, v, **kw)

    def scenario(self, b: int) -> Results:
        """The results of scenario ``b`` alone (batch axis of length 1)."""
        return Results(self.time, {k: v[:, b : b + 1] for k, v in self.signals.items()},
                       dict(self.units), dict(self.meta))

    def save(self, path: str, compress: bool = False) -> None:
        """Write an .npz atomically: keys ``time``, each signal ``block.port``, and the
        manifest (JSON: units, metadata) under ``_manifest``. Uncompressed by default:
        zlib measured 5 s for a 16-MB every-step log that the simulation wrote in 0.3 s
        (``np.load`` reads both)."""
        manifest = json.dumps({"units": self.units, "meta": self.meta}, default=str)
        arrays = {"time": self.time, **self.signals, MANIFEST_KEY: np.array(manifest)}
        write = np.savez_compressed if compress else np.savez
        atomic_write(path, lambda fh: write(fh, **arrays))

    @staticmethod
    def load(path: str) -> Results:
        with np.load(path, allow_pickle=False) as data:
            manifest = json.loads(str(data[MANIFEST_KEY])) if MANIFEST_KEY in data else {}
            signals = {k: data[k] for k in data.files if k not in ("time", MANIFEST_KEY)}
            return Results(data["time"], signals, manifest.get("units", {}),
                           manifest.get("meta", {}))


def window(time, start_s: float | None = None, end_s: float | None = None):
    """The samples of ``time`` (s) within [start_s, end_s] (either open), as a mask;
    ValueError when none is."""
    keep = np.ones(len(time), bool)
    if start_s is not None:
        keep &= time >= start_s
    if end_s is not None:
        keep &= time <= end_s
    if not keep.any():
        raise ValueError(f"no sample between {start_s if start_s is not None else '-inf'} "
                         f"and {end_s if end_s is not None else 'inf'} s (the run: "
                         f"{time[0]:g}-{time[-1]:g} s)")
    return keep


def step_metrics(time: np.ndarray, y: np.ndarray, final: float | None = None,
                 initial: float | None = None, settling: float = 0.05,
                 rise: tuple[float, float] = (0.1, 0.9), start_s: float | None = None,
                 end_s: float | None = None) -> dict[str, float]:
    """python-control's ``step_info`` of a recorded step from ``initial`` (default the
    first sample) to ``final`` (default the last), within [start_s, end_s] (default the
    whole record): Overshoot and Undershoot (% of the step), RiseTime (``rise`` fractions
    of the step, s), SettlingTime (within ``settling`` of the step, s) and PeakTime (s) from
    the window's start; Peak, SettlingMin/Max and SteadyStateValue in y's unit."""
    import control as ct

    keep = window(time, start_s, end_s)
    t, v = time[keep], np.asarray(y, np.float64)[keep]
    if len(t) < 2:
        raise ValueError("fewer than two samples in the time window")
    y0 = float(v[0]) if initial is None else float(initial)
    yf = float(v[-1]) if final is None else float(final)
    if yf == y0:
        raise ValueError(f"no step: the final value equals the initial one ({y0:g})")
    try:
        info = ct.step_info(v - y0, t - t[0], yfinal=yf - y0, SettlingTimeThreshold=settling,
                            RiseTimeLimits=rise)
    except IndexError:  # python-control: the response never reaches the rise limits
        raise ValueError(f"the response never reaches {100 * rise[1]:g} % of the step "
                         f"{y0:g} -> {yf:g}") from None
    for key in ("Peak", "SettlingMin", "SettlingMax", "SteadyStateValue"):
        info[key] = float(info[key]) + y0 if key != "Peak" else float(
            v[np.argmax(np.abs(v - y0))])
    return {k: float(val) for k, val in info.items()}


def atomic_write(path: str, write) -> None:
    """Call ``write(fh)`` on a temporary file beside ``path``, then rename it into place."""
    folder = os.path.dirname(os.path.abspath(path))
    os.makedirs(folder, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=folder, prefix=".tmp-", suffix=os.path.splitext(path)[1])
    try:
        with os.fdopen(fd, "wb") as fh:
            write(fh)
        os.chmod(tmp, default_mode())  # mkstemp makes 0600; a result file is an ordinary file
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def default_mode() -> int:
    """The mode ``open()`` would give a new file (0666 less the umask)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return 0o666 & ~mask


NPZ_MAGIC = b"PK"  # an .npz is a zip archive


def npz_problem(path: str) -> str | None:
    """Why ``path`` cannot be an .npz file (missing, a folder, not a zip archive), or None;
    checked before numpy reads it, so a foreign file never gets numpy's pickle hint."""
    try:
        with open(path, "rb") as fh:
            head = fh.read(4)
    except IsADirectoryError:
        return "is a folder, not an .npz file"
    except OSError as exc:
        return f"cannot read it ({exc.strerror})"
    if not head.startswith(NPZ_MAGIC):
        return "not an .npz file (not a zip archive)"
    return None

