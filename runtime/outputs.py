"""Output paths of a run: checked before simulating, locked while running, never lost after.

* :func:`check_writable` — before a run: the file can be created where the user asked
  (its folder exists or can be made, is a folder, and a probe file can be written there);
  else one line naming the path as the user gave it.
* :class:`OutputLock` — one writer per result file: a second run onto the same ``--out``
  refuses while the first holds ``.NAME.lock`` (``flock``: released when the process ends,
  however it ends).
* :func:`partial_path` — interrupted or failed runs write ``NAME.partial.npz``, never the
  final name.
* :func:`save_or_fallback` — if writing still fails after the run, the results go to a
  named fallback file (the working folder, else the temporary folder) and the caller says
  where.
"""

from __future__ import annotations

import fcntl
import os
import tempfile


class OutputError(ValueError):
    """An output path that cannot be used (one-line message naming the option and path)."""


def _reason(exc: OSError) -> str:
    return exc.strerror or type(exc).__name__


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
        os.close(fd)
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
        fh = open(self.lock_path, "a+")  # noqa: SIM115 - held until __exit__
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            holder = fh.read().strip() or "?"
            fh.close()
            raise OutputError(f"{self.option} {self.path}: another run (pid {holder}) is "
                              "writing this file; wait for it or choose another path") from None
        fh.seek(0)
        fh.truncate()
        fh.write(str(os.getpid()))
        fh.flush()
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


def fallback_path(path: str) -> str:
    """A new file for results that could not be written to ``path``: ``acsflow-NAME-PID``
    in the working folder if it is writable, else in the temporary folder."""
    stem, ext = os.path.splitext(os.path.basename(path) or "results.npz")
    name = f"acsflow-{stem}-{os.getpid()}{ext or '.npz'}"
    for folder in (os.getcwd(), tempfile.gettempdir()):
        if os.access(folder, os.W_OK | os.X_OK):
            return os.path.join(folder, name)
    return os.path.join(tempfile.gettempdir(), name)


def save_or_fallback(save, path: str) -> tuple[str, str | None]:
    """Call ``save(path)``; if it fails with an OSError, ``save`` a fallback file.

    Returns (the path written, the reason ``path`` failed or None). An OSError of the
    fallback too is raised (nowhere left to write)."""
    try:
        save(path)
        return path, None
    except OSError as exc:
        reason = _reason(exc)
    other = fallback_path(path)
    save(other)
    return other, reason
