"""What the service is doing, in the Prometheus format (prometheus-client): ``GET /metrics``.

Counters count real events, each where it happens: `BUILDS` in the one branch
that runs a build (a request that waited for another replica's build is a
`FLIGHT_WAITS`, not a build), `CACHE_HITS` and `CACHE_MISSES` per tier
(``memory``, ``disk``, ``redis``) where that tier is read. Every process keeps
its own figures, so a test or a dashboard sums them over replicas.

Under ``uvicorn --workers N`` and a prefork Celery worker the figures live in
several processes of one replica: the ``serve`` and ``worker`` commands point
prometheus-client's multiprocess mode at a fresh folder (``PROMETHEUS_MULTIPROC_DIR``,
set before this module is first imported), and `exposition` then merges every
process's figures.
"""

import os

from prometheus_client import (
    CONTENT_TYPE_LATEST,
    REGISTRY,
    CollectorRegistry,
    Counter,
    Gauge,
    Histogram,
    generate_latest,
    multiprocess,
)

_MULTIPROC = "PROMETHEUS_MULTIPROC_DIR"
CONTENT_TYPE = CONTENT_TYPE_LATEST

BUILDS = Counter("procmod_builds", "Builds run (not waits for another build)", ["recipe"])
BUILD_SECONDS = Histogram(
    "procmod_build_seconds",
    "Seconds one build took in its worker (build and encode)",
    ["recipe"],
    buckets=(0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1, 2.5, 5, 10, 30, 60),
)
BUILDS_IN_FLIGHT = Gauge(
    "procmod_builds_in_flight", "Builds running now", multiprocess_mode="livesum"
)
CACHE_HITS = Counter("procmod_cache_hits", "Lookups answered by a tier", ["tier"])
CACHE_MISSES = Counter("procmod_cache_misses", "Lookups a tier could not answer", ["tier"])
FLIGHT_WAITS = Counter(
    "procmod_flight_waits", "Builds this process waited for instead of running (single flight)"
)
BUILDS_REFUSED = Counter(
    "procmod_builds_refused", "Builds refused with 429 (queue or client share full)"
)
BUILDS_ABANDONED = Counter(
    "procmod_builds_abandoned", "Queued builds dropped before they started (no waiter left)"
)
POOL_GENERATIONS = Counter(
    "procmod_pool_generations",
    "Worker pools replaced: broken (a worker died) or retired (builds or memory)",
    ["reason"],
)
REDIS_ERRORS = Counter("procmod_redis_errors", "Redis calls that failed (answered locally)")
BATCH_ITEMS_QUEUED = Gauge(
    "procmod_batch_items_queued",
    "Batch items accepted and not yet finished",
    multiprocess_mode="mostrecent",
)
BATCH_ITEMS = Counter("procmod_batch_items", "Batch items finished", ["outcome"])

MEMORY_HITS = CACHE_HITS.labels("memory")  # bound once: the hit path counts every request


def exposition() -> bytes:
    """Every figure of this replica, in the text format (merged over its processes)."""
    if os.environ.get(_MULTIPROC):
        registry = CollectorRegistry()
        multiprocess.MultiProcessCollector(registry)
        return generate_latest(registry)
    return generate_latest(REGISTRY)
