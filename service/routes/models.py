"""Content-addressed models: ``GET /api/models/{key}.{ext}``, immutable and cacheable.

The key is the one a build response named in its ETag and Content-Location.
Cached results are answered by `service.fastpath` before this route runs; here
a result evicted from the cache is rebuilt from the parameters this process
remembers for the key, and a key it never saw is a 404.
"""

from fastapi import APIRouter, HTTPException, Request, Response

from ..builds import BY_EXTENSION, CACHE_IMMUTABLE, MODEL_RESPONSES, not_modified
from ..deps import service
from ..errors import ERRORS

router = APIRouter(prefix="/api/models", tags=["models"])


@router.get(
    "/{key}.{ext}",
    operation_id="get_model",
    response_class=Response,
    responses={**MODEL_RESPONSES, **{status: ERRORS[status] for status in (404, 503)}},
)
async def get_model(key: str, ext: str, request: Request) -> Response:
    """The model with content key ``key``, encoded as extension ``ext`` (glb, gltf, obj, ...)."""
    models = service(request)
    fmt = BY_EXTENSION.get(ext)
    found = None if fmt is None else models.lookup(key)
    if found is None:
        raise HTTPException(404, f"key: no model {key}.{ext} (unknown key or extension)")
    unchanged = not_modified(key, fmt, request.headers.get("if-none-match"), CACHE_IMMUTABLE)
    if unchanged is not None:
        return unchanged
    entry, hit = await models.model(*found, key, fmt)
    return entry.response(CACHE_IMMUTABLE, hit)
