"""The cache-hit fast path: ASGI middleware that answers hits before FastAPI routes.

Measured here on a 292 kB GLB at 64 connections (one uvicorn worker, nginx one
worker on the same bytes at 26.5k req/s): a minimal FastAPI endpoint serves
6.1k req/s with p99 55 ms, a raw ASGI app 15.1k with p99 14 ms. Routing,
dependency solving and request objects cost more than the bytes, so hits skip
them. `CacheHitMiddleware` recognises the two hit-path requests, the
content-addressed ``GET /api/models/<key>.<ext>`` and the viewer's ``POST
/api/recipes/<name>/model`` with a ``Content-Length`` body, and answers them
when the result is cached (or If-None-Match names it) with the same
`Entry.response` the routes use. A body's key is memoised on its raw bytes
(validation and canonical JSON cost 36 µs of a 45 µs in-process POST hit on the
human). Everything else, misses and every error included, goes on to the typed
routes unchanged, with the body it read replayed.
"""

import json
from collections import OrderedDict
from collections.abc import Sequence
from urllib.parse import parse_qs

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from modellib.export import FORMATS
from modellib.recipes import Recipe, canonical_params, model_key

from .builds import (
    BY_EXTENSION,
    CACHE_IMMUTABLE,
    CACHE_REVALIDATE,
    BytesResponse,
    ModelService,
    not_modified,
)

_MODELS = "/api/models/"
_RECIPES = "/api/recipes/"
_BUILD = "/model"
_MEMO_ENTRIES = 1024  # (recipe, raw body) -> key; viewers resend identical bodies
_MEMO_BODY_BYTES = 2048  # bodies larger than this are not memoised


def _header(scope: Scope, name: bytes) -> bytes | None:
    for key, value in scope["headers"]:
        if key == name:
            return value
    return None


class CacheHitMiddleware:
    """Serve cached results of ``service`` for ``recipes`` without routing."""

    def __init__(self, app: ASGIApp, service: ModelService, recipes: Sequence[Recipe]):
        self.app = app
        self.service = service
        self.recipes = {recipe.name: recipe for recipe in recipes}
        self._keys: OrderedDict[tuple[str, bytes], str] = OrderedDict()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            path, method = scope["path"], scope["method"]
            response = None
            if method == "GET" and path.startswith(_MODELS):
                response = self._stored(scope, path[len(_MODELS) :])
            elif method == "POST" and path.startswith(_RECIPES) and path.endswith(_BUILD):
                recipe = self.recipes.get(path[len(_RECIPES) : -len(_BUILD)])
                if recipe is not None and _header(scope, b"content-length") is not None:
                    body = await _read_body(receive)
                    response = self._built(scope, recipe, body)
                    if response is None:
                        receive = _replay(body, receive)
            if response is not None:
                await response(scope, receive, send)
                return
        await self.app(scope, receive, send)

    def _stored(self, scope: Scope, name: str) -> BytesResponse | None:
        key, _, ext = name.rpartition(".")
        fmt = BY_EXTENSION.get(ext)
        entry = None if fmt is None else self.service.cached(key, fmt)
        if entry is None:
            return None
        if_none_match = _header(scope, b"if-none-match")
        unchanged = None
        if if_none_match is not None:
            unchanged = not_modified(key, fmt, if_none_match.decode("latin-1"), CACHE_IMMUTABLE)
        return unchanged or entry.response(CACHE_IMMUTABLE, hit=True)

    def _built(self, scope: Scope, recipe: Recipe, body: bytes) -> BytesResponse | None:
        raw_query = scope["query_string"].decode("latin-1")
        query = parse_qs(raw_query, keep_blank_values=True) if raw_query else {}
        names = query.pop("format", ["glb"])
        fmt = FORMATS.get(names[0]) if len(names) == 1 and not query else None
        if fmt is None:
            return None
        key = self._key(recipe, body)
        if key is None:
            return None
        if_none_match = _header(scope, b"if-none-match")
        if if_none_match is not None:
            unchanged = not_modified(key, fmt, if_none_match.decode("latin-1"), CACHE_REVALIDATE)
            if unchanged is not None:
                return unchanged
        entry = self.service.cached(key, fmt)
        return None if entry is None else entry.response(CACHE_REVALIDATE, hit=True)

    def _key(self, recipe: Recipe, body: bytes) -> str | None:
        """The key of a valid ``body`` (memoised on its bytes), None for an invalid one."""
        memo = (recipe.name, body)
        key = self._keys.get(memo)
        if key is not None:
            return key
        try:
            params = recipe.Params.model_validate(json.loads(body)) if body else recipe.Params()
        except (ValueError, RecursionError):  # the route answers with the error
            return None
        key = model_key(recipe, canonical_params(params))
        if len(body) <= _MEMO_BODY_BYTES:
            self._keys[memo] = key
            if len(self._keys) > _MEMO_ENTRIES:
                self._keys.popitem(last=False)
        return key


async def _read_body(receive: Receive) -> bytes:
    message = await receive()
    body = message.get("body", b"")
    if not message.get("more_body", False):
        return body  # the usual case: one message
    chunks = [body]
    while message.get("more_body", False) and message["type"] == "http.request":
        message = await receive()
        chunks.append(message.get("body", b""))
    return b"".join(chunks)


def _replay(body: bytes, receive: Receive) -> Receive:
    """A receive that yields ``body`` once, then defers to the real one."""
    sent = False

    async def replay() -> Message:
        nonlocal sent
        if sent:
            return await receive()
        sent = True
        return {"type": "http.request", "body": body, "more_body": False}

    return replay
