"""GET /api/recipes/{name}/presets, the groups in the OpenAPI document, and the sizes
the model's glTF carries (asset extras ``size`` and ``measures``)."""

import pytest
from test_api import glb_json

from modellib import recipes
from modellib.recipes import canonical_params, model_key

pytestmark = pytest.mark.anyio

REGISTRY = recipes.names()


@pytest.mark.parametrize("name", REGISTRY)
async def test_presets_are_full_canonical_parameter_sets_with_their_keys_registry(client, name):
    recipe = recipes.get(name)
    response = await client.get(f"/api/recipes/{name}/presets")
    assert response.status_code == 200, response.text
    presets = response.json()
    assert [p["name"] for p in presets] == list(recipe.preset_values)
    for preset in presets:
        canonical = canonical_params(recipe.params(preset["params"]))  # the schema accepts it
        assert preset["params"] == canonical  # every field, defaults filled in
        assert preset["key"] == model_key(recipe, canonical)


@pytest.mark.parametrize("name", REGISTRY)
async def test_every_preset_builds_at_its_key_registry(client, name):
    response = await client.get(f"/api/recipes/{name}/presets")
    for preset in response.json():
        built = await client.post(f"/api/recipes/{name}/model", json=preset["params"])
        assert built.status_code == 200, (preset["name"], built.text)
        assert built.headers["content-location"] == f"/api/models/{preset['key']}.glb"


async def test_the_human_and_table_presets(client):
    human = [p["name"] for p in (await client.get("/api/recipes/human/presets")).json()]
    assert {"average man", "average woman", "child", "tall and thin", "heavy"} <= set(human)
    table = {p["name"]: p for p in (await client.get("/api/recipes/table/presets")).json()}
    assert {"dining", "coffee", "desk"} <= set(table)
    assert table["coffee"]["params"]["height"] < table["dining"]["params"]["height"]


async def test_a_recipe_without_presets_has_an_empty_list(client):
    response = await client.get("/api/recipes/crate/presets")
    assert (response.status_code, response.json()) == (200, [])


async def test_an_unknown_recipe_s_presets_are_a_404(client):
    response = await client.get("/api/recipes/nope/presets")
    assert response.status_code == 404
    assert "nope" in response.json()["detail"]


async def test_openapi_types_the_presets_and_carries_the_groups(client):
    doc = (await client.get("/openapi.json")).json()
    operation = doc["paths"]["/api/recipes/{name}/presets"]["get"]
    assert operation["operationId"] == "get_presets"
    schema = operation["responses"]["200"]["content"]["application/json"]["schema"]
    assert schema["items"] == {"$ref": "#/components/schemas/Preset"}
    assert set(doc["components"]["schemas"]["Preset"]["properties"]) == {"name", "params", "key"}
    for name in REGISTRY:
        title = "".join(part.capitalize() for part in name.split("_")) + "Params"
        body = doc["components"]["schemas"][title]
        library = recipes.get(name).Params.model_json_schema()
        assert body["groups"] == library["groups"]
        for field, prop in body["properties"].items():
            assert prop["group"] == library["properties"][field]["group"], (name, field)


@pytest.mark.parametrize("name", REGISTRY)
async def test_the_glb_carries_the_size_and_measures_registry(client, name):
    recipe = recipes.get(name)
    response = await client.post(f"/api/recipes/{name}/model", json={})
    extras = glb_json(response.content)["asset"]["extras"]
    params = recipe.params()
    assert {"size": extras["size"], "measures": extras["measures"]} == recipe.measure(
        params, recipe.build(params)
    )


async def test_the_human_s_measures_in_the_glb(client):
    response = await client.post("/api/recipes/human/model", json={"height": 1.6})
    extras = glb_json(response.content)["asset"]["extras"]
    assert set(extras["measures"]) == {"height", "arm_span"}
    assert abs(extras["measures"]["height"] - 1.6) < 0.01  # smoothing rounds the crown
    assert extras["size"]["height"] == extras["measures"]["height"]
