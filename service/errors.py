"""The service's exceptions and their JSON answers: every failure says what was wrong, and where.

`RejectedParamsError` (parameters the schema accepts but no build can honour)
and `BuildTimeoutError` are raised by the build and HTTP sides; `add_handlers`
maps them and the library's errors to statuses: 422 for invalid or unbuildable
parameters, in FastAPI's field-level shape whose ``loc`` names the field (also
for a recipe's cross-field check, when it raises `ParameterError`), 404 for an
unknown recipe, 503 with ``Retry-After`` for a build over the timeout, and a
JSON 500 for anything unexpected. `ERRORS` documents them in OpenAPI.
"""

import math
from collections.abc import Mapping, Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel

from modellib.errors import ParameterError
from modellib.recipes import UnknownRecipeError


class RejectedParamsError(Exception):
    """Parameters that pass the schema but cannot be built within the limits (a 422).

    ``fields`` names the parameters to change, each answered as its own error
    item; empty blames the parameters as a whole (``loc`` is ``["body"]``).
    """

    def __init__(self, kind: str, msg: str, fields: Sequence[str] = ()):
        super().__init__(kind, msg, tuple(fields))
        self.kind, self.msg, self.fields = kind, msg, tuple(fields)


class BuildTimeoutError(Exception):
    """The build outlived the request timeout; it goes on and lands in the cache."""

    def __init__(self, retry_after: int):
        super().__init__(retry_after)
        self.retry_after = retry_after


_MODEL_LOCS = ((), ("body",))


def blamed_loc(error: Mapping[str, Any]) -> tuple[str | int, ...]:
    """The ``loc`` of one pydantic error, naming the field a model-level check blames.

    A recipe's cross-field validator that raises `ParameterError` reaches
    pydantic with the model's own ``loc`` (``()`` when the parameters are
    validated directly, ``("body",)`` in a request); its ``param`` is the field.
    """
    loc = tuple(error["loc"])
    cause = (error.get("ctx") or {}).get("error")
    if isinstance(cause, ParameterError) and loc in _MODEL_LOCS:
        return (*loc, cause.param)
    return loc


class Error(BaseModel):
    """An error: ``detail`` says what was wrong."""

    detail: str


ERRORS: dict[int, dict[str, Any]] = {
    400: {"model": Error, "description": "The body cannot be decoded (not UTF-8 text)."},
    404: {"model": Error, "description": "Unknown recipe or model key."},
    413: {"model": Error, "description": "Request body over the size limit."},
    415: {"model": Error, "description": "Request body is not JSON."},
    503: {
        "model": Error,
        "description": "The build outlived the request timeout; it continues, retry later.",
        "headers": {"Retry-After": {"schema": {"type": "integer"}, "description": "seconds"}},
    },
}


def _finite(value: Any) -> Any:
    """``value`` with non-finite floats replaced by their names (JSON has no NaN)."""
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


async def _invalid_request(request: Request, error: RequestValidationError) -> JSONResponse:
    items = [{**item, "loc": blamed_loc(item)} for item in error.errors()]
    return JSONResponse({"detail": _finite(jsonable_encoder(items))}, status_code=422)


async def _rejected_params(request: Request, error: RejectedParamsError) -> JSONResponse:
    locs = [["body", name] for name in error.fields] or [["body"]]
    detail = [{"type": error.kind, "loc": loc, "msg": error.msg} for loc in locs]
    return JSONResponse({"detail": detail}, status_code=422)


async def _unknown_recipe(request: Request, error: UnknownRecipeError) -> JSONResponse:
    return JSONResponse({"detail": str(error)}, status_code=404)


async def _timeout(request: Request, error: BuildTimeoutError) -> JSONResponse:
    return JSONResponse(
        {
            "detail": f"the build is taking longer than the request timeout; retry in "
            f"{error.retry_after} s, when it will be cached"
        },
        status_code=503,
        headers={"Retry-After": str(error.retry_after)},
    )


async def _internal(request: Request, error: Exception) -> JSONResponse:
    return JSONResponse(
        {"detail": f"internal error: {type(error).__name__}: {error}"}, status_code=500
    )


def add_handlers(app: FastAPI) -> None:
    """Register the exception handlers on ``app``."""
    app.add_exception_handler(RequestValidationError, _invalid_request)
    app.add_exception_handler(RejectedParamsError, _rejected_params)
    app.add_exception_handler(UnknownRecipeError, _unknown_recipe)
    app.add_exception_handler(BuildTimeoutError, _timeout)
    app.add_exception_handler(Exception, _internal)
