"""Operations: ``GET /healthz`` (liveness, and whether Redis is shared) and ``GET /metrics``."""

from fastapi import APIRouter, Request, Response
from pydantic import BaseModel

import modellib

from .. import metrics

router = APIRouter(tags=["health"])


class Health(BaseModel):
    """The service is up: ``ok``, or ``degraded`` while a configured Redis is unreachable
    (answers come from this replica's own cache and builds); ``version`` is the library
    version in every cache key."""

    status: str
    version: str


@router.get("/healthz", operation_id="healthz")
async def healthz(request: Request) -> Health:
    """Liveness probe (also the Docker HEALTHCHECK): 200 while the event loop runs."""
    status = await request.app.state.service.tiers.health()
    return Health(status=status, version=modellib.__version__)


@router.get("/metrics", include_in_schema=False)
async def prometheus(request: Request) -> Response:
    """This replica's figures in the Prometheus text format."""
    await request.app.state.batches.queued()
    return Response(metrics.exposition(), media_type=metrics.CONTENT_TYPE)
