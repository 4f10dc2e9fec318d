"""The HTTP server's connection protocol: a deadline on a request's headers, and one
send per response.

uvicorn closes an idle keep-alive connection (``timeout_keep_alive``) but sets no
deadline while a request's headers arrive, so a client that sends them a byte at
a time holds its connection, and its file descriptor, for ever.
`HeaderDeadlineProtocol` is uvicorn's httptools protocol with one timer: armed
when a connection opens and when a request begins, cleared when its headers are
complete; when it fires, the connection is closed. A request whose headers come
whole in the bytes that begin it (the usual case) arms nothing: the timer is
armed after those bytes are parsed, only when its headers are still incomplete.
The body's deadline is `service.limits`'s; once a body has all arrived, the
request's scope says so (the `BODY_RECEIVED` extension). Its transport is a
`CoalescingTransport`, which sends a response's head and body together.
`serve_options` are the uvicorn options that go with them.
"""

import asyncio
import resource
from typing import Any

from .config import get_settings

try:
    from uvicorn.protocols.http.httptools_impl import HttpToolsProtocol
except ImportError:  # uvicorn without httptools: its h11 protocol, without the deadline
    HttpToolsProtocol = None  # type: ignore[assignment, misc]

#: An ASGI extension in a request's ``scope``, set by `HeaderDeadlineProtocol`: its body
#: has all arrived, so ``receive`` answers it at once (no deadline to keep).
BODY_RECEIVED = "procmod.body_received"
#: Largest incomplete request head uvicorn's h11 protocol buffers (bytes).
MAX_HEAD_BYTES = 64 * 1024


if HttpToolsProtocol is not None:

    class HeaderDeadlineProtocol(HttpToolsProtocol):
        """httptools' protocol, closing a connection whose headers take too long."""

        _deadline: asyncio.TimerHandle | None = None
        _begun = False  # a request began in the bytes being parsed

        @property
        def header_timeout(self) -> float:
            """``PROCMOD_READ_TIMEOUT`` (each uvicorn worker reads its own settings)."""
            return get_settings().read_timeout

        def _arm(self) -> None:
            self._disarm()
            self._deadline = self.loop.call_later(self.header_timeout, self._too_slow)

        def _disarm(self) -> None:
            if self._deadline is not None:
                self._deadline.cancel()
                self._deadline = None

        def _too_slow(self) -> None:
            self._deadline = None
            if not self.transport.is_closing():
                self.transport.close()

        def connection_made(self, transport: asyncio.Transport) -> None:  # type: ignore[override]
            super().connection_made(transport)
            self.transport = CoalescingTransport(transport, self.loop)
            self._arm()

        def connection_lost(self, exc: Exception | None) -> None:
            self._disarm()
            super().connection_lost(exc)

        def data_received(self, data: bytes) -> None:
            super().data_received(data)
            if self._begun:  # a request began in these bytes and its headers are not all here
                self._begun = False
                self._arm()

        def on_message_begin(self) -> None:
            super().on_message_begin()
            self._begun = True

        def on_headers_complete(self) -> None:
            self._begun = False
            self._disarm()
            super().on_headers_complete()

        def on_message_complete(self) -> None:
            super().on_message_complete()
            self.scope.setdefault("extensions", {})[BODY_RECEIVED] = {}

        def on_response_complete(self) -> None:
            super().on_response_complete()
            self._disarm()  # idle now: the keep-alive timeout applies


class CoalescingTransport:
    """A transport that sends the writes of one event-loop turn together.

    uvicorn writes a response's head and its body with one ``write`` each, which
    is two ``send`` calls (and two TCP segments) for a cached model; joined into one
    ``writelines`` they are one vectored send. Writes are held until the end of the
    turn they were made in, and before a close.
    """

    def __init__(self, transport: asyncio.Transport, loop: asyncio.AbstractEventLoop):
        self._transport = transport
        self._loop = loop
        self._pending: list[bytes] = []

    def write(self, data: bytes) -> None:
        if not self._pending:
            self._loop.call_soon(self._flush)
        self._pending.append(data)

    def _flush(self) -> None:
        pending, self._pending = self._pending, []
        if pending and not self._transport.is_closing():
            self._transport.writelines(pending)

    def close(self) -> None:
        self._flush()
        self._transport.close()

    def write_eof(self) -> None:
        self._flush()
        self._transport.write_eof()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._transport, name)


def serve_options(read_timeout: float) -> dict[str, Any]:
    """uvicorn options bounding slow clients: the headers' deadline (by import path, so
    that every ``--workers`` process loads it) and the keep-alive."""
    http = "auto" if HttpToolsProtocol is None else f"{__name__}:HeaderDeadlineProtocol"
    return {
        "http": http,
        "timeout_keep_alive": max(1, round(read_timeout)),
        "h11_max_incomplete_event_size": MAX_HEAD_BYTES,
    }


def raise_open_files_limit() -> int:
    """Raise this process's soft limit of open files to its hard limit; returns it."""
    soft, hard = resource.getrlimit(resource.RLIMIT_NOFILE)
    if hard != resource.RLIM_INFINITY and soft < hard:
        try:
            resource.setrlimit(resource.RLIMIT_NOFILE, (hard, hard))
            return hard
        except (ValueError, OSError):
            return soft
    return soft
