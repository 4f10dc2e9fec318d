"""The table of Experiment 2 (paper §6.2): a slab top with four extruded legs.

`slab_with_legs` is shared with the chair: a grid block whose breakpoints put
one cell under each leg, and legs grown from those cells by extrusion.
"""

from __future__ import annotations

import numpy as np
from pydantic import model_validator

from ..model import Model
from ..selection import Selection
from .registry import RecipeParams, param, register

MIN_CELL = 1e-4  # metres: cuts closer than this merge, so no sliver cells appear


def breakpoints(*cuts: float) -> np.ndarray:
    """Sorted breakpoints (n,) from cut positions; cuts within `MIN_CELL` of the
    previous kept one are dropped (the last cut, the far end, is always kept)."""
    values = np.sort(np.asarray(cuts, dtype=np.float64))
    kept = [values[-1]]
    for v in values[-2::-1]:  # a handful of cuts, from the far end down
        if kept[-1] - v >= MIN_CELL:
            kept.append(v)
    if kept[-1] != values[0]:
        kept[-1] = values[0]  # keep the near end exactly
    return np.array(kept[::-1])


def snapped_ratios(cuts: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    """Ratios of the breakpoints nearest to ``lo`` and ``hi`` along ``cuts`` (n,)."""
    extent = cuts[-1] - cuts[0]
    nearest = [cuts[np.argmin(np.abs(cuts - v))] for v in (lo, hi)]
    return ((nearest[0] - cuts[0]) / extent, (nearest[1] - cuts[0]) / extent)


def leg_cuts(extent: float, inset: float, thickness: float) -> list[float]:
    """Cut positions along one axis for legs ``inset`` from both ends."""
    return [0.0, inset, inset + thickness, extent - inset - thickness, extent - inset, extent]


def slab_with_legs(
    length: float,
    width: float,
    thickness: float,
    top_height: float,
    leg_thickness: float,
    leg_inset: float,
    leg_segments: int,
    *,
    name: str,
    extra_z_cuts: tuple[float, ...] = (),
) -> tuple[Model, Selection]:
    """A slab (x: length, z: width) whose top is at ``top_height``, standing on four legs.

    Returns the model and the named slab selection; the legs are named
    ``leg_1`` … ``leg_4`` (children of the slab), front-left first.
    """
    xs = breakpoints(*leg_cuts(length, leg_inset, leg_thickness))
    zs = breakpoints(*leg_cuts(width, leg_inset, leg_thickness), *extra_z_cuts)
    model = Model.block(xs - length / 2, [top_height - thickness, top_height], zs - width / 2)
    slab = model.select(name=name)
    reach = leg_inset + leg_thickness
    near_x, near_z = snapped_ratios(xs, leg_inset, reach), snapped_ratios(zs, leg_inset, reach)
    far_x = snapped_ratios(xs, length - reach, length - leg_inset)
    far_z = snapped_ratios(zs, width - reach, width - leg_inset)
    corners = [(far_x, far_z), (near_x, far_z), (far_x, near_z), (near_x, near_z)]
    # select every footprint before growing any leg: legs join the slab's bbox
    feet = [slab.select(x=x, y=(0.0, 0.01), z=z) for x, z in corners]
    drop = (top_height - thickness) / leg_segments
    for i, foot in enumerate(feet, start=1):
        # later segments inherit the leg's label from the caps they grow from
        tip = model.extrude(foot, (0.0, -drop, 0.0), label=f"leg_{i}")
        for _ in range(leg_segments - 1):
            tip = model.extrude(tip, (0.0, -drop, 0.0))
    return model, slab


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
    leg_segments: int = param(
        3, ge=1, le=12, description="Extrusion segments per leg (detail)", unit="segments", step=1
    )

    @model_validator(mode="after")
    def _legs_fit(self) -> TableParams:
        if 2 * (self.leg_inset + self.leg_thickness) >= min(self.length, self.width):
            raise ValueError(
                "leg_inset: 2 × (leg_inset + leg_thickness) must be less than the top's "
                f"smaller side ({min(self.length, self.width)} m)"
            )
        return self


@register(
    name="table",
    title="Table",
    version=1,
    params=TableParams,
    estimate_faces=lambda p: 2 * (5 * 5 + 5 + 5) + 16 * p.leg_segments,
)
def build_table(p: TableParams) -> Model:
    """A table: a slab top on four legs grown by extrusion (paper Experiment 2)."""
    model, _ = slab_with_legs(
        p.length,
        p.width,
        p.top_thickness,
        p.height,
        p.leg_thickness,
        p.leg_inset,
        p.leg_segments,
        name="top",
    )
    return model
