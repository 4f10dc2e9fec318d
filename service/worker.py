"""Batch builds on Celery: the app, its one task, and the batch record the task writes.

Redis is broker and result store. The task builds one item through the same
`service.flight.Tiers` as a replica (local folder, Redis, single flight), in
its own process (the Celery prefork pool is the build pool), and writes its
outcome to the batch record, idempotently, since builds are pure and may be
redelivered:

- ``pm1:batch:<id>`` a hash (recipe, format, total, created); ``...:started``;
- ``...:results`` a hash index -> item JSON, and ``...:done`` the set of
  finished indices: the batch's progress is ``SCARD done`` against the total;
- ``...:cancelled`` set by DELETE: the tasks still queued record "cancelled";
- ``...:attempts:<i>``: a build that keeps killing its worker is requeued
  (``task_reject_on_worker_lost``) and fails for good after `ATTEMPTS`.

Delivery (``wave2.md`` §5): ``task_acks_late`` and ``task_reject_on_worker_lost``,
so a killed worker's builds come back after ``PROCMOD_BATCH_VISIBILITY``
seconds; ``worker_prefetch_multiplier`` 1; a soft time limit per build (its
error is recorded) and a hard one 10 s later. Start it with ``python -m service
worker`` or ``procmod worker``; ``celery -A service.worker worker`` works too.
"""

import asyncio
import json
import logging
import time
from typing import Any

from celery import Celery, Task
from celery.exceptions import SoftTimeLimitExceeded
from redis.exceptions import RedisError

from modellib import export, recipes

from . import metrics
from .builds import Builder, KeyIndex
from .config import Settings, get_settings
from .errors import RejectedParamsError
from .flight import Tiers
from .store import PREFIX

log = logging.getLogger(__name__)

TASK = "procmod.build_item"
QUEUE = "procmod"
ATTEMPTS = 3
HARD_MARGIN = 10.0  # seconds between the soft and the hard time limit


def batch_key(batch_id: str, part: str = "") -> str:
    """Redis key of batch ``batch_id`` (its hash), or of one of its parts."""
    return f"{PREFIX}:batch:{batch_id}" + (f":{part}" if part else "")


def make_celery(settings: Settings) -> Celery:
    """The Celery app over ``settings.redis_url``, configured for pure, redeliverable builds."""
    url = settings.redis_url or "redis://127.0.0.1:6379/0"
    app = Celery("procmod", broker=url, backend=url, set_as_current=False)
    app.conf.update(
        task_default_queue=QUEUE,
        task_acks_late=True,
        task_reject_on_worker_lost=True,
        worker_prefetch_multiplier=1,
        task_soft_time_limit=settings.batch_time_limit,
        task_time_limit=settings.batch_time_limit + HARD_MARGIN,
        broker_transport_options={
            "visibility_timeout": settings.batch_visibility,
            # look for a dead worker's messages every quarter of the timeout (at most 10 s)
            "unacked_restore_interval": max(1, min(10, int(settings.batch_visibility / 4))),
            "unacked_restore_throttle": 1,
        },
        result_expires=settings.batch_expires,
        task_ignore_result=True,  # the batch record holds every outcome
        task_serializer="json",
        result_serializer="json",
        accept_content=["json"],
        worker_max_tasks_per_child=500,
        worker_max_memory_per_child=2_000_000,  # KiB: a child past it is replaced
        broker_connection_retry_on_startup=True,
        worker_hijack_root_logger=False,
    )
    app.task(name=TASK, bind=True, max_retries=20)(build_item)
    return app


class _Process:
    """One worker process's event loop and tiers, made on its first task (after the fork)."""

    def __init__(self, settings: Settings):
        self.settings = settings
        self.loop = asyncio.new_event_loop()
        builder = Builder(settings, inline=True)  # builds block: a thread renews their lock
        self.tiers = Tiers(settings, builder, KeyIndex(), blocking=True)


_PROCESS: _Process | None = None


def _process() -> _Process:
    global _PROCESS
    if _PROCESS is None:
        _PROCESS = _Process(get_settings())
    return _PROCESS


def build_item(
    task: Task, batch_id: str, index: int, recipe: str, canonical: dict[str, Any], fmt: str
) -> None:
    """Build item ``index`` of batch ``batch_id`` and record its outcome (the Celery task)."""
    process = _process()
    run = process.loop.run_until_complete
    try:
        try:
            run(_build_item(process, batch_id, index, recipe, canonical, fmt))
        except SoftTimeLimitExceeded:  # arrived while the loop waited, not in the build
            limit = process.settings.batch_time_limit
            item = _error(index, canonical, f"the build took longer than {limit:g} s")
            run(record(process, batch_id, index, item))
    except RedisError as error:  # the broker is Redis too: try again when it is back
        raise task.retry(exc=error, countdown=2) from None


def _error(index: int, canonical: dict[str, Any], message: str) -> dict[str, Any]:
    return {"index": index, "params": canonical, "error": message}


async def _build_item(
    process: _Process, batch_id: str, index: int, name: str, canonical: dict[str, Any], fmt: str
) -> None:
    redis = process.tiers.shared.client
    if await redis.sismember(batch_key(batch_id, "done"), index):
        return  # redelivered after it finished: nothing to do
    if await redis.exists(batch_key(batch_id, "cancelled")):
        await record(process, batch_id, index, _error(index, canonical, "cancelled"), "cancelled")
        return
    attempts_key = batch_key(batch_id, f"attempts:{index}")
    attempts = await redis.incr(attempts_key)
    await redis.expire(attempts_key, process.settings.batch_expires)
    if attempts > ATTEMPTS:
        message = f"gave up after {ATTEMPTS} attempts (the build kept stopping its worker)"
        await record(process, batch_id, index, _error(index, canonical, message), "failed")
        return
    await redis.set(batch_key(batch_id, "started"), 1, ex=process.settings.batch_expires)
    try:
        recipe = recipes.get(name)
        key = recipes.model_key(recipe, canonical)
        format_ = export.FORMATS[fmt]
        built = await process.tiers.fetch(recipe, canonical, key, format_)
    except RejectedParamsError as error:
        await record(process, batch_id, index, _error(index, canonical, error.msg), "failed")
        return
    except SoftTimeLimitExceeded:
        limit = process.settings.batch_time_limit
        item = _error(index, canonical, f"the build took longer than {limit:g} s")
        await record(process, batch_id, index, item, "failed")
        return
    item = {
        "index": index,
        "params": canonical,
        "key": key,
        "url": f"/api/models/{key}{format_.extension}",
        "faces": built.faces,
    }
    await record(process, batch_id, index, item)


async def record(
    process: _Process, batch_id: str, index: int, item: dict[str, Any], outcome: str = "built"
) -> None:
    """Store the outcome of one item (again, harmlessly, after a redelivery)."""
    redis = process.tiers.shared.client
    expires = process.settings.batch_expires
    await redis.hset(batch_key(batch_id, "results"), str(index), json.dumps(item))
    added = await redis.sadd(batch_key(batch_id, "done"), index)
    for part in ("results", "done"):
        await redis.expire(batch_key(batch_id, part), expires)
    if added:
        metrics.BATCH_ITEMS.labels(outcome).inc()


def __getattr__(name: str) -> Celery:
    """``app`` (what ``celery -A service.worker`` looks up), made from the environment on
    first use, so that importing this module configures nothing."""
    if name in ("app", "celery"):
        global _APP
        if _APP is None:
            _APP = make_celery(get_settings())
        return _APP
    raise AttributeError(name)


_APP: Celery | None = None


def main(concurrency: int | None = None, loglevel: str = "INFO") -> None:
    """Run a worker on the ``procmod`` queue until interrupted."""
    settings = get_settings()
    if not settings.redis_url:
        raise SystemExit("procmod worker: set PROCMOD_REDIS_URL (broker and result store)")
    argv = [
        "worker",
        f"--loglevel={loglevel}",
        f"--concurrency={concurrency or settings.build_workers}",
        "--pool=prefork",
        f"--queues={QUEUE}",
        f"--hostname=procmod-{int(time.time() * 1000) % 10**9}@%h",
    ]
    __getattr__("app").worker_main(argv)
