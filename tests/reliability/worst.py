"""The most expensive parameter set of a recipe inside its schema, by its face estimate.

`worst_case` walks the numeric fields in schema order and moves each to whichever
end of its range raises the recipe's face estimate most (keeping the parameters
valid: a cross-field check may refuse an end), twice over, so that fields that
multiply each other (legs and toes, cells and smoothing levels) both end up high.
Sets whose estimate is over the served face budget are left out: the service
refuses them before any build.
"""

from typing import Any

from pydantic import ValidationError

from modellib import recipes
from service.config import Settings

BUDGET = Settings.model_fields["face_budget"].default


def _ends(recipe: recipes.Recipe) -> dict[str, tuple[Any, Any]]:
    props = recipe.Params.model_json_schema()["properties"]
    return {
        name: (prop["minimum"], prop["maximum"])
        for name, prop in props.items()
        if prop.get("type") in ("number", "integer")
    }


def worst_case(name: str) -> dict[str, Any]:
    """Parameters of recipe ``name`` with the highest face estimate found (see above)."""
    recipe = recipes.get(name)
    values: dict[str, Any] = {}
    best = recipe.estimate_faces(recipe.params(values))
    for _ in range(2):
        for field, ends in _ends(recipe).items():
            for end in ends:
                trial = {**values, field: end}
                try:
                    estimate = recipe.estimate_faces(recipe.params(trial))
                except (ValidationError, ValueError):
                    continue
                if best < estimate <= BUDGET:
                    best, values = estimate, trial
    return values
