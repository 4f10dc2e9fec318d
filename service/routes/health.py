"""Liveness: ``GET /healthz`` answers while the event loop runs, with the version."""

from fastapi import APIRouter
from pydantic import BaseModel

import modellib

router = APIRouter(tags=["health"])


class Health(BaseModel):
    """The service is up; ``version`` is the library version in every cache key."""

    status: str
    version: str


@router.get("/healthz", operation_id="healthz")
async def healthz() -> Health:
    """Liveness probe (also the Docker HEALTHCHECK)."""
    return Health(status="ok", version=modellib.__version__)
