"""Dependency aliases for the routes: the service object, the JSON guard, the format.

Every dependency here is ``async def`` so that FastAPI calls it on the event
loop; a plain ``def`` would cost a threadpool hop on every request.
"""

from typing import Annotated

from fastapi import Depends, HTTPException, Query, Request

from modellib.export import FORMATS, Format

from .builds import ModelService


async def get_service(request: Request) -> ModelService:
    """The app's `ModelService` (made by `create_app`)."""
    return request.app.state.service


async def require_json(request: Request) -> None:
    """415 unless a non-empty body is declared as JSON (no Content-Type is read as JSON)."""
    content_type = request.headers.get("content-type")
    if content_type is None or not await request.body():
        return
    media_type = content_type.partition(";")[0].strip().lower()
    if media_type != "application/json" and not media_type.endswith("+json"):
        raise HTTPException(
            415, f"Content-Type: expected application/json, got {media_type or 'nothing'!r}"
        )


async def get_format(
    format: Annotated[
        str,
        Query(
            description="encoding of the model",
            json_schema_extra={"enum": list(FORMATS)},
        ),
    ] = "glb",
) -> Format:
    """The `Format` named by ``?format=``; 406 for an unknown one."""
    found = FORMATS.get(format)
    if found is None:
        raise HTTPException(
            406, f"format: unknown format {format!r}; choose one of {', '.join(FORMATS)}"
        )
    return found


ServiceDep = Annotated[ModelService, Depends(get_service)]
FormatDep = Annotated[Format, Depends(get_format)]
