"""`acsflow view`: the Rerun web viewer on 127.0.0.1, stopped with all its children.

The ``rerun`` script of the venv is a Python wrapper that starts the viewer binary as a
child. It runs here in its own process group (its own session), bound to the loopback
address only (``--bind 127.0.0.1``; ``rr.serve_web_viewer()`` would bind 0.0.0.0). On
Ctrl-C, SIGTERM or ``timeout_s`` the whole group is stopped: SIGTERM, then SIGKILL for
whatever is left after a grace period, children that left the group included.
"""

from __future__ import annotations

import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections import deque
from threading import Thread
from urllib.parse import quote

HOST = "127.0.0.1"
START_TIMEOUT_S = 30.0
GRACE_S = 3.0


class ViewerError(Exception):
    """The viewer could not be started (one line for the CLI)."""


def rerun_executable() -> str | None:
    here = os.path.join(os.path.dirname(sys.executable), "rerun")
    if os.path.isfile(here) and os.access(here, os.X_OK):
        return here
    return shutil.which("rerun")


def _listening(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex((HOST, port)) == 0


def _descendants(pid: int) -> list[int]:
    """PIDs of every process below ``pid`` (from /proc; psutil when /proc is absent)."""
    children: dict[int, list[int]] = {}
    try:
        for entry in os.listdir("/proc"):
            if not entry.isdigit():
                continue
            try:
                with open(f"/proc/{entry}/stat", "rb") as fh:
                    stat = fh.read().decode(errors="replace")
            except OSError:
                continue
            ppid = int(stat.rpartition(")")[2].split()[1])
            children.setdefault(ppid, []).append(int(entry))
    except OSError:
        try:
            import psutil

            return [p.pid for p in psutil.Process(pid).children(recursive=True)]
        except Exception:  # noqa: BLE001 - best effort only
            return []
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat", "rb") as fh:
            return fh.read().rpartition(b")")[2].split()[0] != b"Z"
    except OSError:
        return False


def stop(proc: subprocess.Popen) -> None:
    """Stop ``proc``, its process group and every descendant; reap ``proc``."""
    pids = [proc.pid, *_descendants(proc.pid)]
    for sig, wait in ((signal.SIGTERM, GRACE_S), (signal.SIGKILL, GRACE_S)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            pass
        for pid in pids:  # children that made their own group
            try:
                os.kill(pid, sig)
            except ProcessLookupError:
                pass
        deadline = time.monotonic() + wait
        while time.monotonic() < deadline:
            proc.poll()
            if not any(_alive(p) for p in pids):
                break
            time.sleep(0.05)
        else:
            continue
        break
    try:
        proc.wait(timeout=GRACE_S)
    except subprocess.TimeoutExpired:
        pass


def serve(file: str | None, web_port: int = 9090, grpc_port: int = 9876,
          timeout_s: float | None = None) -> int:
    """Serve the web viewer until Ctrl-C/SIGTERM (or ``timeout_s``); 0 on a normal stop."""
    if file is not None and not os.path.isfile(file):
        raise ViewerError(f"{file}: no such recording")
    exe = rerun_executable()
    if exe is None:
        raise ViewerError("the rerun viewer is not installed (pip install rerun-sdk)")
    for port in (web_port, grpc_port):
        if not 0 < port < 65536:
            raise ViewerError(f"port {port} is not between 1 and 65535")
        if _listening(port):
            raise ViewerError(f"port {port} on {HOST} is already in use")
    argv = [exe, "--serve-web", "--bind", HOST, "--web-viewer-port", str(web_port),
            "--port", str(grpc_port)]
    if file is not None:
        argv.append(os.path.abspath(file))
    proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, start_new_session=True)
    tail: deque[str] = deque(maxlen=20)

    def drain():  # keep the pipe flowing; remember the last lines for an error message
        for raw in proc.stdout:
            tail.append(raw.decode(errors="replace").rstrip())

    Thread(target=drain, daemon=True).start()
    try:
        started = time.monotonic()
        while not _listening(web_port):
            if proc.poll() is not None:
                time.sleep(0.2)
                last = next((ln for ln in reversed(tail) if ln.strip()), "no output")
                raise ViewerError(f"the rerun viewer exited at start (code {proc.returncode}):"
                                  f" {' '.join(last.split())[:200]}")
            if time.monotonic() - started > START_TIMEOUT_S:
                raise ViewerError(f"the rerun viewer did not listen on {HOST}:{web_port} "
                                  f"within {START_TIMEOUT_S:g} s")
            time.sleep(0.1)
        connect = f"rerun+http://{HOST}:{grpc_port}/proxy"
        print(f"viewer: http://{HOST}:{web_port}/?url={quote(connect, safe='')}")
        print(f"stream to it with: acsflow run DIAGRAM --rerun-connect {connect}")
        print("Ctrl-C stops the viewer", flush=True)
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while proc.poll() is None:
            if deadline is not None and time.monotonic() >= deadline:
                break
            time.sleep(0.1)
        if proc.returncode not in (None, 0):
            last = next((ln for ln in reversed(tail) if ln.strip()), "no output")
            raise ViewerError(f"the rerun viewer stopped (code {proc.returncode}): "
                              f"{' '.join(last.split())[:200]}")
        return 0
    except KeyboardInterrupt:
        print("viewer stopped", flush=True)
        return 0
    finally:
        stop(proc)
