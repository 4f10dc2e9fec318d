"""Every slider end builds: each numeric parameter at its minimum and at its maximum,
the others at their defaults, through the API with the served face budget.

A slider offers its whole range, so an end the recipe refuses (a cross-field
check at the defaults of the others) or the default face budget cannot take is
a bound to narrow in the recipe. Parametrised over the real registry.
"""

import asyncio

import httpx
import pytest

from modellib import recipes
from service.config import Settings

pytestmark = pytest.mark.anyio

REGISTRY = recipes.names()
SERVED_BUDGET = Settings.model_fields["face_budget"].default


def slider_ends(name: str) -> list[dict[str, int | float]]:
    """``{field: end}`` for both ends of every numeric field of recipe ``name``."""
    props = recipes.get(name).Params.model_json_schema()["properties"]
    return [
        {field: prop[end]}
        for field, prop in props.items()
        if prop.get("type") in ("number", "integer")
        for end in ("minimum", "maximum")
    ]


@pytest.mark.parametrize("name", REGISTRY)
def test_slider_ends_lie_on_the_schema_grid_registry(name: str):
    """An end a ``multipleOf`` refuses could never be sent by a slider."""
    props = recipes.get(name).Params.model_json_schema()["properties"]
    for field, prop in props.items():
        multiple = prop.get("multipleOf")
        if multiple is not None:
            assert prop["minimum"] % multiple == prop["maximum"] % multiple == 0, field
            assert prop["default"] % multiple == 0 and prop["step"] % multiple == 0, field


@pytest.mark.parametrize("name", REGISTRY)
async def test_every_slider_end_builds_registry(make_client, name: str):
    ends = slider_ends(name)
    assert ends, f"{name} has no numeric parameters"
    async with make_client(face_budget=SERVED_BUDGET) as (_, client):

        async def build(body: dict) -> tuple[dict, httpx.Response]:
            return body, await client.post(f"/api/recipes/{name}/model", json=body)

        answers = await asyncio.gather(*(build(body) for body in ends))
    refused = {
        f"{field}={value}": response.json()["detail"]
        for body, response in answers
        if response.status_code != 200
        for field, value in body.items()
    }
    assert refused == {}, refused
    for _, response in answers:
        assert response.content[:4] == b"glTF" and int(response.headers["x-face-count"]) > 0


async def test_an_odd_number_of_luggage_legs_is_refused_by_the_schema(client: httpx.AsyncClient):
    schema = (await client.get("/api/recipes/luggage")).json()["schema"]
    assert schema["properties"]["num_legs"]["multipleOf"] == 2
    response = await client.post("/api/recipes/luggage/model", json={"num_legs": 7})
    assert response.status_code == 422
    (error,) = response.json()["detail"]
    assert (error["loc"], error["type"]) == (["body", "num_legs"], "multiple_of")
