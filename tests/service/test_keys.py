"""Cache keys: the identity of a result, blind to how equal values are spelled."""

import re

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import modellib
from modellib import recipes
from modellib.recipes import canonical_params, model_key, registry


def key_of(recipe, **values) -> str:
    return model_key(recipe, canonical_params(recipe.params(values)))


@pytest.fixture
def crate(test_recipes):
    return recipes.get("crate")


def test_defaults_filled_in_equal_explicit_defaults(crate):
    explicit = crate.Params().model_dump()
    assert key_of(crate) == key_of(crate, **explicit)


def test_int_and_float_spellings_and_signed_zero_share_a_key(crate):
    assert key_of(crate, size=2) == key_of(crate, size=2.0)
    assert key_of(crate, lid=-0.0) == key_of(crate, lid=0.0)
    assert key_of(crate, size=0.1 + 0.2) == key_of(crate, size=0.3)


def test_different_values_recipe_versions_and_library_versions_differ(crate, monkeypatch):
    base = key_of(crate)
    assert key_of(crate, size=1.5) != base
    assert key_of(crate, cells=3) != base
    bumped = recipes.Recipe(**{**crate.__dict__, "version": crate.version + 1})
    assert key_of(bumped) != base
    monkeypatch.setattr(registry, "__version__", modellib.__version__ + ".post1")
    assert key_of(crate) != base


@settings(suppress_health_check=[HealthCheck.function_scoped_fixture])  # crate is read-only
@given(size=st.floats(0.1, 10.0), lid=st.floats(0.0, 0.5), cells=st.integers(1, 64))
def test_canonical_parameters_are_a_fixed_point_and_keys_are_hex(crate, size, lid, cells):
    canonical = canonical_params(crate.params(size=size, lid=lid, cells=cells))
    assert canonical_params(crate.params(canonical)) == canonical
    assert canonical["size"] == pytest.approx(size, rel=1e-11)
    key = model_key(crate, canonical)
    assert re.fullmatch("[0-9a-f]{32}", key)
