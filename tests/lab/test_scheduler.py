"""``--scheduler ADDR``: a peer that is not a Dask scheduler (garbage, an HTTP server, silence)
or no peer at all is a quick one-line error naming the address, before any results directory
is made; a real scheduler runs the batch."""

from __future__ import annotations

import http.server
import socket
import threading
import time
from pathlib import Path

import pytest

from hexleap.cli import main
from hexleap import cluster as sched

CONFIG = """
[batch]
trials = 2
[trial]
kind = "synthetic"
duration = 2.0
start_distance = 1.2
"""


class _Server:
    """A tiny TCP server in a thread: each connection gets ``reply`` and is then held open
    until the client hangs up (``hang_up``: closed at once)."""

    def __init__(self, reply: bytes, hang_up: bool = False):
        self.sock = socket.create_server(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.reply, self.hang_up = reply, hang_up
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self):
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            with conn:
                try:
                    conn.sendall(self.reply)
                    if not self.hang_up:
                        conn.settimeout(10)
                        conn.recv(1)
                except OSError:
                    pass

    def close(self):
        self.sock.close()


@pytest.fixture
def config(tmp_path) -> Path:
    path = tmp_path / "syn.toml"
    path.write_text(CONFIG)
    return path


def _batch_error(capsys, tmp_path, config, address) -> str:
    t = time.perf_counter()
    code = main(["batch", str(config), "--out", str(tmp_path / "out"), "--no-progress",
                 "--scheduler", address])
    err = capsys.readouterr().err
    assert code == 2 and err.count("\n") == 1 and err.startswith("hexleap: error: "), err
    assert address in err and "Traceback" not in err
    assert time.perf_counter() - t < sched.PROBE_TIMEOUT_S + 3
    assert not (tmp_path / "out").exists()  # nothing made before the look
    return err


@pytest.mark.parametrize("reply, hang_up, message", [
    (b"\xff" * 8 + b"garbage" * 20, False, "announces"),  # Dask would allocate 2**64 bytes
    (b"\x2a\x00\x00\x00\x00\x00\x00\x00" + b"x" * 42, False, "not a Dask handshake"),
    (b"SSH-2.0-OpenSSH_9.6\r\n", False, "announces"),
    (b"\x10\x00\x00\x00\x00\x00\x00\x00abc", True, "without a Dask handshake"),
    (b"", True, "without a Dask handshake"),
])
def test_a_peer_that_is_not_a_dask_scheduler_is_a_one_line_error(capsys, tmp_path, config,
                                                                  reply, hang_up, message):
    server = _Server(reply, hang_up)
    try:
        err = _batch_error(capsys, tmp_path, config, f"tcp://127.0.0.1:{server.port}")
        assert message in err, err
    finally:
        server.close()


def test_a_silent_peer_such_as_an_http_server_is_a_bounded_wait(capsys, tmp_path, config,
                                                                 monkeypatch):
    monkeypatch.setattr(sched, "PROBE_TIMEOUT_S", 1.0)
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0),
                                            http.server.SimpleHTTPRequestHandler)
    threading.Thread(target=httpd.serve_forever, daemon=True).start()
    try:
        err = _batch_error(capsys, tmp_path, config,
                           f"tcp://127.0.0.1:{httpd.server_address[1]}")
        assert "no Dask handshake within 1 s" in err
    finally:
        httpd.shutdown()
        httpd.server_close()


def test_a_port_where_nothing_listens_is_a_quick_one_line_error(capsys, tmp_path, config):
    with socket.create_server(("127.0.0.1", 0)) as s:
        port = s.getsockname()[1]  # free again once closed
    t = time.perf_counter()
    err = _batch_error(capsys, tmp_path, config, f"tcp://127.0.0.1:{port}")
    assert "nothing listens" in err and time.perf_counter() - t < 2


@pytest.mark.parametrize("address", ["foo", "tcp://127.0.0.1", "tcp://127.0.0.1:0",
                                     "tcp://127.0.0.1:70000", "http://127.0.0.1:8786"])
def test_a_malformed_address_is_a_one_line_error(capsys, tmp_path, config, address):
    assert "must be tcp://HOST:PORT" in _batch_error(capsys, tmp_path, config, address)


def test_a_real_scheduler_passes_the_look_and_runs_the_batch(tmp_path, config, capsys):
    from distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      protocol="tcp", dashboard_address=":0") as cluster:
        address = cluster.scheduler_address
        assert sched.check_scheduler(address) == address
        code = main(["batch", str(config), "--out", str(tmp_path / "out"), "--no-progress",
                     "--scheduler", address])
    out = capsys.readouterr().out
    assert code == 0 and "2 trials" in out, out
