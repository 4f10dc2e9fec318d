"""The human torso: grown from one cell by repeated extrusion (paper Algorithm 2, spec
§5.1) and shaped to outline curves (Algorithm 3, spec §5.4).

`torso_grid` picks the cell counts, `create_torso` builds the block and
`torso_curves` shapes it: side outlines (waist, hips), front and back outlines
(chest, belly, buttocks), a rounded cross-section and sloping shoulders. The
curves are placed relative to the torso's bounding box, so they follow any
block size or level of detail.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..curves import Bezier, BSpline, Curve
from ..model import Model
from ..selection import Selection
from .parts import SAMPLES, TOL


@dataclass(frozen=True)
class TorsoGrid:
    """Cell counts of the torso block: ``nx`` (width, even), ``ny`` (height), ``nz`` (depth)."""

    nx: int
    ny: int
    nz: int

    @property
    def num_faces(self) -> int:
        """Faces of the closed block, ``2 (nx ny + ny nz + nz nx)``."""
        return 2 * (self.nx * self.ny + self.ny * self.nz + self.nz * self.nx)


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


@dataclass(frozen=True)
class TorsoShape:
    """Outline knobs of `torso_curves` (Algorithm 3 and Figure 5).

    Attributes
    ----------
    waist, hips : full width at the waist / at the hips, as fractions of the block width
    chest : depth of the chest in front of the centre, as a fraction of the half-depth
    belly : abdomen forward of a flat front, as a fraction of the block depth
    buttocks : buttocks behind a flat back, as a fraction of the block depth
    shoulder_slope : drop of the shoulder tips below the neck base, in metres
    """

    waist: float = 0.72
    hips: float = 0.86
    chest: float = 0.82
    belly: float = 0.0
    buttocks: float = 0.1
    shoulder_slope: float = 0.03


def torso_curves(model: Model, torso: Selection, shape: TorsoShape) -> None:
    """Algorithm 3: shape the torso to side, front, back, cross-section and shoulder curves.

    Every curve is placed in the torso's bounding box (x from the centre line, y as
    a fraction ``t`` of the height from the crotch) and applied with
    ``vertices="proportional"``: the outermost vertices land on the curve and inner
    ones scale with them, so the grid never folds. The seed's ``minMax = minX + maxX``
    and ``maxY / 2`` become the width and the mid-height of the box (spec §5.4).

    Parameters
    ----------
    model : the model holding ``torso``
    torso : Selection of the torso faces (before limbs are grown from it)
    shape : the outline knobs
    """
    lo, hi = torso.bounding_box()
    centre = (lo + hi) / 2
    half = (hi - lo) / 2
    x, y, z = np.eye(3)

    def height(t: float) -> float:
        return lo[1] + t * (hi[1] - lo[1])

    def shaped(curve: Curve, projection: np.ndarray, displacement: np.ndarray) -> None:
        """One side's outline; every side is scaled about the box's centre line."""
        side = np.sign(curve.points.mean(axis=0) @ displacement - centre @ displacement)
        model.shape_to_curve(
            torso,
            curve,
            projection,
            displacement,
            vertices="proportional",
            side=side * displacement,
            centre=float(centre @ displacement),
            samples=SAMPLES,
            tol=TOL,
        )

    # cross-section (top view): front and back corners pulled in, so it reads round
    for sign in (1.0, -1.0):
        edge = centre[2] + sign * 0.8 * half[2]
        middle = centre[2] + sign * 1.2 * half[2]
        shaped(Bezier([[lo[0], 0, edge], [centre[0], 0, middle], [hi[0], 0, edge]]), y, z)
    # sides (front view): hips, waist, chest, full width where the arms attach
    side = [shape.hips, shape.hips, shape.waist, shape.waist, 0.93, 1.0, 1.0]
    side_t = [0.0, 0.15, 0.36, 0.5, 0.7, 0.86, 1.0]
    for sign in (1.0, -1.0):
        points = [
            [centre[0] + sign * w * half[0], height(t), 0]
            for w, t in zip(side, side_t, strict=True)
        ]
        shaped(BSpline(points), z, x)
    # front and back (side view): chest, belly, lower back, buttocks
    front = [0.45, 0.62 + shape.belly * 1.2, 0.6 + shape.belly * 2, shape.chest, shape.chest, 0.55]
    front_t = [0.0, 0.2, 0.42, 0.68, 0.82, 1.0]
    back = [0.55, 0.7 + shape.buttocks * 2, 0.55, 0.58, 0.72, 0.6]
    back_t = [0.0, 0.12, 0.38, 0.6, 0.8, 1.0]
    for sign, widths, ts in ((1.0, front, front_t), (-1.0, back, back_t)):
        points = [
            [0, height(t), centre[2] + sign * w * half[2]] for w, t in zip(widths, ts, strict=True)
        ]
        shaped(BSpline(points), x, z)
    # shoulders (front view): the top slopes down from the neck to the shoulder tips
    top, tip = hi[1], hi[1] - shape.shoulder_slope
    shaped(Bezier([[lo[0], tip, 0], [centre[0], 2 * top - tip, 0], [hi[0], tip, 0]]), z, y)
