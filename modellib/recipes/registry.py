"""The recipe registry: named, versioned, parameterised model builders.

A recipe is a plain function ``build(params) -> Model`` plus a pydantic
``Params`` model that declares every parameter with a default, bounds, a
description, a unit and a slider step. `register` fills an explicit registry;
recipe modules are imported by name in `modellib.recipes`.

What a recipe module adds at its end, with `describe`, is data: the group of
each parameter (a folder of sliders; every property of the JSON schema names
one, `DEFAULT_GROUP` unless declared), named presets (parameter sets) and a
``measures(params, model)`` hook naming the recipe's own sizes.
"""

from __future__ import annotations

import dataclasses
import hashlib
import inspect
import json
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from .._version import __version__
from ..errors import ProcModelError
from ..model import Model


class UnknownRecipeError(ProcModelError, KeyError):
    """No recipe is registered under this name."""


#: The group of a parameter nobody placed: a new recipe's sliders share one folder.
DEFAULT_GROUP = "Shape"
#: The group of level-of-detail parameters (cell counts, segments, smoothing).
DETAIL_GROUP = "Detail"


def _schema_groups(schema: dict[str, Any], cls: type[RecipeParams]) -> None:
    """JSON schema hook of `RecipeParams`: every property names its ``group`` (the
    recipe's `describe` groups first, then the field's own, then `DEFAULT_GROUP`),
    and the schema lists the groups, in folder order, as ``groups``."""
    declared = {name: group for group, names in cls.param_groups.items() for name in names}
    properties = schema.get("properties", {})
    for name, prop in properties.items():
        prop["group"] = declared.get(name, prop.get("group", DEFAULT_GROUP))
    used = [prop["group"] for prop in properties.values()]
    order = [group for group in cls.param_groups if group in used]
    schema["groups"] = list(dict.fromkeys(order + used))


class RecipeParams(BaseModel):
    """Base of every recipe's parameters: unknown, non-finite and mistyped values are rejected
    (strict: a string or a boolean is not a number; an integer is a float).

    ``param_groups`` (group -> field names, in folder order) is set by `describe`.
    """

    model_config = ConfigDict(
        extra="forbid",
        allow_inf_nan=False,
        frozen=True,
        strict=True,
        json_schema_extra=_schema_groups,
    )
    param_groups: ClassVar[Mapping[str, tuple[str, ...]]] = {}


def param(
    default: Any,
    *,
    ge: float,
    le: float,
    description: str,
    unit: str = "",
    step: float,
    group: str | None = None,
) -> Any:
    """A bounded slider parameter: ``Field`` with ``unit``, ``step`` and, if given,
    ``group`` in its JSON schema (a recipe's `describe` groups take precedence)."""
    extra: dict[str, Any] = {"unit": unit, "step": step}
    if group is not None:
        extra["group"] = group
    return Field(default, ge=ge, le=le, description=description, json_schema_extra=extra)


Measures = Callable[[Any, Model], Mapping[str, float]]


def model_size(model: Model) -> dict[str, float]:
    """The model's axis-aligned extent in metres: ``width`` (x), ``height`` (y), ``depth`` (z)."""
    extent = np.ptp(model.vertices, axis=0) if model.num_vertices else np.zeros(3)
    return {
        axis: round(float(v), 6)
        for axis, v in zip(("width", "height", "depth"), extent, strict=True)
    }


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
    preset_values : name -> parameter overrides of a named starting point (`describe`)
    measures_fn : optional ``(params, model) -> {name: metres}``, the recipe's own sizes
    """

    name: str
    title: str
    description: str
    version: int
    Params: type[RecipeParams]
    builder: Callable[[Any], Model]
    estimate_faces: Callable[[Any], int] | None = None
    preset_values: Mapping[str, Mapping[str, Any]] = dataclasses.field(default_factory=dict)
    measures_fn: Measures | None = None

    def presets(self) -> dict[str, RecipeParams]:
        """The named presets, each validated into ``Params`` (defaults fill the rest)."""
        return {name: self.params(values) for name, values in self.preset_values.items()}

    def measure(self, params: RecipeParams, model: Model) -> dict[str, Any]:
        """What the export carries about sizes: ``{"size": model_size(model),
        "measures": {name: metres}}`` (the recipe's own, rounded to the micrometre)."""
        own = self.measures_fn(params, model) if self.measures_fn else {}
        measures = {name: round(float(value), 6) for name, value in own.items()}
        return {"size": model_size(model), "measures": measures}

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


def describe(
    name: str,
    *,
    groups: Mapping[str, tuple[str, ...]] | None = None,
    presets: Mapping[str, Mapping[str, Any]] | None = None,
    measures: Measures | None = None,
) -> Recipe:
    """Add data to the registered recipe ``name`` (called at the end of its module).

    Parameters
    ----------
    groups : group -> field names, in folder order; each field in one group at most
        (ValueError otherwise, or for a name that is not a field); the rest keep their
        field's group or `DEFAULT_GROUP`
    presets : preset name -> parameter overrides (validated by `Recipe.presets`)
    measures : ``(params, model) -> {name: metres}``, the recipe's own sizes
    """
    recipe = get(name)
    if groups is not None:
        known = recipe.Params.model_fields
        placed = [field for names in groups.values() for field in names]
        unknown = sorted(set(placed) - set(known))
        if unknown:
            raise ValueError(f"groups: {', '.join(unknown)} are not fields of {name}")
        twice = sorted({field for field in placed if placed.count(field) > 1})
        if twice:
            raise ValueError(f"groups: {', '.join(twice)} are in more than one group")
        recipe.Params.param_groups = {group: tuple(names) for group, names in groups.items()}
    changes: dict[str, Any] = {}
    if presets is not None:
        changes["preset_values"] = {key: dict(values) for key, values in presets.items()}
    if measures is not None:
        changes["measures_fn"] = measures
    _REGISTRY[name] = dataclasses.replace(recipe, **changes)
    return _REGISTRY[name]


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
