"""`acsflow view`: the Rerun web viewer bound to 127.0.0.1 only, no child left after it."""

from __future__ import annotations

import socket
import subprocess
import sys
import time

import pytest

from acsflow.cli import main
from acsflow.runtime.viewer import _alive, _descendants, rerun_executable

pytestmark = pytest.mark.skipif(rerun_executable() is None, reason="rerun CLI not installed")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listeners(port: int) -> set[str]:
    """Local addresses in LISTEN state on ``port`` (from /proc/net/tcp and tcp6)."""
    found = set()
    for table in ("/proc/net/tcp", "/proc/net/tcp6"):
        try:
            rows = open(table).read().splitlines()[1:]
        except OSError:
            continue
        for row in rows:
            local, state = row.split()[1], row.split()[3]
            addr, _, hexport = local.partition(":")
            if state == "0A" and int(hexport, 16) == port:
                if len(addr) == 8:
                    found.add(socket.inet_ntoa(bytes.fromhex(addr)[::-1]))
                else:
                    found.add(addr)  # any IPv6 listener is a failure
    return found


def test_view_binds_loopback_and_leaves_no_child(tmp_path):
    web, grpc = free_port(), free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "acsflow", "view", "--timeout-s", "3", "--web-port", str(web),
         "--grpc-port", str(grpc)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(tmp_path))
    try:
        first = proc.stdout.readline()  # printed once the viewer listens
        assert first.startswith(f"viewer: http://127.0.0.1:{web}/"), (first, proc.stderr.read())
        assert listeners(web) == {"127.0.0.1"}
        assert listeners(grpc) == {"127.0.0.1"}
        children = _descendants(proc.pid)
        assert children  # the rerun wrapper and its viewer process
        out, err = proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, err
    time.sleep(0.2)
    assert [p for p in children if _alive(p)] == []
    assert listeners(web) == set() and listeners(grpc) == set()


def test_view_stops_on_sigterm(tmp_path):
    import signal

    web, grpc = free_port(), free_port()
    proc = subprocess.Popen(
        [sys.executable, "-m", "acsflow", "view", "--web-port", str(web),
         "--grpc-port", str(grpc)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=str(tmp_path))
    try:
        assert proc.stdout.readline().startswith("viewer: ")
        children = _descendants(proc.pid)
        proc.send_signal(signal.SIGTERM)
        proc.communicate(timeout=20)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0
    time.sleep(0.2)
    assert [p for p in children if _alive(p)] == []


def test_view_errors_are_one_line(tmp_path, capsys):
    assert main(["view", str(tmp_path / "none.rrd"), "--timeout-s", "1"]) == 2
    assert capsys.readouterr()[1] == f"acsflow: error: {tmp_path / 'none.rrd'}: no such recording\n"
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["view", "--web-port", str(port), "--timeout-s", "1"]) == 2
    assert capsys.readouterr()[1] == f"acsflow: error: port {port} on 127.0.0.1 is already in use\n"
