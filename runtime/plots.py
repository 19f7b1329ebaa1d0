"""Figures of results (matplotlib, Agg): one axes per signal, one line per scenario and
component, labelled with the swept parameters; time in s, min or h."""

from __future__ import annotations

from acsflow.runtime.labelled import Result, time_unit
from acsflow.runtime.results import atomic_write


def plot(result: Result, signals, scenarios=None, out: str | None = None,
         time: str | None = None, title: str | None = None):
    """Plot ``signals`` (keys or globs) for ``scenarios`` (indices or ``key=value``; all by
    default) and write ``out`` (PNG, SVG or PDF) when given; returns the figure."""
    import matplotlib

    if out is not None:
        matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keys = result.signal_names(list(signals))
    picks = result.select(scenarios)
    unit, scale = time_unit(result.time, time)
    labels = result.labels()
    fig, axes = plt.subplots(len(keys), 1, sharex=True, squeeze=False,
                             figsize=(8, 1.2 + 2.2 * len(keys)))
    for ax, key in zip(axes[:, 0], keys, strict=True):
        v = result.signals[key]
        flat = v.reshape(v.shape[0], v.shape[1], -1)
        for b in picks:
            for c in range(flat.shape[2]):
                name = labels[b] if result.batch > 1 else key
                if flat.shape[2] > 1:
                    name += f" [{c}]"
                ax.plot(result.time / scale, flat[:, b, c], lw=1.0, label=name)
        ax.set_ylabel(f"{key}\n[{result.units.get(key) or 'any'}]", fontsize=8)
        ax.grid(alpha=0.3)
        if len(picks) * flat.shape[2] > 1:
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
