"""Single-flight builds and a free event loop while builds run."""

import asyncio
import os
import signal

import httpx
import pytest

from modellib import recipes

pytestmark = pytest.mark.anyio

REGISTRY = recipes.names()  # the real recipes: process workers import only those


async def test_100_concurrent_identical_requests_build_once(
    client: httpx.AsyncClient, app, test_recipes
):
    body = {"cells": 5, "delay": 0.2}  # long enough for all 100 to arrive during the build
    responses = await asyncio.gather(
        *(client.post("/api/recipes/crate/model", json=body) for _ in range(100))
    )
    assert [r.status_code for r in responses] == [200] * 100
    assert test_recipes["crate"] == 1 and app.state.service.builds == 1
    assert len({r.content for r in responses}) == 1
    assert len({r.headers["etag"] for r in responses}) == 1


async def test_concurrent_distinct_requests_build_once_each(
    client: httpx.AsyncClient, test_recipes
):
    bodies = [{"cells": c} for c in range(1, 9)] * 5
    responses = await asyncio.gather(
        *(client.post("/api/recipes/crate/model", json=b) for b in bodies)
    )
    assert all(r.status_code == 200 for r in responses)
    assert test_recipes["crate"] == 8
    assert len({r.headers["etag"] for r in responses}) == 8


async def test_a_slow_build_does_not_stall_other_requests(client: httpx.AsyncClient):
    cached = await client.post("/api/recipes/crate/model", json={})
    slow = asyncio.create_task(client.post("/api/recipes/crate/model", json={"delay": 1.0}))
    await asyncio.sleep(0.05)  # the slow build is now in the pool
    health = await client.get("/healthz")
    hit = await client.get(cached.headers["content-location"])
    other = await client.post("/api/recipes/crate/model", json={"cells": 3})  # a second build
    assert not slow.done(), "requests were served while the slow build ran"
    assert health.status_code == hit.status_code == other.status_code == 200
    assert hit.headers["x-cache"] == "hit" and other.headers["x-cache"] == "miss"
    assert (await slow).status_code == 200


async def test_process_pool_builds_the_same_bytes_and_replaces_a_dead_worker(make_client):
    name = REGISTRY[0]
    url = f"/api/recipes/{name}/model"
    async with make_client(build_pool="process") as (app, processes), make_client() as (_, threads):
        by_process, by_thread = await processes.post(url, json={}), await threads.post(url, json={})
        assert by_process.status_code == by_thread.status_code == 200
        assert by_process.headers["etag"] == by_thread.headers["etag"]
        assert by_process.content == by_thread.content
        broken = app.state.service.builder.pool.executor
        workers = list(broken._processes.values())
        for worker in workers:
            os.kill(worker.pid, signal.SIGKILL)
        for worker in workers:
            worker.join(timeout=10)
        again = await processes.post(url, params={"format": "obj"}, json={})  # a new build
        assert again.status_code == 200 and again.headers["x-cache"] == "miss"
        assert app.state.service.builder.pool.executor is not broken
