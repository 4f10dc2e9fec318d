"""What the routes take from a request: the service, ``?format=``, ``?rig=``, ``?animation=``.

The build and model routes are on the cache-hit path, so they use no ``Depends``:
each sub-dependency costs FastAPI a recursive solve per request (measured in
``bench/REPORT.md``). The service comes from the app state and the format is a
plain query parameter, typed by `ModelFormat`: one enum, made from
`modellib.export.FORMATS`, that every build route shares (one schema in the
OpenAPI document, one type in a generated client). A value outside it is a 422
whose ``loc`` is ``["query", "format"]``. ``?rig=true`` asks for the format's
rigged form (`modellib.export.rigged`), a format of its own with its own key,
ETag and content address; for a format without one it is a 422 at
``["query", "rig"]``. ``?animation=walk`` asks for the rigged form with that
animation (rigged whatever ``?rig=`` says).
"""

from enum import StrEnum
from typing import Annotated

from fastapi import Query, Request
from fastapi.exceptions import RequestValidationError

from modellib.errors import ExportError
from modellib.export import ANIMATIONS, PLAIN_FORMATS, Format, rigged

from .responses import ModelService

ModelFormat = StrEnum("ModelFormat", {name: name for name in PLAIN_FORMATS})
ModelFormat.__doc__ = "The encoding of a model: " + ", ".join(
    f"{name} ({fmt.media_type})" for name, fmt in PLAIN_FORMATS.items()
)

FormatQuery = Annotated[ModelFormat, Query(description="encoding of the model")]
RigQuery = Annotated[
    bool,
    Query(description="add a skeleton in the part tree and skin the mesh to it (glb, gltf)"),
]
ModelAnimation = StrEnum("ModelAnimation", {name: name for name in ANIMATIONS})
ModelAnimation.__doc__ = "A looping animation of the rig: " + ", ".join(ANIMATIONS)
AnimationQuery = Annotated[
    ModelAnimation | None, Query(description="add a looping animation of the rig (implies rig)")
]


def service(request: Request) -> ModelService:
    """The app's `ModelService` (made by `create_app`)."""
    return request.app.state.service


def client_address(request: Request) -> str:
    """The address a request came from: what the per-client build limit counts."""
    return request.client.host if request.client is not None else "unknown"


def resolve_format(
    name: ModelFormat, rig: bool = False, animation: ModelAnimation | None = None
) -> Format:
    """The `Format` that ``?format=`` names, in its rigged form with ``?rig=true`` or an
    ``?animation=``."""
    fmt = PLAIN_FORMATS[name.value]
    if not rig and animation is None:
        return fmt
    try:
        return rigged(fmt, None if animation is None else animation.value)
    except ExportError as err:
        field = "rig" if animation is None else "animation"
        raise RequestValidationError(
            [{"type": "value_error", "loc": ("query", field), "msg": str(err), "input": fmt.name}]
        ) from None
