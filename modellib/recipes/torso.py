"""The human torso: grown from one cell by repeated extrusion (paper Algorithm 2, spec
§5.1) and shaped to outline curves (Algorithm 3, spec §5.4).

`torso_grid` picks the cell counts, `create_torso` builds the block and
`torso_curves` shapes it to the torso's outline table (`outlines.torso_outline`):
side outlines (waist, hips), front and back outlines (chest, belly, buttocks),
a rounded cross-section and sloping shoulders. The curves are placed relative
to the torso's bounding box, so they follow any block size or level of detail.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..curves import Bezier, BSpline, Curve
from ..model import Model
from ..selection import Selection
from .blocks import block_faces
from .outlines import TorsoShape, torso_outline
from .shaping import AXIS, shape_side

__all__ = ["TorsoGrid", "TorsoShape", "create_torso", "torso_curves", "torso_grid"]


@dataclass(frozen=True)
class TorsoGrid:
    """Cell counts of the torso block: ``nx`` (width, even), ``ny`` (height), ``nz`` (depth)."""

    nx: int
    ny: int
    nz: int

    @property
    def num_faces(self) -> int:
        """Faces of the closed block, ``2 (nx ny + ny nz + nz nx)``."""
        return block_faces(self.nx, self.ny, self.nz)


def torso_grid(width: float, height: float, depth: float, cells: int) -> TorsoGrid:
    """Cells for a torso of ``cells`` rows: square-ish cells of edge ``height / cells``.

    The width gets an even count of at least 4, so the legs split it at 50 % and the
    head's 17.5–82.5 % slab holds whole columns (spec §5.1); the depth gets at least 1.
    """
    u = height / cells
    return TorsoGrid(nx=max(4, 2 * round(width / u / 2)), ny=cells, nz=max(1, round(depth / u)))


def create_torso(
    width: float, height: float, depth: float, cells: int, *, bottom: float = 0.0
) -> tuple[Model, Selection, TorsoGrid]:
    """Algorithm 2: a block of ``width × height × depth`` grown from one cell by extrusion.

    Starting from the cell at the back, top, right corner (x = model's left), the
    front faces are extruded forward ``nz - 1`` times, the left faces sideways
    ``nx - 1`` times and the bottom faces down ``ny - 1`` times, each step one cell
    long (the seed's repeat count minus the starting cell).

    Parameters
    ----------
    width, height, depth : block size in metres (x, y, z)
    cells : int >= 1 rows along the height; see `torso_grid`
    bottom : y of the block's bottom; the block is centred on x = 0 and z = 0

    Returns
    -------
    (model, torso, grid)
        The new model, its named selection ``"torso"`` (every face) and the cell counts.
        The block has ``grid.num_faces`` quads and is closed with χ = 2.
    """
    grid = torso_grid(width, height, depth, cells)
    cell = np.array([width / grid.nx, height / grid.ny, depth / grid.nz])
    start = np.array([-width / 2, bottom + height, -depth / 2]) + cell * (0.5, -0.5, 0.5)
    model = Model.box(tuple(cell), center=tuple(start))
    for ratios, vector, repeats in (
        ({"z": (1.0, 1.0)}, (0.0, 0.0, cell[2]), grid.nz - 1),
        ({"x": (1.0, 1.0)}, (cell[0], 0.0, 0.0), grid.nx - 1),
        ({"y": (0.0, 0.0)}, (0.0, -cell[1], 0.0), grid.ny - 1),
    ):
        for _ in range(repeats):
            model.extrude(model.select(**ratios), vector)
    return model, model.select(name="torso"), grid


def torso_curves(model: Model, torso: Selection, shape: TorsoShape) -> None:
    """Algorithm 3 (torsoCurves): shape the torso to the curves of `torso_outline`.

    Every curve is placed in the torso's bounding box (x from the centre line, y as
    a fraction of the height from the crotch) and shaped with `shape_side`: the
    cross-section (top view), the sides (front view), the front and back (side
    view), then the shoulders sloping from the neck down to their tips. The seed's
    ``minMax = minX + maxX`` and ``maxY / 2`` become the width and the mid-height of
    the box (spec §5.4).

    Parameters
    ----------
    model : the model holding ``torso``
    torso : Selection of the torso faces (before limbs are grown from it)
    shape : the outline knobs
    """
    outline = torso_outline(shape)
    lo, hi = torso.bounding_box()
    centre = (lo + hi) / 2
    half = (hi - lo) / 2
    x, y, z = AXIS

    def height(t: float) -> float:
        return lo[1] + t * (hi[1] - lo[1])

    def shaped(curve: Curve, projection: np.ndarray, displacement: np.ndarray) -> None:
        """One side's outline; every side is scaled about the box's centre line."""
        side = np.sign(curve.points.mean(axis=0) @ displacement - centre @ displacement)
        shape_side(
            model,
            torso,
            curve,
            projection,
            displacement,
            side=side * displacement,
            centre=float(centre @ displacement),
        )

    for sign in (1.0, -1.0):  # cross-section: front and back corners pulled in
        edge = centre[2] + sign * outline.section_corner * half[2]
        middle = centre[2] + sign * outline.section_middle * half[2]
        shaped(Bezier([[lo[0], 0, edge], [centre[0], 0, middle], [hi[0], 0, edge]]), y, z)
    sides = outline.sides
    for sign in (1.0, -1.0):  # sides: hips, waist, chest, full width where the arms attach
        points = [
            [centre[0] + sign * w * half[0], height(t), 0]
            for w, t in zip(sides.widths, sides.stations, strict=True)
        ]
        shaped(BSpline(points), z, x)
    for sign, curve in ((1.0, outline.front), (-1.0, outline.back)):  # chest, belly, seat
        points = [
            [0, height(t), centre[2] + sign * w * half[2]]
            for w, t in zip(curve.widths, curve.stations, strict=True)
        ]
        shaped(BSpline(points), x, z)
    # shoulders (front view): a quadratic Bézier through the neck base and both tips
    top, tip = hi[1], hi[1] - shape.shoulder_slope
    shaped(Bezier([[lo[0], tip, 0], [centre[0], 2 * top - tip, 0], [hi[0], tip, 0]]), z, y)
