"""The service's exceptions and their JSON answers: every failure says what was wrong, and where.

`RejectedParamsError` (parameters the schema accepts but no build can honour),
`BusyError`, `BuildTimeoutError` and `BuildCrashedError` are raised by the build
and HTTP sides; `add_handlers` maps them and the library's errors to statuses:
422 for invalid or unbuildable parameters, in FastAPI's field-level shape whose
``loc`` names the field (also for a recipe's cross-field check, when it raises
`ParameterError`), 404 for an unknown recipe, 429 with ``Retry-After`` when the
build queue (or the client's share of it) is full, 503 with ``Retry-After`` for
a build over the timeout or one that keeps stopping its worker, and a JSON 500
that names nothing for anything unexpected (the exception goes to the log).

Every answer is rendered by `SafeJSONResponse`: ASCII JSON, so that text the
client sent (a lone surrogate such as ``"\\ud800"`` is valid JSON, but not
UTF-8) comes back escaped instead of failing to encode. `ERRORS` documents the
answers in OpenAPI.
"""

import json
import logging
import math
from collections.abc import Mapping, Sequence
from typing import Any

from fastapi import FastAPI, Request
from fastapi.encoders import jsonable_encoder
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from pydantic import BaseModel
from starlette.exceptions import HTTPException as StarletteHTTPException

from modellib.errors import ParameterError
from modellib.recipes import UnknownRecipeError

log = logging.getLogger(__name__)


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


class BuildCrashedError(Exception):
    """The build stopped its worker twice (killed, out of memory): a 503, retry later."""

    def __init__(self, retry_after: int):
        super().__init__(retry_after)
        self.retry_after = retry_after


class BusyError(Exception):
    """The build queue, or this client's share of it, is full: a 429."""

    def __init__(self, retry_after: int, msg: str):
        super().__init__(retry_after, msg)
        self.retry_after, self.msg = retry_after, msg


class BuildAbandonedError(Exception):
    """Every request waiting for a build left before it started; it never ran."""


class SafeJSONResponse(JSONResponse):
    """JSON in ASCII: whatever text a client sent is escaped, never an encoding error."""

    def render(self, content: Any) -> bytes:
        text = json.dumps(content, ensure_ascii=True, allow_nan=False, separators=(",", ":"))
        return text.encode("ascii")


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
    408: {"model": Error, "description": "The request body did not arrive in time."},
    413: {"model": Error, "description": "Request body over the size limit."},
    415: {"model": Error, "description": "Request body is not JSON."},
    429: {
        "model": Error,
        "description": "Too many builds queued (or queued by this client); retry later.",
        "headers": {"Retry-After": {"schema": {"type": "integer"}, "description": "seconds"}},
    },
    503: {
        "model": Error,
        "description": "The build outlived the request timeout (it continues), or keeps "
        "stopping its worker; retry later.",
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
    return SafeJSONResponse({"detail": _finite(jsonable_encoder(items))}, status_code=422)


def rejection_detail(error: RejectedParamsError) -> list[dict[str, Any]]:
    """The 422 items of a rejection: one per blamed field, else one at ``["body"]``."""
    locs = [["body", name] for name in error.fields] or [["body"]]
    return [{"type": error.kind, "loc": loc, "msg": error.msg} for loc in locs]


async def _rejected_params(request: Request, error: RejectedParamsError) -> JSONResponse:
    return SafeJSONResponse({"detail": rejection_detail(error)}, status_code=422)


async def _unknown_recipe(request: Request, error: UnknownRecipeError) -> JSONResponse:
    return SafeJSONResponse({"detail": str(error)}, status_code=404)


def _retry(status: int, retry_after: int, detail: str) -> JSONResponse:
    headers = {"Retry-After": str(retry_after)}
    return SafeJSONResponse({"detail": detail}, status_code=status, headers=headers)


async def _timeout(request: Request, error: BuildTimeoutError) -> JSONResponse:
    detail = (
        f"the build is taking longer than the request timeout; retry in "
        f"{error.retry_after} s, when it will be cached"
    )
    return _retry(503, error.retry_after, detail)


async def _crashed(request: Request, error: BuildCrashedError) -> JSONResponse:
    detail = (
        f"the build stopped its worker twice (out of memory, or killed); retry in "
        f"{error.retry_after} s"
    )
    return _retry(503, error.retry_after, detail)


async def _busy(request: Request, error: BusyError) -> JSONResponse:
    return _retry(429, error.retry_after, error.msg)


async def _abandoned(request: Request, error: BuildAbandonedError) -> JSONResponse:
    return _retry(503, 1, "the build was cancelled before it started; retry")


async def _http(request: Request, error: StarletteHTTPException) -> Response:
    if error.status_code in (204, 304):
        return Response(status_code=error.status_code, headers=error.headers)
    return SafeJSONResponse(
        {"detail": error.detail}, status_code=error.status_code, headers=error.headers
    )


async def _internal(request: Request, error: Exception) -> JSONResponse:
    log.error("unexpected error answering %s %s", request.method, request.url.path, exc_info=error)
    return SafeJSONResponse({"detail": "internal error; it has been logged"}, status_code=500)


def add_handlers(app: FastAPI) -> None:
    """Register the exception handlers on ``app``."""
    app.add_exception_handler(RequestValidationError, _invalid_request)
    app.add_exception_handler(RejectedParamsError, _rejected_params)
    app.add_exception_handler(UnknownRecipeError, _unknown_recipe)
    app.add_exception_handler(BuildTimeoutError, _timeout)
    app.add_exception_handler(BuildCrashedError, _crashed)
    app.add_exception_handler(BusyError, _busy)
    app.add_exception_handler(BuildAbandonedError, _abandoned)
    app.add_exception_handler(StarletteHTTPException, _http)
    app.add_exception_handler(Exception, _internal)
