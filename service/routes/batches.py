"""Batch jobs: ``POST /api/batches`` (202 + Location), ``GET`` and ``DELETE /api/batches/{id}``.

The routes only parse; `service.batches.Batches` (made by `create_app`) plans,
queues, reads and cancels.
"""

from fastapi import APIRouter, HTTPException, Request, Response

from ..batches import Batches, BatchRequest, BatchStatus
from ..errors import ERRORS, Error

router = APIRouter(prefix="/api/batches", tags=["batches"])

_LIMITS = {
    400: ERRORS[400],
    415: ERRORS[415],
    413: {"model": Error, "description": "More items than PROCMOD_BATCH_MAX_ITEMS."},
    429: {
        "model": Error,
        "description": "The queue is full (PROCMOD_BATCH_MAX_QUEUED); retry later.",
        "headers": {"Retry-After": {"schema": {"type": "integer"}, "description": "seconds"}},
    },
}
_UNKNOWN = {404: {"model": Error, "description": "No batch with this id."}}


def _batches(request: Request) -> Batches:
    return request.app.state.batches


def _unknown(batch_id: str) -> HTTPException:
    return HTTPException(404, f"id: no batch {batch_id!r} (unknown, or expired)")


@router.post("", operation_id="submit_batch", status_code=202, responses=_LIMITS)
async def submit_batch(body: BatchRequest, request: Request, response: Response) -> BatchStatus:
    """Queue one build per item; poll the ``Location`` for progress and results."""
    status = await _batches(request).submit(body)
    response.headers["Location"] = f"/api/batches/{status.id}"
    return status


@router.get("/{batch_id}", operation_id="get_batch", responses=_UNKNOWN)
async def get_batch(batch_id: str, request: Request) -> BatchStatus:
    """State (queued, running, done, failed, cancelled), progress and finished results."""
    status = await _batches(request).status(batch_id)
    if status is None:
        raise _unknown(batch_id)
    return status


@router.delete("/{batch_id}", operation_id="cancel_batch", responses=_UNKNOWN)
async def cancel_batch(batch_id: str, request: Request) -> BatchStatus:
    """Cancel the items not yet started (finished ones stay fetchable)."""
    status = await _batches(request).cancel(batch_id)
    if status is None:
        raise _unknown(batch_id)
    return status
