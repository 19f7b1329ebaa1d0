"""Figures of results (matplotlib, Agg): one axes per signal (or all on one, overlaid),
one line per scenario and component, labelled with the swept parameters; time in s, min
or h; a time window."""

from __future__ import annotations

import numpy as np

from acsflow.runtime.results import atomic_write, window

TIME_UNITS = {"s": 1.0, "min": 60.0, "h": 3600.0}


def time_unit(time: np.ndarray, unit: str | None = None) -> tuple[str, float]:
    """The unit to show ``time`` (s) in, and its length in s: s up to 10 min, min up to
    10 h, h beyond (or ``unit``: s, min or h)."""
    if unit is None:
        span = float(time[-1] - time[0]) if len(time) else 0.0
        unit = "s" if span <= 600 else "min" if span <= 36000 else "h"
    if unit not in TIME_UNITS:
        raise ValueError(f"time unit must be one of {', '.join(TIME_UNITS)}, got {unit!r}")
    return unit, TIME_UNITS[unit]


def plot(result, signals, scenarios=None, out: str | None = None,
         time: str | None = None, title: str | None = None, overlay: bool = False,
         start_s: float | None = None, end_s: float | None = None):
    """Plot ``signals`` (keys or globs) of ``result`` (a runtime/labelled.py ``Result``) for
    ``scenarios`` (indices or ``key=value``; all by default) and write ``out`` (PNG, SVG or
    PDF) when given; returns the figure. One axes per signal, or all on one (``overlay``:
    each line named by its signal and unit); only the samples within [start_s, end_s] s."""
    import matplotlib

    if out is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = result.signal_names(list(signals))
    picks = result.select(scenarios)
    keep = window(result.time, start_s, end_s)
    t = result.time[keep]
    unit, scale = time_unit(t, time)
    labels = result.labels()
    rows = 1 if overlay else len(keys)
    fig, axes = plt.subplots(rows, 1, sharex=True, squeeze=False,
                             figsize=(8, 1.2 + 2.2 * rows + (1.0 if overlay else 0.0)))
    lines = {ax: 0 for ax in axes[:, 0]}
    for n, key in enumerate(keys):
        ax = axes[0 if overlay else n, 0]
        v = result.signals[key][keep]
        flat = v.reshape(v.shape[0], v.shape[1], -1)
        key_unit = f"{key} [{result.units.get(key) or 'any'}]"
        for b in picks:
            for c in range(flat.shape[2]):
                name = (key_unit if overlay else key) if result.batch == 1 else (
                    f"{key_unit} {labels[b]}" if overlay else labels[b])
                if flat.shape[2] > 1:
                    name += f" [{c}]"
                ax.plot(t / scale, flat[:, b, c], lw=1.0, label=name)
                lines[ax] += 1
        if not overlay:
            ax.set_ylabel(f"{key}\n[{result.units.get(key) or 'any'}]", fontsize=8)
    if overlay:
        units = list(dict.fromkeys(result.units.get(k) or "any" for k in keys))
        axes[0, 0].set_ylabel(f"[{', '.join(units)}]", fontsize=8)
    for ax, count in lines.items():
        ax.grid(alpha=0.3)
        if count > 1:
            ax.legend(fontsize=7, loc="best")
    axes[-1, 0].set_xlabel(f"time [{unit}]")
    diagram = (result.manifest.get("diagram") or {}).get("name")
    fig.suptitle(title or diagram or "", fontsize=10)
    fig.tight_layout()
    if out is not None:
        fmt = out.rsplit(".", 1)[-1].lower() if "." in out else "png"
        atomic_write(out, lambda fh: fig.savefig(fh, format=fmt, dpi=110))
        plt.close(fig)
    return fig
