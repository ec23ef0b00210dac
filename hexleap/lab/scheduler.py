"""Is ``--scheduler ADDR`` a Dask scheduler? A bounded look before Dask connects.

Dask's own client retries a refused connection until its timeout, waits without end for a
peer that never answers (an HTTP server waits for a request), and believes the first eight
bytes any peer sends are the length of the message that follows (garbage asks it to allocate
exabytes). :func:`check_scheduler` looks first, within :data:`PROBE_TIMEOUT_S`: it connects,
reads the handshake a Dask scheduler sends to every new connection (an 8-byte frame length,
at most :data:`MAX_HANDSHAKE_BYTES`, then msgpack frames), decodes it, and hangs up. Anything
else is a one-line :class:`~hexleap.errors.HexleapError` naming the address.
"""

from __future__ import annotations

import re
import socket
import struct
import time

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
