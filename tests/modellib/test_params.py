"""Recipe parameters are strictly typed: a string or a boolean is never a number."""

import math

import pytest
from pydantic import ValidationError

from modellib import recipes


def numeric_fields():
    for name in recipes.names():
        params = recipes.get(name).Params
        for field, info in params.model_fields.items():
            if info.annotation in (int, float):
                yield name, field, info.annotation


@pytest.mark.parametrize(("recipe", "field", "kind"), list(numeric_fields()))
def test_strings_and_booleans_are_not_numbers(recipe, field, kind):
    r = recipes.get(recipe)
    default = getattr(r.Params(), field)
    for bad in (True, False, str(default), None, [default]):
        with pytest.raises(ValidationError) as caught:
            r.params({field: bad})
        assert caught.value.errors()[0]["loc"] == (field,)
    if kind is int:
        with pytest.raises(ValidationError):
            r.params({field: float(default) + 0.5})
        with pytest.raises(ValidationError):
            r.params({field: float(default)})  # 2.0 is a float, not an int
    else:  # an integer in range is a float
        schema = r.Params.model_json_schema()["properties"][field]
        whole = math.ceil(schema["minimum"])
        if whole <= schema["maximum"]:
            assert getattr(r.params({field: whole}), field) == whole
