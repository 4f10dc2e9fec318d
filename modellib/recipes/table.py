"""The table of Experiment 2 (paper §6.2): a slab top with four extruded legs.

The slab and its legs are the block helpers shared with the chair (`blocks`).
"""

from __future__ import annotations

from pydantic import model_validator

from ..errors import ParameterError
from ..model import Model
from ..selection import Selection
from . import fields
from .blocks import grow_legs, ring_faces, slab
from .registry import RecipeParams, param, register


class TableParams(RecipeParams):
    """Parameters of the table."""

    length: float = param(
        1.60, ge=0.6, le=3.0, description="Table top length (x)", unit="m", step=0.01
    )
    width: float = param(
        0.90, ge=0.5, le=1.5, description="Table top width (z)", unit="m", step=0.01
    )
    height: float = param(
        0.75, ge=0.5, le=1.1, description="Height of the top surface", unit="m", step=0.01
    )
    top_thickness: float = param(
        0.04, ge=0.015, le=0.10, description="Thickness of the top", unit="m", step=0.005
    )
    leg_thickness: float = param(
        0.06, ge=0.02, le=0.15, description="Side of the square legs", unit="m", step=0.005
    )
    leg_inset: float = param(
        0.05,
        ge=0.0,
        le=0.45,
        description="Distance of the legs from the top's edges",
        unit="m",
        step=0.005,
    )
    leg_segments: int = fields.leg_segments()

    @model_validator(mode="after")
    def _legs_fit(self) -> TableParams:
        if 2 * (self.leg_inset + self.leg_thickness) >= min(self.length, self.width):
            raise ParameterError(
                "leg_inset",
                "2 × (leg_inset + leg_thickness) must be less than the top's "
                f"smaller side ({min(self.length, self.width)} m)",
            )
        return self


def top_and_feet(p: TableParams) -> tuple[Model, list[Selection]]:
    """The table's top and the footprints of its four legs."""
    model, _, feet = slab(
        p.length, p.width, p.top_thickness, p.height, p.leg_thickness, p.leg_inset, name="top"
    )
    return model, feet


def estimate_faces(p: TableParams) -> int:
    """The face count, from the top alone: each leg ring adds `ring_faces` of its footprint."""
    model, feet = top_and_feet(p)
    return model.num_faces + sum(map(ring_faces, feet)) * p.leg_segments


@register(
    name="table",
    title="Table",
    version=1,
    params=TableParams,
    estimate_faces=estimate_faces,
)
def build_table(p: TableParams) -> Model:
    """A table: a slab top on four legs grown by extrusion (paper Experiment 2)."""
    model, feet = top_and_feet(p)
    grow_legs(model, feet, p.height - p.top_thickness, p.leg_segments)
    return model
