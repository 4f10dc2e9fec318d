"""From validated parameters to cached model bytes: the key, the build, the limits.

`ModelService` is the one service object the routes call. It names a result by
`model_key` (a hash of recipe name, recipe version, library version and the
canonical parameters), answers from the byte-bounded `ByteLRU` when it can, and
otherwise checks the face budget, runs `build_model` in a worker pool (threads
or processes) under the request timeout, and caches the encoded bytes per
(key, format). The hit path is synchronous and allocation-light: a dict lookup
and a response over precomputed headers.
"""

import asyncio
import json
import math
import multiprocessing
import time
from collections import OrderedDict
from concurrent.futures import Executor, ProcessPoolExecutor, ThreadPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

from pydantic import ValidationError
from starlette.responses import Response

from modellib import export, recipes
from modellib.errors import MeshTooLargeError, ParameterError
from modellib.recipes import Recipe, RecipeParams

from .cache import ByteLRU
from .config import Settings

CACHE_IMMUTABLE = b"public, max-age=31536000, immutable"
CACHE_REVALIDATE = b"no-cache"
_INDEX_ENTRIES = 16_384  # key -> parameters, to rebuild an evicted content address


class RejectedParamsError(Exception):
    """Parameters that pass the schema but cannot be built within the limits (a 422).

    ``loc`` is the field path inside the body (empty for the body as a whole).
    """

    def __init__(self, loc: tuple[str, ...], msg: str, kind: str):
        super().__init__(loc, msg, kind)
        self.loc, self.msg, self.kind = loc, msg, kind


class BuildTimeoutError(Exception):
    """The build outlived the request timeout; it goes on and lands in the cache."""

    def __init__(self, retry_after: int):
        super().__init__(retry_after)
        self.retry_after = retry_after


@dataclass(frozen=True, slots=True)
class Built:
    """What a worker returns: the encoded bytes and what it took to make them."""

    body: bytes
    faces: int
    vertices: int
    build_ms: float
    encode_ms: float


def build_model(name: str, params: RecipeParams, fmt: str, key: str, face_budget: int) -> Built:
    """Build recipe ``name`` and encode it as ``fmt``; runs in a pool worker.

    Raises `MeshTooLargeError` when the model has more than ``face_budget`` faces.
    """
    recipe = recipes.get(name)
    start = time.perf_counter()
    model = recipe.build(params)
    built = time.perf_counter()
    if model.num_faces > face_budget:
        raise MeshTooLargeError(
            f"faces: the model has {model.num_faces} faces, over the face budget of {face_budget}"
        )
    metadata = {
        "recipe": name,
        "recipe_version": recipe.version,
        "params": params.model_dump(mode="json"),
        "key": key,
    }
    body = export.export(model, fmt, metadata=metadata)
    encoded = time.perf_counter()
    return Built(
        body, model.num_faces, model.num_vertices, (built - start) * 1e3, (encoded - built) * 1e3
    )


def extension(fmt: export.Format) -> str:
    """The file extension of a format, without its dot."""
    return fmt.extension.lstrip(".")


BY_EXTENSION = {extension(fmt): fmt for fmt in export.FORMATS.values()}


class BytesResponse(Response):
    """A response over ready-made raw headers: no per-request header encoding."""

    def __init__(self, body: bytes, raw_headers: list[tuple[bytes, bytes]], status_code: int = 200):
        self.status_code = status_code
        self.body = body
        self.background = None
        self.raw_headers = raw_headers


@dataclass(frozen=True, slots=True)
class Entry:
    """One cached result: the bytes of one model in one format, with their headers.

    ``headers`` are the raw content type and length, ETag, Content-Location and
    face and vertex counts; ``timing`` is the Server-Timing of the build.
    """

    body: bytes
    headers: list[tuple[bytes, bytes]] = field(repr=False)
    timing: bytes

    @classmethod
    def make(cls, key: str, fmt: export.Format, built: Built) -> "Entry":
        headers = [
            (b"content-type", fmt.media_type.encode()),
            (b"content-length", str(len(built.body)).encode()),
            (b"etag", etag(key)),
            (b"content-location", location(key, fmt)),
            (b"x-face-count", str(built.faces).encode()),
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


def _header(kind: str, description: str, **schema: Any) -> dict[str, Any]:
    return {"description": description, "schema": {"type": kind, **schema}}


_ADDRESS_HEADERS = {
    "ETag": _header("string", "the result's key, quoted (strong)"),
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
            "X-Face-Count": _header("integer", "polygon faces of the model"),
            "X-Vertex-Count": _header("integer", "vertices of the model"),
            "Server-Timing": _header("string", "build and encode milliseconds on a miss"),
        },
        "content": {
            fmt.media_type: {"schema": {"type": "string", "format": "binary"}}
            for fmt in export.FORMATS.values()
        },
    },
    304: {
        "description": "Not modified: If-None-Match names this result.",
        "headers": _ADDRESS_HEADERS,
    },
}


def location(key: str, fmt: export.Format) -> bytes:
    """The content address of a result: ``/api/models/<key>.<ext>``."""
    return f"/api/models/{key}.{extension(fmt)}".encode()


def etag(key: str) -> bytes:
    """The strong ETag of a result: its key, quoted.

    Each format of a key has its own URL, so one tag per key is unambiguous.
    """
    return f'"{key}"'.encode()


def not_modified(
    key: str, fmt: export.Format, if_none_match: str | None, cache_control: bytes
) -> BytesResponse | None:
    """A 304 when ``If-None-Match`` names this result (or is ``*``), else None."""
    if not if_none_match:
        return None
    tag = etag(key).decode()
    for candidate in if_none_match.split(","):
        candidate = candidate.strip().removeprefix("W/")
        if candidate in ("*", tag):
            headers = [
                (b"etag", tag.encode()),
                (b"content-location", location(key, fmt)),
                (b"cache-control", cache_control),
            ]
            return BytesResponse(b"", headers, status_code=304)
    return None


class ModelService:
    """Cache, face budget, timeout and worker pool behind the model routes.

    Attributes
    ----------
    cache : ByteLRU of `Entry` keyed by (key, format name)
    builds : number of builds started (misses that reached the pool)
    """

    def __init__(self, settings: Settings):
        self.cache: ByteLRU[Entry] = ByteLRU(settings.cache_bytes)
        self.face_budget = settings.face_budget
        self.timeout = settings.request_timeout
        self.builds = 0
        self._pool_kind = settings.build_pool
        self._pool_size = settings.build_workers
        self._pool: Executor | None = None  # started on the first build, after close() too
        self._index: OrderedDict[str, tuple[str, str]] = OrderedDict()

    def _executor(self) -> Executor:
        if self._pool is None:
            if self._pool_kind == "process":
                context = multiprocessing.get_context("forkserver")
                context.set_forkserver_preload([__name__])  # workers share the imports
                self._pool = ProcessPoolExecutor(self._pool_size, mp_context=context)
            else:
                self._pool = ThreadPoolExecutor(self._pool_size, thread_name_prefix="procmod-build")
        return self._pool

    def close(self) -> None:
        """Stop the worker pool (running builds finish first); a later build starts a new one."""
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def cached(self, key: str, fmt: export.Format) -> Entry | None:
        """The cached entry, or None (the hit path: no await, no pool)."""
        return self.cache.get((key, fmt.name))

    async def model(
        self, recipe: Recipe, canonical: dict[str, Any], key: str, fmt: export.Format
    ) -> tuple[Entry, bool]:
        """``(entry, hit)`` for ``recipe`` at ``canonical`` parameters, building on a miss.

        Raises `RejectedParamsError` (over the face budget, or parameters the
        recipe rejects) and `BuildTimeoutError`.
        """
        entry = self.cached(key, fmt)
        if entry is not None:
            return entry, True
        self._remember(key, recipe.name, canonical)

        async def create() -> Entry:
            params = self._validate(recipe, canonical)
            self._check_estimate(recipe, params)
            self.builds += 1
            built = await self._run(recipe, params, fmt, key)
            return Entry.make(key, fmt, built)

        try:
            return await asyncio.wait_for(
                self.cache.get_or_create((key, fmt.name), create), self.timeout
            )
        except TimeoutError:
            raise BuildTimeoutError(max(1, math.ceil(self.timeout))) from None

    def lookup(self, key: str) -> tuple[Recipe, dict[str, Any]] | None:
        """The recipe and canonical parameters behind a key this process has seen."""
        found = self._index.get(key)
        if found is None:
            return None
        name, text = found
        try:
            recipe = recipes.get(name)
        except recipes.UnknownRecipeError:
            return None
        return recipe, json.loads(text)

    def _remember(self, key: str, name: str, canonical: dict[str, Any]) -> None:
        self._index[key] = (name, json.dumps(canonical))
        self._index.move_to_end(key)
        if len(self._index) > _INDEX_ENTRIES:
            self._index.popitem(last=False)

    @staticmethod
    def _validate(recipe: Recipe, canonical: dict[str, Any]) -> RecipeParams:
        try:
            return recipe.params(canonical)
        except ValidationError as error:  # only when rounding crossed a bound
            first = error.errors()[0]
            raise RejectedParamsError(
                tuple(map(str, first["loc"])), first["msg"], first["type"]
            ) from None

    def _check_estimate(self, recipe: Recipe, params: RecipeParams) -> None:
        """Reject before any work when the recipe's face estimate is over budget.

        The parameters named are those whose reset to the default lowers the estimate.
        """
        if recipe.estimate_faces is None:
            return
        estimate = recipe.estimate_faces(params)
        if estimate <= self.face_budget:
            return
        defaults = recipe.Params()
        culprits = [
            name
            for name in type(params).model_fields
            if getattr(params, name) != getattr(defaults, name)
            and recipe.estimate_faces(params.model_copy(update={name: getattr(defaults, name)}))
            < estimate
        ]
        loc = (culprits[0],) if len(culprits) == 1 else ()
        named = f"; lower {', '.join(culprits)}" if culprits else ""
        raise RejectedParamsError(
            loc,
            f"the model would have about {estimate} faces, over the face budget of "
            f"{self.face_budget}{named}",
            "face_budget",
        )

    async def _run(
        self, recipe: Recipe, params: RecipeParams, fmt: export.Format, key: str
    ) -> Built:
        loop = asyncio.get_running_loop()
        job = (build_model, recipe.name, params, fmt.name, key, self.face_budget)
        try:
            try:
                return await loop.run_in_executor(self._executor(), *job)
            except BrokenProcessPool:  # a worker died (e.g. out of memory): start afresh
                self.close()
                return await loop.run_in_executor(self._executor(), *job)
        except MeshTooLargeError as error:
            raise RejectedParamsError((), str(error), "face_budget") from None
        except ParameterError as error:
            loc = (error.param,) if error.param in recipe.Params.model_fields else ()
            raise RejectedParamsError(loc, str(error), "parameter") from None
