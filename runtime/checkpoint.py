"""Checkpoint and resume: no work lost to Ctrl-C, SIGTERM or a failing block.

A checkpoint is an ``.npz`` (``allow_pickle=False``, written atomically) holding everything
a scheduler needs to go on from a consistent point of the run:

* the tick ``k`` reached (ticks ``< k`` are done; tick ``k``'s outputs are not computed);
* every state and every output (discrete outputs are held across ticks and chunks);
* every :class:`~acsflow.runtime.noise.NoiseStream`'s generators (PCG64 state integers),
  its drawn buffer and its position in that buffer;
* the logged rows so far, the failed-scenario flags and failure messages;
* a hash of the plan (diagram files, resolved parameters, seeds, duration, dt, logging)
  and of the backend, so that a checkpoint of another run is refused in one line.

Consistent points are tick boundaries for the interpreter and chunk boundaries for the
compiled backend. The run driver (runtime/driver.py) has the engine mark each with a
cheap snapshot (references for the interpreter, whose values are never changed in place;
copies of the carried arrays for the compiled loop, which writes into them); an interrupt
or an exception saves the last snapshot, so a tick (or chunk) in progress is simply run
again on resume. Since every scenario's noise comes from its own generators and the
compiled loop gives the same numbers however it is chunked, the resumed run's results are
bit for bit those of an uninterrupted run.
"""

from __future__ import annotations

import hashlib
import json
import os
import time as _time

import numpy as np

from acsflow.runtime.results import atomic_write

FORMAT = 1
MASK64 = (1 << 64) - 1


class CheckpointError(ValueError):
    """A checkpoint that cannot be used for this run (one-line message)."""


# ----- the plan's identity --------------------------------------------------------------
def plan_hash(plan, backend: str) -> str:
    """sha256 of what determines a run's numbers: diagram files, the resolved plan
    (parameters per scenario, initial states, seeds, rates, schedule, logging) and backend."""
    from acsflow.runtime.manifest import diagram_hashes

    d = plan.diagram
    files = getattr(d, "files", ()) or (d.file,)
    h = hashlib.sha256(diagram_hashes(files)["sha256"].encode())
    sim = d.simulation
    h.update(json.dumps({
        "format": FORMAT, "backend": backend, "name": d.name, "dt": plan.dt,
        "n_steps": plan.n_steps, "log_every": plan.log_every, "integrator": sim.integrator,
        "seeds": [int(s) for s in sim.seeds], "schedule": list(plan.schedule),
        "logged": [s.key for s in plan.logged],
    }, sort_keys=True).encode())
    for nd in plan.nodes:
        h.update(f"|{nd.path}|{nd.block.__module__}.{nd.block.__qualname__}|{nd.kind}|"
                 f"{nd.every}|{nd.noise}|{nd.inputs}".encode())
        for name in sorted(nd.arrays):
            a = np.ascontiguousarray(nd.arrays[name])
            h.update(f"{name}:{a.dtype.str}:{a.shape}".encode())
            h.update(a.tobytes())
        x0 = np.ascontiguousarray(nd.x0)
        h.update(f"x0:{x0.dtype.str}:{x0.shape}".encode())
        h.update(x0.tobytes())
    return h.hexdigest()


# ----- generator states as integers -----------------------------------------------------
def rng_to_array(states: list[dict]) -> np.ndarray:
    """PCG64 state dicts -> (B, 6) uint64: state hi/lo, inc hi/lo, has_uint32, uinteger."""
    rows = []
    for st in states:
        if st.get("bit_generator") != "PCG64":
            raise CheckpointError(f"cannot store a {st.get('bit_generator')} generator")
        s, inc = int(st["state"]["state"]), int(st["state"]["inc"])
        rows.append([s >> 64, s & MASK64, inc >> 64, inc & MASK64,
                     int(st["has_uint32"]), int(st["uinteger"])])
    return np.array(rows, dtype=np.uint64).reshape(len(rows), 6)


def rng_from_array(a: np.ndarray) -> list[dict]:
    out = []
    for row in np.asarray(a, dtype=np.uint64).tolist():
        s_hi, s_lo, i_hi, i_lo, has, uint = (int(v) for v in row)
        out.append({"bit_generator": "PCG64",
                    "state": {"state": (s_hi << 64) | s_lo, "inc": (i_hi << 64) | i_lo},
                    "has_uint32": has, "uinteger": uint})
    return out


def _noise_snapshot(streams: dict, prev: dict | None) -> dict:
    """{node: (buffer, generator states, pos)}. Through NoiseStream.draw() the generators
    only move when a new buffer is drawn, so with ``prev`` (the interpreter's previous
    snapshot) their states are read again only when the buffer changed."""
    out = {}
    for i, s in streams.items():
        p = prev.get(i) if prev else None
        gens = p[1] if p is not None and p[0] is s.buffer else [
            g.bit_generator.state for g in s.gens]
        out[i] = (s.buffer, gens, s.pos)
    return out


# ----- the checkpointer the schedulers use ----------------------------------------------
class Checkpointer:
    """Marks consistent points, writes checkpoints every ``every_s`` s of wall time and on
    :meth:`save_last`; :attr:`resume` is the loaded checkpoint to continue from, if any."""

    def __init__(self, plan, backend: str, path: str | None, every_s: float = 30.0,
                 resume: str | None = None):
        self.plan, self.backend, self.path = plan, backend, path
        self.every_s = float(every_s)
        self.hash = plan_hash(plan, backend)
        self.resume = load(resume, plan, backend, self.hash) if resume else None
        self.last: dict | None = None
        self.saved_at = _time.perf_counter()
        self.logs: dict | None = None
        self.meta: dict | None = None
        self.written = 0

    def attach(self, logs: dict, meta: dict) -> None:
        """The run's log arrays (rows below a snapshot's ``filled`` are final) and meta."""
        self.logs, self.meta = logs, meta

    # snapshots (cheap: called every tick by the interpreter, every chunk when compiled)
    def mark_interpreted(self, run, tick: int, filled: int, failed: np.ndarray) -> None:
        prev = self.last["noise"] if self.last else None
        arrays = {}
        for i, x in enumerate(run.xs):
            arrays[f"x{i}"] = x
        for i, outs in enumerate(run.outs):
            for j, y in enumerate(outs):
                arrays[f"o{i}_{j}"] = y
        self._mark(tick, filled, failed, arrays, _noise_snapshot(run.noise, prev))

    def mark_compiled(self, tick: int, filled: int, failed: np.ndarray, carried: dict,
                      streams: dict) -> None:
        # the compiled engine draws from the generators directly: read them every time
        self._mark(tick, filled, failed, {k: v.copy() for k, v in carried.items()},
                   _noise_snapshot(streams, None))

    def _mark(self, tick, filled, failed, arrays, noise) -> None:
        self.last = {"tick": tick, "filled": filled, "failed": failed.copy(),
                     "failures": len(self.meta.get("failures", ())), "arrays": arrays,
                     "noise": noise}  # one assignment: an interrupt never sees half of it
        if self.path and _time.perf_counter() - self.saved_at >= self.every_s:
            self.save_last()

    def save_last(self, reason: str = "periodic") -> str | None:
        """Write the last snapshot (atomically); the path, or None if there is none."""
        snap = self.last
        if snap is None or not self.path:
            return None
        filled = snap["filled"]
        info = {"format": FORMAT, "hash": self.hash, "backend": self.backend,
                "diagram": self.plan.diagram.name, "tick": snap["tick"],
                "n_steps": self.plan.n_steps, "time_s": snap["tick"] * self.plan.dt,
                "filled": filled, "failures": list(self.meta.get("failures", ()))[
                    :snap["failures"]], "reason": reason,
                "pos": {str(i): int(v[2]) for i, v in snap["noise"].items()}}
        arrays = {"_info": np.array(json.dumps(info)), "failed": snap["failed"]}
        for k, v in snap["arrays"].items():
            arrays[f"a_{k}"] = np.asarray(v)
        for i, (buffer, gens, _) in snap["noise"].items():
            arrays[f"rng_{i}"] = rng_to_array(gens)
            arrays[f"buf_{i}"] = np.asarray(buffer)
        for j, s in enumerate(self.plan.logged):
            arrays[f"log_{j}"] = self.logs[s.key][:filled]
        self.saved_at = _time.perf_counter()
        try:
            atomic_write(self.path, lambda fh: np.savez(fh, **arrays))
        except OSError as exc:  # a full disk must not stop the run: say so at its end
            self.meta["checkpoint_failed"] = exc.strerror or type(exc).__name__
            return None
        self.written += 1
        self.meta["checkpoint"] = {"path": self.path, "tick": snap["tick"],
                                   "time_s": info["time_s"]}
        return self.path

    # resuming
    def restore_common(self, logs: dict, failed: np.ndarray, meta: dict, streams: dict) -> tuple:
        """Put back logs, failures and noise streams; (tick, filled, arrays by name)."""
        ck = self.resume
        info = ck["info"]
        filled = int(info["filled"])
        for j, s in enumerate(self.plan.logged):
            logs[s.key][:filled] = ck[f"log_{j}"]
        failed[:] = ck["failed"]
        if info["failures"]:
            meta["failures"] = list(info["failures"])
        for i, s in streams.items():
            for g, st in zip(s.gens, rng_from_array(ck[f"rng_{i}"]), strict=True):
                g.bit_generator.state = st
            s.buffer = np.array(ck[f"buf_{i}"])
            s.pos = int(info["pos"][str(i)])
        meta["resumed_from_s"] = float(info["time_s"])
        arrays = {k[2:]: v for k, v in ck.items() if k.startswith("a_")}
        return int(info["tick"]), filled, arrays

    def restore_interpreted(self, run, logs, failed, meta) -> tuple[int, int]:
        tick, filled, arrays = self.restore_common(logs, failed, meta, run.noise)
        run.xs = [arrays[f"x{i}"] for i in range(len(run.xs))]
        run.outs = [[arrays[f"o{i}_{j}"] for j in range(len(outs))]
                    for i, outs in enumerate(run.outs)]
        return tick, filled

    def restore_compiled(self, carried, streams, logs, failed, meta) -> tuple[int, int]:
        tick, filled, arrays = self.restore_common(logs, failed, meta, streams)
        for k in carried:
            if k in arrays:
                carried[k][...] = arrays[k]
        return tick, filled


def session(plan, backend: str, options) -> Checkpointer | None:
    """The run's Checkpointer from RunOptions (``checkpoint``, ``checkpoint_every_s``,
    ``resume``), or None when neither is asked for."""
    path, resume = getattr(options, "checkpoint", None), getattr(options, "resume", None)
    if not path and not resume:
        return None
    return Checkpointer(plan, backend, path or resume, getattr(options, "checkpoint_every_s",
                                                                30.0), resume)


def load(path: str, plan, backend: str, expected: str | None = None) -> dict:
    """A checkpoint's arrays and ``info``; CheckpointError unless it belongs to this run."""
    if not os.path.isfile(path):
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        with np.load(path, allow_pickle=False) as data:
            ck = {k: data[k] for k in data.files}
        info = json.loads(str(ck.pop("_info")))
    except Exception as exc:  # noqa: BLE001 - any unreadable file: one line
        raise CheckpointError(f"{path}: not a checkpoint file "
                              f"({' '.join(str(exc).split()) or type(exc).__name__})") from None
    if info.get("format") != FORMAT:
        raise CheckpointError(f"{path}: checkpoint format {info.get('format')!r}, "
                              f"expected {FORMAT}")
    expected = expected or plan_hash(plan, backend)
    if info.get("hash") != expected:
        if info.get("backend") != backend:
            raise CheckpointError(
                f"{path}: checkpoint made with the {info.get('backend')} backend, this run "
                f"uses the {backend} backend; refusing to resume from it")
        raise CheckpointError(
            f"{path}: checkpoint of another run (diagram {info.get('diagram')!r}; the "
            f"diagram, overrides or duration differ); refusing to resume "
            f"{plan.diagram.name!r} from it")
    ck["info"] = info
    return ck
