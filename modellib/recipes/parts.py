"""Limb procedures shared by the recipes: head, arm, leg with foot and toes (paper
Algorithm 1's createHead / createArm / createLeg, Algorithm 4's FootModel; spec §5.2–5.4).

Each procedure grows a limb from a footprint selection by repeated extrusion,
names its parts (each a child of the part it grows from, so child ⊆ parent) and
shapes it to outline curves with `profile`. A procedure depends only on its
footprint and the lengths it is given, never on the body it is attached to, so
the human, the egg-shaped human and the Luggage share them.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .. import grouping
from ..curves import BSpline
from ..errors import EmptySelectionError, ParameterError, ThresholdNotReachedError
from ..model import Extrusion, Model
from ..selection import Selection

SAMPLES = 64  # polyline segments per shaping call; bisection on the exact curve refines
TOL = 1e-6  # shaping tolerance relative to the part's extent: about a micrometre on a body
DEGREE = 1  # limb outlines pass through their stations; the final smoothing rounds them
# Fewest extrusion rings per segment, so every outline has rings to act on.
HEAD_RINGS = (2, 5)  # neck, head
ARM_RINGS = (2, 2, 3)  # upper arm, forearm, hand
LEG_RINGS = (3, 3, 1)  # thigh, shin, ankle (always one ring)
FOOT_RINGS = 2  # heel to the toe end
AXIS = np.eye(3)

# Outlines: stations (segment index, fraction of that segment) from the limb's root,
# and half-widths at them as fractions of a reference half-width given by the caller.
# Leg (thigh, shin, ankle ring), reference: half the thigh width at the hip.
LEG_MARKS = ((0, 0.0), (0, 0.36), (0, 0.8), (0, 1.0), (1, 0.24), (1, 0.56), (1, 1.0), (2, 1.0))
LEG_SIDES = (1.0, 0.86, 0.66, 0.56, 0.62, 0.46, 0.36, 0.4)
LEG_FRONT = (0.8, 0.82, 0.62, 0.56, 0.52, 0.42, 0.36, 0.4)
LEG_BACK = (0.9, 0.84, 0.64, 0.56, 0.72, 0.46, 0.36, 0.5)
# Foot from the heel (fractions of its length), reference: half the ankle ring's width.
FOOT_T = (0.0, 0.25, 0.6, 0.8, 1.0)
FOOT_WIDTH = (1.0, 1.1, 1.45, 1.45, 1.3)
FOOT_TOP = (1.0, 1.0, 0.75, 0.62, 0.58)  # height above the sole, fraction of the ankle height
# Arm in T-pose (upper arm, forearm, hand; thickness along y, width along z),
# reference: half the arm thickness.
ARM_MARKS = ((0, 0.0), (0, 0.45), (0, 1.0), (1, 0.35), (1, 1.0), (2, 0.45), (2, 1.0))
ARM_THICK = (1.05, 0.88, 0.7, 0.72, 0.45, 0.28, 0.18)
ARM_WIDE = (1.0, 0.86, 0.7, 0.78, 0.5, 1.1, 0.9)
# Neck and head (neck base, mid-neck, chin, jaw, cheek, temple, crown, top);
# reference: half the neck width at the first three, half the head width / depth after.
HEAD_MARKS = ((0, 0.0), (0, 0.5), (1, 0.0), (1, 0.12), (1, 0.35), (1, 0.6), (1, 0.85), (1, 1.0))
NECK_WIDE = (1.3, 1.0, 1.0)
HEAD_WIDE = (0.78, 0.95, 1.0, 0.85, 0.45)
HEAD_FRONT = (0.85, 0.95, 0.95, 0.8, 0.4)
HEAD_BACK = (0.75, 1.05, 1.08, 0.9, 0.45)


def stations(lengths: Sequence[float], marks: Sequence[tuple[int, float]]) -> np.ndarray:
    """(n,) fractions of the total length at ``marks`` (segment index, fraction of it)."""
    ends = np.concatenate([[0.0], np.cumsum(lengths)])
    return np.array([ends[i] + f * lengths[i] for i, f in marks]) / ends[-1]


def ankle_depth(thickness: float) -> float:
    """Depth of the ankle ring at the sole for a leg of hip width ``thickness``."""
    return (LEG_FRONT[-1] + LEG_BACK[-1]) * thickness / 2


def toe_faces_bound(num_toes: int, threshold: int, end_faces: int) -> int:
    """Upper estimate of the faces `foot_model` adds to one foot.

    ``32 n t + 16 n² + 8 k + 100`` for n toes of threshold t on a toe end of k faces:
    twice the most measured over n <= 10, t <= 64 and the human's detail range (the
    refinement stops at the first level where every toe slab is full enough).
    """
    n, t = num_toes, threshold
    return 32 * n * t + 16 * n * n + 8 * end_faces + 100


def boundary_edges(selection: Selection) -> int:
    """Number of region-boundary half-edges of ``selection`` (its outline's length in edges)."""
    model = selection.model
    topo = model.topology
    inside = selection.face_mask()
    rc = np.flatnonzero(inside[topo.face_of_corner])
    twin = topo.twin[rc]
    return int(np.count_nonzero((twin < 0) | ~inside[topo.face_of_corner[twin]]))


def steps_for(length: float, step: float | None, minimum: int) -> int:
    """Extrusion steps for a segment: about ``length / step``, at least ``minimum``."""
    if step is None:
        return minimum
    return max(minimum, math.ceil(length / step - 1e-9))


def extrude_segment(
    model: Model, region: Selection, vector: Sequence[float], steps: int, name: str | None = None
) -> Extrusion:
    """Extrude ``region`` by ``vector`` in ``steps`` equal steps (one ring of side quads each).

    With ``name``, the first step's new faces form that named selection; the later
    steps inherit it through the labels. Returns the caps of the last step.
    """
    v = np.asarray(vector, dtype=np.float64) / steps
    caps = model.extrude(region, v, label=name)
    for _ in range(steps - 1):
        caps = model.extrude(caps, v)
    return caps


def within(model: Model, name: str, selection: Selection) -> Selection:
    """``selection``'s faces as a child of the named selection ``name``."""
    return model.selection(name) & selection


def select_at_least(
    parent: Selection,
    min_faces: int,
    *,
    x: tuple[float, float] | None = None,
    y: tuple[float, float] | None = None,
    z: tuple[float, float] | None = None,
    facing: tuple[tuple[float, float, float], float] | None = None,
    max_width: float = 0.5,
) -> Selection:
    """``parent.select(x, y, z)``, its ratio slabs doubled until it holds ``min_faces``.

    Slabs touching 0 or 1 grow away from that end, others about their middle; used
    where a thin slab (the seed's 1 %) may miss the faces of a curved base shape.
    Raises `EmptySelectionError` when the slabs reach ``max_width`` first.
    """
    ratios = {"x": x, "y": y, "z": z}
    while True:
        sel = parent.select(**ratios, facing=facing)
        if sel.num_faces >= min_faces:
            return sel
        widths = [hi - lo for lo, hi in (r for r in ratios.values() if r is not None)]
        if not widths or min(widths) >= max_width:
            raise EmptySelectionError(
                f"min_faces: fewer than {min_faces} faces even in slabs {ratios}"
            )
        ratios = {k: None if r is None else _widen(r) for k, r in ratios.items()}


def _widen(r: tuple[float, float]) -> tuple[float, float]:
    lo, hi = r
    w = hi - lo
    if hi >= 1.0:
        return (max(0.0, lo - max(w, 0.01)), 1.0)
    if lo <= 0.0:
        return (0.0, min(1.0, hi + max(w, 0.01)))
    grow = max(w, 0.01) / 2
    return (max(0.0, lo - grow), min(1.0, hi + grow))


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
    line, and the selection is shaped to each with ``vertices="proportional"``
    (projection: the third axis, displacement: ``b``), both sides about the same
    centre, so mirror-image calls give mirror-image results.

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
            model.shape_to_curve(
                selection,
                BSpline(points, degree=DEGREE),
                AXIS[k],
                AXIS[b],
                vertices="proportional",
                side=sign * AXIS[b],
                centre=centre[b],
                samples=SAMPLES,
                tol=TOL,
            )


def create_head(
    model: Model,
    footprint: Selection,
    *,
    neck_length: float,
    neck_width: float,
    head_height: float,
    head_width: float,
    head_depth: float,
    step: float | None = None,
    name: str = "head",
    neck_name: str = "neck",
) -> Selection:
    """createHead: a neck and a head extruded up from ``footprint`` and shaped.

    The neck rises ``neck_length`` in one ring per ``step`` (at least 2) and the
    head ``head_height`` (at least 5 rings); then both are shaped to front-view
    and side-view outlines: a neck of ``neck_width``, a head of ``head_width`` ×
    ``head_depth`` with chin, cheeks, temples and crown.

    Returns
    -------
    Selection named ``name`` (a child of ``neck_name``, which is a child of the
    footprint's named ancestor).
    """
    cap = extrude_segment(
        model,
        footprint,
        (0, neck_length, 0),
        steps_for(neck_length, step, HEAD_RINGS[0]),
        neck_name,
    )
    extrude_segment(
        model,
        within(model, neck_name, cap),
        (0, head_height, 0),
        steps_for(head_height, step, HEAD_RINGS[1]),
        name,
    )
    neck = 0.5 * neck_width * np.asarray(NECK_WIDE)
    wide = np.concatenate([neck, 0.5 * head_width * np.asarray(HEAD_WIDE)])
    front = np.concatenate([neck, 0.5 * head_depth * np.asarray(HEAD_FRONT)])
    back = np.concatenate([neck, 0.5 * head_depth * np.asarray(HEAD_BACK)])
    t = stations((neck_length, head_height), HEAD_MARKS)
    outline = {0: (wide, wide), 2: (front, back)}
    profile(model, model.selection(neck_name), (0, 1, 0), t, outline, keep_root=True)
    return model.selection(name)


def create_arm(
    model: Model,
    footprint: Selection,
    side: str,
    *,
    upper: float,
    fore: float,
    hand: float,
    thickness: float,
    step: float | None = None,
    prefix: str | None = None,
) -> Selection:
    """createArm: an arm in T-pose extruded sideways from ``footprint`` and shaped.

    Segments of ``upper``, ``fore`` and ``hand`` length grow along +x for
    ``side="left"`` (the model's left) and -x for ``"right"``, then the whole arm is
    shaped to outlines of ``thickness`` at the shoulder: deltoid, elbow, forearm,
    wrist and a flat hand (palm down).

    Returns
    -------
    Selection named ``{prefix}arm`` ⊇ ``{prefix}forearm`` ⊇ ``{prefix}hand``;
    ``prefix`` defaults to ``side + "_"``.
    """
    if side not in ("left", "right"):
        raise ParameterError("side", f"expected 'left' or 'right', got {side!r}")
    p = f"{side}_" if prefix is None else prefix
    out = 1.0 if side == "left" else -1.0
    cap = footprint
    parent = None
    parts = zip(("arm", "forearm", "hand"), (upper, fore, hand), ARM_RINGS, strict=True)
    for part, length, minimum in parts:
        region = cap if parent is None else within(model, parent, cap)
        cap = extrude_segment(
            model, region, (out * length, 0, 0), steps_for(length, step, minimum), p + part
        )
        parent = p + part
    arm = model.selection(p + "arm")
    half = 0.5 * thickness
    thick, wide = half * np.asarray(ARM_THICK), half * np.asarray(ARM_WIDE)
    t = stations((upper, fore, hand), ARM_MARKS)
    profile(model, arm, (out, 0, 0), t, {1: (thick, thick), 2: (wide, wide)}, keep_root=True)
    return arm


def create_leg(
    model: Model,
    footprint: Selection,
    *,
    name: str,
    thigh: float,
    shin: float,
    ankle: float,
    foot_length: float,
    num_toes: int,
    toe_threshold: int,
    toe_length: float,
    thickness: float | None = None,
    step: float | None = None,
    prefix: str | None = None,
    side: str | None = None,
    max_refinements: int = 16,
) -> Selection:
    """createLeg: a leg grown down from ``footprint``, with a foot and toes pointing +z.

    1. Extrude down (-y) by ``thigh`` (hip to knee), ``shin`` (knee to ankle) and
       ``ankle`` (the ankle ring, which is the back of the foot, down to the sole).
    2. Shape the leg to front-view and side-view outlines scaled by ``thickness``
       (the thigh's width at the hip; None: the footprint's width along x).
    3. Extrude the ankle ring's front faces forward so the foot measures
       ``foot_length`` from heel to the front of its toes, and shape it: widths
       relative to the ankle ring's width, a top sloping down to the toes.
    4. `foot_model` (Algorithm 4): ``num_toes`` toes of ``toe_length``, each grown from
       at least ``toe_threshold`` faces.

    Parameters
    ----------
    model : the model holding ``footprint``
    footprint : faces at the bottom of the parent part; the leg grows from them
    name : name of the leg selection
    thigh, shin, ankle, foot_length, toe_length : lengths in metres, > 0
    num_toes, toe_threshold : ints >= 1
    thickness : thigh width at the hip in metres, or None
    step : target length of one extrusion ring (None: a few rings per segment)
    prefix : prefix of the part names (default ``name + "_"``; the human passes "left_")
    side : "left" or "right" numbers the toes from the big toe (medial) outwards;
        None numbers them along +x
    max_refinements : refinement levels allowed for the toes

    Returns
    -------
    Selection ``name`` ⊇ ``{prefix}shin`` ⊇ ``{prefix}foot`` ⊇ ``{prefix}toe_1 … _n``.

    Raises
    ------
    ParameterError
        A non-positive length, fewer than 1 toe, or a foot too short for its toes.
    ThresholdNotReachedError
        The toes did not reach ``toe_threshold`` faces within ``max_refinements``.
    """
    for label, value in (
        ("thigh", thigh),
        ("shin", shin),
        ("ankle", ankle),
        ("foot_length", foot_length),
        ("toe_length", toe_length),
    ):
        if not (math.isfinite(value) and value > 0):
            raise ParameterError(label, f"must be a positive length, got {value!r}")
    if side not in (None, "left", "right"):
        raise ParameterError("side", f"expected 'left', 'right' or None, got {side!r}")
    p = f"{name}_" if prefix is None else prefix
    shin_name, foot_name = p + "shin", p + "foot"
    down = (0.0, -1.0, 0.0)
    thigh_rings, shin_rings, ankle_rings = (
        steps_for(x, step, m) for x, m in zip((thigh, shin, 0.0), LEG_RINGS, strict=True)
    )
    cap = extrude_segment(model, footprint, (0, -thigh, 0), thigh_rings, name)
    cap = extrude_segment(model, within(model, name, cap), (0, -shin, 0), shin_rings, shin_name)
    extrude_segment(model, within(model, shin_name, cap), (0, -ankle, 0), ankle_rings, foot_name)
    leg = model.selection(name)

    lo, hi = footprint.bounding_box()
    half = 0.5 * (hi[0] - lo[0] if thickness is None else thickness)
    t = stations((thigh, shin, ankle), LEG_MARKS)
    sides, front, back = (half * np.asarray(w) for w in (LEG_SIDES, LEG_FRONT, LEG_BACK))
    profile(model, leg, down, t, {0: (sides, sides), 2: (front, back)}, keep_root=True)

    foot = model.selection(foot_name)
    lo, hi = foot.bounding_box()
    width = 0.5 * (hi[0] - lo[0]) * np.asarray(FOOT_WIDTH)
    forward = foot_length - toe_length - (hi[2] - lo[2])
    if forward <= 0:
        raise ParameterError(
            "foot_length",
            f"{foot_length:.4g} m is too short for toes of {toe_length:.4g} m "
            f"behind an ankle {hi[2] - lo[2]:.4g} m deep",
        )
    # the ankle ring's front: faces within 45° of +z, or within wider cones where a
    # limb grown from a curved footprint leaves its front ring tilted
    for min_cos in (0.7, 0.4, 0.1):
        front_faces = foot.select(z=(0.5, 1.0), facing=((0.0, 0.0, 1.0), min_cos))
        if front_faces.num_faces:
            break
    else:
        raise ParameterError("thickness", f"the ankle of {name} has no faces facing forward")
    extrude_segment(model, front_faces, (0, 0, forward), steps_for(forward, step, FOOT_RINGS))
    lo, hi = foot.bounding_box()
    top = (hi[1] - lo[1]) * np.asarray(FOOT_TOP) - 0.5 * (hi[1] - lo[1])
    heel_t = np.asarray(FOOT_T)
    profile(model, foot, (0, 0, 1), heel_t, {0: (width, width)})
    _shape_top(model, foot, heel_t, top)
    medial = None if side is None else (-1.0 if side == "left" else 1.0)
    foot_model(
        model,
        foot,
        num_toes,
        toe_threshold,
        toe_length=toe_length,
        prefix=p,
        medial=medial,
        max_refinements=max_refinements,
    )
    return leg


def _slab_counts(region: Selection, slabs: np.ndarray) -> np.ndarray:
    """(k,) faces of ``region`` whose x range lies in each of the (k, 2) ratio ``slabs`` of
    its box, with a loose tolerance: never fewer than ``region.select(x=slab)`` holds, so
    a short count proves a toe short without k selections."""
    m = region.model
    element, offsets = grouping.select_segments(m.offsets, region.face_mask())
    x = m.vertices[m.corners[element], 0]
    low, high = np.minimum.reduceat(x, offsets[:-1]), np.maximum.reduceat(x, offsets[:-1])
    lo, width = low.min(), high.max() - low.min()
    eps = 1e-3 * width
    bounds = lo + slabs * width
    inside = (low >= bounds[:, :1] - eps) & (high <= bounds[:, 1:] + eps)  # (k, faces)
    return inside.sum(axis=1)


def _shape_top(model: Model, foot: Selection, t: np.ndarray, top: np.ndarray) -> None:
    """The foot's upper outline (side view): ``top`` (n,) above its mid-height at ``t``."""
    lo, hi = foot.bounding_box()
    mid = 0.5 * (lo[1] + hi[1])
    points = np.zeros((len(t), 3))
    points[:, 2] = lo[2] + t * (hi[2] - lo[2])
    points[:, 1] = mid + top
    model.shape_to_curve(
        foot,
        BSpline(points, degree=DEGREE),
        AXIS[0],
        AXIS[1],
        vertices="proportional",
        side=AXIS[1],
        centre=mid,
        samples=SAMPLES,
        tol=TOL,
    )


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
) -> list[Selection]:
    """Algorithm 4 (FootModel): toes on the front of ``foot``, refined until each is valid.

    The toe region is the foot's front-facing faces in the bottom 40 % and front
    25 % of its box; toe ``i`` is the ``i``-th of ``num_toes`` equal slabs across
    it, shrunk by a gap of a tenth of a slab on each side so that no two toes share
    a vertex. While some toe holds fewer than ``threshold`` faces, the foot's front
    faces are flat-subdivided (√2, smoothness 0, so the surface is unchanged) and
    the selections are taken again. Each toe is then extruded +z by ``toe_length``
    and named ``{prefix}toe_{i}``, numbered from the ``medial`` side (-1: -x,
    +1: +x, None: from -x).

    Returns
    -------
    list of the named toe selections, each a child of ``foot``.
    """
    if isinstance(num_toes, bool) or not isinstance(num_toes, int) or num_toes < 1:
        raise ParameterError("num_toes", f"must be an integer >= 1, got {num_toes!r}")
    if isinstance(threshold, bool) or not isinstance(threshold, int) or threshold < 1:
        raise ParameterError("toe_threshold", f"must be an integer >= 1, got {threshold!r}")
    forward = ((0.0, 0.0, 1.0), 0.7)
    size = 1.0 / num_toes
    gap = 0.1 * size
    order = range(num_toes) if medial != 1.0 else range(num_toes - 1, -1, -1)
    slabs = np.array([(i * size + gap, (i + 1) * size - gap) for i in order])
    toe_end = foot.select(z=(0.75, 1.0), facing=forward)  # labels follow its refinement
    level = 0
    while True:
        region = foot.select(y=(0.0, 0.4), z=(0.75, 1.0), facing=forward)
        toes = []
        if region.num_faces and _slab_counts(region, slabs).min() >= threshold:
            toes = [region.select(x=tuple(slab)) for slab in slabs]
        if toes and min(toe.num_faces for toe in toes) >= threshold:
            break
        if level == max_refinements:
            raise ThresholdNotReachedError(
                f"toe_threshold: some of the {num_toes} toes hold fewer than {threshold} "
                f"faces after {max_refinements} refinements"
            )
        # the seed refines the toe region; while it is empty, the whole toe end
        model.subdivide(region if region.num_faces else toe_end, smoothness=0.0)
        level += 1
    all_toes = toes[0]
    for toe in toes[1:]:
        all_toes = all_toes | toe
    model.extrude(all_toes, (0.0, 0.0, toe_length))  # the toes share no vertex (the gaps)
    for i, toe in enumerate(toes, start=1):  # each toe's label now spans its cap and sides
        toe.select(name=f"{prefix}toe_{i}")
    return [model.selection(f"{prefix}toe_{i}") for i in range(1, num_toes + 1)]
