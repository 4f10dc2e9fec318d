"""Every registered recipe, at its defaults, at each slider's ends and at drawn valid parameters.

Parametrised over the registry, so a recipe is covered the day it is registered.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError
from solids import check_no_self_intersection, check_parts, check_solid

from modellib import recipes
from modellib.errors import ParameterError
from modellib.recipes import UnknownRecipeError
from modellib.recipes.blocks import MIN_CELL

NAMES = recipes.names()


def test_registry_is_not_empty():
    """The one guard for every test parametrised over the registry, here and elsewhere."""
    assert NAMES, "no recipe registered: the registry-parametrised tests have no cases"


def params_strategy(recipe: recipes.Recipe) -> st.SearchStrategy[dict]:
    """Draw values within each field's bounds (cross-field checks may still reject)."""
    fields = {}
    for name, prop in recipe.Params.model_json_schema()["properties"].items():
        if prop["type"] == "integer":
            fields[name] = st.integers(prop["minimum"], prop["maximum"])
        elif prop["type"] == "boolean":
            fields[name] = st.booleans()
        else:
            fields[name] = st.floats(prop["minimum"], prop["maximum"])
    return st.fixed_dictionaries(fields)


def slider_ends(name: str) -> list[dict]:
    """Every numeric field at its minimum, then each alone at its minimum and maximum."""
    props = recipes.get(name).Params.model_json_schema()["properties"]
    numeric = {f: p for f, p in props.items() if p["type"] in ("number", "integer")}
    ends = [{f: p["minimum"] for f, p in numeric.items()}]
    return ends + [{f: p[end]} for f, p in numeric.items() for end in ("minimum", "maximum")]


@pytest.mark.parametrize("name", NAMES)
def test_defaults_build_a_closed_named_solid(name):
    model = recipes.build(name)
    check_solid(model)
    check_no_self_intersection(model)
    check_parts(model)


@pytest.mark.parametrize("name", NAMES)
def test_build_is_deterministic(name):
    a, b = recipes.build(name), recipes.build(name)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    np.testing.assert_array_equal(a.corners, b.corners)
    np.testing.assert_array_equal(a.offsets, b.offsets)
    assert a.hierarchy() == b.hierarchy()
    for part in a.selections:
        np.testing.assert_array_equal(
            a.selection(part).face_indices(), b.selection(part).face_indices()
        )


@pytest.mark.parametrize("name", NAMES)
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_drawn_parameters_build_valid_solids(name, data):
    recipe = recipes.get(name)
    values = data.draw(params_strategy(recipe))
    try:
        params = recipe.params(values)
    except ValidationError:
        assume(False)
    model = recipe.build(params)
    check_solid(model)
    check_parts(model)
    if recipe.estimate_faces is not None:
        assert model.num_faces <= recipe.estimate_faces(params)


@pytest.mark.parametrize("name", NAMES)
@settings(max_examples=6, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_drawn_parameters_do_not_intersect_themselves(name, data):
    recipe = recipes.get(name)
    try:
        params = recipe.params(data.draw(params_strategy(recipe)))
    except ValidationError:
        assume(False)
    check_no_self_intersection(recipe.build(params))


@pytest.mark.parametrize(
    ("name", "values"), [(name, values) for name in NAMES for values in slider_ends(name)]
)
def test_slider_ends_build_valid_solids_within_the_estimate(name, values):
    recipe = recipes.get(name)
    try:
        params = recipe.params(values)
    except ValidationError:
        pytest.skip("the cross-field checks reject these values")
    model = recipe.build(params)
    check_solid(model)
    check_parts(model)
    if recipe.estimate_faces is not None:
        assert model.num_faces <= recipe.estimate_faces(params)


@pytest.mark.parametrize(
    ("name", "values"), [(name, values) for name in NAMES for values in slider_ends(name)]
)
def test_slider_ends_do_not_intersect_themselves(name, values):
    recipe = recipes.get(name)
    try:
        params = recipe.params(values)
    except ValidationError:
        pytest.skip("the cross-field checks reject these values")
    check_no_self_intersection(recipe.build(params))


@pytest.mark.parametrize("name", NAMES)
def test_schema_gives_every_field_bounds_units_and_steps(name):
    schema = recipes.get(name).Params.model_json_schema()
    for field, prop in schema["properties"].items():
        for key in ("default", "description", "unit", "step"):
            assert key in prop, f"{name}.{field} lacks {key}"
        if prop["type"] in ("number", "integer"):
            assert prop["minimum"] <= prop["default"] <= prop["maximum"], field


@pytest.mark.parametrize("name", NAMES)
def test_invalid_parameters_name_the_field(name):
    recipe = recipes.get(name)
    props = recipe.Params.model_json_schema()["properties"]
    for field, prop in props.items():
        if prop["type"] not in ("number", "integer"):
            continue
        for bad in (prop["maximum"] + max(1, prop["maximum"]), "tall"):
            with pytest.raises(ValidationError) as err:
                recipe.params({field: bad})
            assert field in {str(loc) for e in err.value.errors() for loc in e["loc"]}
    with pytest.raises(ValidationError) as err:
        recipe.params({"no_such_parameter": 1})
    assert "no_such_parameter" in str(err.value)
    first_float = next((f for f, p in props.items() if p["type"] == "number"), None)
    if first_float is not None:
        for bad in (math.nan, math.inf):
            with pytest.raises(ValidationError, match=first_float):
                recipe.params({first_float: bad})


@pytest.mark.parametrize(
    ("name", "values", "field"),
    [
        ("human", {"heads_tall": 6.0, "leg_ratio": 0.6, "neck_length": 0.7}, "leg_ratio"),
        ("human", {"foot_length": 0.7, "toe_length": 0.4, "torso_width": 2.5}, "foot_length"),
        ("egg_human", {"foot_length": 0.15, "toe_length": 0.1}, "foot_length"),
        ("egg_human", {"egg_width": 0.3, "leg_thickness": 0.2}, "leg_thickness"),
        ("egg_human", {"egg_height": 0.25, "arm_thickness": 0.15}, "arm_thickness"),
        ("table", {"length": 0.6, "leg_inset": 0.3}, "leg_inset"),
        ("chair", {"seat_width": 0.35, "leg_thickness": 0.1, "leg_inset": 0.1}, "leg_inset"),
        ("luggage", {"length": 0.4, "wall_thickness": 0.1}, "wall_thickness"),
    ],
)
def test_cross_field_checks_name_the_field_they_blame(name, values, field):
    with pytest.raises(ValidationError) as err:
        recipes.get(name).params(values)
    [error] = err.value.errors()
    cause = error["ctx"]["error"]  # what the service turns into the 422's loc
    assert isinstance(cause, ParameterError) and cause.param == field
    assert str(cause).startswith(f"{field}: ")


def test_registry_lists_the_recipes_in_import_order():
    assert recipes.names() == ["table", "chair", "egg_human", "human", "luggage", "quadruped"]


def test_unknown_recipe_is_a_key_error():
    with pytest.raises(UnknownRecipeError) as err:
        recipes.get("unicorn")
    assert isinstance(err.value, KeyError) and "unicorn" in str(err.value)


# ---- table and chair (spec §5.6) -------------------------------------------------


@settings(max_examples=10, deadline=None)
@given(
    length=st.floats(0.6, 3.0),
    width=st.floats(0.5, 1.5),
    height=st.floats(0.5, 1.1),
    segments=st.integers(1, 5),
)
def test_table_matches_its_dimensions_and_face_count(length, width, height, segments):
    model = recipes.build("table", length=length, width=width, height=height, leg_segments=segments)
    lo, hi = model.vertices.min(axis=0), model.vertices.max(axis=0)
    np.testing.assert_allclose(hi - lo, (length, height, width), rtol=0, atol=1e-12)
    # a 5 × 1 × 5 block top, each leg adding 4 faces per segment; the estimate is exact
    assert model.num_faces == 2 * (25 + 5 + 5) + 16 * segments
    assert model.num_faces == recipes.get("table").estimate_faces(
        recipes.get("table").params(
            length=length, width=width, height=height, leg_segments=segments
        )
    )
    legs = [model.selection(f"leg_{i}").face_mask() for i in range(1, 5)]
    assert not np.any(np.sum(legs, axis=0) > 1), "legs overlap"


@given(st.floats(-0.9, 0.9))
def test_a_chair_back_as_thick_as_the_leg_inset_grows_from_the_merged_cell(offset):
    # the back's cut within MIN_CELL of the inset's merges into it (`blocks.breakpoints`);
    # drawn sets once built no back strip at all (EmptySelectionError)
    inset = 0.0623
    back = inset + offset * MIN_CELL
    chair = recipes.build("chair", leg_inset=inset, back_thickness=back)
    lo, hi = chair.selection("back").bounding_box()
    assert hi[2] - lo[2] == pytest.approx(max(back, inset), abs=1e-12)
    check_solid(chair)


def test_chair_back_and_stool():
    p = recipes.get("chair").params()
    chair = recipes.build("chair")
    lo, hi = chair.vertices.min(axis=0), chair.vertices.max(axis=0)
    np.testing.assert_allclose(
        hi - lo, (p.seat_width, p.seat_height + p.back_height, p.seat_depth), atol=1e-12
    )
    back = chair.selection("back")
    assert back.bounding_box()[0][2] == pytest.approx(lo[2])  # at the rear (min z)
    stool = recipes.build("chair", back_height=0.0)
    assert "back" not in stool.selections
    # a back lower than the smallest cell is no back (rather than a sliver)
    assert "back" not in recipes.build("chair", back_height=5e-324).selections
    assert stool.vertices[:, 1].max() == pytest.approx(p.seat_height)
    # the back region is a strip of 1 × n_x cells; its extrusion adds 2 n_x + 2 per segment
    n_x = 3  # seat breakpoints without inset: 0, leg, w - leg, w
    assert chair.num_faces - stool.num_faces == (2 * n_x + 2) * p.back_segments
    estimate = recipes.get("chair").estimate_faces
    assert chair.num_faces == estimate(p)
    assert stool.num_faces == estimate(p.model_copy(update={"back_height": 0.0}))
