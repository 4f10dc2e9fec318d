"""Hands with five fingers on the palms of a pair of arms (issue 14 item 4), grown the
way Algorithm 4 (FootModel) grows toes.

An arm's last segment is the palm (`parts.ArmSpec.palm`); `create_hands` grows the
fingers on both palms at once, so the two hands share every step that is not a
direction (the knuckles' refinement and most of the shaping):

1. The knuckles are each palm's faces facing along the arm at its far end. Like
   Algorithm 4's toe region they are flat-subdivided (√2, smoothness 0: the surface
   keeps its shape) until each finger's slab across them holds a face (an end that
   takes many levels first with the palm's faces around it, `split_rims`, so that its
   rim does not thin into slivers). The slabs leave a gap on both sides
   (`KNUCKLE_GAP`), so no two fingers share a vertex.
2. The four fingers of a hand are extruded together along the arm in
   `FINGER_RINGS` rings, then shaped with the curve tool: narrower and thinner
   towards the tips, and the tips on an arch (the middle finger longest).
3. The thumb is the palm's front-facing faces at its wrist end, extruded forward
   and out in `FINGER_RINGS` rings and shaped thinner towards its tip.

Finger 1 is the thumb, 2 the index finger (on the thumb's side, +z), 5 the little
finger. A hand is made along the direction ``out`` (+1 for the model's left, along
+x; -1 for the right); the human and egg human build the left one, and their right
hand is its mirror image (`parts.create_limbs`).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from .. import grouping
from ..curves import BSpline
from ..errors import ParameterError, ThresholdNotReachedError
from ..model import Model
from ..selection import Selection
from .blocks import patch_of
from .shaping import AXIS, DEGREE, off_root, shape_side

NUM_FINGERS = 5
FINGER_RINGS = 3  # extrusion rings of every finger and the thumb
FINGER_SHARE = 0.45  # of the hand's length (wrist to the middle fingertip): the middle finger
# fingers 2..5 (index, middle, ring, little): length as a fraction of the middle finger's
FINGER_LENGTHS = (0.9, 1.0, 0.93, 0.76)
THUMB_LENGTH = 0.8  # of the middle finger
THUMB_ANGLE = 30.0  # degrees from straight forward (+z) towards ``out``
# the knuckles face along the arm within 45°, or within wider cones where a coarse arm
# grown from a sloping shoulder leaves its end tilted
# (fraction of the palm's length at its far end, cone), the first pair that holds a face
END_CONES = ((0.5, 0.7), (0.5, 0.4), (1.0, 0.4), (1.0, 0.1))
KNUCKLE_FACES = 64  # the knuckles' first refinement aims at this many faces (8 × 8 cells)
KNUCKLE_GAP = 0.09  # of a finger's slab, off each side: the gap between two fingers
KNUCKLE_BAND = (0.05, 0.95)  # the fingers' slab across the palm's thickness (y)
# knuckles that `refine_knuckles` would refine by more levels than this (a one-face end,
# a flat diamond) first take `RIM_LEVELS` levels with the palm's faces around them
# (`split_rims`)
THIN_LEVELS = 4
RIM_LEVELS = 2  # even: every face lies flat on its parent face again
# the thumb grows from the palm's wrist end: the faces in this fraction of its length whose
# normals lie within this cone of the thumb's direction (the first pair that holds any;
# a palm flaring steeply from a thick wrist leaves its sides facing back)
THUMB_FOOTPRINTS = ((0.4, 0.3), (0.7, 0.3), (0.4, 0.1), (0.7, 0.1))
# else the faces facing forward within these cones in these fractions (a short, flaring
# or steeply tilted palm), the knuckles left out
THUMB_FRONT = ((0.7, 0.0), (1.0, 0.2))
# the thumb's footprint lies in the palm's front (z ratios): its front 30 % where that
# holds a face (on a thick palm the front half reaches its underside), else its front half
THUMB_SIDES = ((0.7, 1.0), (0.5, 1.0))
THUMB_MIN_DOT = 0.3  # the thumb grows at least this steeply out of its footprint
THUMB_FOLD = 0.7  # a footprint whose normals' mean is shorter is folded (they fan over 90°)
TIP_WIDTH = 0.78  # a fingertip's width as a fraction of the finger's root
TIP_THICKNESS = 0.72  # a fingertip's thickness as a fraction of the root
THUMB_TIP = 0.5  # the thumb's tip thickness as a fraction of its root
MAX_REFINEMENTS = 10
HAND_BOUND = 5  # `hand_faces_bound`'s calibrated factor
SLAB_TOL = 1e-6  # the selection tool's relative tolerance


@dataclass(frozen=True)
class HandSpec:
    """A hand's finger sizes in metres: ``finger`` is the middle finger's length."""

    finger: float

    @classmethod
    def of(cls, arm: object) -> HandSpec:
        """The fingers of an arm (`parts.ArmSpec`): ``fingers`` of its ``hand`` length."""
        return cls(finger=arm.hand * arm.fingers)  # type: ignore[attr-defined]

    def __post_init__(self) -> None:
        if not (math.isfinite(self.finger) and self.finger > 0):
            raise ParameterError("hand", f"fingers must have a positive length, got {self.finger}")


def finger_slabs() -> np.ndarray:
    """(4, 2) z ratios across the knuckles of fingers 2..5: the index finger at the front
    (+z, the thumb's side), each slab a quarter shrunk by `KNUCKLE_GAP` on both sides."""
    size = 1.0 / (NUM_FINGERS - 1)
    gap = KNUCKLE_GAP * size
    return np.array([(1.0 - (i + 1) * size + gap, 1.0 - i * size - gap) for i in range(4)])


def knuckle_levels(faces: int) -> int:
    """√2 levels that first refine an end of ``faces`` faces towards `KNUCKLE_FACES`:
    ``floor(log2(KNUCKLE_FACES / faces)) - 1``, at least 0 (an isolated face's first
    level makes four, and each further level about doubles them)."""
    return max(0, math.floor(math.log2(KNUCKLE_FACES / max(faces, 1))) - 1)


def hand_faces_bound(end: int, ring: int) -> int:
    """Upper estimate of the faces `create_hands` adds to one palm whose far end has
    ``end`` faces and whose rings add ``ring`` faces: `HAND_BOUND` × (the end, at least
    twice `KNUCKLE_FACES`, plus two rings).

    The knuckles' refinement and the fingers' outlines depend on the mesh, so the
    factor is calibrated: over 900 drawn human and egg-human parameter sets the most a
    hand added was 3.34 times the sum (a margin of 1.5); the slider-end and drawn-set
    tests of every recipe check that the estimate bounds the model.
    """
    return HAND_BOUND * (max(end, 2 * KNUCKLE_FACES) + 2 * ring)


def slab_counts(model: Model, region: Selection) -> np.ndarray:
    """(4,) faces of ``region`` off its rim (`off_root`) wholly inside each finger slab
    (of ``region``'s box): the test of `Selection.select`, for all slabs at once."""
    clear = off_root(model, region)
    faces = clear.face_indices()
    clear.release()
    if len(faces) == 0:
        return np.zeros(NUM_FINGERS - 1, dtype=np.int64)
    lo, hi = region.bounding_box()
    sizes = model.face_sizes[faces]
    starts = np.r_[0, np.cumsum(sizes)[:-1]]
    corner = np.repeat(model.offsets[faces] - starts, sizes) + np.arange(sizes.sum())
    points = model.vertices[model.corners[corner]]
    eps = SLAB_TOL * float((hi - lo).max())
    y, z = points[:, 1], points[:, 2]
    band = lo[1] + np.asarray(KNUCKLE_BAND) * (hi[1] - lo[1])
    in_band = (np.minimum.reduceat(y, starts) >= band[0] - eps) & (
        np.maximum.reduceat(y, starts) <= band[1] + eps
    )
    box = lo[2] + finger_slabs() * (hi[2] - lo[2])
    zlo, zhi = np.minimum.reduceat(z, starts), np.maximum.reduceat(z, starts)
    inside = (zlo >= box[:, :1] - eps) & (zhi <= box[:, 1:] + eps) & in_band
    return inside.sum(axis=1)


def largest_pieces(model: Model, sels: Sequence[Selection]) -> list[np.ndarray]:
    """(F,) bool for each of ``sels``: the largest edge-connected piece of its faces, so
    that a footprint never holds two faces that touch only at a vertex (the pieces of
    all of them found at once). Of equal pieces, the one whose centre is nearest its
    selection's centre in y, then z, then lowest (y and z do not change between mirror
    images in x, so both hands choose alike)."""
    owner = np.full(model.num_faces, -1, dtype=np.int64)
    for k, sel in enumerate(sels):
        owner[sel.face_mask()] = k
    faces = np.flatnonzero(owner >= 0)
    topo = model.topology
    a, b = (topo.face_of_corner[c] for c in topo.twin_pairs)
    inside = (owner[a] >= 0) & (owner[a] == owner[b])
    index = np.full(model.num_faces, -1, dtype=np.int64)
    index[faces] = np.arange(len(faces))
    labels = grouping.connected_labels(len(faces), index[a[inside]], index[b[inside]])
    corner_index, offsets = grouping.select_segments(model.offsets, owner >= 0)
    centres = grouping.segment_sum(model.vertices[model.corners[corner_index]], offsets)
    centres /= np.diff(offsets)[:, None]
    pieces = []
    for k in range(len(sels)):
        mine = owner[faces] == k
        piece = np.zeros(model.num_faces, dtype=bool)
        if mine.any():
            ids, local = np.unique(labels[mine], return_inverse=True)
            sizes = np.bincount(local)
            off = centres[mine] - centres[mine].mean(axis=0)
            y, z = (np.round(np.bincount(local, off[:, j]) / sizes, 9) for j in (1, 2))
            best = ids[np.lexsort((z, y, np.abs(z), np.abs(y), -sizes))[0]]
            piece[faces[mine & (labels == best)]] = True
        pieces.append(piece)
    return pieces


def refine_knuckles(model: Model, ends: Sequence[Selection], most: int) -> int:
    """Flat-subdivide the knuckles ``ends`` together (Algorithm 4's loop) until each of
    their finger slabs holds a face: first by `knuckle_levels` at once, then one level
    at a time, at most ``most`` levels in all. Returns the levels."""
    union = _union(ends)
    levels = min(most, knuckle_levels(min(end.num_faces for end in ends)))
    done = 0
    while True:
        if all(slab_counts(model, end).min() >= 1 for end in ends):
            union.release()
            return done
        step = levels if done == 0 and levels else 1
        if done + step > most:
            raise ThresholdNotReachedError(
                f"hand: the knuckles hold no face in some finger slab after {done} levels"
            )
        model.subdivide(union, smoothness=0.0, levels=step)
        done += step


def levels_alone(model: Model, end: Selection, most: int) -> int:
    """The levels `refine_knuckles` takes the knuckles ``end`` alone to (at most
    ``most``), tried on their patch (`blocks.patch_of`: the faces around come along, so
    the refinement and the slabs' test are the model's)."""
    patch, region, _ = patch_of(model, end)
    return refine_knuckles(patch, [region], most)


def split_rims(
    model: Model,
    palms: Mapping[str, Selection],
    ends: Mapping[str, Selection],
    outs: Mapping[str, float],
    keep: Sequence[Selection],
    most: int,
) -> dict[str, Selection]:
    """The knuckles (side -> the end of each of ``palms``) after `RIM_LEVELS` flat √2
    levels together with the palm's faces around them (less ``keep``: the thumbs), taken
    again by `palm_end`, when `refine_knuckles` (tried on each end's patch, at most
    ``most`` levels) would refine an end alone by more than `THIN_LEVELS`; else ``ends``.

    A level of the ends alone keeps their rims' edges and thins the faces along them to
    a third: the rim of a one-face end refined five levels, or of an egg's diamond end
    refined seven, was a fan of slivers, and a finger's root ring beside them folded
    once smoothed. With the faces around, the rims' edges split instead.
    """
    try:
        levels = max(levels_alone(model, end, most) for end in ends.values())
    except ThresholdNotReachedError:
        levels = most + 1
    if levels <= THIN_LEVELS:
        return dict(ends)
    union = _union(list(ends.values()))
    near = np.zeros(model.num_vertices, dtype=bool)
    near[union.vertex_indices()] = True
    union.release()
    around = grouping.segment_any(near[model.corners], model.offsets)
    inside = np.any([palm.face_mask() for palm in palms.values()], axis=0)
    kept = np.any([sel.face_mask() for sel in keep], axis=0)
    region = model.root.where(around & inside & ~kept)
    model.subdivide(region, smoothness=0.0, levels=RIM_LEVELS)
    region.release()
    for end in ends.values():
        end.release()
    return {side: palm_end(palm, outs[side]) for side, palm in palms.items()}


def _line(points: Sequence[Sequence[float]]) -> BSpline:
    return BSpline(np.asarray(points, dtype=np.float64), degree=DEGREE)


def _taper(
    model: Model, part: Selection, along: int, b: int, sign: float, centre: float,
    roots: Sequence[float], tips: Sequence[float], ratio: float,
) -> None:  # fmt: skip
    """Shape the ``sign`` side of ``part`` across axis ``b`` (proportional, about
    ``centre``) from its extent at each root (coordinates along axis ``along``) to
    ``ratio`` of it at the matching tip; between two pieces the curve is unused."""
    lo, hi = part.bounding_box()
    reach = (hi[b] if sign > 0 else lo[b]) - centre
    pieces = sorted(zip(roots, tips, strict=True), key=lambda p: min(p))
    points = []
    for root, tip in pieces:
        for at, r in sorted(((root, 1.0), (tip, ratio))):
            point = np.zeros(3)
            point[along], point[b] = at, centre + reach * r
            points.append(point)
    k = 3 - along - b
    shape_side(model, part, _line(points), AXIS[k], AXIS[b], side=sign * AXIS[b], centre=centre)


def arch(model: Model, fingers: Selection, out: float, root: float, length: float) -> None:
    """Shape a hand's fingers (their tips ``length`` beyond ``root`` along ``out`` · x)
    along x so that finger i reaches `FINGER_LENGTHS`\\ [i] of the middle finger."""
    lo, hi = fingers.bounding_box()
    z = lo[2] + finger_slabs().mean(axis=1)[::-1] * (hi[2] - lo[2])  # little finger first
    x = root + out * length * np.asarray(FINGER_LENGTHS[::-1])
    inner = zip(x, np.zeros(4), z, strict=True)
    ends = [(x[0], 0.0, lo[2] - 1e-3), *inner, (x[-1], 0.0, hi[2] + 1e-3)]
    shape_side(model, fingers, _line(ends), AXIS[1], AXIS[0], side=out * AXIS[0], centre=root)


def _union(selections: Sequence[Selection]) -> Selection:
    """A new anonymous selection of the faces of all ``selections`` (one or more)."""
    union = selections[0] | selections[-1]
    for sel in selections[1:-1]:
        union = union | sel
    return union


def finger_footprints(model: Model, end: Selection, names: Sequence[str]) -> list[Selection]:
    """The fingers ``names`` (2 to 5): of the knuckles' faces in each finger's slab
    (`finger_slabs`, z ratios) and `KNUCKLE_BAND` (y ratios) off the knuckles' rim (a
    face touching the palm's sides: on a tapered or slanted palm end an outer finger's
    slab reaches them, and its root ring, on the palm's edge, folded once smoothed), the
    largest edge-connected piece."""
    clear = off_root(model, end)
    slabs = [end.select(z=(float(lo), float(hi)), y=KNUCKLE_BAND) for lo, hi in finger_slabs()]
    sels = [slab & clear for slab in slabs]
    pieces = largest_pieces(model, sels)
    for sel in [*slabs, *sels, clear]:
        sel.release()
    return [end.where(piece, name) for piece, name in zip(pieces, names, strict=True)]


def palm_end(palm: Selection, out: float) -> Selection:
    """The palm's faces at its far end that face along the arm (the knuckles), within the
    first of `END_CONES` that holds any. Raises `ParameterError` when none does."""
    for reach, min_cos in END_CONES:
        end = (1.0 - reach, 1.0) if out > 0 else (0.0, reach)
        sel = palm.select(x=end, facing=((out, 0.0, 0.0), min_cos))
        if sel.num_faces:
            return sel
        sel.release()
    raise ParameterError("hand", "the palm has no face at its end facing along the arm")


def thumb_direction(out: float) -> np.ndarray:
    """(3,) unit vector of the thumb of an arm along ``out`` · x: forward and out."""
    a = math.radians(THUMB_ANGLE)
    return np.array([out * math.sin(a), 0.0, math.cos(a)])


def thumb_footprint(palm: Selection, out: float, name: str, knuckles: Selection) -> Selection:
    """The palm's faces near the wrist that face the thumb's way (`thumb_faces`), named
    ``name``, chosen again after `RIM_LEVELS` flat √2 levels:

    - of the palm's faces touching the forearm (less the knuckles), when the footprint
      touches it and faces the palm's top or bottom more than its front: a flaring palm
      of two rings holds no face off the forearm in its first `THUMB_FOOTPRINTS` reach
      but one on its underside, and the thumb grown from it, a plate under the palm,
      its root ring on the wrist seam, folded once smoothed;
    - of a footprint folded over a ridge (`THUMB_FOLD`: the two front faces of a coarse
      palm of diamond section, which span its whole height; extruded whole it made the
      palm's front wedge a thumb, whose root folded once smoothed). Still folded, its
      faces within `THUMB_FOLD` of their mean normal are kept if any (their largest
      piece): a short palm's front, not its top and bottom (whose wedge folded too; a
      diamond's ridge, whose two sides both lie off the mean, is kept whole)."""
    model = palm.model
    faces = thumb_faces(palm, out, knuckles)
    inner = off_root(model, palm)
    seam = faces - inner
    normal = model.face_normals()[faces.face_indices()].mean(axis=0)
    if seam.num_faces and abs(normal[1]) > normal[2]:
        ring = (palm - inner) - knuckles
        model.subdivide(ring, smoothness=0.0, levels=RIM_LEVELS)
        ring.release()
        faces.release()
        faces = thumb_faces(palm, out, knuckles)
    for sel in (seam, inner):
        sel.release()
    if _fold(faces) is not None:
        model.subdivide(faces, smoothness=0.0, levels=RIM_LEVELS)
        faces.release()
        faces = thumb_faces(palm, out, knuckles)
        mean = _fold(faces)
        if mean is not None:
            facing = palm.where(faces.face_mask() & (model.face_normals() @ mean >= THUMB_FOLD))
            if facing.num_faces:
                faces.release()
                faces = palm.where(largest_pieces(model, [facing])[0])
            facing.release()
    named = palm.where(faces.face_mask(), name)
    faces.release()
    return named


def _fold(faces: Selection) -> np.ndarray | None:
    """(3,) unit mean normal of ``faces`` when they are folded (`THUMB_FOLD`), else None."""
    mean = faces.model.face_normals()[faces.face_indices()].mean(axis=0)
    size = np.linalg.norm(mean)
    return mean / size if size < THUMB_FOLD else None


def thumb_faces(palm: Selection, out: float, knuckles: Selection) -> Selection:
    """The palm's faces near the wrist, at its front (`THUMB_SIDES`), that face the
    thumb's way, less the ``knuckles``, their largest edge-connected piece: at each try,
    those touching neither the knuckles nor the forearm if any (a palm of many rings),
    so that the thumb's root ring meets neither, else any.

    Raises `ParameterError` when none of `THUMB_FOOTPRINTS`, nor `THUMB_FRONT` facing
    forward, holds any on either side.
    """
    d = tuple(thumb_direction(out))
    tries = [(reach, (d, cos)) for reach, cos in THUMB_FOOTPRINTS]
    tries += [(reach, ((0.0, 0.0, 1.0), cos)) for reach, cos in THUMB_FRONT]
    rest = palm - knuckles
    clear = off_root(palm.model, rest)  # touching neither the forearm nor the knuckles
    rest.release()
    for side, (reach, facing), pool in itertools.product(THUMB_SIDES, tries, (clear, palm)):
        wrist = (0.0, reach) if out > 0 else (1.0 - reach, 1.0)
        near = palm.select(x=wrist, z=side, facing=facing)  # type: ignore[arg-type]
        sel = (near & pool) - knuckles
        near.release()
        if sel.num_faces:
            piece = palm.where(largest_pieces(palm.model, [sel])[0])
            sel.release()
            clear.release()
            return piece
        sel.release()
    raise ParameterError("hand", "the palm has no face near the wrist for the thumb")


def thumb_axis(model: Model, footprint: Selection, out: float) -> np.ndarray:
    """(3,) unit direction a thumb grows in from ``footprint``: `thumb_direction`, turned
    towards the footprint's mean normal when it would leave less steeply than
    `THUMB_MIN_DOT` (so the extrusion never folds into the palm)."""
    d = thumb_direction(out)
    normal = model.face_normals()[footprint.face_indices()].sum(axis=0)
    normal /= np.linalg.norm(normal)
    if d @ normal < THUMB_MIN_DOT:
        d = d + 2.0 * normal
        d /= np.linalg.norm(d)
    return d


def create_hands(
    model: Model,
    palms: Mapping[str, Selection],
    spec: HandSpec,
    *,
    prefixes: Mapping[str, str] | None = None,
    max_refinements: int = MAX_REFINEMENTS,
) -> dict[str, list[Selection]]:
    """Five fingers on each palm of ``palms`` ({"left": …, "right": …}).

    Parameters
    ----------
    model : the model holding the palms
    palms : side -> the palm, a prism along +x ("left") or -x ("right") ending in
        faces that face that way; the parts are named ``{prefix}finger_1`` (the
        thumb) … ``{prefix}finger_5``, children of the palm's named selection
    spec : the fingers' sizes
    prefixes : side -> prefix of its part names (default ``side + "_"``)
    max_refinements : √2 levels allowed for the knuckles

    Returns
    -------
    side -> the five named finger selections, thumb first.

    Raises
    ------
    ThresholdNotReachedError
        The knuckles did not hold a face in every finger slab within ``max_refinements``.
    ParameterError
        A palm has no front-facing faces near the wrist for the thumb.
    """
    outs = {side: 1.0 if side == "left" else -1.0 for side in palms}
    names = {side: (prefixes or {}).get(side, f"{side}_") + "finger_" for side in palms}
    thumbs, ends = {}, {}
    for side, palm in palms.items():
        out = outs[side]
        ends[side] = palm_end(palm, out)
        thumbs[side] = thumb_footprint(palm, out, f"{names[side]}1", ends[side])
    ends = split_rims(model, palms, ends, outs, list(thumbs.values()), max_refinements)
    refine_knuckles(model, list(ends.values()), max_refinements)
    fingers, roots = {}, {}
    for side, end in ends.items():
        out = outs[side]
        roots[side] = end.bounding_box()[1 if out > 0 else 0][0]
        fingers[side] = finger_footprints(model, end, [f"{names[side]}{i}" for i in range(2, 6)])
        caps = _union(fingers[side])
        for _ in range(FINGER_RINGS):
            caps = model.extrude(caps, (out * spec.finger / FINGER_RINGS, 0.0, 0.0))
    shape_fingers(model, fingers, roots, outs, spec.finger)
    grow_thumbs(model, thumbs, outs, THUMB_LENGTH * spec.finger)
    return {side: [thumbs[side], *fingers[side]] for side in palms}


def shape_fingers(
    model: Model,
    fingers: Mapping[str, list[Selection]],
    roots: Mapping[str, float],
    outs: Mapping[str, float],
    length: float,
) -> None:
    """Taper every hand's fingers at once (width about the hands' centre line on both
    sides, thickness from the palm side up), then arch each hand's tips."""
    every = _union([f for hand in fingers.values() for f in hand])
    lo, hi = every.bounding_box()
    centre = (lo + hi) / 2
    starts = list(roots.values())
    tips = [roots[side] + outs[side] * length for side in roots]
    for sign in (1.0, -1.0):
        _taper(model, every, 0, 2, sign, centre[2], starts, tips, TIP_WIDTH)
    _taper(model, every, 0, 1, 1.0, lo[1], starts, tips, TIP_THICKNESS)
    every.release()
    for side, hand in fingers.items():
        union = _union(hand)
        arch(model, union, outs[side], roots[side], length)
        union.release()


def grow_thumbs(
    model: Model, thumbs: Mapping[str, Selection], outs: Mapping[str, float], length: float
) -> None:
    """Extrude each thumb forward and out in `FINGER_RINGS` rings, then thin them all
    towards their tips about their centre line, from their first ring's front: a thumb
    leaving a palm's sloping front at a slant lies along the palm there, and its root
    ring, thinned from the palm side up, was laid onto the palm's next faces."""
    steps = {
        side: thumb_axis(model, t, outs[side]) * length / FINGER_RINGS for side, t in thumbs.items()
    }
    root = max(t.bounding_box()[1][2] + steps[side][2] for side, t in thumbs.items())
    for side, thumb in thumbs.items():
        caps: Selection = thumb
        for _ in range(FINGER_RINGS):
            caps = model.extrude(caps, steps[side])
    both = _union(list(thumbs.values()))
    lo, hi = both.bounding_box()
    centre = (lo[1] + hi[1]) / 2
    for sign in (1.0, -1.0):
        _taper(model, both, 2, 1, sign, centre, [root], [hi[2]], THUMB_TIP)
    both.release()
