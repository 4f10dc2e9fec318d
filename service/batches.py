"""Batch jobs, the API side: many models from one request, on Celery or on the local pool.

A `BatchRequest` names a recipe and either its ``items`` (parameter sets) or
``vary`` ranges with a ``count`` and ``seed`` (seeded uniform draws inside each
range, over fixed ``params``). `plan` validates every item by the recipe's
schema (a 422 whose ``loc`` names the item and field, or the ``vary`` entry)
and checks the batch limit (413). `Batches` runs a plan:

- with ``PROCMOD_REDIS_URL``, as one Celery task per item (`service.worker`),
  refused with 429 when the queue holds ``PROCMOD_BATCH_MAX_QUEUED`` items;
  any replica reads its record;
- without Redis, or while Redis is unreachable, in this process: one item at a
  time through the same `Tiers` as the requests (so interactive builds keep the
  rest of the pool), recorded in memory.

Either way a batch answers the same `BatchStatus`.
"""

import asyncio
import contextlib
import json
import logging
import random
import secrets
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, Literal

from fastapi import HTTPException
from fastapi.exceptions import RequestValidationError
from pydantic import BaseModel, Field, ValidationError, model_validator
from redis.exceptions import RedisError

from modellib import export, recipes
from modellib.recipes import Recipe

from . import metrics
from .builds import Built
from .config import Settings
from .errors import RejectedParamsError, blamed_loc
from .flight import Tiers
from .worker import QUEUE, TASK, batch_key, make_celery

log = logging.getLogger(__name__)
State = Literal["queued", "running", "done", "failed", "cancelled"]
_LOCAL_BATCHES = 256  # finished local batches remembered


class BatchRequest(BaseModel):
    """Many models of one recipe: ``items``, or ``vary`` ranges with ``count`` and ``seed``."""

    recipe: str = Field(description="recipe name, as in /api/recipes")
    items: list[dict[str, Any]] | None = Field(
        None, description="parameter sets, each validated by the recipe's schema"
    )
    vary: dict[str, tuple[float, float]] | None = Field(
        None, description="parameter -> [low, high]: each item draws uniformly inside"
    )
    count: int | None = Field(None, ge=1, description="items to draw (with vary)")
    seed: int = Field(0, description="seed of the draws: the same seed, the same items")
    params: dict[str, Any] = Field(
        default_factory=dict, description="fixed parameters beside the varied ones"
    )
    format: str = Field("glb", description="encoding of every model", examples=["glb"])

    @model_validator(mode="after")
    def _one_source(self) -> "BatchRequest":
        if (self.items is None) == (self.vary is None):
            raise ValueError("give either items, or vary with count")
        if self.vary is not None and self.count is None:
            raise ValueError("vary needs count")
        return self


class BatchItem(BaseModel):
    """One finished item: its key, URL and face count, or its error."""

    index: int
    params: dict[str, Any]
    key: str | None = None
    url: str | None = None
    faces: int | None = None
    error: str | None = None


class BatchStatus(BaseModel):
    """A batch's progress: ``done`` of ``total`` finished, and the finished ``results``."""

    id: str
    recipe: str
    format: str
    state: State
    done: int
    total: int
    results: list[BatchItem] = Field(default_factory=list)


@dataclass
class Plan:
    """A validated batch: the recipe, the format and the canonical parameters per item."""

    recipe: Recipe
    fmt: export.Format
    items: list[dict[str, Any]]


def _invalid(loc: tuple[str | int, ...], msg: str, kind: str = "value_error") -> Exception:
    return RequestValidationError([{"type": kind, "loc": ("body", *loc), "msg": msg}])


def plan(request: BatchRequest, max_items: int) -> Plan:
    """Validate ``request`` into a `Plan` (422 for a bad item, 413 over ``max_items``)."""
    try:
        recipe = recipes.get(request.recipe)
    except recipes.UnknownRecipeError:
        raise _invalid(("recipe",), f"no recipe named {request.recipe!r}") from None
    fmt = export.FORMATS.get(request.format)
    if fmt is None:
        raise _invalid(("format",), f"choose one of {', '.join(export.FORMATS)}")
    size = len(request.items) if request.items is not None else request.count or 0
    if size > max_items:
        where = "items" if request.items is not None else "count"
        raise HTTPException(
            413, f"{where}: {size} items is over the batch limit of {max_items}; split the batch"
        )
    if request.items is not None:
        sets = [(item, ("items", index)) for index, item in enumerate(request.items)]
    else:
        sets = [(values, ()) for values in _draws(recipe, request)]
    items = []
    for values, loc in sets:
        try:
            params = recipe.Params.model_validate(values)
        except ValidationError as error:
            first = error.errors()[0]
            blamed = blamed_loc(first)
            where = loc + blamed if loc else _source(request, blamed)
            raise _invalid(where, first["msg"], first["type"]) from None
        items.append(recipes.canonical_params(params))
    return Plan(recipe, fmt, items)


def _source(request: BatchRequest, blamed: tuple[str | int, ...]) -> tuple[str | int, ...]:
    """Where a drawn item's error comes from: its ``vary`` range or its fixed ``params``."""
    name = blamed[0] if blamed else None
    if request.vary and name in request.vary:
        return ("vary", name)
    return ("params", *blamed) if blamed else ("params",)


def _draws(recipe: Recipe, request: BatchRequest) -> list[dict[str, Any]]:
    """``count`` parameter sets: seeded uniform draws in each ``vary`` range (integers
    for integer fields), over the fixed ``params``."""
    fields = recipe.Params.model_fields
    for name, (low, high) in (request.vary or {}).items():
        if name not in fields:
            raise _invalid(("vary", name), f"{recipe.name} has no parameter {name!r}")
        if low > high:
            raise _invalid(("vary", name), f"the range [{low}, {high}] is empty")
    rng = random.Random(request.seed)
    names = sorted(request.vary or {})
    draws = []
    for _ in range(request.count or 0):
        values = dict(request.params)
        for name in names:
            low, high = request.vary[name]
            if fields[name].annotation is int:
                values[name] = rng.randint(int(low), int(high))
            else:
                values[name] = rng.uniform(low, high)
        draws.append(values)
    return draws


@dataclass
class _LocalBatch:
    id: str
    plan: Plan
    results: dict[int, BatchItem] = field(default_factory=dict)
    cancelled: bool = False
    started: bool = False
    created: float = field(default_factory=time.time)
    task: asyncio.Task[None] | None = None


def _state(done: int, total: int, started: bool, cancelled: bool, failed: int) -> State:
    if cancelled and done < total:
        return "cancelled"
    if done >= total:
        return "failed" if total and failed == total else "done"
    return "running" if started or done else "queued"


def _item(
    index: int, canonical: dict[str, Any], fmt: export.Format, key: str, built: Built
) -> BatchItem:
    url = f"/api/models/{key}{fmt.extension}"
    return BatchItem(index=index, params=canonical, key=key, url=url, faces=built.faces)


class Batches:
    """Runs plans on Celery when Redis is configured and reachable, else in this process."""

    def __init__(self, settings: Settings, tiers: Tiers):
        self.settings = settings
        self.tiers = tiers
        self.max_items = settings.batch_max_items
        self.max_queued = settings.batch_max_queued
        self._local: OrderedDict[str, _LocalBatch] = OrderedDict()
        self._slot = asyncio.Semaphore(1)  # one local item at a time: requests keep the pool
        self._celery = None
        if tiers.shared is not None:
            self._celery = make_celery(settings)

    # -- submitting --------------------------------------------------------------------------

    async def submit(self, request: BatchRequest) -> BatchStatus:
        """Validate and queue ``request``; raises 413, 422 or 429 (HTTP errors)."""
        batch = plan(request, self.max_items)
        batch_id = secrets.token_hex(12)
        if self._celery is not None and not self.tiers.degraded:
            try:
                return await self._submit_shared(batch_id, batch)
            except RedisError:
                self.tiers.shared.breaker.failure(True)  # fall back to the local pool
        return self._submit_local(batch_id, batch)

    def _submit_local(self, batch_id: str, batch: Plan) -> BatchStatus:
        queued = sum(len(b.plan.items) - len(b.results) for b in self._local.values())
        if queued + len(batch.items) > self.max_queued:
            raise _busy(queued, self.max_queued)
        local = _LocalBatch(batch_id, batch)
        self._local[batch_id] = local
        self._forget_old()
        local.task = asyncio.ensure_future(self._run_local(local))
        return self._local_status(local)

    async def _submit_shared(self, batch_id: str, batch: Plan) -> BatchStatus:
        redis = self.tiers.shared.client
        queued = await self._queued_shared()
        if queued + len(batch.items) > self.max_queued:
            raise _busy(queued, self.max_queued)
        meta = {
            "recipe": batch.recipe.name,
            "format": batch.fmt.name,
            "total": len(batch.items),
            "created": time.time(),
        }
        await redis.hset(batch_key(batch_id), mapping=meta)
        await redis.expire(batch_key(batch_id), self.settings.batch_expires)
        await asyncio.to_thread(self._send, batch_id, batch)
        metrics.BATCH_ITEMS_QUEUED.set(queued + len(batch.items))
        return BatchStatus(
            id=batch_id,
            recipe=batch.recipe.name,
            format=batch.fmt.name,
            state="queued",
            done=0,
            total=len(batch.items),
        )

    def _send(self, batch_id: str, batch: Plan) -> None:
        with self._celery.producer_or_acquire() as producer:
            for index, canonical in enumerate(batch.items):
                self._celery.send_task(
                    TASK,
                    args=(batch_id, index, batch.recipe.name, canonical, batch.fmt.name),
                    queue=QUEUE,
                    producer=producer,
                )

    # -- running locally ---------------------------------------------------------------------

    async def _run_local(self, local: _LocalBatch) -> None:
        fmt = local.plan.fmt
        recipe = local.plan.recipe
        for index, canonical in enumerate(local.plan.items):
            if local.cancelled:
                break
            async with self._slot:
                if local.cancelled:
                    break
                local.started = True
                key = recipes.model_key(recipe, canonical)
                try:
                    built = await self.tiers.fetch(recipe, canonical, key, fmt)
                    local.results[index] = _item(index, canonical, fmt, key, built)
                    metrics.BATCH_ITEMS.labels("built").inc()
                except RejectedParamsError as error:
                    local.results[index] = BatchItem(index=index, params=canonical, error=error.msg)
                    metrics.BATCH_ITEMS.labels("failed").inc()
                except Exception:  # a broken build (a timeout, a dead pool) must not stop the batch
                    log.exception("batch %s item %d", local.id, index)
                    message = "the build failed; retry the item alone to see why"
                    local.results[index] = BatchItem(index=index, params=canonical, error=message)
                    metrics.BATCH_ITEMS.labels("failed").inc()

    def _forget_old(self) -> None:
        expired = time.time() - self.settings.batch_expires
        for batch_id, local in list(self._local.items()):
            finished = local.task is not None and local.task.done()
            if local.created < expired or (finished and len(self._local) > _LOCAL_BATCHES):
                del self._local[batch_id]

    def _local_status(self, local: _LocalBatch) -> BatchStatus:
        results = [local.results[i] for i in sorted(local.results)]
        total = len(local.plan.items)
        failed = sum(1 for item in results if item.error)
        done = len(results)
        return BatchStatus(
            id=local.id,
            recipe=local.plan.recipe.name,
            format=local.plan.fmt.name,
            state=_state(done, total, local.started, local.cancelled, failed),
            done=done,
            total=total,
            results=results,
        )

    # -- reading and cancelling --------------------------------------------------------------

    async def status(self, batch_id: str) -> BatchStatus | None:
        """The batch's status, or None for an unknown id (503 when Redis is unreachable)."""
        local = self._local.get(batch_id)
        if local is not None:
            return self._local_status(local)
        if self._celery is None:
            return None
        try:
            return await self._shared_status(batch_id)
        except RedisError:
            self.tiers.shared.breaker.failure(True)
            raise _unreachable() from None

    async def _shared_status(self, batch_id: str) -> BatchStatus | None:
        redis = self.tiers.shared.client
        meta = await redis.hgetall(batch_key(batch_id))
        if not meta:
            return None
        raw = await redis.hgetall(batch_key(batch_id, "results"))
        done = await redis.scard(batch_key(batch_id, "done"))
        started = await redis.exists(batch_key(batch_id, "started"))
        cancelled = await redis.exists(batch_key(batch_id, "cancelled"))
        results = sorted(
            (BatchItem.model_validate(json.loads(value)) for value in raw.values()),
            key=lambda item: item.index,
        )
        total = int(meta[b"total"])
        failed = sum(1 for item in results if item.error)
        return BatchStatus(
            id=batch_id,
            recipe=meta[b"recipe"].decode(),
            format=meta[b"format"].decode(),
            state=_state(done, total, bool(started), bool(cancelled), failed),
            done=done,
            total=total,
            results=results,
        )

    async def cancel(self, batch_id: str) -> BatchStatus | None:
        """Cancel the items not started yet; the batch's status, or None for an unknown id."""
        local = self._local.get(batch_id)
        if local is not None:
            local.cancelled = True
            return self._local_status(local)
        if self._celery is None:
            return None
        try:
            redis = self.tiers.shared.client
            if not await redis.exists(batch_key(batch_id)):
                return None
            await redis.set(batch_key(batch_id, "cancelled"), 1, ex=self.settings.batch_expires)
            return await self._shared_status(batch_id)
        except RedisError:
            self.tiers.shared.breaker.failure(True)
            raise _unreachable() from None

    async def queued(self) -> int:
        """Batch items waiting or running, here and (when shared) on the Celery queue."""
        count = sum(
            len(b.plan.items) - len(b.results) for b in self._local.values() if not b.cancelled
        )
        if self._celery is not None and not self.tiers.degraded:
            with contextlib.suppress(RedisError):
                count += await self._queued_shared()
        metrics.BATCH_ITEMS_QUEUED.set(count)
        return count

    async def _queued_shared(self) -> int:
        """Messages on the queue plus those delivered and not yet acknowledged."""
        redis = self.tiers.shared.client
        return int(await redis.llen(QUEUE)) + int(await redis.hlen("unacked"))

    async def close(self) -> None:
        for local in self._local.values():
            if local.task is not None:
                local.task.cancel()


def _busy(queued: int, limit: int) -> HTTPException:
    return HTTPException(
        429,
        f"count: {queued} batch items are queued, and this batch would pass the limit of "
        f"{limit}; retry when some have finished",
        headers={"Retry-After": "10"},
    )


def _unreachable() -> HTTPException:
    return HTTPException(
        503,
        "id: the batch records are in Redis, which is unreachable; retry soon",
        headers={"Retry-After": "5"},
    )
