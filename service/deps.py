"""What the routes take from a request: the service object and the ``?format=`` choice.

The build and model routes are on the cache-hit path, so they use no ``Depends``:
each sub-dependency costs FastAPI a recursive solve per request (measured in
``bench/REPORT.md``). The service comes from the app state and the format is a
plain query parameter, resolved here.
"""

from typing import Annotated

from fastapi import HTTPException, Query, Request

from modellib.export import FORMATS, Format

from .responses import ModelService

FormatQuery = Annotated[
    str, Query(description="encoding of the model", json_schema_extra={"enum": list(FORMATS)})
]


def service(request: Request) -> ModelService:
    """The app's `ModelService` (made by `create_app`)."""
    return request.app.state.service


def resolve_format(name: str) -> Format:
    """The `Format` named by ``?format=``; 406 for an unknown one."""
    found = FORMATS.get(name)
    if found is None:
        raise HTTPException(
            406, f"format: unknown format {name!r}; choose one of {', '.join(FORMATS)}"
        )
    return found
