"""Content-addressed models: ``GET``/``HEAD /api/models/{key}.{ext}`` and ``{key}.json``.

The key is the one a build response named in its Content-Location. Cached
results are answered by `service.fastpath` before these routes run (both
through `ModelService`); here a result evicted from the cache is rebuilt from
the parameters this process remembers for the key, and a key it never saw is a
404. ``HEAD`` answers the same status and headers with no body.
``GET /api/models/{key}.json`` says what a key is: its recipe, the recipe's
version and the canonical parameters, enough to reopen it (the viewer's
``?key=`` links do).
"""

from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Path, Request, Response
from pydantic import BaseModel

from ..deps import client_address, service
from ..errors import ERRORS
from ..responses import BY_EXTENSION, CACHE_IMMUTABLE, MODEL_RESPONSES, without_body

router = APIRouter(prefix="/api/models", tags=["models"])

Key = Annotated[str, Path(description="content key, from a build's Content-Location")]
#: A plain string, not the `ModelFormat` enum: an unknown extension is a 404 (no such
#: resource), not a 422.
Extension = Annotated[
    str, Path(description=f"a format's file extension: {', '.join(BY_EXTENSION)}")
]


class ModelSource(BaseModel):
    """What a content key stands for: a recipe, its version and the canonical parameters."""

    key: str
    recipe: str
    version: int
    params: dict[str, Any]


def _unknown(key: str, ext: str) -> HTTPException:
    return HTTPException(404, f"key: no model {key}.{ext} (unknown key or extension)")


@router.get("/{key}.json", operation_id="get_model_source", responses={404: ERRORS[404]})
async def get_model_source(key: Key, request: Request) -> ModelSource:
    """The recipe, recipe version and canonical parameters behind content key ``key``."""
    found = await service(request).find(key)
    if found is None:
        raise _unknown(key, "json")
    recipe, canonical = found
    return ModelSource(key=key, recipe=recipe.name, version=recipe.version, params=canonical)


async def _model(key: str, ext: str, request: Request) -> Response:
    models = service(request)
    key, _, ext = f"{key}.{ext}".partition(".")  # keys have no dot, extensions may (rig.glb)
    fmt = BY_EXTENSION.get(ext)
    found = None if fmt is None else await models.find(key)
    if found is None:
        raise _unknown(key, ext)
    recipe, canonical = found
    return await models.respond(
        recipe,
        canonical,
        fmt,
        request.headers.get("if-none-match"),
        CACHE_IMMUTABLE,
        client=client_address(request),
        receive=request.receive,
    )


_ERRORS = {status: ERRORS[status] for status in (404, 503)}


@router.get(
    "/{key}.{ext}",
    operation_id="get_model",
    response_class=Response,
    responses={**MODEL_RESPONSES, **_ERRORS},
)
async def get_model(key: Key, ext: Extension, request: Request) -> Response:
    """The model with content key ``key``, encoded as extension ``ext`` (glb, gltf, obj, ...)."""
    return await _model(key, ext, request)


@router.head(
    "/{key}.{ext}",
    operation_id="head_model",
    response_class=Response,
    responses={
        **{status: {**answer, "content": {}} for status, answer in MODEL_RESPONSES.items()},
        **_ERRORS,
    },
)
async def head_model(key: Key, ext: Extension, request: Request) -> Response:
    """The headers ``GET`` would answer (length, ETag, counts), without the body."""
    return without_body(await _model(key, ext, request))
