"""Curve shaping as the recipes use it (paper §3.3, Algorithm 3; spec §5.4).

`shape_side` is the one way a recipe shapes a part to a curve: proportional
vertices (the outermost land on the curve, inner ones scale with them, so a
grid never folds), one side of a centre line, at the recipes' sampling and
tolerance. `profile` shapes a limb to the outline tables of `outlines`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
from scipy.spatial import ConvexHull

from ..curves import BSpline, Curve
from ..model import Model
from ..selection import Selection
from .outlines import Mark

SAMPLES = 64  # polyline segments per shaping call (curves of degree > 1); bisection refines
TOL = 1e-6  # shaping tolerance relative to the part's extent: about a micrometre on a body
DEGREE = 1  # limb outlines pass through their stations; the final smoothing rounds them
AXIS = np.eye(3)
FLAT = 1e-9  # `flatten`'s scale across its plane: a projection, less its zero determinant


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
        samples=2 if curve.degree == 1 else SAMPLES,  # a polyline's breaks are its samples
        tol=TOL,
    )


def flatten(model: Model, part: Selection, axis: Sequence[float]) -> None:
    """Put ``part``'s vertices onto the plane across ``axis`` (a signed coordinate unit
    vector) through its farthest point along it, so that a leaning ring grows straight
    (a scaling along the axis about that plane by `FLAT`, which keeps the orientation)."""
    direction = np.asarray(axis, dtype=np.float64)
    a = int(np.argmax(np.abs(direction)))
    lo, hi = part.bounding_box()
    plane = hi[a] if direction[a] > 0 else lo[a]
    matrix = np.eye(4)
    matrix[a, a] = FLAT
    matrix[a, 3] = plane * (1.0 - FLAT)
    model.transform(matrix, part)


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
    keep_root : replace the first station's distances by the selection's extent, and
        leave the root ring (the vertices the selection shares with the rest of the
        model: the parent part, and the other leg at the crotch) where it is
    """
    a_vec = np.asarray(axis, dtype=np.float64)
    a = int(np.argmax(np.abs(a_vec)))
    lo, hi = selection.bounding_box()
    centre = (lo + hi) / 2
    root, length = (lo[a], hi[a] - lo[a]) if a_vec[a] > 0 else (hi[a], lo[a] - hi[a])
    along = root + np.asarray(t, dtype=np.float64) * length
    moved = off_root(model, selection) if keep_root else selection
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
            shape_side(model, moved, curve, AXIS[k], AXIS[b], side=sign * AXIS[b], centre=centre[b])
    if moved is not selection:
        moved.release()


def off_root(model: Model, part: Selection) -> Selection:
    """``part``'s faces that share no vertex with a face outside it."""
    sizes = model.face_sizes
    inside = part.face_mask()
    shared = np.zeros(model.num_vertices, dtype=bool)
    shared[model.corners[np.repeat(~inside, sizes)]] = True
    touching = np.logical_or.reduceat(shared[model.corners], model.offsets[:-1])
    return part.where(inside & ~touching)


# ---- round cross-sections (wave 2 §3) ----------------------------------------------------

SECTION_POINTS = 17  # samples of a section curve (a polyline: degree-1 B-spline)
DISC_KINK = 2**-0.5  # the second pass's curve turns flat here (see `disc_factors`)
MIN_REACH = 0.2  # of the half-extent: the least reach of a section across its centre
# a diamond (a footprint on the grid that odd √2 levels turn by 45°) rounded square to
# the axes keeps its corners: a leg's ankle keeps a pointed front, where the toes fold
TURN_GAIN = 0.25  # sections that their turn (`diagonal_turn`) covers this much better turn


def disc_factors(q: np.ndarray, weight: float) -> tuple[np.ndarray, np.ndarray]:
    """The two passes' scale factors at normalised cross coordinates ``q`` (n,).

    The first pass scales one cross axis by ``P(r) = sqrt(1 - r²/2)`` at normalised
    ``r`` on the other, the second scales the other by ``Q(s') = sqrt(1 - s'²)`` for
    ``|s'| <= 1/√2`` and ``1/√2`` beyond; together they send the square [-1, 1]² onto
    the unit disc and its boundary onto the circle (the sides s = ±1 land at
    s' = sqrt(1 - r²/2) >= 1/√2, where Q = 1/√2 closes them). ``weight`` in [0, 1]
    blends each factor with the identity: 1 - w (1 - P).
    """
    first = np.sqrt(1 - 0.5 * q**2)
    second = np.where(np.abs(q) <= DISC_KINK, np.sqrt(np.clip(1 - q**2, 0.5, 1)), DISC_KINK)
    return 1 - weight * (1 - first), 1 - weight * (1 - second)


def ring_distances(
    model: Model, part: Selection, limb: Selection, a: int, sign: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The root ring of a prism grown along axis ``a`` (direction ``sign``), how far
    each vertex lies from it, and the root vertex it was extruded from.

    Returns
    -------
    root : (k,) int64 ``part``'s vertices on faces outside ``limb``
    distance : (V,) float64 for each of ``part``'s vertices, its distance along the axis
        from the root vertex it was extruded from (same cross coordinates, which
        extrusion along the axis keeps exactly); +inf for a cap vertex extruded from
        inside the footprint, NaN for vertices outside ``part``
    source : (V,) int64 for each of ``part``'s vertices with a distance, that root vertex;
        -1 for the others
    """
    v = model.vertices
    sizes = model.face_sizes
    in_part = np.zeros(len(v), dtype=bool)
    in_part[model.corners[np.repeat(part.face_mask(), sizes)]] = True
    outside = np.zeros(len(v), dtype=bool)
    outside[model.corners[np.repeat(~limb.face_mask(), sizes)]] = True
    ids = np.flatnonzero(in_part)
    root = np.flatnonzero(in_part & outside)
    cross = [i for i in range(3) if i != a]
    rows = np.ascontiguousarray(np.concatenate([v[root][:, cross], v[ids][:, cross]]))
    _, key = np.unique(rows.view(np.dtype((np.void, 16))).ravel(), return_inverse=True)
    origin = np.full(len(rows), -1)
    origin[key[: len(root)]] = root
    found = origin[key[len(root) :]]
    distance = np.full(len(v), np.nan)
    distance[ids] = np.where(found >= 0, sign * (v[ids, a] - v[np.maximum(found, 0), a]), np.inf)
    source = np.full(len(v), -1)
    source[ids] = found
    return root, distance, source


# of the section's size: a root vertex deeper inside its hull is a pleat's (a staircase of
# diagonal cells is pleated some 15-30 % deep; axis-aligned cells on the curved egg bow in
# by 0.3 % at its defaults, and stay as they are)
PLEAT_DEPTH = 0.02


def convex_rings(model: Model, limb: Selection, axis: Sequence[float]) -> None:
    """Push the rings of a prism ``limb`` grown along ``axis`` (a signed coordinate unit
    vector) out onto the convex hull of its root ring's section: a footprint of diagonal
    cells (the egg's at odd √2 levels) is a staircase whose pleats every ring copies, and
    the outline's narrowing turns them into thin teeth that fold once smoothed.

    Each pocket of the root ring (its vertices between two hull vertices along it) goes
    straight onto its lid, the hull edge between them (`Model.shape_to_section` with
    ``edges``), so the ring keeps its order. The root ring stays on the parent, the cap's
    inside stays, and vertices on the hull or shallowly inside it (`PLEAT_DEPTH`) do not
    move."""
    a = int(np.argmax(np.abs(np.asarray(axis, dtype=np.float64))))
    root, distance, source = ring_distances(model, limb, limb, a, float(np.sign(axis[a])))
    cross = [i for i in range(3) if i != a]
    section = model.vertices[root][:, cross]
    order = ConvexHull(section).vertices  # counter-clockwise
    hull = section[order]
    edge = np.roll(hull, -1, axis=0) - hull
    rel = section[:, None, :] - hull[None]
    inside = (edge[:, 0] * rel[..., 1] - edge[:, 1] * rel[..., 0]) / np.linalg.norm(edge, axis=1)
    deep = inside.min(axis=1) > PLEAT_DEPTH * float(np.ptp(section, axis=0).max())
    if not deep.any():
        return
    # the root ring's order: the limb's edges between two root vertices (its root band's)
    local = np.full(model.num_vertices, -1)
    local[root] = np.arange(len(root))
    here, there = local[model.corners], local[model.corners[model.topology.next_corner]]
    on_ring = np.repeat(limb.face_mask(), model.face_sizes) & (here >= 0) & (there >= 0)
    ahead, behind = np.arange(len(root)), np.arange(len(root))
    ahead[here[on_ring]], behind[there[on_ring]] = there[on_ring], here[on_ring]
    on_hull = np.zeros(len(root), dtype=bool)
    on_hull[order] = True
    ahead[on_hull], behind[on_hull] = np.flatnonzero(on_hull), np.flatnonzero(on_hull)
    for _ in range(len(root).bit_length()):  # pointer doubling: the hull vertices either way
        ahead, behind = ahead[ahead], behind[behind]
    at = np.full(len(root), -1)
    at[order] = np.arange(len(order))
    first, last = at[behind], at[ahead]
    k = len(order)
    forward, backward = (first + 1) % k == last, (last + 1) % k == first
    lid = np.where(forward, first, last)  # the ring runs either way round
    # a pocket is moved only between two neighbouring hull vertices (a ring that is no
    # simple loop around its section stays as it is)
    deep &= on_hull[ahead] & on_hull[behind] & (forward | backward)
    moves = (source >= 0) & (np.nan_to_num(distance) > 0)
    moves[moves] = deep[local[source[moves]]]
    edges = np.full(model.num_vertices, -1)
    edges[moves] = lid[local[source[moves]]]
    model.shape_to_section(limb, hull, a, moves, edges=edges)


def section_extents(points: np.ndarray, across: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where lines ``y = across`` (n,) leave the convex polygon ``points`` (k, 2), given in
    order: ``(lowest x (n,), highest x (n,))``."""
    hull = points
    across = np.clip(across, hull[:, 1].min(), hull[:, 1].max())
    p, q = hull, np.roll(hull, -1, axis=0)
    y0, y1 = p[:, 1][:, None], q[:, 1][:, None]
    t = (across[None, :] - y0) / np.where(y1 == y0, np.inf, y1 - y0)
    hit = (np.minimum(y0, y1) <= across + 1e-12) & (across - 1e-12 <= np.maximum(y0, y1))
    x = p[:, 0][:, None] + np.clip(t, 0, 1) * (q[:, 0] - p[:, 0])[:, None]
    flat = (y1 == y0) & hit  # an edge along the line: both its ends
    lows = np.where(hit, x, np.inf).min(axis=0)
    highs = np.where(hit, x, -np.inf).max(axis=0)
    lows = np.minimum(lows, np.where(flat, np.minimum(p[:, 0], q[:, 0])[:, None], np.inf).min(0))
    highs = np.maximum(highs, np.where(flat, np.maximum(p[:, 0], q[:, 0])[:, None], -np.inf).max(0))
    return lows, highs


def _stretch(
    hull: np.ndarray, root: np.ndarray, q: np.ndarray, centre: np.ndarray, half: np.ndarray
) -> dict[float, np.ndarray]:
    """The first pass's stretch of each side (±1) of a section along its first cross
    axis, at normalised lines ``q`` (n,) of the other: half the box's extent over the
    section's reach past the centre there (``hull``: the section's hull (k, 2) in order,
    ``centre``, ``half``: its box's, both (2,) along the two axes).

    A footprint on a curved parent may not reach far across its box's centre line on
    every line: such lines stretch at most 1/`MIN_REACH` times. And no line stretches
    any of the ``root`` vertices (j, 2) on its side within the lines next to it past
    the box: the stretch between lines is interpolated, and a section turned a little
    off its box, touching the box's end line at a corner, stretched the vertices near
    that line far past the box."""
    lows, highs = section_extents(hull, centre[1] + q * half[1])
    at = (root[:, 1] - centre[1]) / half[1]
    before, after = np.concatenate([q[:1], q[:-1]]), np.concatenate([q[1:], q[-1:]])
    near = (at >= before[:, None]) & (at <= after[:, None])  # (n, j): between its neighbours
    stretch = {}
    for sign, edge in ((1.0, highs), (-1.0, lows)):
        reach = sign * (edge - centre[0])
        past = sign * (root[:, 0] - centre[0])  # each root vertex's reach, moved when > 0
        most = np.where(near & (past > 0), past, 0.0).max(axis=1)
        stretch[sign] = half[0] / np.maximum(np.maximum(reach, most), MIN_REACH * half[0])
    return stretch


def round_sections(
    model: Model,
    part: Selection,
    limb: Selection,
    axis: Sequence[float],
    blend: float,
    *,
    turned: bool = False,
) -> None:
    """Shape every ring of a limb's ``part`` to an ellipse with the curve tool (wave 2 §3).

    The part is a prism grown along ``axis`` from its root ring, so every ring has
    the root's section. With the section's bounding box (centre c, half-extents
    A_m, A_o along the cross axes m and o), each ring is shaped as a slab, projecting
    along the limb's axis, in two passes of proportional shaping: m scaled at each o
    so that the section's edges reach c ± A_m there (a trapezoid becomes its box)
    and then by ``P`` (`disc_factors`), then o by ``Q`` at each new m. That sends the
    box onto the inscribed ellipse and its inside onto the ellipse's inside, with no
    fold. m is the axis whose extent varies along the other (either, for a box).

    The root ring (on the parent) stays; rings closer to it than ``blend`` metres are
    rounded in proportion to their distance, so the flare from the parent's section
    to the ellipse is equally long at every level of detail. Rings at one distance
    form a slab; slab k holds the faces whose rings all lie at least as far as ring
    k and is scaled by the ratio of its factor to the previous slab's, so each ring
    ends with its own.

    A section that its diagonal turn (`diagonal_turn`) covers `TURN_GAIN` better is
    turned, rounded as ``turned`` (without the first pass's stretch of each line to
    the box, for a section that does not reach it: the turn brought the diamond's
    sides there, and a corner the parent's curve cut off would stretch the lines
    beside it past the box) and turned back.

    Parameters
    ----------
    model : the model holding the limb
    part : Selection of the faces to round (for an arm: the upper arm and forearm)
    limb : the whole limb; ``part``'s vertices on faces outside it are the root ring
    axis : (3,) coordinate unit vector from the root to the tip
    blend : metres from the root over which the rounding ramps up (> 0)
    turned : the section was turned by its diagonal turn already
    """
    a = int(np.argmax(np.abs(np.asarray(axis, dtype=np.float64))))
    root, distance, _ = ring_distances(model, part, limb, a, float(np.sign(axis[a])))
    lo, hi = part.bounding_box()
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    centre[a] = 0.0  # curves are swept along the axis: any position will do
    ring = model.vertices[root]
    ring = ring[ConvexHull(ring[:, [i for i in range(3) if i != a]]).vertices]  # in order
    spans = _spans(ring, a, centre, half)
    turn = None if turned else diagonal_turn(ring, a, centre, half, spans)
    if turn is not None:
        model.transform(turn, part)
        round_sections(model, part, limb, axis, blend, turned=True)
        model.transform(np.linalg.inv(turn), part)
        return
    m, o = _first_axis(spans, half)
    q = np.union1d(np.linspace(-1.0, 1.0, SECTION_POINTS), (-DISC_KINK, DISC_KINK))
    stretch = {1.0: 1.0, -1.0: 1.0}
    if not turned:
        axes = [m, o]
        points = model.vertices[root][:, axes]
        stretch = _stretch(ring[:, axes], points, q, centre[axes], half[axes])
    slabs = _slabs(model, part, np.clip(distance / blend, 0.0, 1.0))
    for step, (moved, across) in enumerate(((m, o), (o, m))):
        previous = {1.0: np.ones_like(q), -1.0: np.ones_like(q)}
        for slab, w in slabs:
            factor = {}
            for sign in (1.0, -1.0):
                full = disc_factors(q, 1.0)[step] * (stretch[sign] if step == 0 else 1.0)
                factor[sign] = 1 - w * (1 - full)
            _scale_section(model, slab, a, moved, across, q, factor, previous, centre, half)
            previous = factor
    for slab, _ in slabs:
        slab.release()


def _spans(root: np.ndarray, a: int, centre: np.ndarray, half: np.ndarray) -> list:
    """``[((m, o), spans (9,)), ...]`` for both orders of the cross axes: how far each of
    9 lines of constant o across the box ``centre ± half`` runs inside the section
    (``root``: the root ring's hull, in order), in metres along m."""
    cross = [k for k in range(3) if k != a]
    lines = np.linspace(-1, 1, 9)
    found = []
    for m, o in (cross, cross[::-1]):
        lows, highs = section_extents(root[:, [m, o]], centre[o] + lines * half[o])
        found.append(((m, o), highs - lows))
    return found


def _first_axis(spans: list, half: np.ndarray) -> tuple[int, int]:
    """``(m, o)``: the cross axes such that every line of constant o crosses the section
    over as much of its m-extent as possible, ends included (``spans``: `_spans`); the
    first pass stretches m along those lines to the section's box."""
    best = None
    for (m, o), span in spans:
        cover = float(np.min(span)) / (2 * half[m])
        if best is None or cover > best[0] + 1e-9:
            best = (cover, m, o)
    return best[1], best[2]


def _cover(spans: list, half: np.ndarray) -> float:
    """The mean share of the box's m-extent over which lines of constant o cross the
    section (``spans``: `_spans`), on the better cross axes: 1 for the box, 4/9 for the
    diamond inscribed in it."""
    return max(float(np.mean(span)) / (2 * half[m]) for (m, _), span in spans)


def diagonal_turn(
    ring: np.ndarray, a: int, centre: np.ndarray, half: np.ndarray, spans: list | None = None
) -> np.ndarray | None:
    """(4, 4) the affine map across axis ``a`` that takes the diamond inscribed in the
    box ``centre ± half`` onto that box (its sides onto the box's; positive
    determinant; the axis coordinate kept exactly), when it covers the section
    (``ring``: its hull, in order; `_cover`) `TURN_GAIN` better than the box does;
    else None (``spans``: the section's `_spans`, when known). On the -x side it is the
    mirror image of the +x side's, so that mirror images across x = 0 (the two legs)
    come out as mirror images."""
    i, j = (k for k in range(3) if k != a)
    turn = np.eye(4)
    flip = -1.0 if a != 0 and centre[0] < 0 else 1.0
    turn[i, j], turn[j, i] = flip * half[i] / half[j], -flip * half[j] / half[i]
    turn[:3, 3] = centre - turn[:3, :3] @ centre
    turned = ring @ turn[:3, :3].T + turn[:3, 3]
    lo, hi = turned.min(axis=0), turned.max(axis=0)
    spans = _spans(ring, a, centre, half) if spans is None else spans
    turned_half = (hi - lo) / 2
    gain = _cover(_spans(turned, a, (lo + hi) / 2, turned_half), turned_half) - _cover(spans, half)
    return turn if gain > TURN_GAIN else None


def square_diamond(model: Model, part: Selection, axis: Sequence[float]) -> None:
    """Turn ``part``, a prism along ``axis``, onto its section's box when that section
    is a diamond (`diagonal_turn`): a leg's ankle ring keeps its footprint's section
    for the foot, which grows from its front, a corner on a diamond."""
    a = int(np.argmax(np.abs(np.asarray(axis, dtype=np.float64))))
    lo, hi = part.bounding_box()
    points = model.vertices[part.vertex_indices()]
    ring = points[ConvexHull(points[:, [k for k in range(3) if k != a]]).vertices]
    turn = diagonal_turn(ring, a, (lo + hi) / 2, (hi - lo) / 2)
    if turn is not None:
        model.transform(turn, part)


def _slabs(model: Model, part: Selection, weight: np.ndarray) -> list[tuple[Selection, float]]:
    """The nested slabs of `round_sections`: for each distinct ring weight w > 0, the
    faces of ``part`` whose vertices all weigh at least w, with w."""
    levels = np.unique(np.round(weight[weight > 0], 9))
    known = np.nan_to_num(weight, nan=-1.0)[model.corners]
    starts = model.offsets[:-1]
    return [(part.where(np.logical_and.reduceat(known >= w - 1e-9, starts)), w) for w in levels]


def _scale_section(model, slab, a, moved, across, q, factor, previous, centre, half) -> None:
    """Scale ``slab``'s vertices along axis ``moved`` about ``centre`` by
    ``factor[side] / previous[side]`` (n,) on each side, given at normalised coordinates
    ``q`` (n,) along ``across``: one proportional shaping per side, projecting along
    the limb's axis ``a``."""
    lo, hi = slab.bounding_box()
    for sign, extreme in ((1.0, hi[moved]), (-1.0, lo[moved])):
        points = np.zeros((len(q), 3))
        points[:, a] = centre[a]
        points[:, across] = centre[across] + q * half[across]
        ratio = factor[sign] / previous[sign]
        points[:, moved] = centre[moved] + (extreme - centre[moved]) * ratio
        shape_side(
            model,
            slab,
            BSpline(points, degree=1),
            AXIS[a],
            AXIS[moved],
            side=sign * AXIS[moved],
            centre=float(centre[moved]),
        )
