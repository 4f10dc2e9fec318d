"""Recipes: the paper's models as parameterised builders, and their registry.

Recipe modules are imported here by name, which registers them; `names` lists
the recipes in this order.
"""

# isort: off
from . import table, chair, egg, human, luggage, quadruped  # noqa: F401  (importing registers them)

# isort: on
from .registry import (
    Recipe,
    RecipeParams,
    UnknownRecipeError,
    build,
    canonical_params,
    get,
    model_key,
    names,
    param,
    register,
    unregister,
)

__all__ = [
    "Recipe",
    "RecipeParams",
    "UnknownRecipeError",
    "build",
    "canonical_params",
    "get",
    "model_key",
    "names",
    "param",
    "register",
    "unregister",
]
