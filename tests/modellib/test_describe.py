"""What recipes declare beside their parameters (`registry.describe`): the group of
every parameter in the JSON schema, presets that validate and build, and measures.

Parametrised over the registry, so a recipe registered later is covered at once
(with no declarations it gets `DEFAULT_GROUP` and its detail fields "Detail").
"""

import numpy as np
import pytest

from modellib import recipes
from modellib.recipes import registry
from modellib.recipes.registry import DEFAULT_GROUP, RecipeParams, describe, param

REGISTRY = recipes.names()
PRESETS = [(name, preset) for name in REGISTRY for preset in recipes.get(name).preset_values]


@pytest.mark.parametrize("name", REGISTRY)
def test_every_parameter_names_a_group_and_the_schema_lists_them(name):
    schema = recipes.get(name).Params.model_json_schema()
    groups = [prop["group"] for prop in schema["properties"].values()]
    assert all(isinstance(group, str) and group for group in groups)
    assert sorted(schema["groups"]) == sorted(set(groups))  # each once, none unused
    assert list(schema["properties"]) == list(recipes.get(name).Params.model_fields)


@pytest.mark.parametrize("name", REGISTRY)
def test_declared_groups_come_first_in_their_order(name):
    Params = recipes.get(name).Params
    schema = Params.model_json_schema()
    declared = list(Params.param_groups)
    assert schema["groups"][: len(declared)] == declared
    for group, fields in Params.param_groups.items():
        assert {schema["properties"][f]["group"] for f in fields} <= {group}


def test_the_human_has_the_issue_s_groups_and_detail_is_last():
    schema = recipes.get("human").Params.model_json_schema()
    assert schema["groups"] == ["Body", "Torso", "Head", "Arms", "Legs", "Feet", "Detail"]
    assert schema["properties"]["smooth_levels"]["group"] == "Detail"
    assert schema["properties"]["upper_arm"]["group"] == "Arms"


def test_required_presets_exist():
    assert {"average man", "average woman", "child", "tall and thin", "heavy"} <= set(
        recipes.get("human").preset_values
    )
    assert {"dining", "coffee", "desk"} <= set(recipes.get("table").preset_values)
    for name in ("chair", "egg_human", "luggage"):
        assert recipes.get(name).preset_values, name


@pytest.mark.parametrize(("name", "preset"), PRESETS)
def test_every_preset_validates_differs_and_builds_a_closed_model(name, preset):
    recipe = recipes.get(name)
    params = recipe.presets()[preset]  # validated by the recipe's schema (ValidationError)
    assert params != recipe.Params(), "a preset should change something"
    model = recipe.build(params)
    assert model.num_faces > 0
    assert model.is_closed() and model.is_manifold()


@pytest.mark.parametrize("name", REGISTRY)
def test_measure_gives_the_bounding_box_and_the_recipe_s_measures(name):
    recipe = recipes.get(name)
    params = recipe.params()
    model = recipe.build(params)
    measured = recipe.measure(params, model)
    extent = model.vertices.max(axis=0) - model.vertices.min(axis=0)
    size = measured["size"]
    assert list(size) == ["width", "height", "depth"]
    np.testing.assert_allclose([size["width"], size["height"], size["depth"]], extent, atol=1e-6)
    assert all(isinstance(v, float) for v in measured["measures"].values())


def test_the_recipes_own_measures():
    human = recipes.get("human")
    p = human.params()
    m = human.build(p)
    got = human.measure(p, m)
    assert got["measures"]["height"] == got["size"]["height"]
    assert got["measures"]["arm_span"] == got["size"]["width"]  # T-pose: fingertip to fingertip
    table = recipes.get("table")
    p = table.params(height=0.8)
    assert table.measure(p, table.build(p))["measures"] == {"top_height": 0.8}
    chair = recipes.get("chair")
    p = chair.params(seat_height=0.5, back_height=0.3)
    assert chair.measure(p, chair.build(p))["measures"] == {"seat_height": 0.5}


class _Probe(RecipeParams):
    a: float = param(1.0, ge=0.0, le=2.0, description="A", step=0.1)
    b: int = param(1, ge=0, le=3, description="B", step=1, group="Detail")
    c: float = param(1.0, ge=0.0, le=2.0, description="C", step=0.1)


@pytest.fixture
def probe():
    recipes.register(name="probe", title="Probe", version=1, params=_Probe)(lambda p: None)
    yield
    _Probe.param_groups = {}
    recipes.unregister("probe")


def test_an_undeclared_recipe_gets_the_default_group_and_its_fields_own(probe):
    schema = _Probe.model_json_schema()
    groups = [p["group"] for p in schema["properties"].values()]
    assert groups == [DEFAULT_GROUP, "Detail", DEFAULT_GROUP]
    assert schema["groups"] == [DEFAULT_GROUP, "Detail"]
    assert recipes.get("probe").presets() == {}


def test_describe_places_fields_and_rejects_unknown_or_twice_placed_ones(probe):
    recipe = describe("probe", groups={"Second": ("c",), "First": ("a", "b")})
    assert recipe is registry.get("probe")
    schema = _Probe.model_json_schema()
    assert schema["groups"] == ["Second", "First"]
    assert schema["properties"]["b"]["group"] == "First"  # the declaration wins
    with pytest.raises(ValueError, match="z are not fields"):
        describe("probe", groups={"X": ("z",)})
    with pytest.raises(ValueError, match="a are in more than one group"):
        describe("probe", groups={"X": ("a",), "Y": ("a",)})


def test_describe_keeps_presets_and_measures(probe):
    describe("probe", presets={"low": {"a": 0.5}}, measures=lambda p, m: {"a": p.a})
    recipe = recipes.get("probe")
    assert recipe.presets() == {"low": _Probe(a=0.5)}
    assert recipe.measures_fn(_Probe(), None) == {"a": 1.0}
