"""How `ipu serve` runs the app under uvicorn: a bounded number of connections, and
no connection held open by a client that sends half a request. uvicorn times out only
idle keep-alive connections, so a request line or headers that never end would hold a
connection for ever; the protocol here closes a connection whose request has not been
read whole within HEADER_TIMEOUT seconds of its first byte (or of the connection)."""

from __future__ import annotations

import h11
import uvicorn
from uvicorn.protocols.http.h11_impl import H11Protocol

HEADER_TIMEOUT = 10.0        # s for a request line and its headers
MAX_CONNECTIONS = 64         # more at once are answered 503 by uvicorn
KEEP_ALIVE = 5               # s an idle connection stays open between requests


class HeaderTimeoutProtocol(H11Protocol):
    """uvicorn's h11 protocol with a deadline on reading each request's head."""

    header_timeout = HEADER_TIMEOUT

    def connection_made(self, transport) -> None:
        super().connection_made(transport)
        self._head_timer = None
        self._arm_head_timer()

    def data_received(self, data: bytes) -> None:
        super().data_received(data)
        if self.conn.their_state is h11.IDLE and not self.transport.is_closing():
            self._arm_head_timer()          # a head begun (or the next one) and not done
        elif self._head_timer is not None:
            self._head_timer.cancel()
            self._head_timer = None

    def connection_lost(self, exc) -> None:
        if self._head_timer is not None:
            self._head_timer.cancel()
            self._head_timer = None
        super().connection_lost(exc)

    def _arm_head_timer(self) -> None:
        if self._head_timer is None:
            self._head_timer = self.loop.call_later(self.header_timeout, self._head_overdue)

    def _head_overdue(self) -> None:
        self._head_timer = None
        if self.conn.their_state is h11.IDLE:       # still no whole request head
            self.transport.close()


def config(app) -> uvicorn.Config:
    """uvicorn's settings for the app of `ipu serve`."""
    return uvicorn.Config(app, log_level="warning", access_log=False,
                          http=HeaderTimeoutProtocol, limit_concurrency=MAX_CONNECTIONS,
                          timeout_keep_alive=KEEP_ALIVE)
