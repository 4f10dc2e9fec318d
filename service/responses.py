"""The HTTP side of a model: the one place its answer is written, hit or miss.

`ModelService` is the service object the routes and the cache-hit middleware
call. It names a result by `model_key` (a hash of recipe name, recipe version,
library version and the canonical parameters) and one representation of it by
`representation` (the key and the format: the file name of its content address,
also its ETag); `ModelService.hit` is the hit path, synchronous and
allocation-light: a 304 when ``If-None-Match`` names the representation (``*``
only for one that exists), else the cached `Entry`, a response over precomputed
headers (`without_body` for HEAD). `ModelService.respond` answers the hit, or a
refusal remembered for the key (`Rejections`), or waits for the `Tiers` under
the request timeout (and while its client is connected) and caches the `Entry`
per (key, format), one build per key at a time. `MODEL_RESPONSES` documents
these answers in OpenAPI.
"""

import asyncio
import math
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any

from starlette.responses import Response
from starlette.types import Receive

from modellib import export
from modellib.recipes import Recipe, model_key

from .builds import Builder, Built, KeyIndex
from .cache import ByteLRU
from .config import Settings
from .errors import BuildAbandonedError, BuildTimeoutError, RejectedParamsError
from .flight import Tiers

_REJECTION_ENTRIES = 4096  # keys whose refusal is answered again without a build
CACHE_IMMUTABLE = b"public, max-age=31536000, immutable"
CACHE_REVALIDATE = b"no-cache"


def extension(fmt: export.Format) -> str:
    """The file extension of a format, without its dot."""
    return fmt.extension.lstrip(".")


BY_EXTENSION = {extension(fmt): fmt for fmt in export.FORMATS.values()}


def representation(key: str, fmt: export.Format) -> str:
    """The name of one representation of a result: ``<key>.<ext>``.

    Everything that changes the bytes beside the parameters (the format, whose
    rigged forms have extensions of their own such as ``rig.glb``) is part of
    this name, so the content address and the ETag, both made from it, differ
    with the bytes.
    """
    return f"{key}.{extension(fmt)}"


def location(key: str, fmt: export.Format) -> bytes:
    """The content address of a representation: ``/api/models/<key>.<ext>``."""
    return f"/api/models/{representation(key, fmt)}".encode()


def etag(key: str, fmt: export.Format) -> bytes:
    """The strong ETag of a representation: its name, quoted (``"<key>.<ext>"``).

    The GLB's tag does not match the OBJ of the same key, so a cache that
    revalidates one format never gets a 304 for another.
    """
    return f'"{representation(key, fmt)}"'.encode()


class BytesResponse(Response):
    """A response over ready-made raw headers: no per-request header encoding."""

    def __init__(self, body: bytes, raw_headers: list[tuple[bytes, bytes]], status_code: int = 200):
        self.status_code = status_code
        self.body = body
        self.background = None
        self.raw_headers = raw_headers


def without_body(response: BytesResponse) -> BytesResponse:
    """The answer to HEAD: ``response``'s status and headers (Content-Length too), no body."""
    return BytesResponse(b"", response.raw_headers, response.status_code)


@dataclass(frozen=True, slots=True)
class Entry:
    """One cached result: the bytes of one model in one format, with their headers.

    ``headers`` are the raw content type and length, ETag, Content-Location and
    face (polygon), triangle and vertex counts; ``timing`` is the Server-Timing
    of the build.
    """

    body: bytes
    headers: list[tuple[bytes, bytes]] = field(repr=False)
    timing: bytes

    @classmethod
    def make(cls, key: str, fmt: export.Format, built: Built) -> "Entry":
        headers = [
            (b"content-type", fmt.media_type.encode()),
            (b"content-length", str(len(built.body)).encode()),
            (b"etag", etag(key, fmt)),
            (b"content-location", location(key, fmt)),
            (b"x-face-count", str(built.faces).encode()),
            (b"x-triangle-count", str(built.triangles).encode()),
            (b"x-vertex-count", str(built.vertices).encode()),
        ]
        timing = f"build;dur={built.build_ms:.1f}, encode;dur={built.encode_ms:.1f}".encode()
        return cls(built.body, headers, timing)

    @property
    def nbytes(self) -> int:
        return len(self.body)

    def response(self, cache_control: bytes, hit: bool) -> BytesResponse:
        """The 200 response; Server-Timing reports the build only when this request paid it."""
        cache, timing = (b"hit", b"cache;desc=hit") if hit else (b"miss", self.timing)
        extra = [(b"cache-control", cache_control), (b"x-cache", cache), (b"server-timing", timing)]
        return BytesResponse(self.body, self.headers + extra)


def not_modified(
    key: str,
    fmt: export.Format,
    if_none_match: str | None,
    cache_control: bytes,
    exists: bool = True,
) -> BytesResponse | None:
    """A 304 when ``If-None-Match`` names this representation, or is ``*`` and the
    representation ``exists`` (RFC 9110: ``*`` matches any current one), else None."""
    if not if_none_match:
        return None
    tag = etag(key, fmt).decode()
    for candidate in if_none_match.split(","):
        candidate = candidate.strip().removeprefix("W/")
        if candidate == tag or (candidate == "*" and exists):
            headers = [
                (b"etag", tag.encode()),
                (b"content-location", location(key, fmt)),
                (b"cache-control", cache_control),
            ]
            return BytesResponse(b"", headers, status_code=304)
    return None


class Rejections:
    """The last `RejectedParamsError` of each key refused, answered again like a hit."""

    def __init__(self, entries: int = _REJECTION_ENTRIES):
        self.entries = entries
        self._errors: OrderedDict[str, RejectedParamsError] = OrderedDict()

    def get(self, key: str) -> RejectedParamsError | None:
        return self._errors.get(key)

    def put(self, key: str, error: RejectedParamsError) -> None:
        self._errors[key] = error
        self._errors.move_to_end(key)
        if len(self._errors) > self.entries:
            self._errors.popitem(last=False)


async def _disconnected(receive: Receive) -> None:
    """Return when the client has gone (``http.disconnect``), after its body was read."""
    while (await receive())["type"] != "http.disconnect":
        pass


class ModelService:
    """Cache, request timeout and `Builder` behind every model answer.

    Attributes
    ----------
    cache : ByteLRU of `Entry` keyed by (key, format name)
    builder : the `Builder` that runs the misses
    index : the `KeyIndex` of the keys asked for, for `lookup`
    """

    def __init__(self, settings: Settings):
        self.cache: ByteLRU[Entry] = ByteLRU(settings.cache_bytes)
        self.timeout = settings.request_timeout
        self.builder = Builder(settings)
        self.index = KeyIndex()
        self.rejections = Rejections()
        self.tiers = Tiers(settings, self.builder, self.index)

    @property
    def builds(self) -> int:
        """Builds started: the misses that reached the worker pool."""
        return self.builder.builds

    def close(self) -> None:
        """Stop the worker pool (running builds finish first); a later build starts a new one."""
        self.builder.close()

    def hit(
        self, key: str, fmt: export.Format, if_none_match: str | None, cache_control: bytes
    ) -> BytesResponse | None:
        """The answer that needs no build, or None on a miss (no await, no pool).

        A 304 when ``If-None-Match`` names the result (``*``: when it is cached), else
        the cached 200.
        """
        entry = self.cache.get((key, fmt.name))
        unchanged = not_modified(key, fmt, if_none_match, cache_control, entry is not None)
        if unchanged is not None:
            return unchanged
        return None if entry is None else entry.response(cache_control, hit=True)

    async def respond(
        self,
        recipe: Recipe,
        canonical: dict[str, Any],
        fmt: export.Format,
        if_none_match: str | None,
        cache_control: bytes = CACHE_REVALIDATE,
        client: str | None = None,
        receive: Receive | None = None,
    ) -> BytesResponse:
        """The answer for ``recipe`` at ``canonical`` parameters: the `hit`, else the build.

        ``client`` (the address) is charged for a new build; with ``receive``, a
        client that hangs up stops waiting at once (a build nobody else waits for
        is dropped if it has not started). Raises `RejectedParamsError` (over a
        budget, or parameters the recipe rejects; remembered and raised again for
        the same key), `BusyError`, `BuildTimeoutError` and `BuildCrashedError`.
        """
        key = model_key(recipe, canonical)
        answer = self.hit(key, fmt, if_none_match, cache_control)
        if answer is not None:
            return answer
        rejected = self.rejections.get(key)
        if rejected is not None:
            raise rejected
        self.index.remember(key, recipe.name, canonical)

        async def create() -> Entry:
            built = await self.tiers.fetch(recipe, canonical, key, fmt, client)
            return Entry.make(key, fmt, built)

        with self.builder.admission.waiting(key):
            try:
                entry, hit = await self._wait(
                    self.cache.get_or_create((key, fmt.name), create), receive
                )
            except TimeoutError:
                raise BuildTimeoutError(max(1, math.ceil(self.timeout))) from None
            except RejectedParamsError as error:
                self.rejections.put(key, error)
                raise
        return entry.response(cache_control, hit)

    async def _wait(self, work: Any, receive: Receive | None) -> Any:
        """``await work`` under the request timeout, and while the client is there."""
        if receive is None:
            return await asyncio.wait_for(work, self.timeout)
        task = asyncio.ensure_future(work)
        gone = asyncio.ensure_future(_disconnected(receive))
        try:
            done, _ = await asyncio.wait(
                {task, gone}, timeout=self.timeout, return_when=asyncio.FIRST_COMPLETED
            )
        finally:
            gone.cancel()
        if task in done:
            return task.result()
        task.cancel()
        if gone in done:
            raise BuildAbandonedError()  # nobody reads this answer
        raise TimeoutError

    def lookup(self, key: str) -> tuple[Recipe, dict[str, Any]] | None:
        """The recipe and canonical parameters behind a key this process has seen."""
        return self.index.lookup(key)

    async def find(self, key: str) -> tuple[Recipe, dict[str, Any]] | None:
        """The recipe and canonical parameters behind a key this process has seen, or
        that the persistent store or Redis knows."""
        return await self.tiers.find(key)

    def knows(self, key: str, fmt: export.Format) -> bool:
        """Whether ``key`` in ``fmt`` is cached or can be rebuilt (a content address to answer)."""
        return (key, fmt.name) in self.cache or self.lookup(key) is not None


def _header(kind: str, description: str, **schema: Any) -> dict[str, Any]:
    return {"description": description, "schema": {"type": kind, **schema}}


_BINARY = {"schema": {"type": "string", "format": "binary"}}
#: Every media type of a model response, each bytes: GLB (the default) first, then
#: ``application/octet-stream`` for generators that know no model types (they take the
#: first type they recognise, and would read ``model/gltf+json`` as JSON), then the rest.
BINARY_CONTENT: dict[str, dict[str, Any]] = {
    export.FORMATS["glb"].media_type: _BINARY,
    "application/octet-stream": _BINARY,
    **{fmt.media_type: _BINARY for fmt in export.FORMATS.values()},
}
_ADDRESS_HEADERS = {
    "ETag": _header("string", "the representation, <key>.<ext>, quoted (strong)"),
    "Content-Location": _header("string", "the content address, /api/models/<key>.<ext>"),
    "Cache-Control": _header("string", "immutable for the content address, else no-cache"),
}
MODEL_RESPONSES: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "The model bytes, in the format asked for (GLB by default).",
        "headers": {
            **_ADDRESS_HEADERS,
            "X-Cache": _header(
                "string",
                "hit, or miss when this request waited for the build",
                enum=["hit", "miss"],
            ),
            "X-Face-Count": _header(
                "integer", "faces of the model as built: polygons (quads mostly), not triangles"
            ),
            "X-Triangle-Count": _header(
                "integer", "triangles of the fan-triangulated model (what GLB, STL and USDZ hold)"
            ),
            "X-Vertex-Count": _header("integer", "vertices of the model"),
            "Server-Timing": _header("string", "build and encode milliseconds on a miss"),
        },
        "content": BINARY_CONTENT,
    },
    304: {
        "description": "Not modified: If-None-Match names this result.",
        "headers": _ADDRESS_HEADERS,
    },
}
