"""What the routes take from a request: the service object and the ``?format=`` choice.

The build and model routes are on the cache-hit path, so they use no ``Depends``:
each sub-dependency costs FastAPI a recursive solve per request (measured in
``bench/REPORT.md``). The service comes from the app state and the format is a
plain query parameter, typed by `ModelFormat`: one enum, made from
`modellib.export.FORMATS`, that every build route shares (one schema in the
OpenAPI document, one type in a generated client). A value outside it is a 422
whose ``loc`` is ``["query", "format"]``.
"""

from enum import StrEnum
from typing import Annotated

from fastapi import Query, Request

from modellib.export import FORMATS, Format

from .responses import ModelService

ModelFormat = StrEnum("ModelFormat", {name: name for name in FORMATS})
ModelFormat.__doc__ = "The encoding of a model: " + ", ".join(
    f"{name} ({fmt.media_type})" for name, fmt in FORMATS.items()
)

FormatQuery = Annotated[ModelFormat, Query(description="encoding of the model")]


def service(request: Request) -> ModelService:
    """The app's `ModelService` (made by `create_app`)."""
    return request.app.state.service


def client_address(request: Request) -> str:
    """The address a request came from: what the per-client build limit counts."""
    return request.client.host if request.client is not None else "unknown"


def resolve_format(name: ModelFormat) -> Format:
    """The `Format` that ``?format=`` names."""
    return FORMATS[name.value]
