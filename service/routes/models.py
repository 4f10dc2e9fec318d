"""Content-addressed models: ``GET /api/models/{key}.{ext}``, immutable and cacheable.

The key is the one a build response named in its ETag and Content-Location.
Cached results are answered by `service.fastpath` before this route runs (both
through `ModelService`); here a result evicted from the cache is rebuilt from
the parameters this process remembers for the key, and a key it never saw is a 404.
"""

from fastapi import APIRouter, HTTPException, Request, Response

from ..deps import service
from ..errors import ERRORS
from ..responses import BY_EXTENSION, CACHE_IMMUTABLE, MODEL_RESPONSES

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
    recipe, canonical = found
    return await models.respond(
        recipe, canonical, fmt, request.headers.get("if-none-match"), CACHE_IMMUTABLE
    )
