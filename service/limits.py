"""Request limits, as plain ASGI middleware: body size (413), media type (415) and time (408).

Every body this API accepts is JSON, so a body declared as anything else is
refused before routing (no ``Content-Type`` is read as JSON). A declared
``Content-Length`` over the limit is refused at once; a streamed body is counted
as it arrives and refused when the count passes the limit. A body must arrive
within ``read_timeout`` seconds of the request's headers, or the request is
answered 408 and its connection closed (a slow client holds no connection; the
headers' own deadline is `service.server`'s). Requests without a body pass
straight through.
"""

import asyncio

from fastapi import HTTPException
from fastapi.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send


class LimitError(HTTPException):
    """A limit this middleware enforces while the body is read (413, 408)."""


def is_json(content_type: bytes) -> bool:
    """Whether a Content-Type value is ``application/json`` or ``*/*+json``."""
    media_type = content_type.partition(b";")[0].strip().lower()
    return media_type == b"application/json" or (
        media_type.startswith(b"application/") and media_type.endswith(b"+json")
    )


class RequestLimitsMiddleware:
    """Refuse bodies over ``max_bytes`` (413) and bodies that are not JSON (415)."""

    def __init__(self, app: ASGIApp, max_bytes: int, read_timeout: float = 5.0):
        self.app = app
        self.max_bytes = max_bytes
        self.read_timeout = read_timeout
        self.too_large = f"body: over the limit of {max_bytes} bytes"
        self.too_slow = f"body: not received within {read_timeout:g} s"

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http":
            await self.app(scope, receive, send)
            return
        length = content_type = None
        chunked = False
        for name, value in scope["headers"]:
            if name == b"content-length":
                length = value
            elif name == b"content-type":
                content_type = value
            elif name == b"transfer-encoding":
                chunked = True
        if not chunked and length in (None, b"0"):
            await self.app(scope, receive, send)
            return
        if length is not None and length.isdigit() and int(length) > self.max_bytes:
            await JSONResponse({"detail": self.too_large}, 413)(scope, receive, send)
            return
        if content_type is not None and not is_json(content_type):
            detail = (
                f"Content-Type: expected application/json, got {content_type.decode('latin-1')!r}"
            )
            await JSONResponse({"detail": detail}, 415)(scope, receive, send)
            return
        await self._limited(scope, receive, send)

    async def _limited(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Run the app over a receive that counts the body and keeps its deadline; a
        limit passed outside FastAPI's handlers (the cache-hit path) is answered here."""
        loop = asyncio.get_running_loop()
        deadline = loop.time() + self.read_timeout
        received = 0
        complete = False
        started = False

        async def counted() -> Message:
            nonlocal received, complete
            if complete:
                return await receive()  # after the body: only a disconnect, no deadline
            try:
                async with asyncio.timeout_at(deadline):  # a timer, not a task per message
                    message = await receive()
            except TimeoutError:
                raise LimitError(408, self.too_slow, headers={"Connection": "close"}) from None
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    raise LimitError(413, self.too_large, headers={"Connection": "close"})
                complete = not message.get("more_body", False)
            return message

        async def watched(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, counted, watched)
        except LimitError as error:
            if started:
                raise
            answer = JSONResponse({"detail": error.detail}, error.status_code, error.headers)
            await answer(scope, receive, send)
