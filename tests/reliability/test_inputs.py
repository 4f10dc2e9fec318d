"""Whatever a client sends gets a clean answer: 4xx or 200, never a 5xx or a class name.

A real service process: JSON the standard parser accepts, lone surrogates
included, is 422 or 200; the catch-all handler names no exception; a refused
parameter set is remembered (asked again, it is answered without a build);
``If-None-Match: *`` on parameters never built is a 200; ``OPTIONS`` on a POST
route answers its ``Allow``; ``HEAD`` on the API's GET routes answers their
headers; an undeclared method is 405 with ``Allow``.
"""

import asyncio
import json
import time

import httpx
import pytest
from fastapi import FastAPI
from fastapi.routing import APIRoute
from processes import metric

from service.app import create_app
from service.config import Settings

CLASS_NAMES = ("Error:", "Exception", "Traceback", "UnicodeEncodeError")
BODIES = [
    '{"\\ud800": 1}',
    '{"height": "\\udfff"}',
    '{"\\udbff\\udfff\\ud800": [1, "\\ud800"]}',
    '["\\ud800"]',
    '"\\ud800"',
    '{"height": 1e400}',
    '{"height": true}',
    '{"height": "1.9"}',
    '{"legs": {"a": {"b": {"c": []}}}}',
    "null",
    "[]",
    "{}",
]


@pytest.mark.parametrize("body", BODIES)
def test_any_json_is_422_or_200_and_names_no_class(service, body):
    json.loads(body)  # the standard parser accepts it
    for path in ("/api/recipes/table/model", "/api/batches"):
        reply = httpx.post(
            service.base + path,
            content=body.encode(),
            headers={"Content-Type": "application/json"},
            timeout=30,
        )
        assert reply.status_code in (200, 202, 422), (path, reply.status_code, reply.text)
        if reply.status_code != 200:  # a model's bytes, else JSON
            assert not any(name in reply.text for name in CLASS_NAMES), reply.text
            reply.json()  # valid JSON, even when it repeats a lone surrogate


def test_strings_and_booleans_are_not_numbers(service):
    for value in (True, "1.9", "0.8"):
        reply = httpx.post(f"{service.base}/api/recipes/table/model", json={"height": value})
        assert reply.status_code == 422 and reply.json()["detail"][0]["loc"] == ["body", "height"]


def test_the_catch_all_handler_names_no_exception():
    app: FastAPI = create_app(Settings(build_pool="thread", data_dir=""))

    async def broken() -> None:
        raise KeyError("a secret detail")

    app.router.routes.insert(0, APIRoute("/api/broken", broken))  # before the viewer's mount

    transport = httpx.ASGITransport(app=app, raise_app_exceptions=False)

    async def call() -> httpx.Response:
        async with httpx.AsyncClient(transport=transport, base_url="http://test") as http:
            return await http.get("/api/broken")

    reply = asyncio.run(call())
    assert reply.status_code == 500
    assert "KeyError" not in reply.text and "secret" not in reply.text
    assert reply.json() == {"detail": "internal error; it has been logged"}


def test_a_costly_set_is_refused_up_front_by_name_and_remembered(server):
    """A CPU budget of 1 s: the estimate refuses 64 legs before any build (422 naming
    num_legs), and the same request again is answered from memory, fast."""
    service = server(build_pool="process", build_cpu_seconds=1)
    body = {"num_legs": 64, "leg_length": 1.0, "num_toes": 10, "length": 2.0}
    url = f"{service.base}/api/recipes/luggage/model"
    first = httpx.post(url, json=body, params={"format": "ply"}, timeout=60)
    assert first.status_code == 422, first.text
    detail = first.json()["detail"]
    assert {item["type"] for item in detail} == {"cpu_budget"}
    assert ["body", "num_legs"] in [item["loc"] for item in detail]
    assert "s of CPU, over the budget of 1 s" in detail[0]["msg"]
    assert httpx.post(url, json={}, timeout=60).status_code == 200  # the defaults build
    builds = metric(service.metrics(), "procmod_builds_total")
    start = time.perf_counter()
    again = [httpx.post(url, json=body, params={"format": "ply"}) for _ in range(5)]
    seconds = (time.perf_counter() - start) / 5
    assert {r.status_code for r in again} == {first.status_code}
    assert metric(service.metrics(), "procmod_builds_total") == builds
    assert seconds < 0.05


def test_if_none_match_star_on_parameters_never_built_is_200(service):
    url = f"{service.base}/api/recipes/table/model"
    body = {"height": 0.77}
    fresh = httpx.post(url, json=body, headers={"If-None-Match": "*"}, timeout=60)
    assert fresh.status_code == 200 and fresh.content[:4] == b"glTF"
    cached = httpx.post(url, json=body, headers={"If-None-Match": "*"})
    assert cached.status_code == 304 and cached.headers["etag"] == fresh.headers["etag"]
    other = httpx.post(url, json={"height": 0.78}, headers={"If-None-Match": fresh.headers["etag"]})
    assert other.status_code == 200


def test_options_head_and_undeclared_methods_answer_allow(service):
    base = service.base
    options = httpx.options(f"{base}/api/recipes/table/model")
    assert options.status_code == 204 and options.headers["allow"] == "OPTIONS, POST"
    models = httpx.options(f"{base}/api/models/{'0' * 32}.glb")
    assert models.status_code == 204 and models.headers["allow"] == "GET, HEAD, OPTIONS"
    for path in ("/api/recipes", "/api/recipes/table", "/healthz", "/openapi.json"):
        head, get = httpx.head(base + path), httpx.get(base + path)
        assert head.status_code == get.status_code == 200, path
        assert head.content == b"" and head.headers["content-length"] == str(len(get.content))
    put = httpx.put(f"{base}/api/recipes")
    assert put.status_code == 405 and put.headers["allow"] == "GET, HEAD, OPTIONS"
    assert httpx.head(f"{base}/api/models/{'0' * 32}.glb").status_code == 404  # unknown key
