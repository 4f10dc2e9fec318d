"""A byte-bounded LRU of encoded models, with single-flight creation.

`ByteLRU` holds values that know their size in bytes and evicts the least
recently used ones past its budget. `ByteLRU.get_or_create` runs at most one
creation per key at a time: concurrent callers for the same key await the same
task, which is shielded so that a caller that times out or disconnects does not
cancel the work the others are waiting for. Everything runs on the event loop;
no locks are needed. Values found count as ``procmod_cache_hits_total{tier}``
(the memory tier unless told otherwise), and each `get_or_create` that finds
nothing as ``procmod_cache_misses_total{tier}``.
"""

import asyncio
from collections import OrderedDict
from collections.abc import Awaitable, Callable, Hashable
from typing import Generic, Protocol, TypeVar

from . import metrics


class Sized(Protocol):
    """Anything with a size in bytes."""

    nbytes: int


V = TypeVar("V", bound=Sized)


class ByteLRU(Generic[V]):
    """Least-recently-used cache bounded by the sum of its values' ``nbytes``.

    Parameters
    ----------
    max_bytes : int
        Budget; a value larger than the whole budget is returned but not stored.
    tier : str
        Label of its hits in ``procmod_cache_hits_total``.
    """

    def __init__(self, max_bytes: int, tier: str = "memory"):
        self.max_bytes = max_bytes
        self.tier = tier
        self._hits = metrics.MEMORY_HITS if tier == "memory" else metrics.CACHE_HITS.labels(tier)
        self.nbytes = 0
        self._items: OrderedDict[Hashable, V] = OrderedDict()
        self._inflight: dict[Hashable, asyncio.Future[V]] = {}

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, key: Hashable) -> bool:
        """Whether ``key`` is stored (without marking it used)."""
        return key in self._items

    def get(self, key: Hashable) -> V | None:
        """The value under ``key`` (marked most recently used), or None."""
        value = self._items.get(key)
        if value is not None:
            self._items.move_to_end(key)
            self._hits.inc()
        return value

    def put(self, key: Hashable, value: V) -> None:
        """Store ``value``, then evict least recently used values past the budget."""
        old = self._items.pop(key, None)
        if old is not None:
            self.nbytes -= old.nbytes
        if value.nbytes > self.max_bytes:
            return
        self._items[key] = value
        self.nbytes += value.nbytes
        while self.nbytes > self.max_bytes:
            _, evicted = self._items.popitem(last=False)
            self.nbytes -= evicted.nbytes

    async def get_or_create(
        self, key: Hashable, create: Callable[[], Awaitable[V]]
    ) -> tuple[V, bool]:
        """``(value, hit)``: the cached value, or the result of one shared ``create()``.

        A failed creation is not cached; its exception reaches every waiter.
        """
        value = self.get(key)
        if value is not None:
            return value, True
        metrics.CACHE_MISSES.labels(self.tier).inc()
        task = self._inflight.get(key)
        if task is None:
            task = asyncio.ensure_future(create())
            self._inflight[key] = task
            task.add_done_callback(lambda done: self._settle(key, done))
        return await asyncio.shield(task), False

    def _settle(self, key: Hashable, task: asyncio.Future[V]) -> None:
        del self._inflight[key]
        if not task.cancelled() and task.exception() is None:
            self.put(key, task.result())
