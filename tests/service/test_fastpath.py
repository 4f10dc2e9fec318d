"""The cache-hit fast path answers exactly as the routes would, and only hits.

A body sent chunked (no Content-Length) skips the fast path, so the same hit
through the typed route is the reference for each response the fast path gives.
"""

import asyncio
import json

import httpx
import pytest

pytestmark = pytest.mark.anyio

URL = "/api/recipes/crate/model"


async def chunked(body: bytes):
    yield body


async def via_route(client: httpx.AsyncClient, body: dict, **kwargs) -> httpx.Response:
    headers = {"Content-Type": "application/json", **kwargs.pop("headers", {})}
    content = chunked(json.dumps(body).encode())
    return await client.post(URL, content=content, headers=headers, **kwargs)


def same(a: httpx.Response, b: httpx.Response) -> None:
    assert a.status_code == b.status_code
    assert a.content == b.content
    assert sorted(a.headers.multi_items()) == sorted(b.headers.multi_items())


async def test_a_hit_is_the_routes_hit(client: httpx.AsyncClient, app):
    first = await client.post(URL, json={"cells": 3})
    assert first.headers["x-cache"] == "miss"
    fast = await client.post(URL, json={"cells": 3})
    assert "content-length" in fast.request.headers
    routed = await via_route(client, {"cells": 3})
    assert "content-length" not in routed.request.headers
    assert fast.headers["x-cache"] == routed.headers["x-cache"] == "hit"
    same(fast, routed)
    for query in ({"format": "glb"}, {"format": "obj"}):
        await client.post(URL, json={"cells": 3}, params=query)
        same(
            await client.post(URL, json={"cells": 3}, params=query),
            await via_route(client, {"cells": 3}, params=query),
        )


async def test_if_none_match_on_the_fast_path_is_the_routes_304(client: httpx.AsyncClient):
    first = await client.post(URL, json={})
    tag = {"If-None-Match": first.headers["etag"]}
    fast = await client.post(URL, json={}, headers=tag)
    routed = await via_route(client, {}, headers=tag)
    assert fast.status_code == 304
    same(fast, routed)
    stored = await client.get(first.headers["content-location"], headers=tag)
    assert stored.status_code == 304 and stored.headers["cache-control"].endswith("immutable")


@pytest.mark.parametrize(
    ("content", "query", "status"),
    [
        (b'{"size": 99}', {}, 422),
        (b'{"size": NaN}', {}, 422),
        (b'{"size": ', {}, 422),
        (b"[" * 100_000 + b"]" * 100_000, {}, 413),  # over the test limit, before parsing
        (b"[" * 2000 + b"]" * 2000, {}, 400),  # too deep for the JSON parser
        (b'{"size": "\xc3\x28"}', {}, 400),  # not UTF-8
        (b"{}", {"format": "fbx"}, 422),
        (b"{}", {"format": ""}, 422),
    ],
    ids=["range", "nan", "truncated", "huge", "deep", "not-utf8", "format", "blank-format"],
)
async def test_anything_but_a_hit_reaches_the_routes(
    client: httpx.AsyncClient, content: bytes, query: dict, status: int
):
    await client.post(URL, json={})  # the defaults are cached
    response = await client.post(
        URL, content=content, params=query, headers={"Content-Type": "application/json"}
    )
    assert response.status_code == status
    assert "detail" in response.json()


async def test_a_miss_replays_the_body_to_the_route(client: httpx.AsyncClient, test_recipes):
    response = await client.post(URL, json={"cells": 7, "size": 2.0})
    assert response.status_code == 200 and response.headers["x-cache"] == "miss"
    assert int(response.headers["x-face-count"]) == 6 * 7**2
    assert test_recipes["crate"] == 1


async def test_a_body_in_several_messages_is_read_whole(client: httpx.AsyncClient):
    body = json.dumps({"cells": 3, "size": 2.0}).encode()
    first = await client.post(URL, content=body, headers={"Content-Type": "application/json"})

    async def pieces():
        for i in range(0, len(body), 5):
            yield body[i : i + 5]

    split = await client.post(
        URL,
        content=pieces(),
        headers={"Content-Type": "application/json", "Content-Length": str(len(body))},
    )
    assert split.request.headers["content-length"] == str(len(body))
    assert split.status_code == 200 and split.headers["x-cache"] == "hit"
    assert split.content == first.content


async def test_the_limits_apply_before_the_fast_path(make_client):
    async with make_client(read_timeout=0.2) as (app, client):
        first = await client.post(URL, json={})
        location = first.headers["content-location"]
        # a body on a GET goes by the limits, as it did through the middleware
        plain = {"Content-Type": "text/plain"}
        typed = await client.request("GET", location, content=b"x", headers=plain)
        assert typed.status_code == 415
        # an empty body passes the limits unchecked: a hit of the defaults
        empty = await client.post(URL, content=b"", headers=plain)
        assert empty.request.headers["content-length"] == "0"
        assert empty.status_code == 200 and empty.headers["x-cache"] == "hit"
        assert empty.content == first.content
        # a body that never arrives: the limits' 408, answered by the fast path
        sent = []

        async def never():
            await asyncio.sleep(10)

        async def keep(message):
            sent.append(message)

        headers = [(b"content-type", b"application/json"), (b"content-length", b"2")]
        scope = {
            "type": "http",
            "method": "POST",
            "path": URL,
            "query_string": b"",
            "headers": headers,
        }
        await app(scope, never, keep)
        assert sent[0]["status"] == 408
        assert (b"connection", b"close") in sent[0]["headers"]
        assert json.loads(sent[1]["body"]) == {"detail": "body: not received within 0.2 s"}


async def test_head_on_the_fast_path_is_the_get_without_its_body(client: httpx.AsyncClient):
    location = (await client.post(URL, json={})).headers["content-location"]
    got, head = await client.get(location), await client.head(location)
    assert head.status_code == 200 and head.content == b""
    assert sorted(head.headers.multi_items()) == sorted(got.headers.multi_items())
