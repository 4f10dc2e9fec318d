"""Request limits, as plain ASGI middleware: body size (413) and body media type (415).

Every body this API accepts is JSON, so a body declared as anything else is
refused before routing (no ``Content-Type`` is read as JSON). A declared
``Content-Length`` over the limit is refused at once; a streamed body is counted
as it arrives and refused when the count passes the limit. Requests without a
body pass straight through.
"""

from fastapi import HTTPException
from fastapi.responses import JSONResponse
from starlette.types import ASGIApp, Message, Receive, Scope, Send


def is_json(content_type: bytes) -> bool:
    """Whether a Content-Type value is ``application/json`` or ``*/*+json``."""
    media_type = content_type.partition(b";")[0].strip().lower()
    return media_type == b"application/json" or (
        media_type.startswith(b"application/") and media_type.endswith(b"+json")
    )


class RequestLimitsMiddleware:
    """Refuse bodies over ``max_bytes`` (413) and bodies that are not JSON (415)."""

    def __init__(self, app: ASGIApp, max_bytes: int):
        self.app = app
        self.max_bytes = max_bytes
        self.too_large = f"body: over the limit of {max_bytes} bytes"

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
        received = 0

        async def counted() -> Message:
            nonlocal received
            message = await receive()
            if message["type"] == "http.request":
                received += len(message.get("body", b""))
                if received > self.max_bytes:
                    raise HTTPException(413, self.too_large)
            return message

        await self.app(scope, counted, send)
