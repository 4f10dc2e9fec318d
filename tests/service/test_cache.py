"""`ByteLRU`: eviction by bytes in LRU order, and single-flight creation."""

import asyncio
from dataclasses import dataclass

import pytest

from service.cache import ByteLRU

pytestmark = pytest.mark.anyio


@dataclass
class Blob:
    nbytes: int


def test_evicts_least_recently_used_past_the_byte_budget():
    cache = ByteLRU(100)
    for key in "abc":
        cache.put(key, Blob(30))
    assert cache.get("a") is not None  # a is now the most recently used
    cache.put("d", Blob(30))  # 120 > 100: b goes
    assert cache.get("b") is None and [cache.get(k) is not None for k in "acd"] == [True] * 3
    assert cache.nbytes == 90 and len(cache) == 3


def test_replacing_a_key_recounts_and_oversized_values_are_not_stored():
    cache = ByteLRU(100)
    cache.put("a", Blob(60))
    cache.put("a", Blob(10))
    assert cache.nbytes == 10 and len(cache) == 1
    cache.put("big", Blob(101))
    assert cache.get("big") is None and cache.nbytes == 10
    cache.put("a", Blob(101))  # replacing with an oversized value drops the old one
    assert cache.get("a") is None and cache.nbytes == 0


async def test_concurrent_creations_of_one_key_run_once():
    cache: ByteLRU[Blob] = ByteLRU(1000)
    calls = 0
    gate = asyncio.Event()

    async def create() -> Blob:
        nonlocal calls
        calls += 1
        await gate.wait()
        return Blob(10)

    waiters = [asyncio.create_task(cache.get_or_create("k", create)) for _ in range(50)]
    await asyncio.sleep(0)
    gate.set()
    results = await asyncio.gather(*waiters)
    assert calls == 1
    assert len({id(value) for value, _ in results}) == 1
    assert not any(hit for _, hit in results)
    value, hit = await cache.get_or_create("k", create)
    assert hit and value is results[0][0] and calls == 1


async def test_a_cancelled_waiter_does_not_cancel_the_shared_creation():
    cache: ByteLRU[Blob] = ByteLRU(1000)
    gate = asyncio.Event()

    async def create() -> Blob:
        await gate.wait()
        return Blob(10)

    first = asyncio.create_task(cache.get_or_create("k", create))
    second = asyncio.create_task(cache.get_or_create("k", create))
    await asyncio.sleep(0)
    first.cancel()
    gate.set()
    value, hit = await second
    assert value == Blob(10) and not hit and first.cancelled()
    assert cache.get("k") is value


async def test_a_failed_creation_reaches_every_waiter_and_is_not_cached():
    cache: ByteLRU[Blob] = ByteLRU(1000)
    calls = 0

    async def fail() -> Blob:
        nonlocal calls
        calls += 1
        await asyncio.sleep(0)
        raise ValueError("boom")

    results = await asyncio.gather(
        *(cache.get_or_create("k", fail) for _ in range(5)), return_exceptions=True
    )
    assert calls == 1 and all(isinstance(r, ValueError) for r in results)
    assert cache.get("k") is None
    with pytest.raises(ValueError, match="boom"):
        await cache.get_or_create("k", fail)
    assert calls == 2
