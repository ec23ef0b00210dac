"""Dask for every command that runs on it (a batch, a success map, a leap sweep run as a batch,
a refinement's rollouts): the scheduler's address looked at before connecting, one client
set-up, and the code's git revision recorded beside what it made.

Is ``--scheduler ADDR`` a Dask scheduler? Dask's own client retries a refused connection until
its timeout, waits without end for a peer that never answers (an HTTP server waits for a
request), and believes the first eight bytes any peer sends are the length of the message that
follows (garbage asks it to allocate exabytes). :func:`check_scheduler` looks first, within
:data:`PROBE_TIMEOUT_S`: it connects, reads the handshake a Dask scheduler sends to every new
connection (an 8-byte frame length, at most :data:`MAX_HANDSHAKE_BYTES`, then msgpack frames),
decodes it, and hangs up. Anything else is a one-line :class:`~hexleap.errors.HexleapError`
naming the address.

:func:`dask_client` is the client: on that scheduler, or on a fresh local cluster of
single-threaded worker processes, closed on leaving, a Ctrl-C stopping it cleanly.
"""

from __future__ import annotations

import _thread
import logging
import re
import signal
import socket
import struct
import subprocess
import sys
import threading
import time
from contextlib import contextmanager
from pathlib import Path
from typing import Callable

from hexleap.errors import HexleapError

PROBE_TIMEOUT_S = 5.0
"""The whole look: connecting and reading the scheduler's handshake [s]."""
MAX_HANDSHAKE_BYTES = 1 << 20
"""A Dask handshake is a few hundred bytes; a peer that announces more is not one."""

_ADDRESS = re.compile(r"^(?:tcp://)?(\[[0-9A-Fa-f:.]+\]|[A-Za-z0-9._-]+):([0-9]{1,5})/?$")
_HANDSHAKE_KEYS = {"compression", "python", "pickle-protocol"}
"""Keys of every Dask handshake (``distributed.comm.core.Comm.handshake_info``)."""


def parse_address(address: str) -> tuple[str, int]:
    """(host, port) of ``tcp://HOST:PORT`` (or ``HOST:PORT``), else a one-line error."""
    m = _ADDRESS.match(address.strip()) if isinstance(address, str) else None
    if not m or not 0 < int(m.group(2)) < 65536:
        raise HexleapError(f"--scheduler {address!r} must be tcp://HOST:PORT (a running Dask "
                           "scheduler, port 1-65535)")
    return m.group(1).strip("[]"), int(m.group(2))


def _read(sock: socket.socket, n: int, deadline: float, address: str) -> bytes:
    """Exactly ``n`` bytes before ``deadline``, else a one-line error."""
    chunks, got = [], 0
    while got < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise HexleapError(f"--scheduler {address}: something answers there but it sent no "
                               f"Dask handshake within {PROBE_TIMEOUT_S:g} s (not a Dask "
                               "scheduler?)")
        sock.settimeout(left)
        try:
            chunk = sock.recv(min(n - got, 65536))
        except socket.timeout:
            continue
        except OSError as exc:
            raise HexleapError(f"--scheduler {address}: the connection failed "
                               f"({exc.strerror or exc})") from None
        if not chunk:
            raise HexleapError(f"--scheduler {address}: the peer closed the connection "
                               "without a Dask handshake (not a Dask scheduler)")
        chunks.append(chunk)
        got += len(chunk)
    return b"".join(chunks)


def _decode(body: bytes) -> dict | None:
    """The handshake dict in Dask's frames (a count, the frame lengths, the frames; the first
    is msgpack), or None when they are not Dask's. Only msgpack's plain types are decoded:
    nothing from the peer is unpickled."""
    import msgpack

    try:
        (count,) = struct.unpack_from("Q", body, 0)
        if not 0 < count <= 16:
            return None
        lengths = struct.unpack_from(f"{count}Q", body, 8)
        start = 8 * (count + 1)
        if start + sum(lengths) > len(body):
            return None
        msg = msgpack.loads(body[start:start + lengths[0]], raw=False, strict_map_key=False)
    except Exception:  # noqa: BLE001 -- whatever garbage raises, it is not a handshake
        return None
    return msg if isinstance(msg, dict) and _HANDSHAKE_KEYS <= set(msg) else None


def check_scheduler(address: str, timeout: float | None = None) -> str:
    """Say now, in one line, if ``address`` is not a Dask scheduler that answers; the
    address as Dask takes it (``tcp://HOST:PORT``) if it is."""
    timeout = PROBE_TIMEOUT_S if timeout is None else timeout
    host, port = parse_address(address)
    deadline = time.monotonic() + timeout
    try:
        sock = socket.create_connection((host, port), timeout=timeout)
    except socket.gaierror as exc:
        raise HexleapError(f"--scheduler {address}: unknown host {host!r} "
                           f"({exc.strerror or exc})") from None
    except (socket.timeout, TimeoutError):
        raise HexleapError(f"--scheduler {address}: no answer within {timeout:g} s") from None
    except ConnectionRefusedError:
        raise HexleapError(f"--scheduler {address}: nothing listens there (connection "
                           "refused); start the scheduler first (dask scheduler)") from None
    except OSError as exc:
        raise HexleapError(f"--scheduler {address}: cannot connect "
                           f"({exc.strerror or exc})") from None
    with sock:
        (n,) = struct.unpack("Q", _read(sock, struct.calcsize("Q"), deadline, address))
        if not 0 < n <= MAX_HANDSHAKE_BYTES:
            raise HexleapError(f"--scheduler {address}: the peer is not a Dask scheduler (its "
                               f"first message announces {n} bytes, not a handshake)")
        if _decode(_read(sock, n, deadline, address)) is None:
            raise HexleapError(f"--scheduler {address}: the peer is not a Dask scheduler (its "
                               "first message is not a Dask handshake)")
    return address if address.startswith("tcp://") else f"tcp://{address}"


CLOSE_TIMEOUT_S = 5.0
"""After a Ctrl-C: how long the client and the local cluster get to close [s] each."""


def git_revision() -> str:
    """The repository's HEAD (``-dirty`` when the package's files differ from it); "" outside
    a git checkout."""
    root = Path(__file__).resolve().parents[1]
    try:
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True,
                             text=True, timeout=5)
        if out.returncode:
            return ""
        dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--",
                                "hexleap"], capture_output=True, text=True, timeout=5).stdout
        return out.stdout.strip() + ("-dirty" if dirty.strip() else "")
    except (OSError, subprocess.SubprocessError):
        return ""


def _interrupt_main_soon() -> None:
    time.sleep(0.01)
    _thread.interrupt_main(signal.SIGINT)


@contextmanager
def _ctrl_c_stops_once():
    """Around a batch on the main thread: the first Ctrl-C (SIGINT) raises KeyboardInterrupt
    in this thread, every later one is ignored while the batch stops (a double Ctrl-C does
    not interrupt the clean-up; one that Python drops, raised inside a garbage-collection
    callback, is raised again); SIGINT is blocked for the threads and worker processes
    started inside (they inherit the mask), so a terminal's Ctrl-C, sent to the whole
    process group, reaches only this thread and no worker prints a traceback."""
    if threading.current_thread() is not threading.main_thread():  # signals are the main's
        yield _SigintGate(False)
        return
    stopping = False
    logging_disabled = logging.root.manager.disable
    previous_hook = sys.unraisablehook

    def on_sigint(signum, frame):
        nonlocal stopping
        if not stopping:
            stopping = True
            # from now on Dask's threads log only about the interrupted trials: no lines
            logging.disable(logging.CRITICAL)
            raise KeyboardInterrupt

    def on_unraisable(unraisable):
        # the handler ran inside a garbage-collection callback or a __del__ (Dask has both),
        # where Python prints the KeyboardInterrupt and drops it: deliver it again, at once
        nonlocal stopping
        if stopping and isinstance(unraisable.exc_value, KeyboardInterrupt):
            stopping = False
            # from another thread: the handler then runs in the main thread's own code, once
            # this hook has returned (raised in here, Python would drop it again)
            threading.Thread(target=_interrupt_main_soon, daemon=True).start()
            return
        previous_hook(unraisable)

    previous = signal.signal(signal.SIGINT, on_sigint)
    sys.unraisablehook = on_unraisable
    blocked = hasattr(signal, "pthread_sigmask")
    try:
        yield _SigintGate(blocked)
    finally:
        signal.signal(signal.SIGINT, previous)
        sys.unraisablehook = previous_hook
        logging.disable(logging_disabled)


class _SigintGate:
    """``with gate.closed():`` SIGINT blocked in this thread while threads and processes
    that must never see it start (a Ctrl-C meanwhile waits, and is raised on leaving)."""

    def __init__(self, enabled: bool):
        self.enabled = enabled

    @contextmanager
    def closed(self):
        if not self.enabled:
            yield
            return
        # multiprocessing starts its resource tracker with the first worker process and
        # unblocks SIGINT in the thread that started it (Dask's loop thread, whose mask
        # the workers inherit): start it now, with this thread's mask as it is
        from multiprocessing import resource_tracker
        resource_tracker.ensure_running()
        old = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:
            yield
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _close_quietly(client, cluster) -> None:
    """Close the client and the local cluster after a Ctrl-C or an error, bounded."""
    for thing in (client, cluster):
        if thing is not None:
            try:
                thing.close(timeout=CLOSE_TIMEOUT_S)
            except Exception:  # noqa: BLE001 -- stopping; what is stored is stored
                pass


def make_client(workers: int, scheduler: str | None):
    from distributed import Client, LocalCluster

    if scheduler:
        try:
            return Client(scheduler, timeout="10s"), None
        except (OSError, TimeoutError, ValueError) as exc:
            raise HexleapError(f"--scheduler {scheduler}: cannot connect ({exc})") from None
    # dashboard on any free port; Dask's own log lines stay off the terminal (a trial that
    # fails or loses its worker is a failed row with its reason, not a log line)
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.CRITICAL)
    return Client(cluster), cluster


@contextmanager
def dask_client(workers: int, scheduler: str | None,
                interrupted: Callable[[], Exception] | None = None):
    """A Dask client: on the scheduler at ``scheduler`` (checked first with
    :func:`check_scheduler` by the caller), else on a fresh local
    cluster of ``workers`` single-threaded processes; closed on leaving. The one set-up of
    every command that runs on Dask (a batch, a success map, a sweep, a refinement).

    A Ctrl-C inside (the first; later ones are ignored while it stops) closes the client and
    the cluster, bounded, and raises what ``interrupted()`` returns (it runs with the later
    Ctrl-Cs still ignored; None: the KeyboardInterrupt itself)."""
    client = cluster = None
    with _ctrl_c_stops_once() as gate:
        try:
            with gate.closed():
                client, cluster = make_client(workers, scheduler)
            yield client
        except KeyboardInterrupt:
            _close_quietly(client, cluster)
            if interrupted is None:
                raise
            raise interrupted() from None
        except BaseException:
            _close_quietly(client, cluster)
            raise
        client.close()
        if cluster is not None:
            cluster.close()
