"""One detector's filtered residual on a matplotlib axes, readable over five decades.

The band of a healthy wheel is a few µN·m wide, a fault's residual 100-10,000 µN·m: the
residual is drawn in µN·m on a symmetric-log scale, linear within ±``linthresh`` (the power
of ten above 4x the band's half-width, recording.linthresh) and logarithmic beyond, over
the recordings' range (recording.residual_range), with ticks only
at 0 and ±10^k from ``linthresh`` up, labelled as plain numbers (no ``10^-6`` stacked
over ``0``). The band, the fault flag (shaded) and the applied fault (a bar at the bottom)
sit on the same axes.
"""

from __future__ import annotations

import numpy as np

from acsflow.fdi.reports.recording import MICRO, linthresh, residual_range


def symlog_ticks(lin: float, top: float) -> list[float]:
    """0 and ±10^k for lin <= 10^k <= top (µN·m)."""
    ks = np.arange(np.log10(lin), np.floor(np.log10(max(top, lin))) + 1)
    pos = [float(10.0 ** k) for k in ks]
    return sorted([-p for p in pos] + [0.0] + pos)


def draw(ax, t_min, view, b: int, applied, label: str) -> None:
    """``view`` (fdi/decision/views.AxisView) of scenario ``b`` on ``ax``; ``applied``:
    (T,) bool, a fault acts on the wheel."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    filt, up, lo = (MICRO * np.asarray(x[b], float) for x in (view.filtered, view.upper,
                                                               view.lower))
    ax.plot(t_min, filt, lw=0.8, label=f"{label}: filtered residual")
    ax.plot(t_min, up, "r--", lw=0.6, label="thresholds")
    ax.plot(t_min, lo, "r--", lw=0.6)
    flag = view.flag[b]
    if flag.any():
        ax.fill_between(t_min, 0, 1, where=flag, transform=ax.get_xaxis_transform(),
                        color="orange", alpha=0.25, label="fault flag")
    if np.any(applied):
        ax.fill_between(t_min, 0, 0.06, where=applied, transform=ax.get_xaxis_transform(),
                        color="k", alpha=0.5, label="fault applied")
    lin = linthresh(up, lo)
    top = residual_range(filt, up, lo)[1]
    ax.set_yscale("symlog", linthresh=lin, linscale=0.6)
    ax.set_ylim(-top, top)
    ax.yaxis.set_major_locator(FixedLocator(symlog_ticks(lin, top)))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_major_formatter(FuncFormatter(lambda y, _: f"{y:,.0f}" if abs(y) >= 1
                                               else f"{y:g}"))
    ax.set_ylabel("residual (µN·m)")
