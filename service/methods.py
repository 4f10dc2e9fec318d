"""HEAD, OPTIONS and unlisted methods on the API's paths, as plain ASGI middleware.

FastAPI routes answer only the methods they declare, and every other request
falls through to the viewer's static mount at ``/``, which answers 404 or 405
without ``Allow``. For a path one of the API's routes matches:

- ``HEAD`` where only ``GET`` is declared runs the ``GET`` and sends its status
  and headers without the body;
- ``OPTIONS`` answers 204 with ``Allow`` listing the methods the path's routes
  declare (``HEAD`` with ``GET``, and ``OPTIONS``): what the OpenAPI document says;
- any other undeclared method answers 405 with the same ``Allow``.

``GET``, ``POST`` and ``DELETE`` pass straight through, so the hit path pays nothing.
CORS preflights are answered before this by the CORS middleware, when configured.
"""

import re

from fastapi import FastAPI
from starlette.types import ASGIApp, Message, Receive, Scope, Send

_PASS = frozenset({"GET", "POST", "DELETE"})
_METHODS = frozenset({"GET", "HEAD", "POST", "PUT", "PATCH", "DELETE", "OPTIONS", "TRACE"})


def path_pattern(template: str) -> re.Pattern[str]:
    """The regex of an OpenAPI path template: each ``{name}`` is one path segment's text."""
    parts = re.split(r"\{[^}]*\}", template)
    return re.compile("[^/]+".join(re.escape(part) for part in parts) + "$")


class MethodsMiddleware:
    """``HEAD`` as ``GET`` without a body, ``OPTIONS`` and 405 with ``Allow`` (see above)."""

    def __init__(self, app: ASGIApp, api: FastAPI):
        self.app = app
        self.api = api
        self._table: list[tuple[re.Pattern[str], frozenset[str]]] | None = None

    def table(self) -> list[tuple[re.Pattern[str], frozenset[str]]]:
        """(path pattern, methods) of every path in the OpenAPI document, and of the
        app's own routes (the documentation pages), made on first use."""
        if self._table is None:
            table = []
            for template, operations in self.api.openapi()["paths"].items():
                methods = frozenset(m.upper() for m in operations) & _METHODS
                table.append((path_pattern(template), methods))
            for route in self.api.router.routes:
                methods = getattr(route, "methods", None)
                pattern = getattr(route, "path_regex", None)
                if methods and pattern is not None:
                    table.append((pattern, frozenset(methods)))
            self._table = table
        return self._table

    def _allowed(self, scope: Scope) -> set[str]:
        """The methods the API declares for this path (none: not an API path)."""
        path = scope["path"]
        methods: set[str] = set()
        for pattern, declared in self.table():
            if pattern.match(path):
                methods |= declared
        return methods

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] != "http" or scope["method"] in _PASS:
            await self.app(scope, receive, send)
            return
        method = scope["method"]
        allowed = self._allowed(scope)
        if not allowed or method in allowed:
            await self.app(scope, receive, send)  # the static files, or a declared method
            return
        if method == "HEAD" and "GET" in allowed:
            await self.app({**scope, "method": "GET"}, receive, _without_body(send))
            return
        if "GET" in allowed:
            allowed.add("HEAD")
        allow = ", ".join(sorted(allowed | {"OPTIONS"})).encode()
        status = 204 if method == "OPTIONS" else 405
        headers = [(b"allow", allow), (b"content-length", b"0")]
        await send({"type": "http.response.start", "status": status, "headers": headers})
        await send({"type": "http.response.body", "body": b""})


def _without_body(send: Send) -> Send:
    """A send that passes the status and headers (Content-Length too) and no body."""

    async def head(message: Message) -> None:
        if message["type"] == "http.response.body":
            if not message.get("more_body", False):
                await send({"type": "http.response.body", "body": b""})
            return
        await send(message)

    return head
