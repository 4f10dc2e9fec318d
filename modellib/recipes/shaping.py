"""Curve shaping as the recipes use it (paper §3.3, Algorithm 3; spec §5.4).

`shape_side` is the one way a recipe shapes a part to a curve: proportional
vertices (the outermost land on the curve, inner ones scale with them, so a
grid never folds), one side of a centre line, at the recipes' sampling and
tolerance. `profile` shapes a limb to the outline tables of `outlines`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from ..curves import BSpline, Curve
from ..model import Model
from ..selection import Selection
from .outlines import Mark

SAMPLES = 64  # polyline segments per shaping call; bisection on the exact curve refines
TOL = 1e-6  # shaping tolerance relative to the part's extent: about a micrometre on a body
DEGREE = 1  # limb outlines pass through their stations; the final smoothing rounds them
AXIS = np.eye(3)


def shape_side(
    model: Model,
    selection: Selection,
    curve: Curve,
    projection: np.ndarray,
    displacement: np.ndarray,
    *,
    side: np.ndarray,
    centre: float,
) -> None:
    """Shape the ``side`` of ``selection`` about ``centre`` to ``curve``.

    Parameters
    ----------
    projection, displacement : (3,) unit axes of the view and of the vertex moves
    side : (3,) the half-space (along ``displacement``) whose vertices move
    centre : coordinate along ``displacement`` the vertices scale about
    """
    model.shape_to_curve(
        selection,
        curve,
        projection,
        displacement,
        vertices="proportional",
        side=side,
        centre=centre,
        samples=SAMPLES,
        tol=TOL,
    )


def stations(lengths: Sequence[float], marks: Sequence[Mark]) -> np.ndarray:
    """(n,) fractions of the total length at ``marks`` (segment index, fraction of it)."""
    ends = np.concatenate([[0.0], np.cumsum(lengths)])
    return np.array([ends[i] + f * lengths[i] for i, f in marks]) / ends[-1]


def profile(
    model: Model,
    selection: Selection,
    axis: Sequence[float],
    t: Sequence[float],
    outline: Mapping[int, tuple[Sequence[float], Sequence[float]]],
    *,
    keep_root: bool = False,
) -> None:
    """Shape a limb to outline curves along its axis (spec §5.4).

    For each cross axis ``b`` two B-splines of degree `DEGREE`, one per side, run from
    the limb's root to its tip at the given distances from the selection's centre
    line, and the selection is shaped to each (projection: the third axis,
    displacement: ``b``), both sides about the same centre, so mirror-image calls
    give mirror-image results.

    Parameters
    ----------
    model : the model holding ``selection``
    selection : the limb's faces, a prism along ``axis`` or close to one
    axis : (3,) coordinate unit vector from the limb's root to its tip, e.g. (0, -1, 0)
    t : (n,) stations, fractions of the selection's extent along ``axis`` from the root
    outline : cross-axis index -> ``(plus (n,), minus (n,))`` distances in metres of the
        outline from the centre line on the + and - side of that axis
    keep_root : replace the first station's distances by the selection's extent, so
        the root ring, shared with the parent part (and between two legs at the
        crotch), does not move
    """
    a_vec = np.asarray(axis, dtype=np.float64)
    a = int(np.argmax(np.abs(a_vec)))
    lo, hi = selection.bounding_box()
    centre = (lo + hi) / 2
    root = lo[a] if a_vec[a] > 0 else hi[a]
    along = root + np.sign(a_vec[a]) * np.asarray(t, dtype=np.float64) * (hi[a] - lo[a])
    for b, sides in outline.items():
        k = 3 - a - b
        extents = (hi[b] - centre[b], centre[b] - lo[b])
        for sign, distance, extent in zip((1.0, -1.0), sides, extents, strict=True):
            points = np.zeros((len(along), 3))
            points[:, a] = along
            points[:, b] = centre[b] + sign * np.asarray(distance, dtype=np.float64)
            if keep_root:
                points[0, b] = centre[b] + sign * extent
            curve = BSpline(points, degree=DEGREE)
            shape_side(
                model, selection, curve, AXIS[k], AXIS[b], side=sign * AXIS[b], centre=centre[b]
            )
