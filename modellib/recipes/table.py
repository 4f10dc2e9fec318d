"""The table of Experiment 2 (paper §6.2): a slab top with four extruded legs.

The slab and its legs are the block helpers shared with the chair (`blocks`).
"""

from __future__ import annotations

from pydantic import model_validator

from ..model import Model
from ..selection import Selection
from . import fields
from .blocks import grow_legs, ring_faces, slab
from .registry import RecipeParams, describe, register


class TableParams(RecipeParams):
    """Parameters of the table."""

    length: float = fields.metres(1.6, 0.6, 3.0, "Table top length (x)")
    width: float = fields.metres(0.9, 0.5, 1.5, "Table top width (z)")
    height: float = fields.metres(0.75, 0.5, 1.1, "Height of the top surface")
    top_thickness: float = fields.metres(0.04, 0.015, 0.1, "Thickness of the top", step=0.005)
    leg_thickness: float = fields.leg_thickness(0.06, 0.15)
    leg_inset: float = fields.leg_inset(0.05, 0.38, slab="top")  # fits the 0.9 m default width
    leg_segments: int = fields.leg_segments()

    @model_validator(mode="after")
    def _legs_fit(self) -> TableParams:
        fields.check_legs_fit(self.leg_inset, self.leg_thickness, self.length, self.width, "top")
        return self

    def estimate_faces(self) -> int:
        """The face count, from the top alone: each leg ring adds `ring_faces` of its footprint."""
        model, feet = top_and_feet(self)
        return model.num_faces + sum(map(ring_faces, feet)) * self.leg_segments


def top_and_feet(p: TableParams) -> tuple[Model, list[Selection]]:
    """The table's top and the footprints of its four legs."""
    model, _, feet = slab(
        p.length, p.width, p.top_thickness, p.height, p.leg_thickness, p.leg_inset, name="top"
    )
    return model, feet


@register(name="table", title="Table", version=1, params=TableParams)
def build_table(p: TableParams) -> Model:
    """A table: a slab top on four legs grown by extrusion (paper Experiment 2)."""
    model, feet = top_and_feet(p)
    grow_legs(model, feet, p.height - p.top_thickness, p.leg_segments)
    return model


GROUPS = {
    "Top": ("length", "width", "height", "top_thickness"),
    "Legs": ("leg_thickness", "leg_inset"),
    "Detail": ("leg_segments",),
}
PRESETS = {
    "dining": {"length": 1.8, "width": 0.9, "height": 0.75, "top_thickness": 0.04},
    "coffee": {"length": 1.1, "width": 0.6, "height": 0.5, "leg_thickness": 0.05},
    "desk": {
        "length": 1.4,
        "width": 0.7,
        "height": 0.74,
        "top_thickness": 0.03,
        "leg_thickness": 0.045,
        "leg_inset": 0.03,
    },
}


def table_measures(p: TableParams, model: Model) -> dict[str, float]:
    """The height of the top surface above the floor, as built (m)."""
    return {"top_height": float(model.selection("top").bounding_box()[1][1])}


describe("table", groups=GROUPS, presets=PRESETS, measures=table_measures)
