"""Past one machine, for real: two replicas and a worker over one redis-server.

The tests run in this order on one module-wide cluster (``conftest.py``); each
uses parameters no other test (or run) built, so every build is cold. The last
one stops Redis and starts it again.
"""

import asyncio
import subprocess
import sys
import time
import uuid

import httpx
import pytest
from cluster import Cluster, wait_until

BATCH_SECONDS = 60


def fresh_height() -> float:
    """A human height no earlier build used (a cold key)."""
    return round(1.5 + (uuid.uuid4().int % 10**6) / 2e6, 7)


def build(base: str, height: float, timeout: float = 30, **params: object) -> httpx.Response:
    reply = httpx.post(
        f"{base}/api/recipes/human/model", json={"height": height, **params}, timeout=timeout
    )
    assert reply.status_code == 200, reply.text
    return reply


def batch_done(base: str, location: str, seconds: float = BATCH_SECONDS) -> dict:
    def finished() -> dict | None:
        status = httpx.get(f"{base}{location}", timeout=5).json()
        return status if status["state"] in ("done", "failed", "cancelled") else None

    return wait_until(finished, seconds, f"batch {location} finishes", every=0.2)


def test_a_model_built_on_a_is_served_by_b_byte_for_byte(cluster: Cluster):
    built = build(cluster.a.base, fresh_height())
    address = built.headers["content-location"]
    before = cluster.b.builds()
    served = httpx.get(f"{cluster.b.base}{address}", timeout=30)
    assert served.status_code == 200
    assert served.content == built.content
    assert served.headers["etag"] == built.headers["etag"]
    assert cluster.b.builds() == before, "B answered from Redis, without a build"
    source = httpx.get(f"{cluster.b.base}{address.rsplit('.', 1)[0]}.json", timeout=5)
    assert source.status_code == 200 and source.json()["recipe"] == "human"


def test_32_concurrent_cold_requests_over_both_replicas_make_one_build(cluster: Cluster):
    height = fresh_height()
    before = cluster.builds()

    async def storm() -> list[httpx.Response]:
        async with httpx.AsyncClient(timeout=60) as client:
            calls = [
                client.post(
                    f"{cluster.replicas[i % 2].base}/api/recipes/human/model",
                    json={"height": height},
                )
                for i in range(32)
            ]
            return await asyncio.gather(*calls)

    replies = asyncio.run(storm())
    assert [r.status_code for r in replies] == [200] * 32
    assert len({r.content for r in replies}) == 1
    assert cluster.builds() - before == 1


def test_a_batch_of_12_finishes_on_the_worker_and_each_result_is_on_both_replicas(
    cluster: Cluster,
):
    low = fresh_height()
    body = {"recipe": "human", "vary": {"height": [low, low + 0.2]}, "count": 12, "seed": 7}
    before = cluster.builds()
    submitted = httpx.post(f"{cluster.a.base}/api/batches", json=body, timeout=30)
    assert submitted.status_code == 202, submitted.text
    location = submitted.headers["location"]
    assert location == f"/api/batches/{submitted.json()['id']}"
    status = batch_done(cluster.b.base, location)
    assert status["state"] == "done" and status["done"] == status["total"] == 12
    assert [item["index"] for item in status["results"]] == list(range(12))
    assert all(item["error"] is None and item["faces"] > 0 for item in status["results"])
    assert cluster.builds() == before, "the worker built them, not the replicas"
    for item in status["results"]:
        bodies = {httpx.get(f"{r.base}{item['url']}", timeout=30).content for r in cluster.replicas}
        assert len(bodies) == 1 and len(next(iter(bodies))) > 1000
    assert cluster.builds() == before, "both replicas answered every result from Redis"


def test_procmod_batch_shows_progress_and_saves_every_model(cluster: Cluster, tmp_path):
    low = fresh_height()
    command = [
        sys.executable, "-c", "from service.cli import main; raise SystemExit(main())",
        "batch", "human", "--vary", f"height={low}:{low + 0.1}", "--count", "4", "--seed", "7",
        "--server", cluster.b.base, "-o", str(tmp_path / "out"), "--poll", "0.1",
    ]  # fmt: skip
    run = subprocess.run(command, capture_output=True, text=True, timeout=BATCH_SECONDS)
    assert run.returncode == 0, run.stderr
    assert "[##############################] 4/4 done" in run.stderr
    saved = sorted((tmp_path / "out").iterdir())
    assert [path.name[:5] for path in saved] == ["00000", "00001", "00002", "00003"]
    assert all(path.suffix == ".glb" and path.read_bytes()[:4] == b"glTF" for path in saved)


def test_a_worker_killed_mid_batch_loses_no_item(cluster: Cluster):
    low = fresh_height()
    # about a second per build, so the kill lands while one runs (its message unacknowledged)
    body = {
        "recipe": "human",
        "vary": {"height": [low, low + 0.2]},
        "params": {"smooth_levels": 4, "torso_cells": 24},
        "count": 6,
        "seed": 11,
    }
    submitted = httpx.post(f"{cluster.a.base}/api/batches", json=body, timeout=30)
    assert submitted.status_code == 202, submitted.text
    location = submitted.headers["location"]

    def some_done() -> bool:
        return httpx.get(f"{cluster.a.base}{location}", timeout=5).json()["done"] >= 1

    wait_until(some_done, BATCH_SECONDS, "the first item finishes", every=0.1)
    time.sleep(0.3)  # into the next build
    cluster.worker.kill()
    assert httpx.get(f"{cluster.a.base}{location}", timeout=5).json()["done"] < 6
    cluster.worker.start()
    status = batch_done(cluster.b.base, location)
    assert status["state"] == "done", status
    assert [item["index"] for item in status["results"]] == list(range(6))
    assert all(item["error"] is None for item in status["results"]), status["results"]


def test_batch_limits_answer_413_and_clear_422s(cluster: Cluster):
    too_many = {"recipe": "human", "vary": {"height": [1.5, 2.0]}, "count": 5000}
    reply = httpx.post(f"{cluster.a.base}/api/batches", json=too_many, timeout=10)
    assert reply.status_code == 413 and "count" in reply.json()["detail"]
    bad = {"recipe": "human", "items": [{}, {"height": 9.0}]}
    reply = httpx.post(f"{cluster.a.base}/api/batches", json=bad, timeout=10)
    assert reply.status_code == 422
    assert reply.json()["detail"][0]["loc"] == ["body", "items", 1, "height"]
    missing = httpx.get(f"{cluster.b.base}/api/batches/nope", timeout=5)
    assert missing.status_code == 404


def test_redis_stopped_builds_answer_and_health_is_degraded_then_sharing_resumes(
    cluster: Cluster,
):
    cluster.redis.stop()
    try:
        for replica in cluster.replicas:
            started = time.monotonic()
            build(replica.base, fresh_height(), timeout=5)
            assert time.monotonic() - started < 5
            health = httpx.get(f"{replica.base}/healthz", timeout=2).json()
            assert health["status"] == "degraded"
        # a cached result still answers, and a batch falls back to the local pool
        reply = httpx.post(
            f"{cluster.a.base}/api/batches", json={"recipe": "table", "items": [{}]}, timeout=5
        )
        assert reply.status_code == 202
        assert batch_done(cluster.a.base, reply.headers["location"], 20)["state"] == "done"
    finally:
        cluster.redis.start()

    def healthy(replica) -> bool:
        return httpx.get(f"{replica.base}/healthz", timeout=2).json()["status"] == "ok"

    for replica in cluster.replicas:
        wait_until(lambda r=replica: healthy(r), 15, f"{replica.name} sees Redis again", 0.2)
    built = build(cluster.a.base, fresh_height())
    before = cluster.b.builds()
    served = httpx.get(f"{cluster.b.base}{built.headers['content-location']}", timeout=30)
    assert served.status_code == 200 and served.content == built.content
    assert cluster.b.builds() == before, "shared again through Redis"


@pytest.fixture(autouse=True)
def _bounded(request):
    """Each scale-out test gets a bound on its wall time (the suite stays near 2 minutes)."""
    started = time.monotonic()
    yield
    assert time.monotonic() - started < 90, f"{request.node.name} took too long"
