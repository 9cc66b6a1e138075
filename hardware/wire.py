"""One TCP connection as a stream of checked protocol messages, for both ends of the link."""

from __future__ import annotations

import select
import socket
import threading
import time

from .protocol import MAX_LINE, ProtocolError, decode, encode

SEND_TIMEOUT = 5.0           # s a send may block before the link counts as gone


class LinkDown(ConnectionError):
    """The connection closed, reset or stalled."""


class Channel:
    """Messages in and out of one socket. Sends are serialised (a heartbeat thread shares
    the socket); receiving belongs to one thread. A line over the limit is reported once
    as a ProtocolError and skipped up to its newline, so the link stays usable."""

    def __init__(self, sock: socket.socket):
        sock.settimeout(SEND_TIMEOUT)
        try:            # small messages go out at once (no Nagle delay on a round trip)
            sock.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        except OSError:
            pass        # not a TCP socket (a socketpair in tests)
        self.sock = sock
        self._buffer = bytearray()
        self._skipping = False          # inside a line that was too long
        self._send_lock = threading.Lock()
        self.closed = False
        self.last_heard = time.monotonic()

    def send(self, message: dict) -> None:
        self.send_raw(encode(message))

    def send_raw(self, data: bytes) -> None:
        """Bytes as they are: an encoded message (or a fake bridge's malformed line)."""
        with self._send_lock:
            if self.closed:
                raise LinkDown("the connection is closed")
            try:
                self.sock.sendall(data)
            except OSError as exc:
                self.close()
                raise LinkDown(f"sending failed: {exc}") from None

    def receive(self, timeout: float) -> dict | None:
        """The next message, or None when none arrived within ``timeout`` seconds.
        LinkDown when the other side closed; ProtocolError for a bad line (consumed)."""
        deadline = time.monotonic() + max(timeout, 0.0)
        while True:
            line = self._next_line()
            if line is not None:              # its bytes set last_heard when they came
                return decode(line)
            if len(self._buffer) > MAX_LINE:
                self._buffer.clear()
                self._skipping = True
                raise ProtocolError(f"a line over the {MAX_LINE}-byte limit",
                                    code="line_too_long")
            remaining = deadline - time.monotonic()
            if remaining <= 0 or not self._readable(remaining):
                return None
            self._fill()

    def _next_line(self) -> bytes | None:
        while True:
            end = self._buffer.find(b"\n")
            if end < 0:
                if self._skipping:
                    self._buffer.clear()
                return None
            line = bytes(self._buffer[:end]).rstrip(b"\r")
            del self._buffer[:end + 1]
            if self._skipping:
                self._skipping = False
                continue
            return line

    def _readable(self, timeout: float) -> bool:
        try:
            ready, _, _ = select.select([self.sock], [], [], timeout)
        except (OSError, ValueError):
            raise LinkDown("the connection is closed") from None
        return bool(ready)

    def _fill(self) -> None:
        try:
            data = self.sock.recv(65536)
        except OSError as exc:
            self.close()
            raise LinkDown(f"receiving failed: {exc}") from None
        if not data:
            self.close()
            raise LinkDown("the other side closed the connection")
        self.last_heard = time.monotonic()
        self._buffer += data

    def close(self) -> None:
        self.closed = True
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        self.sock.close()
