"""The HTTP API: builds of every registered recipe, caching headers, formats, errors.

Tests named ``*_registry`` are parametrised over the real registry (collected
before the test recipes exist), so a new recipe is covered the day it lands.
"""

import asyncio
import io
import json
import struct

import httpx
import pytest
import trimesh
from pxr import Usd, UsdGeom

from modellib import recipes
from modellib.export import FORMATS, PLAIN_FORMATS
from modellib.export.usd import usdz_problems
from modellib.recipes import canonical_params, model_key

pytestmark = pytest.mark.anyio

REGISTRY = recipes.names()


def glb_json(body: bytes) -> dict:
    """The JSON chunk of a GLB (header, then chunk length, chunk type, chunk data)."""
    magic, version, length = struct.unpack_from("<4sII", body)
    assert (magic, version, length) == (b"glTF", 2, len(body))
    chunk_length, chunk_type = struct.unpack_from("<II", body, 12)
    assert chunk_type == 0x4E4F534A  # "JSON"
    return json.loads(body[20 : 20 + chunk_length])


def changed_value(schema: dict) -> int | float:
    """A valid value other than the default: halfway to the farther bound."""
    default, lo, hi = schema["default"], schema["minimum"], schema["maximum"]
    target = hi if hi - default >= default - lo else lo
    value = (default + target) / 2
    return round(value) if schema["type"] == "integer" else value


def changed_params(name: str, face_budget: int) -> dict:
    """One parameter moved off its default, lengths first, within checks and budget."""
    recipe = recipes.get(name)
    props = recipe.Params.model_json_schema()["properties"]
    numeric = sorted(
        (k for k, v in props.items() if v.get("type") in ("number", "integer")),
        key=lambda k: (props[k]["type"] != "number", props[k].get("unit") != "m"),
    )
    for field in numeric:
        change = {field: changed_value(props[field])}
        try:
            params = recipe.params(change)
        except ValueError:  # a cross-field check
            continue
        if recipe.estimate_faces is None or recipe.estimate_faces(params) <= face_budget:
            return change
    raise AssertionError(f"{name}: no single parameter can move off its default")


async def test_healthz(client: httpx.AsyncClient):
    import modellib

    response = await client.get("/healthz")
    assert response.status_code == 200
    assert response.json() == {"status": "ok", "version": modellib.__version__}


async def test_recipe_list_is_the_registry(client: httpx.AsyncClient):
    response = await client.get("/api/recipes")
    assert response.status_code == 200
    listed = response.json()
    assert [r["name"] for r in listed] == recipes.names()
    for entry in listed:
        recipe = recipes.get(entry["name"])
        assert entry == {
            "name": recipe.name,
            "title": recipe.title,
            "description": recipe.description,
            "version": recipe.version,
        }


@pytest.mark.parametrize("name", REGISTRY)
async def test_recipe_schema_has_slider_metadata_registry(client: httpx.AsyncClient, name: str):
    response = await client.get(f"/api/recipes/{name}")
    assert response.status_code == 200
    detail = response.json()
    assert detail["name"] == name and detail["version"] == recipes.get(name).version
    schema = detail["schema"]
    assert schema == recipes.get(name).Params.model_json_schema()
    assert schema["additionalProperties"] is False
    for field, prop in schema["properties"].items():
        assert "default" in prop and "description" in prop, field
        if prop.get("type") in ("number", "integer"):
            assert {"minimum", "maximum", "unit", "step"} <= prop.keys(), field


@pytest.mark.parametrize("name", REGISTRY)
async def test_default_build_is_a_glb_trimesh_loads_registry(client: httpx.AsyncClient, name: str):
    recipe = recipes.get(name)
    response = await client.post(f"/api/recipes/{name}/model", json={})
    assert response.status_code == 200, response.text
    assert response.headers["content-type"] == "model/gltf-binary"
    key = model_key(recipe, canonical_params(recipe.Params()))
    assert response.headers["etag"] == f'"{key}.glb"'
    assert response.headers["content-location"] == f"/api/models/{key}.glb"
    assert response.headers["x-cache"] == "miss"
    assert response.headers["server-timing"].startswith("build;dur=")
    model = recipe.build()
    assert int(response.headers["x-face-count"]) == model.num_faces
    assert int(response.headers["x-vertex-count"]) == model.num_vertices
    triangles = len(model.triangles()[0])
    assert int(response.headers["x-triangle-count"]) == triangles
    extras = glb_json(response.content)["asset"]["extras"]
    assert extras["recipe"] == name and extras["key"] == key
    assert extras["recipe_version"] == recipe.version
    assert extras["params"] == recipe.Params().model_dump(mode="json")
    scene = trimesh.load(io.BytesIO(response.content), file_type="glb")
    assert sum(len(g.faces) for g in scene.geometry.values()) == triangles


@pytest.mark.parametrize("name", REGISTRY)
async def test_same_params_same_etag_changed_params_differ_registry(
    client: httpx.AsyncClient, settings, name: str
):
    defaults = recipes.get(name).Params().model_dump(mode="json")
    url = f"/api/recipes/{name}/model"
    empty = await client.post(url, json={})
    explicit = await client.post(url, json=defaults)
    changed = await client.post(url, json=changed_params(name, settings.face_budget))
    assert empty.status_code == explicit.status_code == changed.status_code == 200
    assert explicit.headers["etag"] == empty.headers["etag"]
    assert explicit.headers["x-cache"] == "hit" and explicit.content == empty.content
    assert changed.headers["etag"] != empty.headers["etag"]
    assert changed.headers["x-cache"] == "miss"


async def test_second_request_is_a_hit_and_if_none_match_gives_304(client: httpx.AsyncClient):
    url = "/api/recipes/crate/model"
    first = await client.post(url, json={"cells": 3})
    second = await client.post(url, json={"cells": 3})
    assert (first.headers["x-cache"], second.headers["x-cache"]) == ("miss", "hit")
    assert second.content == first.content and second.headers["etag"] == first.headers["etag"]
    assert second.headers["server-timing"] == "cache;desc=hit"
    assert second.headers["cache-control"] == "no-cache"
    tag = first.headers["etag"]
    for header in (tag, f"W/{tag}", f'"other", {tag}', "*"):
        again = await client.post(url, json={"cells": 3}, headers={"If-None-Match": header})
        assert again.status_code == 304 and again.content == b""
        assert again.headers["etag"] == tag
    other = await client.post(url, json={"cells": 3}, headers={"If-None-Match": '"other"'})
    assert other.status_code == 200


async def test_equal_values_in_other_spellings_share_a_key(client: httpx.AsyncClient):
    url = "/api/recipes/crate/model"
    tags = set()
    for size in (1, 1.0, 1.0000000000001, 0.1 * 10):
        response = await client.post(url, json={"size": size, "lid": -0.0})
        assert response.status_code == 200
        tags.add(response.headers["etag"])
    assert len(tags) == 1


def usdz_triangles(data: bytes, folder) -> int:
    """Triangles of every Mesh prim of a USDZ package, read by USD itself."""
    path = folder / "model.usdz"
    path.write_bytes(data)
    stage = Usd.Stage.Open(str(path))
    counts = [
        count
        for prim in stage.Traverse()
        if prim.IsA(UsdGeom.Mesh)
        for count in UsdGeom.Mesh(prim).GetFaceVertexCountsAttr().Get()
    ]
    assert set(counts) == {3}, "USDZ meshes hold triangles"
    return len(counts)


@pytest.mark.parametrize("name", sorted(FORMATS))
async def test_each_format_has_its_media_type_and_geometry(
    client: httpx.AsyncClient, name: str, tmp_path
):
    fmt = FORMATS[name]
    query = {"format": name} if fmt.rig_of is None else {"format": fmt.rig_of, "rig": "true"}
    query.update({"animation": fmt.animation} if fmt.animation else {})
    response = await client.post("/api/recipes/crate/model", params=query, json={})
    assert response.status_code == 200
    assert response.headers["content-type"].split(";")[0] == fmt.media_type
    ext = fmt.extension.lstrip(".")
    assert response.headers["content-location"].endswith(f".{ext}")
    assert response.headers["etag"].endswith(f'.{ext}"')
    triangles = 2 * 6 * 2**2  # the 2-cell crate's quads, triangulated
    assert int(response.headers["x-triangle-count"]) == triangles
    if name == "usdz":  # trimesh reads no USD: ask USD, and its validators
        assert usdz_triangles(response.content, tmp_path) == triangles
        assert [p for p in usdz_problems(response.content) if p[0] == "error"] == []
    else:
        kind = ext.rpartition(".")[2]
        loaded = trimesh.load(io.BytesIO(response.content), file_type=kind, force="mesh")
        assert len(loaded.faces) == triangles


async def test_content_address_is_immutable(client: httpx.AsyncClient):
    posted = await client.post("/api/recipes/crate/model", json={"cells": 4})
    location = posted.headers["content-location"]
    got = await client.get(location)
    assert got.status_code == 200 and got.content == posted.content
    assert got.headers["cache-control"] == "public, max-age=31536000, immutable"
    assert got.headers["x-cache"] == "hit" and got.headers["etag"] == posted.headers["etag"]
    not_modified = await client.get(location, headers={"If-None-Match": posted.headers["etag"]})
    assert not_modified.status_code == 304
    as_obj = await client.get(location.replace(".glb", ".obj"))
    assert as_obj.status_code == 200 and as_obj.headers["content-type"] == "model/obj"
    assert as_obj.headers["x-cache"] == "miss"


async def test_each_format_has_its_own_etag(client: httpx.AsyncClient):
    glb = await client.post("/api/recipes/crate/model", json={"cells": 3})
    key = glb.headers["content-location"].removeprefix("/api/models/").removesuffix(".glb")
    assert glb.headers["etag"] == f'"{key}.glb"'
    tag = {"If-None-Match": glb.headers["etag"]}
    as_obj = await client.post(
        "/api/recipes/crate/model?format=obj", json={"cells": 3}, headers=tag
    )
    assert as_obj.status_code == 200 and as_obj.headers["content-type"] == "model/obj"
    assert as_obj.headers["etag"] == f'"{key}.obj"'
    stored_obj = await client.get(f"/api/models/{key}.obj", headers=tag)
    assert stored_obj.status_code == 200 and stored_obj.content == as_obj.content
    for url in (f"/api/models/{key}.obj", "/api/recipes/crate/model?format=obj"):
        again = await client.request(
            "GET" if "models" in url else "POST",
            url,
            json=None if "models" in url else {"cells": 3},
            headers={"If-None-Match": as_obj.headers["etag"]},
        )
        assert again.status_code == 304 and again.headers["etag"] == as_obj.headers["etag"]


async def test_a_rigged_model_has_its_own_key_etag_and_content_address(
    client: httpx.AsyncClient,
):
    plain = await client.post("/api/recipes/crate/model", json={"cells": 3})
    key = plain.headers["content-location"].removeprefix("/api/models/").removesuffix(".glb")
    tag = {"If-None-Match": plain.headers["etag"]}
    rigged = await client.post("/api/recipes/crate/model?rig=true", json={"cells": 3}, headers=tag)
    assert rigged.status_code == 200 and rigged.content != plain.content
    assert rigged.headers["etag"] == f'"{key}.rig.glb"'
    assert rigged.headers["content-location"] == f"/api/models/{key}.rig.glb"
    doc = glb_json(rigged.content)
    (skin,) = doc["skins"]
    assert skin["joints"] == list(range(len(doc["nodes"]) - 1))
    assert doc["nodes"][doc["scenes"][0]["nodes"][1]]["skin"] == 0
    for url, method in (
        (f"/api/models/{key}.rig.glb", "GET"),
        ("/api/recipes/crate/model?rig=true", "POST"),
    ):
        again = await client.request(
            method,
            url,
            json={"cells": 3} if method == "POST" else None,
            headers={"If-None-Match": rigged.headers["etag"]},
        )
        assert again.status_code == 304 and again.headers["etag"] == rigged.headers["etag"]
        fresh = await client.request(method, url, json={"cells": 3} if method == "POST" else None)
        assert fresh.status_code == 200 and fresh.content == rigged.content
        assert fresh.headers["x-cache"] == "hit"
    off = await client.post("/api/recipes/crate/model?rig=false", json={"cells": 3})
    assert off.content == plain.content and off.headers["etag"] == plain.headers["etag"]
    gltf = await client.post("/api/recipes/crate/model?format=gltf&rig=1", json={"cells": 3})
    assert gltf.status_code == 200 and gltf.headers["etag"] == f'"{key}.rig.gltf"'
    assert json.loads(gltf.content)["skins"][0]["joints"] == skin["joints"]


async def test_a_walking_model_is_rigged_and_has_its_own_address(client: httpx.AsyncClient):
    rigged = await client.post("/api/recipes/crate/model?rig=true", json={"cells": 2})
    key = rigged.headers["content-location"].removeprefix("/api/models/").split(".")[0]
    for query in ("animation=walk", "rig=true&animation=walk", "rig=false&animation=walk"):
        walking = await client.post(f"/api/recipes/crate/model?{query}", json={"cells": 2})
        assert walking.status_code == 200, walking.text
        assert walking.headers["etag"] == f'"{key}.walk.glb"'
        assert walking.headers["content-location"] == f"/api/models/{key}.walk.glb"
    stored = await client.get(f"/api/models/{key}.walk.glb")
    assert stored.status_code == 200 and stored.content == walking.content
    bad = await client.post("/api/recipes/crate/model?animation=dance", json={})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["query", "animation"]
    flat = await client.post("/api/recipes/crate/model?format=stl&animation=walk", json={})
    assert flat.status_code == 422 and flat.json()["detail"][0]["loc"] == ["query", "animation"]


async def test_rig_for_a_format_without_a_skin_is_422_naming_rig(client: httpx.AsyncClient):
    response = await client.post("/api/recipes/crate/model?format=obj&rig=true", json={})
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    assert error["loc"] == ["query", "rig"] and "obj" in error["msg"]
    bad = await client.post("/api/recipes/crate/model?rig=maybe", json={})
    assert bad.status_code == 422 and bad.json()["detail"][0]["loc"] == ["query", "rig"]
    unknown = await client.post("/api/recipes/crate/model?format=glb_rig", json={})
    assert unknown.status_code == 422 and unknown.json()["detail"][0]["loc"] == ["query", "format"]


async def test_head_on_a_model_url_has_the_get_headers_and_no_body(make_client):
    async with make_client(cache_bytes=100) as (_, uncached):  # HEAD by the route: a rebuild
        posted = await uncached.post("/api/recipes/crate/model", json={"cells": 2})
        head = await uncached.head(posted.headers["content-location"])
        assert head.status_code == 200 and head.content == b""
        assert head.headers["content-length"] == str(len(posted.content))
    async with make_client() as (_, client):  # HEAD by the fast path: a hit
        posted = await client.post("/api/recipes/crate/model", json={"cells": 2})
        location = posted.headers["content-location"]
        got, head = await client.get(location), await client.head(location)
        assert head.status_code == 200 and head.content == b""
        assert dict(head.headers) == dict(got.headers)
        assert head.headers["content-length"] == str(len(got.content))
        for name in ("etag", "x-face-count", "x-triangle-count", "x-vertex-count"):
            assert head.headers[name] == posted.headers[name]
        tag = {"If-None-Match": posted.headers["etag"]}
        assert (await client.head(location, headers=tag)).status_code == 304
        assert (await client.head(f"/api/models/{'0' * 32}.glb")).status_code == 404


async def test_model_source_names_the_recipe_version_and_canonical_params(
    client: httpx.AsyncClient,
):
    posted = await client.post("/api/recipes/crate/model", json={"size": 2, "cells": 3})
    key = posted.headers["content-location"].removeprefix("/api/models/").removesuffix(".glb")
    source = await client.get(f"/api/models/{key}.json")
    assert source.status_code == 200
    crate = recipes.get("crate")
    assert source.json() == {
        "key": key,
        "recipe": "crate",
        "version": crate.version,
        "params": canonical_params(crate.params({"size": 2, "cells": 3})),
    }
    again = await client.post("/api/recipes/crate/model", json=source.json()["params"])
    assert again.headers["etag"] == posted.headers["etag"]
    missing = await client.get(f"/api/models/{'0' * 32}.json")
    assert missing.status_code == 404 and missing.json()["detail"].startswith("key: no model")


async def test_content_address_is_rebuilt_when_not_cached(make_client):
    async with make_client(cache_bytes=100) as (_, client):  # too small to keep any model
        posted = await client.post("/api/recipes/crate/model", json={"cells": 4})
        rebuilt = await client.get(posted.headers["content-location"])
        assert rebuilt.status_code == 200 and rebuilt.headers["x-cache"] == "miss"
        assert rebuilt.content == posted.content


async def test_unknown_key_or_extension_is_404(client: httpx.AsyncClient):
    posted = await client.post("/api/recipes/crate/model", json={})
    key = posted.headers["etag"].strip('"')
    for path in (f"/api/models/{'0' * 32}.glb", f"/api/models/{key}.fbx", "/api/models/x.y.z"):
        response = await client.get(path)
        assert response.status_code == 404
        assert response.json()["detail"].startswith("key: no model")


async def test_unknown_recipe_is_404_json(client: httpx.AsyncClient):
    for response in (
        await client.post("/api/recipes/teapot/model", json={}),
        await client.get("/api/recipes/teapot"),
    ):
        assert response.status_code == 404
        assert "no recipe named 'teapot'" in response.json()["detail"]
    assert "crate" in response.json()["detail"]  # it lists the known ones


@pytest.mark.parametrize(
    ("body", "loc", "kind"),
    [
        ({"size": 11.0}, ["body", "size"], "less_than_equal"),
        ({"size": 0.0}, ["body", "size"], "greater_than_equal"),
        ({"cells": "many"}, ["body", "cells"], "int_type"),
        ({"cells": 2.5}, ["body", "cells"], "int_type"),
        ({"cells": 2.0}, ["body", "cells"], "int_type"),
        ({"size": "1.9"}, ["body", "size"], "float_type"),
        ({"size": True}, ["body", "size"], "float_type"),
        ({"colour": "red"}, ["body", "colour"], "extra_forbidden"),
        ([1, 2], ["body"], "model_attributes_type"),
    ],
)
async def test_invalid_field_is_422_naming_it(client: httpx.AsyncClient, body, loc, kind):
    response = await client.post("/api/recipes/crate/model", json=body)
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    assert (error["loc"], error["type"]) == (loc, kind)
    assert error["msg"]


@pytest.mark.parametrize("literal", [b"NaN", b"Infinity", b"-Infinity", b"1e999"])
async def test_non_finite_is_422_not_500(client: httpx.AsyncClient, literal: bytes):
    response = await client.post(
        "/api/recipes/crate/model",
        content=b'{"size": ' + literal + b"}",
        headers={"Content-Type": "application/json"},
    )
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    assert error["loc"] == ["body", "size"] and error["type"] == "finite_number"


async def test_malformed_json_is_422(client: httpx.AsyncClient):
    response = await client.post(
        "/api/recipes/crate/model",
        content=b'{"size": ',
        headers={"Content-Type": "application/json"},
    )
    assert response.status_code == 422
    assert response.json()["detail"][0]["type"] == "json_invalid"


async def test_cross_field_check_is_422_naming_the_field_it_blames(client: httpx.AsyncClient):
    response = await client.post("/api/recipes/crate/model", json={"lid": 1.0, "size": 6.0})
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    assert error["loc"] == ["body", "lid"] and "lid × size must be at most 5 m" in error["msg"]


async def test_non_json_body_is_415(client: httpx.AsyncClient):
    for content_type in ("text/plain", "application/x-www-form-urlencoded", "application/xml"):
        response = await client.post(
            "/api/recipes/crate/model", content=b"size=2", headers={"Content-Type": content_type}
        )
        assert response.status_code == 415
        assert content_type in response.json()["detail"]
    merged = await client.post(
        "/api/recipes/crate/model",
        content=b"{}",
        headers={"Content-Type": "application/merge-patch+json; charset=utf-8"},
    )
    assert merged.status_code == 200


async def test_unknown_format_is_422_naming_the_query_parameter(client: httpx.AsyncClient):
    response = await client.post("/api/recipes/crate/model", params={"format": "fbx"}, json={})
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    assert (error["loc"], error["type"]) == (["query", "format"], "enum")
    assert "'glb'" in error["msg"] and "'usdz'" in error["msg"]


async def test_body_over_the_limit_is_413(client: httpx.AsyncClient, settings):
    big = json.dumps({"size": 1.0, "pad": "x" * settings.max_body_bytes}).encode()
    declared = await client.post(
        "/api/recipes/crate/model", content=big, headers={"Content-Type": "application/json"}
    )
    assert declared.status_code == 413

    async def chunks():
        for i in range(0, len(big), 1000):
            yield big[i : i + 1000]

    streamed = await client.post(
        "/api/recipes/crate/model", content=chunks(), headers={"Content-Type": "application/json"}
    )
    assert "content-length" not in streamed.request.headers
    assert streamed.status_code == 413
    for response in (declared, streamed):
        assert (
            response.json()["detail"] == f"body: over the limit of {settings.max_body_bytes} bytes"
        )


async def test_face_budget_by_estimate_is_422_naming_the_parameter_before_building(
    client: httpx.AsyncClient, settings, test_recipes
):
    response = await client.post("/api/recipes/crate/model", json={"cells": 64, "size": 2.0})
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    assert error["loc"] == ["body", "cells"] and error["type"] == "face_budget"
    assert f"about {6 * 64**2} faces" in error["msg"] and str(settings.face_budget) in error["msg"]
    assert test_recipes["crate"] == 0


async def test_face_budget_without_estimate_is_checked_after_the_build(client: httpx.AsyncClient):
    response = await client.post("/api/recipes/slab/model", json={"cells": 100})
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    faces = 2 * 100 * 100 + 4 * 100
    assert error["type"] == "face_budget" and error["loc"] == ["body"]
    assert f"has {faces} faces" in error["msg"]


async def test_mesh_too_large_from_the_build_is_422(client: httpx.AsyncClient):
    response = await client.post("/api/recipes/slab/model", json={"levels": 24})
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    assert error["type"] == "face_budget" and "max_faces" in error["msg"]


async def test_build_over_the_timeout_is_503_then_cached(make_client, test_recipes):
    async with make_client(request_timeout=0.3) as (_, client):
        body = {"delay": 0.5}
        response = await client.post("/api/recipes/crate/model", json=body)
        assert response.status_code == 503
        assert response.headers["retry-after"] == "1"
        assert "retry in 1 s" in response.json()["detail"]
        await asyncio.sleep(0.5)  # the build went on without the request
        later = await client.post("/api/recipes/crate/model", json=body)
        assert later.status_code == 200 and later.headers["x-cache"] == "hit"
        assert test_recipes["crate"] == 1


async def test_openapi_lists_a_typed_body_per_recipe(client: httpx.AsyncClient):
    document = (await client.get("/openapi.json")).json()
    schemas = document["components"]["schemas"]
    assert "/api/recipes/{name}/model" not in document["paths"]
    for name in recipes.names():
        operation = document["paths"][f"/api/recipes/{name}/model"]["post"]
        assert operation["operationId"] == f"build_{name}"
        title = "".join(part.capitalize() for part in name.split("_")) + "Params"
        ref = operation["requestBody"]["content"]["application/json"]["schema"]["$ref"]
        assert ref == f"#/components/schemas/{title}"
        expected = recipes.get(name).Params.model_json_schema()["properties"]
        assert schemas[title]["properties"] == expected
        assert schemas[title]["additionalProperties"] is False
        assert_binary_content(operation["responses"]["200"]["content"])
        (fmt_param,) = [p for p in operation["parameters"] if p["name"] == "format"]
        assert fmt_param["schema"]["$ref"] == "#/components/schemas/ModelFormat"
        (rig_param,) = [p for p in operation["parameters"] if p["name"] == "rig"]
        assert (rig_param["schema"]["type"], rig_param["schema"]["default"]) == ("boolean", False)
    assert schemas["ModelFormat"]["enum"] == list(PLAIN_FORMATS)
    assert_binary_content(
        document["paths"]["/api/models/{key}.{ext}"]["get"]["responses"]["200"]["content"]
    )


def assert_binary_content(content: dict) -> None:
    """Every model media type, each bytes; GLB first, then octet-stream before any ``+json``
    type (a generator takes the first type it knows, and would read ``+json`` as JSON)."""
    types = list(content)
    assert set(types) == {fmt.media_type for fmt in FORMATS.values()} | {"application/octet-stream"}
    assert types[:2] == ["model/gltf-binary", "application/octet-stream"]
    for media in content.values():
        assert media["schema"] == {"type": "string", "format": "binary"}


async def test_face_budget_names_each_parameter_to_lower(make_client):
    recipes.register(
        name="plate",
        title="Plate",
        version=1,
        params=recipes.get("slab").Params,
        estimate_faces=lambda p: 2 * p.cells**2 * 2 ** (p.levels + 1),
    )(recipes.get("slab").builder)
    try:
        async with make_client() as (_, client):
            response = await client.post(
                "/api/recipes/plate/model", json={"cells": 60, "levels": 3}
            )
    finally:
        recipes.unregister("plate")
    assert response.status_code == 422
    detail = response.json()["detail"]
    assert [error["loc"] for error in detail] == [["body", "cells"], ["body", "levels"]]
    assert {error["type"] for error in detail} == {"face_budget"}
    assert all(error["msg"].endswith("lower cells, levels") for error in detail)
