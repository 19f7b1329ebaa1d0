"""Simulation results: logged signals with time and units, batch axis kept; npz files;
step-response metrics of a logged signal (python-control ``step_info``)."""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from typing import Any, NamedTuple

import numpy as np

MANIFEST_KEY = "_manifest"
FORMAT = 2
"""The .npz layout written: 1 had a ``time`` array; 2 keeps an evenly spaced time axis as
``time_axis`` (start, step, count) in the manifest instead (``time`` only when uneven)."""


class TimeAxis(NamedTuple):
    """Evenly spaced sample times ``start + step * k`` for ``k < count`` (s): what a run
    logs, kept as three numbers; the array is made only when a reader asks for it."""

    start: float
    step: float
    count: int

    def values(self, first: int = 0, stop: int | None = None) -> np.ndarray:
        """The times of samples ``first`` .. ``stop - 1`` (default all): the same values as
        the whole array's slice (k * step for each integer k, exact)."""
        stop = self.count if stop is None else min(stop, self.count)
        t = np.arange(first, stop) * self.step
        return t + self.start if self.start else t


class Results:
    """``time`` (T,) in s; ``signals[key]`` (T, B, *shape); ``units[key]``; ``meta`` dict.

    ``time`` may be given as a :class:`TimeAxis` (``axis``): the array is made on first
    access; ``samples`` is T without making it."""

    def __init__(self, time, signals: dict[str, np.ndarray], units: dict[str, str | None],
                 meta: dict[str, Any] | None = None):
        self.time = time
        self.signals, self.units = signals, units
        self.meta = {} if meta is None else meta

    @property
    def time(self) -> np.ndarray:
        if self._time is None:
            self._time = self.axis.values()
        return self._time

    @time.setter
    def time(self, value) -> None:
        self.axis = value if isinstance(value, TimeAxis) else None
        self._time = None if self.axis is not None else value

    @property
    def samples(self) -> int:
        """T, the number of log rows."""
        return self.axis.count if self.axis is not None else len(self._time)

    @property
    def timeline(self):
        """The time as given: a TimeAxis, or the array."""
        return self.axis if self.axis is not None else self._time

    def times(self, start: int, stop: int) -> np.ndarray:
        """``time[start:stop]`` (the same values) without making the whole array."""
        if self.axis is None or self._time is not None:
            return self.time[start:stop]
        return self.axis.values(start, stop)

    def head(self, rows: int) -> None:
        """Keep the first ``rows`` log rows (in place): what a stopped run computed."""
        rows = min(max(rows, 0), self.samples)
        if self.axis is not None:
            self.time = self.axis._replace(count=rows)
        else:
            self.time = self._time[:rows]
        for key in self.signals:
            self.signals[key] = self.signals[key][:rows]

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
        return Results(self.timeline, {k: v[:, b : b + 1] for k, v in self.signals.items()},
                       dict(self.units), dict(self.meta))

    def save(self, path: str, compress: bool = False) -> None:
        """Write an .npz atomically: each signal ``block.port``, and the manifest (JSON:
        format, units, metadata, the time axis) under ``_manifest``; ``time`` as an array
        only when it is not a :class:`TimeAxis`. Uncompressed by default (zlib measured 5 s
        for a 16-MB every-step log that the simulation wrote in 0.3 s), each array written
        from its memory without a copy (``np.load`` reads both)."""
        manifest = {"format": FORMAT, "units": self.units, "meta": self.meta}
        arrays = dict(self.signals)
        if self.axis is not None:
            manifest["time_axis"] = list(self.axis)
        else:
            arrays = {"time": self.time, **arrays}
        arrays[MANIFEST_KEY] = np.array(json.dumps(manifest, default=str))
        if compress:
            atomic_write(path, lambda fh: np.savez_compressed(fh, **arrays))
        else:
            atomic_write(path, lambda fh: write_npz(fh, arrays))

    @classmethod
    def load(cls, path: str) -> Results:
        with np.load(path, allow_pickle=False) as data:
            manifest = json.loads(str(data[MANIFEST_KEY])) if MANIFEST_KEY in data else {}
            signals = {k: data[k] for k in data.files if k not in ("time", MANIFEST_KEY)}
            axis = manifest.get("time_axis")
            time = data["time"] if axis is None else TimeAxis(float(axis[0]),
                                                              float(axis[1]), int(axis[2]))
            return cls(time, signals, manifest.get("units", {}), manifest.get("meta", {}))


def write_npz(fh, arrays: dict[str, np.ndarray]) -> None:
    """``np.savez(fh, **arrays)``, the same file, but a C-ordered array goes from its memory
    to the file in one write (numpy copies it in 16-MB pieces first)."""
    with zipfile.ZipFile(fh, "w", zipfile.ZIP_STORED, allowZip64=True) as zf:
        for name, value in arrays.items():
            arr = np.asanyarray(value)
            with zf.open(name + ".npy", "w", force_zip64=True) as member:
                if arr.ndim and arr.flags.c_contiguous and arr.dtype.isnative \
                        and arr.dtype.kind in "biufc":
                    np.lib.format.write_array_header_1_0(
                        member, np.lib.format.header_data_from_array_1_0(arr))
                    member.write(arr)
                else:
                    np.lib.format.write_array(member, arr, allow_pickle=False)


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

