"""The chair of Experiment 2 (paper §6.2): the table's slab and legs, plus a back.

The back is grown by extrusion from a strip of the seat's top at its rear edge;
a back height of 0 gives a stool.
"""

from __future__ import annotations

from pydantic import model_validator

from ..errors import ParameterError
from ..model import Model
from ..selection import Selection
from . import fields
from .blocks import MIN_CELL, extrude_segment, grow_legs, ring_faces, slab
from .registry import RecipeParams, describe, param, register


class ChairParams(RecipeParams):
    """Parameters of the chair."""

    seat_height: float = fields.metres(0.45, 0.3, 0.6, "Height of the seat's top surface")
    seat_width: float = fields.metres(0.45, 0.35, 0.7, "Seat width (x)")
    seat_depth: float = fields.metres(0.45, 0.35, 0.6, "Seat depth (z)")
    seat_thickness: float = fields.metres(0.04, 0.015, 0.1, "Seat thickness", step=0.005)
    leg_thickness: float = fields.leg_thickness(0.04, 0.1)
    leg_inset: float = fields.leg_inset(0.0, 0.1, slab="seat")
    back_height: float = fields.metres(
        0.4, 0.0, 0.9, "Back height above the seat (below 0.1 mm: a stool)"
    )
    back_thickness: float = fields.metres(0.04, 0.015, 0.1, "Thickness of the back", step=0.005)
    leg_segments: int = fields.leg_segments()
    back_segments: int = param(
        4,
        ge=1,
        le=12,
        description="Extrusion segments of the back (detail)",
        unit="segments",
        step=1,
    )

    @model_validator(mode="after")
    def _parts_fit(self) -> ChairParams:
        fields.check_legs_fit(
            self.leg_inset, self.leg_thickness, self.seat_width, self.seat_depth, "seat"
        )
        if self.back_thickness >= self.seat_depth / 2:
            raise ParameterError("back_thickness", "must be less than half the seat depth")
        return self

    def estimate_faces(self) -> int:
        """The face count, from the seat alone: each ring of a leg or of the back adds
        `ring_faces` of its footprint."""
        model, feet, strip = seat_parts(self)
        back = 0 if strip is None else ring_faces(strip) * self.back_segments
        return model.num_faces + sum(map(ring_faces, feet)) * self.leg_segments + back


def seat_parts(p: ChairParams) -> tuple[Model, list[Selection], Selection | None]:
    """The seat, the footprints of its legs, and the strip of its top the back grows
    from (None for a stool: a back lower than `MIN_CELL`), all on the bare slab."""
    model, seat, feet = slab(
        p.seat_width,
        p.seat_depth,
        p.seat_thickness,
        p.seat_height,
        p.leg_thickness,
        p.leg_inset,
        name="seat",
        extra_z_cuts=(p.back_thickness,),
    )
    strip = None
    if p.back_height >= MIN_CELL:  # anything lower is a stool, not a sliver of a back
        # the back's cut merges into a leg's cut up to MIN_CELL beyond it (`breakpoints`)
        reach = (p.back_thickness + MIN_CELL) / p.seat_depth
        strip = seat.select(y=(0.99, 1.0), z=(0.0, reach))
    return model, feet, strip


@register(name="chair", title="Chair", version=1, params=ChairParams)
def build_chair(p: ChairParams) -> Model:
    """A chair: a seat on four legs and a back grown from its rear edge (paper Experiment 2)."""
    model, feet, strip = seat_parts(p)
    grow_legs(model, feet, p.seat_height - p.seat_thickness, p.leg_segments)
    if strip is not None:
        extrude_segment(model, strip, (0.0, p.back_height, 0.0), p.back_segments, "back")
    return model


GROUPS = {
    "Seat": ("seat_height", "seat_width", "seat_depth", "seat_thickness"),
    "Legs": ("leg_thickness", "leg_inset"),
    "Back": ("back_height", "back_thickness"),
    "Detail": ("leg_segments", "back_segments"),
}
PRESETS = {
    "dining": {"seat_height": 0.46, "seat_width": 0.45, "seat_depth": 0.45, "back_height": 0.45},
    "stool": {"seat_height": 0.6, "seat_width": 0.38, "seat_depth": 0.38, "back_height": 0.0},
    "lounge": {
        "seat_height": 0.38,
        "seat_width": 0.6,
        "seat_depth": 0.55,
        "seat_thickness": 0.08,
        "leg_thickness": 0.06,
        "back_height": 0.5,
        "back_thickness": 0.08,
    },
}


def chair_measures(p: ChairParams, model: Model) -> dict[str, float]:
    """The height of the seat's top surface above the floor, as built (m)."""
    seat = model.selection("seat")
    if "back" in model.selections:  # grown from the seat's top, so within its selection
        seat = seat - model.selection("back")
    return {"seat_height": float(seat.bounding_box()[1][1])}


describe("chair", groups=GROUPS, presets=PRESETS, measures=chair_measures)
