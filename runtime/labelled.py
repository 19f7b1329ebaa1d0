"""Labelled results: scenario labels from the swept parameters, a text summary
(``acsflow info``) and exports to xarray, NetCDF and CSV.

A :class:`Result` is a :class:`~acsflow.runtime.results.Results` that knows its scenarios:
``meta['scenarios']`` holds, per scenario, the values of the swept (``--batch``/``--grid``)
parameters, written by the CLI and the Python API. Signals are (time, scenario, *shape);
``to_xarray`` names those dims ``time``, ``scenario`` and ``component`` (``component_<n>``
when vector signals of different lengths meet), with one coordinate per swept parameter
along ``scenario``.
"""

from __future__ import annotations

import csv
import json
import math
from typing import Any

import numpy as np

from acsflow.runtime.results import Results, atomic_write


def _text(value) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return repr(value)
    if isinstance(value, str | int | float):
        return str(value)
    return json.dumps(value, separators=(",", ":"))


class Result(Results):
    """Results with scenario labels, exports and a summary (see the module docstring)."""

    @classmethod
    def of(cls, results: Results) -> Result:
        return cls(results.timeline, results.signals, results.units, results.meta)

    @classmethod
    def load(cls, path: str) -> Result:
        return cls.of(Results.load(path))

    @property
    def batch(self) -> int:
        first = next(iter(self.signals.values()), None)
        return 1 if first is None else first.shape[1]

    @property
    def manifest(self) -> dict:
        return self.meta.get("manifest") or {}

    @property
    def scenarios(self) -> list[dict[str, Any]]:
        """Per scenario, the values of the swept parameters ({} when nothing was swept)."""
        found = self.meta.get("scenarios")
        if isinstance(found, list) and len(found) == self.batch:
            return [dict(s) for s in found]
        return [{} for _ in range(self.batch)]

    def labels(self) -> list[str]:
        """``setpoint_deg=2.5 seed=1`` per scenario (``s<b>`` when nothing tells them
        apart); unique."""
        out = [" ".join(f"{k}={_text(v)}" for k, v in s.items()) for s in self.scenarios]
        if len(set(out)) < len(out) or not all(out):
            out = [f"s{b}" + (f" {t}" if t else "") for b, t in enumerate(out)]
        return out

    def select(self, picks) -> list[int]:
        """Scenario indices for ``picks``: integers, or ``key=value`` matching the swept
        values (YAML values: ``setpoint_deg=2.5``); all scenarios for none."""
        if not picks:
            return list(range(self.batch))
        from acsflow.runtime.yamlfile import load_value

        out = []
        for pick in picks:
            text = str(pick)
            if text.lstrip("-").isdigit():
                b = int(text)
                if not 0 <= b < self.batch:
                    raise ValueError(f"--scenario {text}: there are {self.batch} scenarios "
                                     f"(0-{self.batch - 1})")
                out.append(b)
                continue
            key, eq, value = text.partition("=")
            if not eq:
                raise ValueError(f"--scenario {text!r}: expected an index or key=value")
            want = load_value(value)
            hits = [b for b, s in enumerate(self.scenarios)
                    if key in s and (s[key] == want or _text(s[key]) == _text(want))]
            if not hits:
                keys = sorted({k for s in self.scenarios for k in s})
                raise ValueError(f"--scenario {text!r}: no scenario has it (swept: "
                                 f"{', '.join(keys) or 'nothing'})")
            out += [b for b in hits if b not in out]
        return out

    def signal_names(self, patterns) -> list[str]:
        """The signal keys ``patterns`` name: a key, or a glob (``wheel.*``)."""
        import fnmatch

        out = []
        for pat in patterns:
            hits = [k for k in self.signals if k == pat] or fnmatch.filter(self.signals, pat)
            if not hits:
                from acsflow.runtime.params import suggest

                raise ValueError(f"no signal {pat!r}{suggest(pat, self.signals)} "
                                 f"(it has: {', '.join(self.signals)})")
            out += [k for k in hits if k not in out]
        return out

    def plot(self, *signals, scenarios=None, out: str | None = None, time: str | None = None,
             **kw):
        """A matplotlib figure of ``signals`` (runtime/plots.py: ``overlay``, ``start_s``,
        ``end_s``); written to ``out``."""
        from acsflow.runtime.plots import plot

        return plot(self, signals, scenarios, out=out, time=time, **kw)

    # ----- exports -----
    def to_xarray(self):
        """An ``xarray.Dataset``: one variable per signal, dims time x scenario
        [x component], units in ``attrs['units']``, swept parameters as coordinates."""
        import xarray as xr

        lengths: dict[int, set[int]] = {}
        for v in self.signals.values():
            for axis, n in enumerate(v.shape[2:]):
                lengths.setdefault(axis, set()).add(n)
        data = {}
        for key, v in self.signals.items():
            dims = ["time", "scenario"]
            for axis, n in enumerate(v.shape[2:]):
                name = "component" + (str(axis + 1) if axis else "")
                dims.append(name if len(lengths[axis]) == 1 else f"{name}_{n}")
            data[key] = xr.Variable(dims, v, attrs={"units": self.units.get(key) or ""})
        coords: dict[str, Any] = {"time": ("time", self.time, {"units": "s"}),
                                  "scenario": np.arange(self.batch),
                                  "label": ("scenario", np.array(self.labels()))}
        for key in dict.fromkeys(k for s in self.scenarios for k in s):
            values = [s.get(key) for s in self.scenarios]
            if all(isinstance(x, int | float) and not isinstance(x, bool) for x in values):
                coords[key] = ("scenario", np.array(values, dtype=float))
            else:
                coords[key] = ("scenario", np.array([_text(x) for x in values]))
        manifest = self.manifest
        attrs = {"diagram": str((manifest.get("diagram") or {}).get("name", "")),
                 "manifest": json.dumps(manifest, default=str)}
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def to_netcdf(self, path: str) -> None:
        """NetCDF 3 through scipy (no netCDF4 needed). NetCDF names allow no ``/``: a
        signal ``wheel/rotor.speed`` is stored as ``wheel__rotor.speed``, its key kept in
        the variable's ``signal`` attribute."""
        ds = self.to_xarray()
        names = {k: k.replace("/", "__") for k in list(ds.data_vars) + list(ds.coords)}
        for old in names:
            ds[old].attrs["signal"] = old
        ds = ds.rename({k: v for k, v in names.items() if k != v})
        atomic_write(path, lambda fh: fh.write(ds.to_netcdf(None, engine="scipy")))

    def columns(self) -> tuple[list[str], np.ndarray]:
        """Wide table: ``time [s]`` then one column per signal, scenario and component,
        named ``key [unit] {label}`` (``key[i]`` for components)."""
        labels = self.labels()
        names, cols = ["time [s]"], [self.time]
        for key, v in self.signals.items():
            unit = self.units.get(key)
            flat = v.reshape(v.shape[0], v.shape[1], -1)
            for b in range(v.shape[1]):
                for c in range(flat.shape[2]):
                    part = "" if flat.shape[2] == 1 and v.ndim == 2 else f"[{c}]"
                    names.append(f"{key}{part}" + (f" [{unit}]" if unit else "")
                                 + (f" {{{labels[b]}}}" if self.batch > 1 else ""))
                    cols.append(flat[:, b, c])
        return names, np.column_stack(cols)

    def to_csv(self, path: str) -> None:
        names, table = self.columns()

        def write(fh):
            import io

            text = io.StringIO()
            w = csv.writer(text, lineterminator="\n")
            w.writerow(names)
            w.writerows([[repr(float(x)) for x in row] for row in table])
            fh.write(text.getvalue().encode())

        atomic_write(path, write)

    # ----- summary -----
    def summary(self, name: str = "") -> str:
        """Signals (units, shapes), scenarios and the manifest, for ``acsflow info``."""
        m = self.manifest
        d = m.get("diagram") or {}
        run = m.get("run") or {}
        n = len(self.time)
        step = float(np.median(np.diff(self.time))) if n > 1 else 0.0
        head = f"{name}: " if name else ""
        lines = [f"{head}diagram {d.get('name', '?')} ({d.get('file', '?')}), {n} samples "
                 f"t = {self.time[0]:g}-{self.time[-1]:g} s"
                 + (f" every {step:g} s" if n > 1 else "") + f", {self.batch} scenario(s)"]
        lines.append("signals:")
        width = max((len(k) for k in self.signals), default=0)
        uw = max((len(self.units.get(k) or "any") for k in self.signals), default=0) + 2
        for key, v in self.signals.items():
            shape = "scalar" if v.ndim == 2 else "x".join(map(str, v.shape[2:]))
            finite = np.isfinite(v)
            rng = (f"{np.min(v[finite]):.4g} .. {np.max(v[finite]):.4g}" if finite.any()
                   else "no finite value")
            unit = f"[{self.units.get(key) or 'any'}]"
            lines.append(f"  {key:<{width}s}  {unit:<{uw}s}  {shape:<7s} {rng}")
        lines.append("scenarios:")
        seeds = m.get("seeds") or []
        for b, label in enumerate(self.labels()):
            seed = f"  seed {seeds[b]}" if b < len(seeds) else ""
            lines.append(f"  {b:3d}  {label}{seed}")
        if m:
            git = m.get("git") or {}
            pk = m.get("packages") or {}
            over = m.get("overrides") or {}
            lines.append("manifest:")
            lines.append(f"  run: backend {run.get('backend')}, dt {run.get('dt')} s, "
                         f"{run.get('n_steps')} steps, {run.get('integrator')}")
            if over.get("set") or over.get("batch"):
                lines.append("  overrides: " + " ".join(
                    [f"--set {x}" for x in over.get("set") or []]
                    + [f"--batch {x}" for x in over.get("batch") or []]))
            files = (d.get("files") or {})
            lines.append(f"  diagram files: {len(files)}, sha256 {str(d.get('sha256'))[:12]}")
            if git:
                lines.append(f"  git {str(git.get('revision'))[:10]}"
                             + (" (dirty)" if git.get("dirty") else ""))
            lines.append("  packages: " + ", ".join(f"{k} {v}" for k, v in pk.items() if v))
            lines.append("  command: " + " ".join(m.get("command") or []))
        meta = {k: v for k, v in self.meta.items()
                if k in ("backend", "wall_time_s", "compile_time_s", "interrupted")}
        if meta:
            lines.append("  " + ", ".join(
                f"{k} {v:.3g}" if isinstance(v, float) and math.isfinite(v) else f"{k} {v}"
                for k, v in meta.items()))
        return "\n".join(lines)
