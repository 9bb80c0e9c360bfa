"""Byte links an emulator serves a serial protocol on: a TCP socket on 127.0.0.1 (the
driver opens `socket://127.0.0.1:PORT`), UDP datagrams on 127.0.0.1 (MAVLink's usual
link), a pseudo-terminal (the driver opens the pty's device path like any serial port),
or a serial port of its own (a real one wired to the host's by a null-modem cable, or one
end of a `socat` pty pair). All are non-blocking for the emulator: read() returns
what has arrived, write() gives up after a bounded wait and drops the rest, as a UART
whose host stopped reading loses bytes.
"""
from __future__ import annotations

import errno
import logging
import os
import select
import socket
import time
import tty
from pathlib import Path

import serial

log = logging.getLogger(__name__)

WRITE_WAIT_S = 1.0


PTY_FOLDERS = ("/dev/pts/", "/dev/ttys", "/dev/pty")  # where openpty() puts the slave end (Linux, macOS, BSD)

class TcpLink:
    """Serves one client at a time; a new connection is a new session."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0):
        self._server = socket.create_server((host, port))
        self._server.setblocking(False)
        self.host, self.port = self._server.getsockname()[:2]
        self._client: socket.socket | None = None
        self.session = 0  # increases with each client, so the emulator can reset its state
        self.dropped_bytes = 0

    @property
    def url(self) -> str:
        return f"socket://{self.host}:{self.port}"

    @property
    def connected(self) -> bool:
        return self._client is not None

    def read(self) -> bytes:
        if self._client is None:
            try:
                self._client, _ = self._server.accept()
            except BlockingIOError:
                return b""
            self._client.setblocking(False)
            self.session += 1
        try:
            data = self._client.recv(65536)
        except BlockingIOError:
            return b""
        except OSError:
            data = b""
        if not data:  # the peer closed
            self.drop()
        return data

    def write(self, data: bytes) -> None:
        if self._client is None:
            return
        view, deadline = memoryview(data), time.monotonic() + WRITE_WAIT_S
        try:
            while view:
                _, ready, _ = select.select([], [self._client], [], max(0.0, deadline - time.monotonic()))
                if not ready:
                    self.dropped_bytes += len(view)
                    return
                view = view[self._client.send(view):]
        except OSError:
            self.drop()

    def drop(self) -> None:
        """Closes the client's connection: the driver sees the link go."""
        if self._client is not None:
            try:
                self._client.shutdown(socket.SHUT_RDWR)
            except OSError:
                pass
            self._client.close()
            self._client = None

    def close(self) -> None:
        self.drop()
        self._server.close()


class UdpLink:
    """A UDP socket on 127.0.0.1: each write() is one datagram to the peer, the address the last
    datagram came from, or `target` from the start (a vehicle that sends to its ground station).

    `url` is pymavlink's for the driver: udpout:HOST:PORT to this socket, or udpin:HOST:PORT
    on the target's port when there is one."""

    MAX_DATAGRAM = 65507

    def __init__(self, host: str = "127.0.0.1", port: int = 0, target: tuple[str, int] | None = None):
        self._socket: socket.socket | None = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self._socket.bind((host, port))
        self._socket.setblocking(False)
        self.host, self.port = self._socket.getsockname()[:2]
        self.target, self.peer = target, target
        self.session = 1
        self.dropped_bytes = 0

    @property
    def url(self) -> str:
        return f"udpin:{self.target[0]}:{self.target[1]}" if self.target else f"udpout:{self.host}:{self.port}"

    @property
    def connected(self) -> bool:
        return self._socket is not None

    def read(self) -> bytes:
        data = bytearray()
        while self._socket is not None:
            try:
                datagram, self.peer = self._socket.recvfrom(self.MAX_DATAGRAM)
            except OSError:  # nothing waiting, or an ICMP "refused" of an earlier datagram
                break
            data += datagram
        return bytes(data)

    def write(self, data: bytes) -> None:
        if self._socket is None or self.peer is None:
            return
        try:
            self._socket.sendto(data, self.peer)
        except OSError:  # a full buffer or nobody listening: UDP loses it
            self.dropped_bytes += len(data)

    def drop(self) -> None:
        if self._socket is not None:
            self._socket.close()
            self._socket = None

    def close(self) -> None:
        self.drop()


class PtyLink:
    """A pseudo-terminal pair: the emulator holds the master; the driver opens `url`.

    The emulator keeps the slave open too, so a driver may close and reopen the port;
    drop() closes the master, which the driver sees as a hang-up for good.
    """

    def __init__(self, symlink: str | os.PathLike | None = None):
        self.symlink = Path(symlink) if symlink else None
        if self.symlink:
            _check_replaceable(self.symlink)
        self._master, self._slave = os.openpty()
        tty.setraw(self._slave)  # no echo, no line discipline: a clean byte pipe
        os.set_blocking(self._master, False)
        self.path = os.ttyname(self._slave)
        if self.symlink:
            self.symlink.unlink(missing_ok=True)
            self.symlink.symlink_to(self.path)
        self.session = 1
        self.dropped_bytes = 0

    @property
    def url(self) -> str:
        return str(self.symlink or self.path)

    @property
    def connected(self) -> bool:
        return self._master is not None

    def read(self) -> bytes:
        if self._master is None:
            return b""
        try:
            return os.read(self._master, 65536)
        except BlockingIOError:
            return b""
        except OSError as exc:
            if exc.errno != errno.EIO:
                raise
            return b""

    def write(self, data: bytes) -> None:
        if self._master is None:
            return
        view, deadline = memoryview(data), time.monotonic() + WRITE_WAIT_S
        while view:
            _, ready, _ = select.select([], [self._master], [], max(0.0, deadline - time.monotonic()))
            if not ready:
                self.dropped_bytes += len(view)
                return
            try:
                view = view[os.write(self._master, view):]
            except BlockingIOError:
                continue

    def drop(self) -> None:
        for attr in ("_master", "_slave"):
            fd = getattr(self, attr)
            if fd is not None:
                os.close(fd)
                setattr(self, attr, None)

    def close(self) -> None:
        self.drop()
        if self.symlink and self.symlink.is_symlink() and os.readlink(self.symlink) == self.path:
            self.symlink.unlink()  # only the link this emulator made


def _check_replaceable(symlink: Path) -> None:
    """A --pty-link may replace a stale link to a pty, never a file or a link to anything else."""
    if symlink.is_symlink() and os.readlink(symlink).startswith(PTY_FOLDERS):
        return
    if os.path.lexists(symlink):
        raise ValueError(f"--pty-link {symlink}: exists and is not a link to a pty; refusing to replace it")


class PortLink:
    """The emulator's end of a serial line; `peer` names the end the driver opens."""

    def __init__(self, url: str, peer: str = "", baudrate: int = 115200):
        self._port = serial.serial_for_url(url, baudrate=baudrate, timeout=0, write_timeout=WRITE_WAIT_S)
        self.port_url = url
        self.peer = peer
        self.session = 1
        self.dropped_bytes = 0

    @property
    def url(self) -> str:
        return self.peer or f"the port wired to {self.port_url}"

    @property
    def connected(self) -> bool:
        return self._port is not None

    def read(self) -> bytes:
        return self._port.read(65536) if self._port is not None else b""

    def write(self, data: bytes) -> None:
        if self._port is None:
            return
        try:
            self._port.write(data)
        except serial.SerialTimeoutException:
            self.dropped_bytes += len(data)  # nobody reads the other end

    def drop(self) -> None:
        if self._port is not None:
            self._port.close()
            self._port = None

    def close(self) -> None:
        self.drop()


class LinkReader:
    """An emulator's reading of its byte link: disconnect() (safe from any thread) drops the link
    at the next read, and each read says whether a new session began (a new client), on which
    the emulator starts afresh."""

    def __init__(self, link):
        self.link = link
        self._drop = False
        self._session = None

    def disconnect(self) -> None:
        self._drop = True

    def read(self) -> tuple[bytes, bool]:
        """(what arrived, whether it is a new session's)."""
        if self._drop:
            self._drop = False
            self.link.drop()
        data = self.link.read()
        fresh, self._session = self.link.session != self._session, self.link.session
        return data, fresh
