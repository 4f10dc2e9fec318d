"""The recipe registry: named, versioned, parameterised model builders.

A recipe is a plain function ``build(params) -> Model`` plus a pydantic
``Params`` model that declares every parameter with a default, bounds, a
description, a unit and a slider step. `register` fills an explicit registry;
recipe modules are imported by name in `modellib.recipes`.
"""

from __future__ import annotations

import hashlib
import inspect
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from pydantic import BaseModel, ConfigDict, Field

from .._version import __version__
from ..errors import ProcModelError
from ..model import Model


class UnknownRecipeError(ProcModelError, KeyError):
    """No recipe is registered under this name."""


class RecipeParams(BaseModel):
    """Base of every recipe's parameters: unknown, non-finite and mistyped values are rejected
    (strict: a string or a boolean is not a number; an integer is a float).
    """

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True, strict=True)


def param(
    default: Any, *, ge: float, le: float, description: str, unit: str = "", step: float
) -> Any:
    """A bounded slider parameter: ``Field`` with ``unit`` and ``step`` in its JSON schema."""
    return Field(
        default,
        ge=ge,
        le=le,
        description=description,
        json_schema_extra={"unit": unit, "step": step},
    )


@dataclass(frozen=True)
class Recipe:
    """A registered recipe.

    Attributes
    ----------
    name, title, description : identity shown to users
    version : int, bumped whenever the output for the same parameters changes
    Params : the pydantic parameter model (``extra="forbid"``)
    builder : ``Params -> Model``
    estimate_faces : optional ``Params -> int`` upper estimate, for face budgets
    """

    name: str
    title: str
    description: str
    version: int
    Params: type[RecipeParams]
    builder: Callable[[Any], Model]
    estimate_faces: Callable[[Any], int] | None = None

    def params(
        self, values: Mapping[str, Any] | RecipeParams | None = None, **overrides: Any
    ) -> RecipeParams:
        """Validate ``values`` plus ``overrides`` into ``Params`` (pydantic ValidationError)."""
        if isinstance(values, self.Params):
            data = values.model_dump()
        else:
            data = dict(values or {})
        data.update(overrides)
        return self.Params.model_validate(data)

    def build(
        self, params: Mapping[str, Any] | RecipeParams | None = None, **overrides: Any
    ) -> Model:
        """Validate the parameters and build the model."""
        return self.builder(self.params(params, **overrides))


def _normalise(value: Any) -> Any:
    """Floats to 12 significant digits (and -0.0 to 0.0), recursively."""
    if isinstance(value, float):
        return float(f"{value:.12g}") + 0.0
    if isinstance(value, dict):
        return {k: _normalise(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_normalise(v) for v in value]
    return value


def canonical_params(params: RecipeParams) -> dict[str, Any]:
    """The JSON form of validated ``params`` (defaults filled in), floats normalised."""
    return _normalise(params.model_dump(mode="json"))


def model_key(recipe: Recipe, canonical: dict[str, Any]) -> str:
    """32 hex digits naming the result of ``recipe`` at ``canonical`` parameters.

    The hash of recipe name, recipe version, library version and the canonical
    parameters: the identity of a build, used as cache key, ETag and content address.
    """
    identity = {
        "recipe": recipe.name,
        "recipe_version": recipe.version,
        "library_version": __version__,
        "params": canonical,
    }
    text = json.dumps(identity, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.blake2b(text.encode(), digest_size=16).hexdigest()


_REGISTRY: dict[str, Recipe] = {}


def register(
    *,
    name: str,
    title: str,
    version: int,
    params: type[RecipeParams],
    description: str | None = None,
    estimate_faces: Callable[[Any], int] | None = None,
) -> Callable[[Callable[[Any], Model]], Callable[[Any], Model]]:
    """Decorator registering ``build(params) -> Model`` as recipe ``name``.

    The description defaults to the first paragraph of the function's docstring,
    and ``estimate_faces`` to the ``estimate_faces(self) -> int`` method of
    ``params``, if it has one.
    """
    estimate = estimate_faces or getattr(params, "estimate_faces", None)

    def decorate(fn: Callable[[Any], Model]) -> Callable[[Any], Model]:
        if name in _REGISTRY:
            raise ValueError(f"name: a recipe named {name!r} is already registered")
        doc = description or (inspect.getdoc(fn) or "").split("\n\n")[0].replace("\n", " ")
        _REGISTRY[name] = Recipe(name, title, doc, version, params, fn, estimate)
        return fn

    return decorate


def unregister(name: str) -> None:
    """Remove a recipe (for tests and plugins that replace one)."""
    get(name)
    del _REGISTRY[name]


def get(name: str) -> Recipe:
    """The recipe ``name``; `UnknownRecipeError` (a KeyError) if none."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise UnknownRecipeError(
            f"name: no recipe named {name!r} (known: {', '.join(_REGISTRY) or 'none'})"
        ) from None


def names() -> list[str]:
    """Registered recipe names, in registration order."""
    return list(_REGISTRY)


def build(
    name: str, params: Mapping[str, Any] | RecipeParams | None = None, **overrides: Any
) -> Model:
    """Build recipe ``name`` from ``params`` (defaults filled in) and keyword overrides."""
    return get(name).build(params, **overrides)
