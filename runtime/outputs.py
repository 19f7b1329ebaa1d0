"""Output paths of a run: checked before simulating, locked while running, never lost after.

* :func:`check_writable` — before a run: the file can be created where the user asked
  (its folder exists or can be made, is a folder, and a probe file can be written there);
  else one line naming the path as the user gave it.
* :class:`OutputLock` — one writer per result file: a second run onto the same ``--out``
  refuses while the first holds ``.NAME.lock`` (``flock``: released when the process ends,
  however it ends).
* :func:`partial_path` — interrupted or failed runs write ``NAME.partial.npz``, never the
  final name.
* :func:`refuse_inputs` — no output onto a file the run reads (the diagram, its
  subsystems, imported modules, model and curve files, a scenario file, the result read).
* :func:`save_or_fallback` — if writing still fails after the run (a full disk), the
  results go to a named fallback file (the working folder, else the temporary folder) and
  the caller says where; if nowhere can take them, the line says how many bytes they need.

Every file is written under a temporary name and renamed when complete
(``runtime/results.atomic_write``; the recording: ``runtime/streaming``), so a failed
write never leaves a truncated file under the user's name.
"""

from __future__ import annotations

import fcntl
import os
import tempfile


class OutputError(ValueError):
    """An output path that cannot be used (one-line message naming the option and path)."""


PROBE_BYTES = 4096  # written (and removed) by check_writable: a full disk fails here


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


def same_file(a: str, b: str) -> bool:
    """``a`` and ``b`` are one file (by resolved path, or by inode when both exist)."""
    try:
        if os.path.realpath(a) == os.path.realpath(b):
            return True
        return os.path.exists(a) and os.path.exists(b) and os.path.samefile(a, b)
    except OSError:
        return False


def refuse_inputs(path: str | None, option: str, reads) -> None:
    """OutputError when ``path`` is one of ``reads`` ((file, what) pairs: the files the
    command reads), before anything is written there."""
    if not path:
        return
    for file, what in reads:
        if file and same_file(path, file):
            raise OutputError(f"{option} {path}: is {what} this command reads; writing "
                              "there would destroy it (choose another path)")


def check_writable(path: str, option: str) -> None:
    """Raise OutputError unless a file can be written at ``path`` (nothing is left behind
    but the folders a run would make anyway)."""
    if not path:
        raise OutputError(f"{option}: empty path")
    if os.path.isdir(path):
        raise OutputError(f"{option} {path}: is a folder, not a file")
    folder = os.path.dirname(os.path.abspath(path))
    existing = folder
    while not os.path.exists(existing):
        existing = os.path.dirname(existing)
    if not os.path.isdir(existing):
        raise OutputError(f"{option} {path}: {existing} is a file, not a folder")
    longest = len(os.fsencode(os.path.basename(path))) + len(".partial") + len("..lock")
    try:
        limit = os.pathconf(existing, "PC_NAME_MAX")
    except (OSError, ValueError):
        limit = None  # no limit known: the probe below decides
    if limit is not None and longest > limit:
        raise OutputError(f"{option} {path}: file name too long")
    try:
        os.makedirs(folder, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".probe-")
        try:
            with os.fdopen(fd, "wb") as fh:
                fh.write(b"\0" * PROBE_BYTES)
                fh.flush()
                os.fsync(fh.fileno())
        finally:
            os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{option} {path}: cannot write there ({_reason(exc)})") from None


def partial_path(path: str) -> str:
    """``r.npz`` -> ``r.partial.npz`` (where an interrupted run's results go)."""
    stem, ext = os.path.splitext(path)
    return f"{stem}.partial{ext or '.npz'}"


def is_partial_name(path: str) -> bool:
    return os.path.splitext(path)[0].endswith(".partial")


class OutputLock:
    """Hold ``.NAME.lock`` beside ``path`` for the run; a second holder gets OutputError."""

    def __init__(self, path: str, option: str = "--out"):
        folder, name = os.path.split(os.path.abspath(path))
        self.lock_path = os.path.join(folder, f".{name}.lock")
        self.path, self.option, self.fh = path, option, None

    def __enter__(self) -> OutputLock:
        existed = os.path.lexists(self.lock_path)
        try:
            fh = open(self.lock_path, "a+")  # noqa: SIM115 - held until __exit__
        except OSError as exc:
            what = ("a folder is in the way" if os.path.isdir(self.lock_path)
                    else _reason(exc))
            raise OutputError(f"{self.option} {self.path}: cannot hold the lock file "
                              f"{self.lock_path} ({what})") from None
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            holder = fh.read().strip() or "?"
            fh.close()
            raise OutputError(f"{self.option} {self.path}: another run (pid {holder}) is "
                              "writing this file; wait for it or choose another path") from None
        try:
            fh.seek(0)
            fh.truncate()
            fh.write(str(os.getpid()))
            fh.flush()
        except OSError as exc:  # a full disk: no stale lock is left behind
            fh.close()
            if not existed:
                os.unlink(self.lock_path)
            raise OutputError(f"{self.option} {self.path}: cannot write there "
                              f"({_reason(exc)})") from None
        self.fh = fh
        return self

    def __exit__(self, *exc) -> None:
        if self.fh is not None:
            try:
                os.unlink(self.lock_path)
            except OSError:
                pass
            self.fh.close()
            self.fh = None


def fallback_paths(path: str) -> list[str]:
    """New files for results that could not be written to ``path``: ``acsflow-NAME-PID``
    in the working folder, then in the temporary folder (another file system, often)."""
    stem, ext = os.path.splitext(os.path.basename(path) or "results.npz")
    name = f"acsflow-{stem}-{os.getpid()}{ext or '.npz'}"
    folders = [os.getcwd(), tempfile.gettempdir()]
    return [os.path.join(f, name) for f in dict.fromkeys(folders)
            if os.access(f, os.W_OK | os.X_OK)
            and os.path.dirname(os.path.abspath(path)) != os.path.abspath(f)]


def save_or_fallback(save, path: str, size: int | None = None) -> tuple[str, str | None]:
    """Call ``save(path)``; if it fails with an OSError, ``save`` a fallback file.

    Returns (the path written, the reason ``path`` failed or None). When no fallback can
    be written either, OutputError names ``path``, the cause and the ``size`` (bytes)."""
    try:
        save(path)
        return path, None
    except OSError as exc:
        reason = _reason(exc)
    for other in fallback_paths(path):
        try:
            save(other)
            return other, reason
        except OSError:
            continue
    need = f"; they need about {size / 1e6:.3g} MB: free some space and run again" \
        if size else ""
    raise OutputError(f"cannot write {path} ({reason}) nor a fallback file in the working "
                      f"or the temporary folder: the results are lost{need}")
