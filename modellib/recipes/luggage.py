"""The Luggage of Experiment 4 (paper §6.4): a hollow trunk, an arched lid and many legs.

The trunk is hollowed by extruding its top inward; the lid is a separate block
shaped onto an arch by the curve tool; the legs are grown from footprints on
the trunk's base by the very leg procedure the human uses (`parts.create_leg`),
in the default human's proportions (`HumanParams().leg_spec`) scaled to the
Luggage's leg length. One leg grows on its own footprint patch, the others are
its translates (`blocks.grow_parts`), all grafted back (`blocks.graft`), so that
the legs cost one leg's steps and a copy each, not the whole model's steps.
"""

from __future__ import annotations

import dataclasses
from typing import Annotated

import numpy as np
from pydantic import Field, model_validator

from ..curves import Bezier
from ..errors import ParameterError
from ..model import Model
from ..selection import Selection
from . import fields
from .blocks import (
    FOOTPRINT_Y,
    block_faces,
    breakpoints,
    graft,
    grow_parts,
    ring_faces,
    snapped_ratios,
    stand,
)
from .human import HumanParams
from .parts import LegSpec, create_leg
from .registry import RecipeParams, describe, param, register

LID_GAP = 0.002  # metres between trunk rim and closed lid, so the shells never touch
LID_CELLS = (16, 2, 2)  # enough columns along x for the arch
TOE_THRESHOLD = 2  # faces per toe before it is grown (Algorithm 4)
FOOT_ROOM = 0.8  # the most of the leg rows' spacing one foot may take
HUMAN = HumanParams()  # the legs are the default human's, scaled to leg_length


class LuggageParams(RecipeParams):
    """Parameters of the Luggage."""

    length: float = fields.metres(0.9, 0.4, 2.0, "Trunk length (x)")
    depth: float = fields.metres(0.55, 0.3, 1.2, "Trunk depth (z)")
    height: float = fields.metres(0.5, 0.25, 1.0, "Trunk height")
    wall_thickness: float = fields.metres(
        0.03, 0.01, 0.1, "Thickness of the walls and floor", step=0.005
    )
    lid_height: float = fields.metres(0.12, 0.05, 0.4, "Lid height at its edges")
    lid_arch: float = fields.metres(0.08, 0.0, 0.3, "Rise of the lid's arch at its middle")
    lid_open_angle: float = param(
        0.0, ge=0.0, le=110.0, description="Lid opening about the rear hinge", unit="°", step=1.0
    )
    num_legs: Annotated[int, Field(multiple_of=2)] = param(
        8, ge=2, le=64, description="Number of legs (even: two rows)", unit="legs", step=2
    )
    leg_length: float = fields.metres(0.25, 0.05, 1.0, "Leg length, hip to floor")
    num_toes: int = fields.num_toes(3)

    @model_validator(mode="after")
    def _check(self) -> LuggageParams:
        if 2 * self.wall_thickness >= 0.5 * min(self.length, self.depth):
            raise ParameterError("wall_thickness", "the walls would leave no room inside the trunk")
        if self.wall_thickness >= 0.5 * self.height:
            raise ParameterError("wall_thickness", "the floor would be thicker than half the trunk")
        return self

    def estimate_faces(self) -> int:
        """Upper estimate of the face count: the trunk is laid out (no leg is grown), its
        pocket adds one ring of the opening, the lid is a `LID_CELLS` box, and each leg
        adds `LegSpec.faces` for its footprint's ring (at most that many faces across
        the ankle's front)."""
        model, opening, feet = trunk(self)
        leg = leg_spec(self)
        legs = sum(leg.faces(ring, ring, None) for ring in map(ring_faces, feet))
        return model.num_faces + ring_faces(opening) + block_faces(*LID_CELLS) + legs


def leg_footprint(p: LuggageParams) -> float:
    """Side of each leg's square footprint (m)."""
    per_row = p.num_legs // 2
    return min(0.6 * p.length / per_row, 0.3 * p.depth, 0.12)


def leg_margin(p: LuggageParams) -> float:
    """Distance of the leg rows from the trunk's front and back (m)."""
    return min(p.wall_thickness, 0.1 * p.depth)


def row_spacing(p: LuggageParams) -> float:
    """Distance between the front and back rows of footprints (m)."""
    return p.depth - 2 * leg_margin(p) - leg_footprint(p)


def leg_spec(p: LuggageParams) -> LegSpec:
    """The default human's leg scaled so that it measures ``leg_length`` from hip to
    floor, with ``num_toes`` toes, and a thigh no wider than the human's in
    proportion, however wide the footprint."""
    heads = HUMAN.leg_spec(HUMAN.heads_tall * HUMAN.leg_ratio, 1.0)  # in head units
    head = p.leg_length / (HUMAN.heads_tall * HUMAN.leg_ratio)
    # a back-row foot must stop short of the front-row heel: long legs on a shallow
    # trunk get feet scaled down to `FOOT_ROOM` of the rows' spacing
    foot = min(head, FOOT_ROOM * row_spacing(p) / heads.foot_length)
    return dataclasses.replace(
        heads,
        thigh=heads.thigh * head,
        shin=heads.shin * head,
        ankle=heads.ankle * head,
        foot_length=heads.foot_length * foot,
        toe_length=heads.toe_length * foot,
        num_toes=p.num_toes,
        toe_threshold=TOE_THRESHOLD,
        thickness=min(leg_footprint(p), 0.3 * p.leg_length),
    )


def trunk(p: LuggageParams) -> tuple[Model, Selection, list[Selection]]:
    """The closed trunk block, its top's opening and the leg footprints on its base.

    The block's breakpoints put a cell under each leg (``num_legs / 2`` columns
    along x, two rows near the front and back) and the walls ``wall_thickness``
    from each side; the footprints are numbered from the front row, the model's
    left (+x) first.
    """
    per_row, side, w = p.num_legs // 2, leg_footprint(p), p.wall_thickness
    centres = (np.arange(per_row) + 0.5) * p.length / per_row
    leg_x = np.concatenate([centres - side / 2, centres + side / 2])
    margin = leg_margin(p)
    rows = (margin, margin + row_spacing(p))
    xs = breakpoints(0.0, w, p.length - w, p.length, *leg_x)
    zs = breakpoints(0.0, w, p.depth - w, p.depth, *rows, *(r + side for r in rows))
    model = Model.block(xs, [0.0, p.height], zs)
    box = model.select(name="trunk")
    opening = box.select(
        x=(w / p.length, 1 - w / p.length), y=(0.99, 1.0), z=(w / p.depth, 1 - w / p.depth)
    )
    feet = [
        box.select(
            x=snapped_ratios(xs, c - side / 2, c + side / 2),
            y=FOOTPRINT_Y,
            z=snapped_ratios(zs, r, r + side),
        )
        for r in rows[::-1]  # front row first
        for c in centres[::-1]  # the model's left (+x) first
    ]
    return model, opening, feet


def _lid(p: LuggageParams) -> Model:
    """The lid: a block resting on the trunk, its top shaped onto an arch, then opened."""
    lid = Model.box(
        size=(p.length, p.lid_height, p.depth),
        cells=LID_CELLS,
        center=(p.length / 2, p.height + LID_GAP + p.lid_height / 2, p.depth / 2),
    )
    part = lid.select(name="lid")
    if p.lid_arch > 0:
        top = p.height + LID_GAP + p.lid_height
        arch = Bezier(
            [(0.0, top, 0.0), (p.length / 2, top + 2 * p.lid_arch, 0.0), (p.length, top, 0.0)]
        )
        lid.shape_to_curve(part, arch, (0, 0, 1), (0, 1, 0), vertices="proportional")
    if p.lid_open_angle > 0:
        a = np.radians(p.lid_open_angle)
        hinge = np.array([0.0, p.height + LID_GAP, 0.0])
        turn = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
        opening = np.eye(4)
        opening[:3, :3] = turn.T  # rotate about x so the front edge swings up and back
        opening[:3, 3] = hinge - turn.T @ hinge
        lid.transform(opening)
    return lid


@register(name="luggage", title="The Luggage", version=1, params=LuggageParams)
def build_luggage(p: LuggageParams) -> Model:
    """The Luggage: a hollow trunk with an arched lid, walking on many legs (Experiment 4)."""
    model, opening, feet = trunk(p)
    model.extrude(opening, (0.0, -(p.height - p.wall_thickness), 0.0), label="interior")
    leg = leg_spec(p)
    grafts = grow_parts(  # one leg grown, the others its translates
        model,
        [(f"leg_{i}", foot, False) for i, foot in enumerate(feet, start=1)],
        lambda patch, root, name: create_leg(patch, root, leg, name=name),
    )
    model = graft(model, grafts)
    model.append(_lid(p))
    stand(model, centre_z=True)
    return model


GROUPS = {
    "Trunk": ("length", "depth", "height", "wall_thickness"),
    "Lid": ("lid_height", "lid_arch", "lid_open_angle"),
    "Legs": ("num_legs", "leg_length", "num_toes"),
}
PRESETS = {
    "lid open": {"lid_open_angle": 75.0},
    "centipede": {"length": 1.6, "depth": 0.5, "height": 0.4, "num_legs": 20, "leg_length": 0.15},
}

describe("luggage", groups=GROUPS, presets=PRESETS)
