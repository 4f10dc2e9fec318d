"""Recipe routes: the catalogue, each recipe's parameter schema and presets, and the builds.

`recipe_router` is made at app creation from the registered recipes, so that
each recipe gets its own typed build route (``POST /api/recipes/human/model``
with body ``HumanParams``, operation ``build_human``) and a generated client
gets one typed method per recipe. Unknown names under the same path give 404.
"""

from collections.abc import Sequence
from typing import Annotated, Any

from fastapi import APIRouter, Body, Request, Response
from pydantic import BaseModel, ConfigDict, Field, create_model

from modellib.recipes import (
    Recipe,
    RecipeParams,
    UnknownRecipeError,
    canonical_params,
    model_key,
)

from ..deps import (
    AnimationQuery,
    FormatQuery,
    ModelFormat,
    RigQuery,
    client_address,
    resolve_format,
    service,
)
from ..errors import ERRORS, Error
from ..responses import MODEL_RESPONSES


class RecipeSummary(BaseModel):
    """A recipe as listed in the catalogue."""

    name: str
    title: str
    description: str
    version: int


class RecipeDetail(RecipeSummary):
    """A recipe with the JSON schema of its parameters (units, steps, defaults, bounds)."""

    model_config = ConfigDict(populate_by_name=True)

    params_schema: dict[str, Any] = Field(alias="schema")


class Preset(BaseModel):
    """A named starting point: every parameter of the recipe (canonical, defaults filled
    in) and the content key of its model, so a preset shares the cache and the URL."""

    name: str
    params: dict[str, Any]
    key: str = Field(description="Content key: GET /api/models/{key}.glb once built")


def presets_of(recipe: Recipe) -> list[Preset]:
    """The recipe's presets, validated by its ``Params``, in declaration order."""
    out = []
    for name, params in recipe.presets().items():
        canonical = canonical_params(params)
        out.append(Preset(name=name, params=canonical, key=model_key(recipe, canonical)))
    return out


def _summary(recipe: Recipe) -> RecipeSummary:
    return RecipeSummary(
        name=recipe.name, title=recipe.title, description=recipe.description, version=recipe.version
    )


def body_model(recipe: Recipe) -> type[RecipeParams]:
    """``recipe.Params`` renamed for the OpenAPI document: ``egg_human`` -> ``EggHumanParams``."""
    title = "".join(part.capitalize() for part in recipe.name.split("_")) + "Params"
    return create_model(
        title,
        __base__=recipe.Params,
        __doc__=recipe.Params.__doc__ or f"Parameters of the {recipe.title} recipe.",
    )


def _build_endpoint(recipe: Recipe):
    """The typed ``POST /api/recipes/<name>/model`` endpoint of one recipe."""
    Params = body_model(recipe)

    async def build(
        request: Request,
        params: Annotated[Params, Body(description=f"{recipe.title} parameters")] = None,
        format: FormatQuery = ModelFormat.glb,
        rig: RigQuery = False,
        animation: AnimationQuery = None,
    ) -> Response:
        fmt = resolve_format(format, rig, animation)
        canonical = canonical_params(params if params is not None else recipe.Params())
        return await service(request).respond(
            recipe,
            canonical,
            fmt,
            request.headers.get("if-none-match"),
            client=client_address(request),
            receive=request.receive,
        )

    build.__doc__ = (
        f"Build the {recipe.title} model (recipe version {recipe.version}). Missing "
        "parameters take their defaults. The response names its content address in "
        "Content-Location and the representation (key and format) in the ETag."
    )
    return build


def recipe_router(recipes: Sequence[Recipe]) -> APIRouter:
    """The ``/api/recipes`` routes for ``recipes`` (the registry at app creation)."""
    by_name = {recipe.name: recipe for recipe in recipes}
    presets = {recipe.name: presets_of(recipe) for recipe in recipes}  # a bad one fails here
    router = APIRouter(prefix="/api/recipes", tags=["recipes"])

    def unknown(name: str) -> UnknownRecipeError:
        return UnknownRecipeError(
            f"name: no recipe named {name!r} (known: {', '.join(by_name) or 'none'})"
        )

    @router.get("", operation_id="list_recipes")
    async def list_recipes() -> list[RecipeSummary]:
        """Every recipe: name, title, description and version."""
        return [_summary(recipe) for recipe in recipes]

    @router.get("/{name}", operation_id="get_recipe", responses={404: ERRORS[404]})
    async def get_recipe(name: str) -> RecipeDetail:
        """One recipe, with the JSON schema of its parameters for building sliders."""
        recipe = by_name.get(name)
        if recipe is None:
            raise unknown(name)
        return RecipeDetail(
            **_summary(recipe).model_dump(), schema=recipe.Params.model_json_schema()
        )

    @router.get("/{name}/presets", operation_id="get_presets", responses={404: ERRORS[404]})
    async def get_presets(name: str) -> list[Preset]:
        """The recipe's named presets: parameter sets to start from (empty if it has none)."""
        if name not in presets:
            raise unknown(name)
        return presets[name]

    for recipe in recipes:
        router.add_api_route(
            f"/{recipe.name}/model",
            _build_endpoint(recipe),
            methods=["POST"],
            operation_id=f"build_{recipe.name}",
            summary=f"Build {recipe.title}",
            response_class=Response,
            responses={
                **MODEL_RESPONSES,
                **{status: ERRORS[status] for status in (400, 404, 408, 413, 415, 429, 503)},
            },
        )

    @router.post("/{name}/model", include_in_schema=False)
    async def build_unknown(name: str) -> Error:
        """Any other name (each known one has its own route above): 404."""
        raise unknown(name)

    return router
