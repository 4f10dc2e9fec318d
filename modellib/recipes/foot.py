"""The foot and its toes (paper Algorithm 4, FootModel; spec §5.3).

A leg's ankle ring, levelled and made convex (a leg grown from a curved or pleated
footprint leaves it tilted and folded), grows a heel backwards and a midfoot and a
ball ring forwards from its sides (`grow_foot`), and the foot is shaped to the side
view of its outline, the instep and the arch (`foot_curves`). `foot_model` then lays
the toe region out as a row of cells across the front: the ball ring's end (the
second toe) and, on either side, one cell per toe and per gap, made by extruding the
ball ring's sides outwards. The foot is shaped to the top view of its outline, the
toe cells are refined until every toe holds ``toe_threshold`` faces, and the toes
grow from them in rings, shaped to round tips. Each toe's footprint is its cell (or
the ball's end), so it is edge-connected by construction, and a gap cell separates
every two toes.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.spatial import ConvexHull

from .. import grouping
from ..curves import BSpline
from ..errors import ParameterError, ThresholdNotReachedError
from ..model import Model
from ..selection import Selection
from .blocks import extrude_segment, steps_for
from .outlines import FOOT, TOES
from .shaping import AXIS, flatten, shape_side

FOOT_RINGS = 2  # fewest rings from the ankle's front to the toe row: the midfoot and the ball
# (the ball's front ring, when `grow_foot` makes one, `toe_faces_bound` counts with the row)
TOE_RINGS = 2  # rings of every toe: a short one at the root, then the toe
TOE_ROOT = 0.2  # the root ring's share of the toe length, ...
ROOT_GAP = 1.0  # ... and at most this many gaps between toes (a longer root ring rounds,
# once smoothed, into the next toe)
TIP_FACES = 4  # faces a toe's tip needs to be rounded: four around a vertex of its own
HEEL = 0.45  # the heel reaches behind the ankle ring by this share of the foot in front of it
BALL = 0.6  # the ball ring's share of the foot from the ankle's front to the toe row, ...
BALL_FRONT = 0.05  # ... and its front ring's share of it, made for two toes or more on an
FRONT_FACES = 5  # ankle front of this many faces or more (narrow edge columns), or ...
SLANT = 4.0  # ... this many times as wide as the ball ring is long (a hoof; `grow_foot`)
WING_BACK = 0.3  # a side cell's width at the back of the ball, against its toe-row width,
WING_MOST = 0.22  # ... and all of a side's cells there at most this share of the end's width
FLAT = 1e-6  # a sole flattened onto the ground keeps this share of its relief
ARCH_CENTRE = 0.3  # the sole is lifted about this height (of the ankle's) above the ground
FORWARD = np.array([0.0, 0.0, 1.0])
CONES = (0.7, 0.4, 0.1)  # faces within 45° of a direction, or wider cones on tilted rings
TOE_FACING = 0.7  # +z within 45°: the middle cone of the ball's end
END_CONES = (0.9, TOE_FACING, 0.4)  # the ball's end faces +z within 25°, wider when tilted
DOME = np.linspace(0.0, 1.0, 9)  # heights across a toe where its tip's length is set


def toe_faces_bound(num_toes: int, threshold: int, end_faces: int) -> int:
    """Upper estimate of the faces `grow_foot`'s heel and `foot_model` add to one foot,
    for ``num_toes`` toes of ``threshold`` faces on a ball end of ``end_faces`` faces.

    The heel is one ring of the ankle's back; the toe row adds, with two toes or more,
    the ball's front ring (`grow_foot` makes it for some of those feet): one ring of
    the end (2 k + 2 faces) and 6 faces per side cell (at most 2 n - 1 of them); a toe grown
    from one cell ends with fewer than 2 t faces at its tip (refinement doubles them),
    the one grown from the ball's k faces with at most max(2 t, 6 k + 2) (two levels
    first), and every toe adds `TOE_RINGS` rings of its outline (4 edges, or 2 k + 2).
    """
    n, k, t = num_toes, end_faces, max(threshold, TIP_FACES)
    heel = 4 * k + 4
    row = 2 * k + 2 + 6 * (2 * n - 1) if n > 1 else 0
    end = max(2 * t, 6 * k + 2) + TOE_RINGS * (2 * k + 2)
    toes = (n - 1) * (2 * t + TOE_RINGS * 4) + end
    return heel + row + toes + 16


@dataclass(frozen=True)
class FootFrame:
    """Where a foot's landmarks lie.

    Attributes
    ----------
    ends : (5,) z of the heel's back, the ankle ring's back and front (where the
        shin's ring meets the foot), the ball ring's back and the toe row
    sole : height of the sole (the foot's lowest point)
    height : height of the ankle (the lowest point of the shin's ring) above the sole
    """

    ends: np.ndarray
    sole: float
    height: float

    @classmethod
    def of(cls, model: Model, foot: Selection, ring: np.ndarray) -> FootFrame:
        """The frame of ``foot`` as grown by `grow_foot` (before its toes); ``ring`` (F,)
        is the ball ring's mask from `_ball_ring`."""
        lo, hi = foot.bounding_box()
        joint = model.vertices[_joint(model, foot)]
        if len(joint):
            back, front, top = joint[:, 2].min(), joint[:, 2].max(), joint[:, 1].min()
        else:  # a foot on its own: no ankle
            back, front, top = lo[2], lo[2], hi[1]
        ring = np.repeat(ring, model.face_sizes)
        ball = model.vertices[model.corners[ring], 2].min() if ring.any() else front
        ends = np.maximum.accumulate([lo[2], back, front, ball, hi[2]])  # a short foot's
        return cls(ends, float(lo[1]), top - lo[1])  # ankle front reaches past its ball

    def at(self, marks: Sequence[tuple[int, float]]) -> np.ndarray:
        """(n,) z of the `FOOT` stations ``marks`` (segment, fraction of it)."""
        e = self.ends
        return np.array([e[i] + f * (e[i + 1] - e[i]) for i, f in marks])


def _joint(model: Model, part: Selection) -> np.ndarray:
    """Vertex ids of ``part`` that faces outside it share: where it meets its parent."""
    sizes = model.face_sizes
    inside = part.face_mask()
    mine = np.zeros(model.num_vertices, dtype=bool)
    mine[model.corners[np.repeat(inside, sizes)]] = True
    other = np.zeros(model.num_vertices, dtype=bool)
    other[model.corners[np.repeat(~inside, sizes)]] = True
    return np.flatnonzero(mine & other)


def _ball_ring(model: Model, foot: Selection) -> tuple[Selection, np.ndarray]:
    """The ball's end and the mask (F,) of the ball ring's sides around it: the faces
    sharing an edge with it, and the ring behind them when they are `grow_foot`'s
    short front ring (less than half as deep).

    The end is the edge-connected piece of the foot's faces facing forwards (in the
    narrowest of `END_CONES` that holds any) that reaches the foot's front: a short
    foot's steep instep may face forwards too, behind the ball ring.
    """
    topo = model.topology
    front = np.argmax(np.where(vertex_mask(model, foot.face_mask()), model.vertices[:, 2], -np.inf))
    for min_cos in END_CONES:
        facing = foot.select(z=(0.5, 1.0), facing=(tuple(FORWARD), min_cos)).face_mask()
        if facing[topo.face_of_corner[model.corners == front]].any():
            break
    corner = np.flatnonzero(facing[topo.face_of_corner] & (topo.twin >= 0))
    a, b = topo.face_of_corner[corner], topo.face_of_corner[topo.twin[corner]]
    joined = facing[b]
    piece = grouping.connected_labels(model.num_faces, a[joined], b[joined])
    tip = topo.face_of_corner[(model.corners == front) & facing[topo.face_of_corner]]
    inside = facing & np.isin(piece, piece[tip])
    end = foot.where(inside)
    rings = [inside]
    for _ in range(2):  # the faces around the end, then those around them
        twin = topo.twin[np.flatnonzero(rings[-1][topo.face_of_corner])]
        ring = np.zeros(model.num_faces, dtype=bool)
        ring[topo.face_of_corner[twin[twin >= 0]]] = True
        rings.append(ring & ~np.logical_or.reduce(rings) & foot.face_mask())
    z = [model.vertices[vertex_mask(model, ring), 2] for ring in rings]
    depth = [np.ptp(zs) if len(zs) else 0.0 for zs in z]
    return end, rings[1] | rings[2] if depth[1] < 0.5 * depth[2] else rings[1]


def vertex_mask(model: Model, faces: np.ndarray) -> np.ndarray:
    """(V,) the vertices of the faces where ``faces`` (F,) is True."""
    mask = np.zeros(model.num_vertices, dtype=bool)
    mask[model.corners[np.repeat(faces, model.face_sizes)]] = True
    return mask


def _facing(part: Selection, direction: Sequence[float], z: tuple[float, float], leg: str):
    """The faces of ``part`` in the ``z`` slab facing ``direction``, in the narrowest of
    `CONES` that holds any; `ParameterError` naming ``leg`` when none does."""
    for min_cos in CONES:
        faces = part.select(z=z, facing=(tuple(direction), min_cos))
        if faces.num_faces:
            return faces
    raise ParameterError("thickness", f"the ankle of {leg} has no faces facing {direction}")


def _ring(model: Model, ankle: Selection) -> Selection:
    """The side faces of the ``ankle`` ring (those touching the shin's ring), without its
    bottom cap: a cap copied from a curved footprint has steep faces at its rim, which
    would fold under the heel or the midfoot if they grew with the ring. ``ankle``
    itself when it has no shin (a foot on its own)."""
    joint = np.zeros(model.num_vertices, dtype=bool)
    joint[_joint(model, ankle)] = True
    if not joint.any():
        return ankle
    return ankle.where(np.logical_or.reduceat(joint[model.corners], model.offsets[:-1]))


def _convex_ankle(model: Model, ankle: Selection, ring: Selection) -> None:
    """Shape the top and the bottom loop of the ``ankle``'s side faces ``ring`` each to
    the convex hull of its section (across y, `Model.shape_to_section`): a leg grown
    from a footprint of diagonal cells (the egg's at odd levels) has pleated rings,
    whose faces facing forwards or backwards alternate with others and would fold
    where they grow into the foot. Every vertex moves outwards only; a convex loop
    stays as it is."""
    top = np.zeros(model.num_vertices, dtype=bool)
    top[_joint(model, ankle)] = True
    on_ring = vertex_mask(model, ring.face_mask())
    for loop in (top & on_ring, ~top & on_ring):
        section = model.vertices[loop][:, [0, 2]]
        if len(section) >= 3:
            model.shape_to_section(ring, section[ConvexHull(section).vertices], 1, loop)


def _level_ankle(model: Model, foot: Selection) -> None:
    """Shear the ankle ring ``foot`` along y so that its top (the shin's ring, fitted by a
    plane) is level: a leg grown from a curved footprint and narrowed to its outline
    leaves its rings steeply tilted, and a foot grown from such a ring folds into the
    shin above it."""
    joint = model.vertices[_joint(model, foot)]
    if len(joint) < 3:
        return
    centre = joint.mean(axis=0)
    across = joint[:, [0, 2]] - centre[[0, 2]]
    slope = np.linalg.lstsq(across, joint[:, 1] - centre[1], rcond=None)[0]
    if np.abs(slope).max() < 1e-9:
        return
    shear = np.eye(4)
    shear[1, [0, 2]] = -slope
    shear[1, 3] = slope @ centre[[0, 2]]
    model.transform(shear, foot)


def grow_foot(
    model: Model,
    foot: Selection,
    foot_length: float,
    toe_length: float,
    *,
    num_toes: int,
    step: float | None,
    leg: str,
) -> None:
    """Grow the ankle ring ``foot`` into a foot ``foot_length`` long with toes of
    ``toe_length``: its back faces extrude backwards into the heel, `HEEL` of the foot
    in front of the ankle's top ring, and its front faces forwards into the midfoot, in
    one ring per ``step``, and the ball ring (`BALL` of the way), whose end is the toe
    row. For ``num_toes`` > 1 toes on an ankle front of `FRONT_FACES` or more, or
    more than `SLANT` times as wide as the ball ring is long, the ball ring is two
    rings, the front one `BALL_FRONT` of it: the toe row's side cells narrow the
    ball's end, the second toe, towards the toe row, and a √2 smoothing step moves
    each vertex there sideways by a share of its back edges' sideways run; over a
    single ring that carried the root corners of the toe past its edge columns
    (narrow on an end of many faces) or, on a ball ring much shorter than the end is
    wide (a hoof's), past the gap beside it into the next toe, folding the sole.

    Raises `ParameterError` when the ankle is already too deep for that, or has no
    faces facing forwards or backwards (``leg`` names the leg in the message).
    """
    _level_ankle(model, foot)
    ring = _ring(model, foot)
    _convex_ankle(model, foot, ring)
    front = _facing(ring, FORWARD, (0.25, 1.0), leg)  # a diamond's sides reach past the
    back = _facing(ring, -FORWARD, (0.0, 0.75), leg)  # middle
    lo, tip = back.bounding_box()[0][2], front.bounding_box()[1][2]
    joint = model.vertices[_joint(model, foot), 2]
    ahead = tip - (joint.max() if len(joint) else lo)  # the ankle's front past its top ring
    forward = (foot_length - toe_length - (tip - lo) - HEEL * ahead) / (1 + HEEL)
    if forward <= 0:
        raise ParameterError(
            "foot_length",
            f"{foot_length:.4g} m is too short for toes of {toe_length:.4g} m "
            f"behind an ankle {tip - lo:.4g} m deep",
        )
    model.extrude(back, (0.0, 0.0, -HEEL * (forward + ahead)))
    ball, midfoot = BALL * forward, (1 - BALL) * forward
    wide = np.ptp(np.array(front.bounding_box())[:, 0]) > SLANT * ball
    split = num_toes > 1 and (front.num_faces >= FRONT_FACES or wide)
    caps = extrude_segment(model, front, (0, 0, midfoot), steps_for(midfoot, step, FOOT_RINGS - 1))
    if split:
        caps = model.extrude(caps, (0.0, 0.0, (1 - BALL_FRONT) * ball))
        ball *= BALL_FRONT
    model.extrude(caps, (0.0, 0.0, ball))


def _scale(
    model: Model,
    part: Selection,
    axis: int,
    along: int,
    stations: np.ndarray,
    factors: np.ndarray,
    *,
    side: float,
    centre: float,
) -> None:
    """Scale ``part``'s vertices on ``side`` (±1) of ``centre`` along ``axis`` by
    ``factors`` (n,), given at ascending ``stations`` (n,) along ``along`` and linear
    between them: proportional curve shaping (`shape_side`) onto the polyline through
    ``centre + factor · (extreme - centre)``, projecting along the third axis."""
    lo, hi = part.bounding_box()
    extreme = (hi if side > 0 else lo)[axis]
    keep = np.concatenate([[True], np.diff(stations) > 0])  # a station per height
    stations, factors = np.asarray(stations)[keep], np.asarray(factors)[keep]
    pad = 1e-3 * (hi[along] - lo[along]) + 1e-9  # the ends reach past every vertex
    h = np.concatenate([[min(stations[0], lo[along]) - pad], stations])
    h = np.concatenate([h, [max(stations[-1], hi[along]) + pad]])
    f = np.concatenate([factors[:1], factors, factors[-1:]])
    points = np.zeros((len(h), 3))
    points[:, along] = h
    points[:, axis] = centre + f * (extreme - centre)
    projection = AXIS[3 - axis - along]
    curve = BSpline(points, degree=1)
    shape_side(model, part, curve, projection, AXIS[axis], side=side * AXIS[axis], centre=centre)


def foot_curves(model: Model, foot: Selection) -> tuple[Selection, np.ndarray]:
    """Shape ``foot`` to the side view of the `FOOT` outline; returns its ball's end and
    ring (`_ball_ring`), told before the instep falls.

    A leg grown from a curved footprint (the egg's) ends in a tilted ankle ring, and the
    heel and the midfoot copy it: first the sole is flattened onto the ground and the
    ball ring levelled across (`_level`). Then the instep falls from the ankle (whose
    ring, shared with the shin, stays) to the heel and to the toe row, and the sole
    rises into the arch between the heel and the ball.
    """
    end, ring = _ball_ring(model, foot)
    _level(model, foot, end, ring)
    frame = FootFrame.of(model, foot, ring)
    z = frame.at(FOOT.stations)
    _scale(model, foot, 1, 2, z, np.asarray(FOOT.top), side=1.0, centre=frame.sole)
    # the sole onto its lifted line: factors about a line ARCH_CENTRE above the ground
    lift = 1.0 - np.asarray(FOOT.sole) / ARCH_CENTRE
    _scale(model, foot, 1, 2, z, lift, side=-1.0, centre=frame.sole + ARCH_CENTRE * frame.height)
    return end, ring


def _copies(model: Model, of: np.ndarray, ids: np.ndarray, axes: Sequence[int]) -> np.ndarray:
    """(V,) the vertices ``ids`` that share their ``axes`` coordinates with one of the
    vertices ``of``: their copies by extrusions along the other axis."""
    v = model.vertices[:, axes]
    _, key = np.unique(np.concatenate([v[of], v[ids]]), axis=0, return_inverse=True)
    key = key.ravel()
    mask = np.zeros(model.num_vertices, dtype=bool)
    mask[ids[np.isin(key[len(of) :], key[: len(of)])]] = True
    return mask


def _level(model: Model, foot: Selection, end: Selection, ring: np.ndarray) -> None:
    """Flatten the sole and level the ball ring of a foot as `grow_foot` left it.

    Its vertices are copies, along z, of the ankle ring's top (the shin's ring) or of
    its bottom, told apart by their (x, y). The bottom's faces are scaled onto the
    ground (y by `FLAT` about the sole); the ball ring is scaled (y about the sole, by
    a factor along x) so that the top edge of the ball's end is level with its lowest
    point.
    """
    v = model.vertices
    joint = _joint(model, foot)
    if not len(joint):
        return
    ids = foot.vertex_indices()
    top = _copies(model, joint, ids, [0, 1])
    bottom = np.zeros(model.num_vertices, dtype=bool)
    bottom[ids] = ~top[ids]
    sole, height = v[ids, 1].min(), v[joint, 1].min() - v[ids, 1].min()
    if np.ptp(v[bottom, 1]) > 1e-9 * height:
        flat = np.diag([1.0, FLAT, 1.0, 1.0])
        flat[1, 3] = sole * (1 - FLAT)
        base = _faces_where(model, foot, bottom)
        model.transform(flat, base)
        base.release()
    edge = np.intersect1d(end.vertex_indices(), np.flatnonzero(top))
    if len(edge) > 1 and np.ptp(v[edge, 1]) > 1e-9 * height:
        edge = edge[np.argsort(v[edge, 0])]
        factors = (v[edge, 1].min() - sole) / (v[edge, 1] - sole)
        ball = foot.where(ring | end.face_mask())
        _scale(model, ball, 1, 0, v[edge, 0], factors, side=1.0, centre=sole)
        ball.release()


def _count(value: object, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ParameterError(name, f"must be an integer >= 1, got {value!r}")


def toe_cells(num_toes: int, width: float) -> tuple[np.ndarray, int]:
    """The toe row across a front ``width`` wide, from the big toe outwards.

    Returns the cell widths (m,) in metres, toe ``i`` (from 0) in cell ``2 i`` and
    gaps between (a toeless pad last when two toes or more fill fewer than
    `ToeRow.row` units; a single toe, a hoof, is the whole row), and the index of the
    middle cell, the second toe (the first if alone).
    """
    toes = TOES.widths(num_toes)
    cells = np.zeros(2 * num_toes - 1)
    cells[::2], cells[1::2] = toes, TOES.gap
    pad = TOES.row - cells.sum()
    if num_toes > 1 and pad > TOES.gap:
        cells = np.append(cells, pad)
    return cells * width / cells.sum(), min(2, 2 * num_toes - 2)


def _union(parent: Selection, parts: Sequence[Selection]) -> Selection:
    """The faces of ``parts``, as an anonymous child of ``parent``."""
    return parent.where(np.logical_or.reduce([part.face_mask() for part in parts]))


def _faces_where(model: Model, part: Selection, vertex_mask: np.ndarray) -> Selection:
    """The faces of ``part`` whose vertices all satisfy ``vertex_mask`` (V,)."""
    inside = np.logical_and.reduceat(vertex_mask[model.corners], model.offsets[:-1])
    return part.where(inside)


def _side_faces(
    model: Model, foot: Selection, end: Selection, ring: np.ndarray, sign: float
) -> Selection:
    """The faces of the ball ``ring`` (F,) that face ``sign`` · x and lie at that side of
    its ``end`` (not its top or bottom, which a tilted ring turns sideways)."""
    facing = model.face_normals()[:, 0] * sign >= 0.5
    lo, hi = end.bounding_box()
    edge = sign * (model.vertices[:, 0] - 0.5 * (lo[0] + hi[0])) >= 0.4 * (hi[0] - lo[0])
    at_edge = np.logical_and.reduceat(edge[model.corners], model.offsets[:-1])
    return foot.where(ring & facing & at_edge)


def _widen(model: Model, region: Selection, sign: float, widths: np.ndarray) -> list[Selection]:
    """Extrude ``region`` along ``sign`` · x once per width: the sides of each step (the
    front one faces forwards), and last the final caps."""
    made = []
    for width in widths:
        region = model.extrude(region, (sign * width, 0.0, 0.0))
        made.append(region.sides)
    return made + [region] if len(widths) else made


def toe_row(
    model: Model,
    foot: Selection,
    frame: FootFrame,
    num_toes: int,
    medial: float,
    ball_ring: tuple[Selection, np.ndarray],
) -> list[Selection]:
    """Lay the toe row out on the ball's end and shape the foot's top view.

    The ball ring's sides are extruded outwards, one step per cell of `toe_cells`
    (the big toe on the ``medial`` side, ±1 along x), to lengths that the top-view
    shaping brings to the cells' widths: each side's cells narrow to `WING_BACK`
    at the ball's back (all of them to at most `WING_MOST` of the end's width: many
    toes' cells pinched the end there far inside the midfoot, a notch that folded
    once smoothed), then the foot is scaled on either side of the ankle's centre
    line to the `FOOT` widths, the ball's end to the second toe's width.
    ``ball_ring`` is the ball's end and ring from `_ball_ring`.

    Returns the toes' footprints, from the big toe: cells, and the ball's end.
    """
    end, ring = ball_ring
    lo, hi = end.bounding_box()
    centre, width = 0.5 * (lo[0] + hi[0]), hi[0] - lo[0]
    cells, middle = toe_cells(num_toes, FOOT.sides[-1] * width)
    scale = cells[middle] / width  # the ball's end becomes the second toe
    wings = {medial: cells[:middle][::-1] / scale, -medial: cells[middle + 1 :] / scale}
    sides = {sign: _side_faces(model, foot, end, ring, sign) for sign in wings}
    edges = [np.intersect1d(side.vertex_indices(), end.vertex_indices()) for side in sides.values()]
    made = {sign: _widen(model, sides[sign], sign, widths) for sign, widths in wings.items()}
    steps = {medial: -1, -medial: 1}
    cells_at = {middle: end} | {
        middle + steps[sign] * (j + 1): step
        for sign in wings
        for j, step in enumerate(made[sign][: len(wings[sign])])
    }
    ball, toe_row_z = frame.ends[3], frame.ends[4]
    backs = {
        sign: min(WING_BACK, WING_MOST * width / (scale * widths.sum())) if len(widths) else 0.0
        for sign, widths in wings.items()
    }
    for sign, widths in wings.items():
        if len(widths):  # each side's cells, narrowed towards the ball's back
            inner = centre + sign * width / 2
            wing = _union(foot, made[sign])
            stations, factors = np.array([ball, toe_row_z]), np.array([backs[sign] * scale, 1.0])
            _scale(model, wing, 0, 2, stations, factors, side=sign, centre=inner)
            wing.release()
    z = frame.at(FOOT.stations)
    for sign, widths in wings.items():
        factors = np.array(FOOT.sides, dtype=np.float64)
        factors[-2] /= 1 + 2 * backs[sign] * scale * widths.sum() / width  # the cells' backs
        factors[-1] = scale
        _scale(model, foot, 0, 2, z, factors, side=sign, centre=centre)
    # a step's front faces: copies along x of the ball's end's edges (its top face,
    # falling with the instep over a short ball ring, may face forwards too)
    row = _union(foot, list(cells_at.values()))
    copies = _copies(model, np.concatenate(edges), row.vertex_indices(), [1, 2])
    fronts = _faces_where(model, row, copies)
    front = fronts.face_mask() & ~end.face_mask()
    fronts.release()
    toes = [cells_at[2 * i] for i in range(num_toes)]
    toes = [toe if toe is end else foot.where(toe.face_mask() & front) for toe in toes]
    cells = row.where(front | end.face_mask())
    lo, hi = cells.bounding_box()
    if hi[2] - lo[2] > 1e-9 * (hi[0] - lo[0]):  # every toe grows from one z (an ankle
        flatten(model, cells, AXIS[2])  # ring's front copied forward may lean)
    cells.release()
    row.release()
    return toes


def refine_toes(
    model: Model,
    foot: Selection,
    toes: list[Selection],
    threshold: int,
    max_refinements: int,
    end: int,
) -> None:
    """Flat-subdivide the toes (√2, smoothness 0: the surface stays) once, so that each
    tip has a vertex of its own to round (toe ``end``, grown from the ball's end, twice
    when it holds several faces: the lines between them get one too, so that its tip
    rounds as one), then those holding fewer than max(``threshold``, `TIP_FACES`) faces
    until none does (Algorithm 4's loop).

    Raises `ThresholdNotReachedError` when some toe still holds fewer than
    ``threshold`` after ``max_refinements`` levels.
    """
    need = max(threshold, TIP_FACES)
    twice = toes[end].num_faces > 1
    for level in range(max_refinements + 1):
        # every toe once (the ball's end of several faces twice), then those still short
        short = [
            toe
            for i, toe in enumerate(toes)
            if toe.num_faces < need or level == 0 or (level == 1 and twice and i == end)
        ]
        if not short or level == max_refinements:
            break
        region = _union(foot, short)
        model.subdivide(region, smoothness=0.0)
        region.release()
    if min(toe.num_faces for toe in toes) < threshold:
        raise ThresholdNotReachedError(
            f"toe_threshold: some of the {len(toes)} toes hold fewer than {threshold} "
            f"faces after {max_refinements} refinements"
        )


def toe_curves(
    model: Model, foot: Selection, toes: list[Selection], frame: FootFrame, end: int
) -> None:
    """Shape the grown toes (from the big toe; toe ``end`` grown from the ball's end):
    tips domed in both views (the middle of each edge of a toe's tip `ToeRow.tip` as
    long as its middle), lengths along an arc (`ToeRow.lengths`) and heights falling
    outwards (`ToeRow.heights`, with the ball under them)."""
    n = len(toes)
    every = _union(foot, toes)
    root, sole = frame.ends[4], frame.sole
    lo, hi = every.bounding_box()
    dome = TOES.tip + (1 - TOES.tip) * np.sin(np.pi * DOME)
    _scale(model, every, 2, 1, lo[1] + DOME * (hi[1] - lo[1]), dome, side=1.0, centre=root)
    boxes = np.array([np.array(toe.bounding_box())[:, 0] for toe in toes])  # (n, 2) x spans
    order = np.argsort(boxes[:, 0])
    # across the ball's end, a tip of several columns, the same dome (one round tip,
    # not one point per column; a toe of one cell rounds about its own middle vertex),
    # each toe whole, ramps between in the gaps
    across = np.where(np.arange(n)[:, None] == end, dome, 1.0)[order]
    spans = (boxes[order, :1] + DOME * np.ptp(boxes[order], axis=1)[:, None]).ravel()
    lengths = (TOES.spread(n, TOES.lengths)[order][:, None] * across).ravel()
    _scale(model, every, 2, 0, spans, lengths, side=1.0, centre=root)
    centres = boxes.mean(axis=1)
    heights = TOES.spread(n, TOES.heights)
    forefoot = _faces_where(model, foot, model.vertices[:, 2] >= frame.ends[3] - 1e-9)
    _scale(model, forefoot, 1, 0, centres[order], heights[order], side=1.0, centre=sole)
    forefoot.release()
    every.release()


def foot_model(
    model: Model,
    foot: Selection,
    num_toes: int,
    threshold: int,
    *,
    toe_length: float,
    prefix: str,
    medial: float | None = None,
    max_refinements: int = 16,
    ball_ring: tuple[Selection, np.ndarray] | None = None,
) -> list[Selection]:
    """Algorithm 4 (FootModel): toes on the front of ``foot``, refined until each is valid.

    The toe region is a row of cells across the foot's front (`toe_row`): one per toe,
    the big toe on the ``medial`` side (-1: -x, +1: +x, None: -x), a gap cell between
    every two. The toe cells are flat-subdivided until every toe holds ``threshold``
    faces (`refine_toes`), then extruded +z by ``toe_length`` in `TOE_RINGS` rings,
    named ``{prefix}toe_{i}`` and shaped (`toe_curves`). ``ball_ring`` is the ball's
    end and ring as `foot_curves` told them, before the instep fell (over a tall hoof's
    short ball the midfoot's and the ball's tops then face forwards, and `_ball_ring`
    would take them into the end, up to the ankle's front); None: told now (a foot of
    its own, unshaped).

    Returns
    -------
    list of the named toe selections, each a child of ``foot``.
    """
    _count(num_toes, "num_toes")
    _count(threshold, "toe_threshold")
    ball_ring = _ball_ring(model, foot) if ball_ring is None else ball_ring
    frame = FootFrame.of(model, foot, ball_ring[1])
    lo, hi = ball_ring[0].bounding_box()
    cells = toe_cells(num_toes, FOOT.sides[-1] * (hi[0] - lo[0]))[0]
    root = np.append(ROOT_GAP * cells[1 : 2 * num_toes - 1 : 2], TOE_ROOT * toe_length).min()
    toes = toe_row(model, foot, frame, num_toes, -1.0 if medial is None else medial, ball_ring)
    end = min(1, num_toes - 1)  # the toe grown from the ball's end (the middle cell)
    refine_toes(model, foot, toes, threshold, max_refinements, end=end)
    every = _union(foot, toes)
    caps = model.extrude(every, (0.0, 0.0, root))  # no two toes meet
    model.extrude(caps, (0.0, 0.0, toe_length - root))
    every.release()
    named = [toe.select(name=f"{prefix}toe_{i}") for i, toe in enumerate(toes, start=1)]
    toe_curves(model, foot, named, frame, end)
    return named
