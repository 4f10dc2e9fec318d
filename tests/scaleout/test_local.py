"""The embedded default's share of the scale-out work, in process (no Redis): the
persistent store, batches on the local pool, /metrics and the store's pieces."""

import asyncio
import os
import re
import signal
import subprocess
import sys
import time

import httpx
import pytest
from cluster import free_port, wait_until
from fastapi import FastAPI

from service.app import create_app
from service.builds import Built
from service.config import Settings
from service.store import Breaker, Record, pack, unpack

SETTINGS = {"build_pool": "thread", "face_budget": 200_000, "request_timeout": 30.0}


def client(app: FastAPI) -> httpx.AsyncClient:
    return httpx.AsyncClient(transport=httpx.ASGITransport(app=app), base_url="http://test")


def builds(text: str, recipe: str) -> float:
    found = re.search(rf'^procmod_builds_total\{{recipe="{recipe}"\}} (\S+)$', text, re.M)
    return float(found.group(1)) if found else 0.0


@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


@pytest.mark.anyio
async def test_a_content_address_outlives_the_process(tmp_path):
    settings = Settings(**SETTINGS, data_dir=str(tmp_path))
    first = create_app(settings)
    async with client(first) as http:
        built = await http.post("/api/recipes/table/model", json={"height": 0.71})
        assert built.status_code == 200
    first.state.service.close()
    second = create_app(settings)  # a restart: empty memory, same folder
    try:
        async with client(second) as http:
            served = await http.get(built.headers["content-location"])
            assert served.status_code == 200 and served.content == built.content
            assert second.state.service.builds == 0
            source = await http.get(built.headers["content-location"].replace(".glb", ".json"))
            assert source.json()["params"]["height"] == 0.71
    finally:
        second.state.service.close()


@pytest.mark.anyio
async def test_without_a_data_dir_nothing_is_kept():
    app = create_app(Settings(**SETTINGS, data_dir=""))
    try:
        assert app.state.service.tiers.local is None
        async with client(app) as http:
            reply = await http.get("/api/models/" + "0" * 32 + ".glb")
            assert reply.status_code == 404 and "key" in reply.json()["detail"]
    finally:
        app.state.service.close()


async def _finished(http: httpx.AsyncClient, location: str, seconds: float = 30) -> dict:
    deadline = time.monotonic() + seconds
    while True:
        status = (await http.get(location)).json()
        if status["state"] in ("done", "failed", "cancelled"):
            return status
        assert time.monotonic() < deadline, status
        await asyncio.sleep(0.05)


@pytest.mark.anyio
async def test_a_batch_runs_on_the_local_pool_without_redis(tmp_path):
    app = create_app(Settings(**SETTINGS, data_dir=str(tmp_path)))
    body = {"recipe": "chair", "vary": {"seat_height": [0.4, 0.5]}, "count": 5, "seed": 3}
    try:
        async with client(app) as http:
            reply = await http.post("/api/batches", json=body)
            assert reply.status_code == 202
            assert reply.headers["location"] == f"/api/batches/{reply.json()['id']}"
            status = await _finished(http, reply.headers["location"])
            assert status["state"] == "done" and status["done"] == status["total"] == 5
            heights = [item["params"]["seat_height"] for item in status["results"]]
            assert all(0.4 <= h <= 0.5 for h in heights) and len(set(heights)) == 5
            for item in status["results"]:
                model = await http.get(item["url"])
                assert model.status_code == 200 and model.headers["x-face-count"] == str(
                    item["faces"]
                )
            again = await http.post("/api/batches", json=body)  # same seed, same items
            repeat = await _finished(http, again.headers["location"])
            assert [i["key"] for i in repeat["results"]] == [i["key"] for i in status["results"]]
            metrics = (await http.get("/metrics")).text
            assert builds(metrics, "chair") >= 5
            assert "procmod_batch_items_queued" in metrics
            assert 'procmod_cache_hits_total{tier="disk"}' in metrics
    finally:
        app.state.service.close()


@pytest.mark.anyio
async def test_a_cancelled_batch_stops_and_says_so(tmp_path):
    app = create_app(Settings(**SETTINGS, data_dir=str(tmp_path)))
    body = {"recipe": "luggage", "vary": {"length": [0.5, 0.7]}, "count": 40, "seed": 1}
    try:
        async with client(app) as http:
            reply = await http.post("/api/batches", json=body)
            cancelled = await http.delete(reply.headers["location"])
            assert cancelled.status_code == 200 and cancelled.json()["state"] == "cancelled"
            status = await _finished(http, reply.headers["location"])
            assert status["state"] == "cancelled" and status["done"] < 40
            assert (await http.delete("/api/batches/unknown")).status_code == 404
    finally:
        app.state.service.close()


@pytest.mark.anyio
@pytest.mark.parametrize(
    "body, status, loc",
    [
        ({"recipe": "nope", "items": [{}]}, 422, ["body", "recipe"]),
        ({"recipe": "human", "items": [{}], "format": "doc"}, 422, ["body", "format"]),
        ({"recipe": "human", "items": [{}, {"height": "tall"}]}, 422, ["body", "items", 1]),
        ({"recipe": "human", "vary": {"height": [1.0, 9.0]}, "count": 3}, 422, None),
        ({"recipe": "human", "vary": {"wings": [0, 1]}, "count": 3}, 422, ["body", "vary"]),
        ({"recipe": "human", "vary": {"height": [2.0, 1.5]}, "count": 3}, 422, ["body", "vary"]),
        ({"recipe": "human", "vary": {"height": [1.5, 2.0]}}, 422, ["body"]),
        ({"recipe": "human"}, 422, ["body"]),
        ({"recipe": "human", "count": 0, "vary": {}}, 422, ["body", "count"]),
        ({"recipe": "human", "vary": {"height": [1.5, 2.0]}, "count": 11}, 413, None),
    ],
)
async def test_bad_batches_are_4xx_naming_the_field(tmp_path, body, status, loc):
    app = create_app(Settings(**SETTINGS, data_dir=str(tmp_path), batch_max_items=10))
    try:
        async with client(app) as http:
            reply = await http.post("/api/batches", json=body)
            assert reply.status_code == status, reply.text
            detail = reply.json()["detail"]
            if status == 413:
                assert detail.startswith("count:") and "10" in detail
            elif loc is None:  # a drawn value out of the schema: blamed on its vary entry
                assert detail[0]["loc"] == ["body", "vary", "height"]
            else:
                assert detail[0]["loc"][: len(loc)] == loc, detail
    finally:
        app.state.service.close()


@pytest.mark.anyio
async def test_a_full_queue_answers_429_with_retry_after(tmp_path):
    app = create_app(Settings(**SETTINGS, data_dir=str(tmp_path), batch_max_queued=8))
    body = {"recipe": "luggage", "vary": {"length": [0.5, 0.7]}, "count": 6, "seed": 2}
    try:
        async with client(app) as http:
            assert (await http.post("/api/batches", json=body)).status_code == 202
            full = await http.post("/api/batches", json=body)
            assert full.status_code == 429 and int(full.headers["retry-after"]) > 0
            assert "queued" in full.json()["detail"]
    finally:
        app.state.service.close()


def test_packed_results_and_records_round_trip():
    built = Built(b"\x00glb\nbytes", 10, 20, 8, 1.5, 0.5)
    assert unpack(pack(built)) == built
    assert unpack(b"") is None and unpack(b"not json\nbody") is None
    record = Record("table", {"height": 0.7})
    assert Record.loads(record.dumps()) == record and Record.loads(b"{") is None


def test_the_breaker_opens_on_a_timeout_and_lets_one_trial_through(monkeypatch):
    now = [100.0]
    monkeypatch.setattr("service.store.time.monotonic", lambda: now[0])
    breaker = Breaker(cooldown=5.0, failures=3)
    breaker.failure(timeout=False)
    assert breaker.closed and breaker.allow()
    breaker.failure(timeout=True)
    assert not breaker.closed and not breaker.allow()
    now[0] += 7
    assert breaker.allow() and not breaker.allow(), "one trial at a time"
    breaker.success()
    assert breaker.closed and breaker.allow()


def test_uvicorn_workers_share_the_store_and_merge_their_metrics(tmp_path):
    """``--workers 2``: each answers the other's content addresses (the persistent store),
    and /metrics from either counts the builds of both (multiprocess mode)."""
    port = free_port()
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PROCMOD_", "PROMETHEUS"))}
    env |= {"PROCMOD_DATA_DIR": str(tmp_path / "data"), "PROCMOD_BUILD_POOL": "thread"}
    command = [sys.executable, "-m", "service", "--port", str(port), "--workers", "2"]
    proc = subprocess.Popen(command, env=env, stderr=subprocess.DEVNULL, start_new_session=True)
    base = f"http://127.0.0.1:{port}"
    try:
        wait_until(lambda: httpx.get(f"{base}/healthz", timeout=1).status_code == 200, 60, "up")
        built = [
            httpx.post(f"{base}/api/recipes/table/model", json={"height": 0.6 + i / 100})
            for i in range(10)
        ]
        assert all(reply.status_code == 200 for reply in built)
        for reply in built:
            for _ in range(5):  # a new connection each time: either worker may answer
                again = httpx.get(base + reply.headers["content-location"], timeout=30)
                assert again.status_code == 200 and again.content == reply.content
        text = httpx.get(f"{base}/metrics", timeout=5).text
        assert builds(text, "table") == 10
    finally:
        os.killpg(proc.pid, signal.SIGTERM)
        proc.wait(timeout=30)
