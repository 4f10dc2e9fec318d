"""Recipes: the paper's models as parameterised builders, and their registry.

Recipe modules are imported here by name, which registers them.
"""

from . import chair, egg, human, luggage, table  # noqa: F401  (importing registers them)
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
