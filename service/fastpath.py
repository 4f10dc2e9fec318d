"""The cache-hit fast path: ASGI middleware that answers hits before FastAPI routes.

Routing, dependency solving and request objects cost more than the bytes of a
cached model (the figures are in ``bench/REPORT.md``), so hits skip them.
`CacheHitMiddleware` only parses: it recognises the two hit-path requests, the
content-addressed ``GET`` (and ``HEAD``) ``/api/models/<key>.<ext>`` and the viewer's ``POST
/api/recipes/<name>/model`` with a ``Content-Length`` body, finds their key and
format, and lets `ModelService.hit` answer, the same function the routes'
`ModelService.respond` answers hits with. A body's key is memoised on its raw
bytes, since validation and canonical JSON cost most of an in-process POST hit.
Everything else, misses and every error included, goes on to the typed routes
unchanged, with the body it read replayed.
"""

import json
from collections import OrderedDict
from collections.abc import Sequence
from urllib.parse import parse_qs

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from modellib.export import FORMATS, PLAIN_FORMATS
from modellib.recipes import Recipe, canonical_params, model_key

from .responses import (
    BY_EXTENSION,
    CACHE_IMMUTABLE,
    CACHE_REVALIDATE,
    BytesResponse,
    ModelService,
    without_body,
)

_MODELS = "/api/models/"
_RECIPES = "/api/recipes/"
_BUILD = "/model"
_MEMO_ENTRIES = 1024  # (recipe, raw body) -> key; viewers resend identical bodies
_MEMO_BODY_BYTES = 2048  # bodies larger than this are not memoised
_RIGGED = {(f.rig_of, f.animation): f for f in FORMATS.values() if f.rig_of is not None}


def _header(scope: Scope, name: bytes) -> bytes | None:
    for key, value in scope["headers"]:
        if key == name:
            return value
    return None


def _if_none_match(scope: Scope) -> str | None:
    value = _header(scope, b"if-none-match")
    return None if value is None else value.decode("latin-1")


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
            if method in ("GET", "HEAD") and path.startswith(_MODELS):
                response = self._stored(scope, path[len(_MODELS) :])
                if response is not None and method == "HEAD":
                    response = without_body(response)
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
        key, _, ext = name.partition(".")  # keys have no dot, extensions may (rig.glb)
        fmt = BY_EXTENSION.get(ext)
        if fmt is None or not self.service.knows(key, fmt):
            return None  # the route answers 404
        return self.service.hit(key, fmt, _if_none_match(scope), CACHE_IMMUTABLE)

    def _built(self, scope: Scope, recipe: Recipe, body: bytes) -> BytesResponse | None:
        raw_query = scope["query_string"].decode("latin-1")
        query = parse_qs(raw_query, keep_blank_values=True) if raw_query else {}
        names = query.pop("format", ["glb"])
        rigs = query.pop("rig", ["false"])
        animations = query.pop("animation", [None])
        fmt = PLAIN_FORMATS.get(names[0]) if len(names) == 1 and not query else None
        if fmt is not None and (rigs != ["false"] or animations != [None]):
            # other spellings and repeats go to the route, which parses (or refuses) them
            choice = (fmt.name, animations[0]) if rigs in (["true"], ["false"]) else None
            fmt = _RIGGED.get(choice) if len(animations) == 1 else None
        key = None if fmt is None else self._key(recipe, body)
        if key is None:
            return None
        return self.service.hit(key, fmt, _if_none_match(scope), CACHE_REVALIDATE)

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
