"""Request limits, as plain ASGI middleware: body size (413), media type (415) and time (408).

Every body this API accepts is JSON, so a body declared as anything else is
refused before routing (no ``Content-Type`` is read as JSON). A declared
``Content-Length`` over the limit is refused at once; a streamed body is counted
as it arrives and refused when the count passes the limit. A body must arrive
within ``read_timeout`` seconds of the request's headers, or the request is
answered 408 and its connection closed (a slow client holds no connection; the
headers' own deadline is `service.server`'s). Requests without a body pass
straight through. `RequestLimits` holds the limits and their answers, shared
with the cache-hit fast path, which runs before this middleware.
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


class RequestLimits:
    """The body limits of one app: ``max_bytes`` (413), JSON only (415), ``read_timeout`` (408).

    Shared by `RequestLimitsMiddleware` and the cache-hit fast path in front of it
    (`service.fastpath`), so both refuse with the same answers.
    """

    def __init__(self, max_bytes: int, read_timeout: float = 5.0):
        self.max_bytes = max_bytes
        self.read_timeout = read_timeout
        self.too_large = f"body: over the limit of {max_bytes} bytes"
        self.too_slow = f"body: not received within {read_timeout:g} s"

    def refusal(self, length: bytes | None, content_type: bytes | None) -> JSONResponse | None:
        """The 413 for a declared ``Content-Length`` over the limit, the 415 for a
        ``Content-Type`` that is not JSON, or None."""
        if length is not None and length.isdigit() and int(length) > self.max_bytes:
            return JSONResponse({"detail": self.too_large}, 413)
        if content_type is not None and not is_json(content_type):
            detail = (
                f"Content-Type: expected application/json, got {content_type.decode('latin-1')!r}"
            )
            return JSONResponse({"detail": detail}, 415)
        return None

    def counted(self, receive: Receive) -> Receive:
        """``receive`` counting the body and keeping its deadline, ``read_timeout`` from now:
        raises `LimitError` 413 past ``max_bytes``, 408 past the deadline (`answer` them)."""
        deadline = asyncio.get_running_loop().time() + self.read_timeout
        received = 0
        complete = False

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

        return counted


def answer(error: LimitError) -> JSONResponse:
    """The JSON answer to a limit passed while the body was read."""
    return JSONResponse({"detail": error.detail}, error.status_code, error.headers)


class RequestLimitsMiddleware:
    """Refuse bodies over the `RequestLimits` (413, 415, 408) before routing."""

    def __init__(self, app: ASGIApp, limits: RequestLimits):
        self.app = app
        self.limits = limits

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
        refusal = self.limits.refusal(length, content_type)
        if refusal is not None:
            await refusal(scope, receive, send)
            return
        await self._limited(scope, receive, send)

    async def _limited(self, scope: Scope, receive: Receive, send: Send) -> None:
        """Run the app over a `RequestLimits.counted` receive; a limit passed outside
        FastAPI's handlers is answered here."""
        started = False

        async def watched(message: Message) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, self.limits.counted(receive), watched)
        except LimitError as error:
            if started:
                raise
            await answer(error)(scope, receive, send)
