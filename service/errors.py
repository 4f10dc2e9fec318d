"""Error responses: every failure is JSON that says what was wrong.

`add_handlers` maps the library's and the service's exceptions to statuses:
422 for invalid or unbuildable parameters (FastAPI's field-level shape), 404
for an unknown recipe, 503 with ``Retry-After`` for a build over the timeout,
and a JSON 500 for anything unexpected. `ERRORS` documents them in OpenAPI.
"""

import math
from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from pydantic import BaseModel

from modellib.recipes import UnknownRecipeError

from .builds import BuildTimeoutError, RejectedParamsError


class Error(BaseModel):
    """An error: ``detail`` says what was wrong."""

    detail: str


ERRORS: dict[int, dict[str, Any]] = {
    400: {"model": Error, "description": "The body cannot be decoded (not UTF-8 text)."},
    404: {"model": Error, "description": "Unknown recipe or model key."},
    406: {"model": Error, "description": "Unknown ?format=."},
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
    return JSONResponse({"detail": _finite(jsonable_encoder(error.errors()))}, status_code=422)


async def _rejected_params(request: Request, error: RejectedParamsError) -> JSONResponse:
    detail = [{"type": error.kind, "loc": ["body", *error.loc], "msg": error.msg}]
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
