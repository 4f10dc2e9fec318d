"""The cache-hit fast path: the outermost ASGI layer, answering hits before FastAPI.

Routing, dependency solving, request objects and even FastAPI's and Starlette's
own layers cost more than the bytes of a cached model (the figures are in
``bench/REPORT.md``), so hits skip them: `service.app.ServiceApp` runs
`CacheHitMiddleware` in front of its whole stack. It only parses: it recognises
the two hit-path requests, the content-addressed ``GET`` (and ``HEAD``)
``/api/models/<key>.<ext>`` and the viewer's ``POST /api/recipes/<name>/model``
with a ``Content-Length`` body, finds their key and format, and lets
`ModelService.hit` answer, the same function the routes' `ModelService.respond`
answers hits with. A body's key is memoised on its raw bytes, since validation
and canonical JSON cost most of an in-process POST hit.

What the layers it skips do for these requests, it does: a ``HEAD`` is answered
without the body (`service.methods`); a body is read under the `RequestLimits`
(408 and 413 while reading are answered as `service.limits` answers them, and a
declared length or type those limits refuse goes to them). A request the CORS
middleware would add headers to (an ``Origin``, when CORS is on), a streamed
body, a ``GET`` with a body, misses and every other error go on to the stack
unchanged, with the body it read replayed.
"""

import json
from collections import OrderedDict
from collections.abc import Sequence
from urllib.parse import parse_qs

from starlette.types import ASGIApp, Message, Receive, Scope, Send

from modellib.export import FORMATS, PLAIN_FORMATS
from modellib.recipes import Recipe, canonical_params, model_key

from .limits import LimitError, RequestLimits, answer
from .responses import (
    BY_EXTENSION,
    CACHE_IMMUTABLE,
    CACHE_REVALIDATE,
    BytesResponse,
    ModelService,
    without_body,
)
from .server import BODY_RECEIVED

_MODELS = "/api/models/"
_RECIPES = "/api/recipes/"
_BUILD = "/model"
_MEMO_ENTRIES = 1024  # (recipe, raw body) -> key; viewers resend identical bodies
_MEMO_BODY_BYTES = 2048  # bodies larger than this are not memoised
#: Request headers whose requests the full stack answers: a streamed body (the limits
#: count it) and, with CORS on, an Origin (the CORS middleware adds its headers).
_ROUTED = frozenset({b"transfer-encoding"})
_CORS_ROUTED = _ROUTED | {b"origin"}
_NONE: dict = {}
_RIGGED = {(f.rig_of, f.animation): f for f in FORMATS.values() if f.rig_of is not None}


class CacheHitMiddleware:
    """Serve cached results of ``service`` for ``recipes`` before ``app`` (all of FastAPI)."""

    def __init__(
        self,
        app: ASGIApp,
        service: ModelService,
        recipes: Sequence[Recipe],
        limits: RequestLimits,
        cors: bool = False,
    ):
        self.app = app
        self.service = service
        self.recipes = {recipe.name: recipe for recipe in recipes}
        self.limits = limits
        self._routed = _CORS_ROUTED if cors else _ROUTED
        self._keys: OrderedDict[tuple[str, bytes], str] = OrderedDict()

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        if scope["type"] == "http":
            length = content_type = if_none_match = None
            routed = False
            for name, value in scope["headers"]:
                if name == b"content-length":
                    length = value
                elif name == b"if-none-match" and if_none_match is None:  # the first, as routed
                    if_none_match = value.decode("latin-1")
                elif name == b"content-type":
                    content_type = value
                elif name in self._routed:
                    routed = True
            path, method = scope["path"], scope["method"]
            response = None
            if not routed and method in ("GET", "HEAD") and path.startswith(_MODELS):
                if length is None or length == b"0":  # a body goes by the limits
                    response = self._stored(path[len(_MODELS) :], if_none_match)
                if response is not None and method == "HEAD":
                    response = without_body(response)
            elif (
                not routed
                and method == "POST"
                and path.startswith(_RECIPES)
                and path.endswith(_BUILD)
            ):
                recipe = self.recipes.get(path[len(_RECIPES) : -len(_BUILD)])
                if recipe is not None and self._admits(length, content_type):
                    reading = receive  # the body is here: no deadline to keep
                    if BODY_RECEIVED not in scope.get("extensions", _NONE):
                        reading = self.limits.counted(receive)
                    try:
                        body = await _read_body(reading)
                    except LimitError as error:
                        await answer(error)(scope, receive, send)
                        return
                    response = self._built(scope, recipe, body, if_none_match)
                    if response is None:
                        receive = _replay(body, receive)
            if response is not None:
                await response(scope, receive, send)
                return
        await self.app(scope, receive, send)

    def _admits(self, length: bytes | None, content_type: bytes | None) -> bool:
        """Whether a body of declared ``length`` and ``content_type`` is read here: the
        limits would not refuse it (an empty body they let through unchecked)."""
        if length is None:
            return False
        return length == b"0" or self.limits.refusal(length, content_type) is None

    def _stored(self, name: str, if_none_match: str | None) -> BytesResponse | None:
        key, _, ext = name.partition(".")  # keys have no dot, extensions may (rig.glb)
        fmt = BY_EXTENSION.get(ext)
        if fmt is None or not self.service.knows(key, fmt):
            return None  # the route answers 404
        return self.service.hit(key, fmt, if_none_match, CACHE_IMMUTABLE)

    def _built(
        self, scope: Scope, recipe: Recipe, body: bytes, if_none_match: str | None
    ) -> BytesResponse | None:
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
        return self.service.hit(key, fmt, if_none_match, CACHE_REVALIDATE)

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
