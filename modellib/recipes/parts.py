"""Limb procedures shared by the recipes: head, arm, leg with foot and toes (paper
Algorithm 1's createHead / createArm / createLeg and their curves; spec §5.2–5.4).

Each procedure grows a limb from a footprint selection by repeated extrusion
(``grow_*``), names its parts (each a child of the part it grows from, so
child ⊆ parent), then shapes it to its outline table (``*_curves``, see
`outlines`). A procedure depends only on its footprint and on the sizes in
its spec (`HeadSpec`, `ArmSpec`, `LegSpec`), never on the body it is attached
to, so the human, the egg-shaped human and the Luggage share them. A spec also
says how many rings each segment gets (``rings``), which the face estimates use.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import EmptySelectionError, ParameterError
from ..model import Model
from ..selection import Selection
from .blocks import grow_parts, steps_for
from .face import FaceSpec, create_face
from .foot import FOOT_RINGS, foot_curves, foot_model, grow_foot, toe_faces_bound
from .hand import FINGER_SHARE, HandSpec, create_hands, largest_pieces
from .outlines import ARM, HEAD, LEG, NECK, Mark
from .shaping import (
    convex_rings,
    flatten,
    profile,
    round_sections,
    square_diamond,
    stations,
)

# Fewest extrusion rings per segment, so every outline has rings to act on.
HEAD_RINGS = (2, 4)  # neck, head
ARM_RINGS = (2, 2, 3)  # upper arm, forearm, hand
LEG_RINGS = (3, 3, 1)  # thigh, shin, ankle (always one ring)
SIDES = ("left", "right")
# Every limb first grows a short band from its parent (at most a quarter of its first
# segment): a ring near the root at every level of detail, so the joint (crotch,
# armpit, neck base) is shaped and smoothed alike from coarse to fine, and the
# cross-section's flare from the parent's section to the ellipse has one length.
ROOT_BAND = 0.025  # metres
MIN_RING = 0.002  # metres: stations closer than this share a ring
SPLIT_SLACK = 0.3  # a gap between stations splits into rings once 1.3 steps long
# The band above the ankle ring runs from the rounded shin to the ankle's box section,
# whose corners stand at most (1 - √½) of its half-diagonal outside the ellipse: the
# band is long enough that they rise at most ANKLE_SLOPE of its length (a big ankle's
# rose 0.7 over the root band's length, a ledge that folded against the heel's top
# once smoothed)
ANKLE_SLOPE = 0.5
DOWN = (0.0, -1.0, 0.0)
UP = (0.0, 1.0, 0.0)


@dataclass(frozen=True)
class HeadSpec:
    """Sizes of a neck and head in metres (createHead)."""

    neck_length: float
    neck_width: float
    head_height: float
    head_width: float
    head_depth: float

    def ring_lengths(self, step: float | None) -> list[np.ndarray]:
        """The neck's and the head's rings (`ring_lengths`) for rings of about ``step``."""
        lengths = (self.neck_length, self.head_height)
        return ring_lengths(lengths, NECK.stations + HEAD.stations, step, HEAD_RINGS)

    def rings(self, step: float | None) -> tuple[int, ...]:
        """Extrusion rings of the neck and the head for rings of about ``step``."""
        return tuple(map(len, self.ring_lengths(step)))


@dataclass(frozen=True)
class ArmSpec:
    """Sizes of an arm in metres (createArm): segment lengths and the shoulder's thickness.

    ``hand`` runs from the wrist to the tip of the middle finger; the arm's last
    segment is the palm, and ``fingers`` of ``hand`` is the middle finger
    (`hand.create_hands` grows the fingers on the palm).
    """

    upper: float
    fore: float
    hand: float
    thickness: float
    fingers: float = FINGER_SHARE

    @property
    def palm(self) -> float:
        """Length of the palm, wrist to knuckles."""
        return self.hand * (1.0 - self.fingers)

    @property
    def lengths(self) -> tuple[float, float, float]:
        return (self.upper, self.fore, self.palm)

    def ring_lengths(self, step: float | None) -> list[np.ndarray]:
        """The upper arm's, forearm's and hand's rings (`ring_lengths`); the shoulder's
        flare to the deltoid is one ring at every level, like the root band, when it
        ends before the band (an upper arm under 5 `ROOT_BAND`): in rings of a step, the
        first, a few millimetres out at fine levels, took most of the flare and lay
        along the parent's side (an egg's, bulging out below the footprint: 40-100
        pairs at levels 10-11)."""
        return ring_lengths(self.lengths, ARM.stations, step, ARM_RINGS, band=self.deltoid[0])

    @property
    def deltoid(self) -> tuple[float, float]:
        """The deltoid's distance from the root and its half-thickness in metres (`ARM`)."""
        i = ARM.names.index("deltoid")
        return ARM.stations[i][1] * self.upper, 0.5 * ARM.sides[i] * self.thickness

    def rings(self, step: float | None) -> tuple[int, ...]:
        """Extrusion rings of the upper arm, forearm and hand."""
        return tuple(map(len, self.ring_lengths(step)))


@dataclass(frozen=True)
class LegSpec:
    """A leg with its foot and toes (createLeg, Algorithm 4).

    Attributes
    ----------
    thigh, shin, ankle : metres from hip to knee, knee to ankle, and the ankle ring
        (the back of the foot) down to the sole
    foot_length, toe_length : metres from the heel to the toe tips, and of the toes
    num_toes, toe_threshold : toes per foot, and the faces each grows from
    thickness : the thigh's width at the hip in metres (None: the footprint's width)

    Raises `ParameterError` for a length that is not finite and positive.
    """

    thigh: float
    shin: float
    ankle: float
    foot_length: float
    toe_length: float
    num_toes: int
    toe_threshold: int
    thickness: float | None = None

    def __post_init__(self) -> None:
        for name in ("thigh", "shin", "ankle", "foot_length", "toe_length"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ParameterError(name, f"must be a positive length, got {value!r}")

    def ring_lengths(self, step: float | None, width: float | None = None) -> list[np.ndarray]:
        """The thigh's, shin's and ankle's rings (`ring_lengths`; the ankle has one) under
        a footprint ``width`` wide, for a leg of no `thickness` (neither: the shortest
        band above the ankle, so no fewer rings than any width gives)."""
        # a band above the ankle too: the ankle's ring keeps the footprint's section
        # (the foot grows from its front), the shin is round down to the band
        band = self.ankle_band(width if self.thickness is None else self.thickness)
        marks = (*LEG.stations, (1, 1 - band / self.shin))
        rings = ring_lengths((self.thigh, self.shin), marks, step, LEG_RINGS[:2], band)
        return [*rings, np.array([self.ankle])]

    def ankle_band(self, width: float | None) -> float:
        """Length of the shin's band above the ankle ring for a thigh ``width`` wide:
        the root band's (`root_band`), longer when the ankle's box corners would rise
        more than `ANKLE_SLOPE` over it, at most a quarter of the shin."""
        if width is None:
            return root_band(self.shin)
        half = 0.5 * width * math.hypot(LEG.sides[-2], max(LEG.front[-2], LEG.back[-2]))
        corner = (1 - math.sqrt(0.5)) * half
        return min(max(ROOT_BAND, corner / ANKLE_SLOPE), 0.25 * self.shin)

    def rings(self, step: float | None) -> tuple[int, ...]:
        """Extrusion rings of the thigh, the shin and the ankle (always one)."""
        return tuple(map(len, self.ring_lengths(step)))

    def faces(self, ring: int, front: int, step: float | None) -> int:
        """Upper estimate of the faces `create_leg` adds to a footprint whose rings add
        ``ring`` faces, with at most ``front`` faces across the ankle's front (and at
        most ``ring`` - 1: the heel grows from the ring's faces facing backwards,
        `grow_foot` raises when there are none)."""
        front = min(front, ring - 1)
        foot = (2 * front + 2) * steps_for(self.foot_length, step, FOOT_RINGS)
        toes = toe_faces_bound(self.num_toes, self.toe_threshold, front)
        return ring * sum(self.rings(step)) + foot + toes


def ankle_depth(thickness: float) -> float:
    """Depth of the ankle ring at the sole for a leg of hip width ``thickness``."""
    return (LEG.front[-1] + LEG.back[-1]) * thickness / 2


def off(part: Selection, other: Selection) -> Selection:
    """``part``'s faces that share no vertex with ``other``'s."""
    model = part.model
    near = np.zeros(model.num_vertices, dtype=bool)
    near[model.corners[np.repeat(other.face_mask(), model.face_sizes)]] = True
    touching = np.logical_or.reduceat(near[model.corners], model.offsets[:-1])
    return part.where(~touching)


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
    growth: float = 2.0,
    connected: bool = False,
) -> Selection:
    """``parent.select(x, y, z)``, its ratio slabs widened ``growth`` times (by 0.01 at
    least) until it holds ``min_faces``; a small ``growth`` holds not many more. With
    ``connected``, its largest edge-connected piece (`hand.largest_pieces`) must hold
    them and is returned: a thin slab of diagonal cells (√2 at odd levels) holds a row
    of faces touching only at their corners, which would grow into prisms meeting
    along an edge.

    Slabs touching 0 or 1 grow away from that end, others about their middle; used
    where a thin slab (the seed's 1 %) may miss the faces of a curved base shape.
    Raises `EmptySelectionError` when the slabs reach ``max_width`` first.
    """
    ratios = {"x": x, "y": y, "z": z}
    while True:
        sel = parent.select(**ratios, facing=facing)
        if connected and sel.num_faces:
            piece = parent.where(largest_pieces(parent.model, [sel])[0])
            sel.release()
            sel = piece
        if sel.num_faces >= min_faces:
            return sel
        sel.release()
        widths = [hi - lo for lo, hi in (r for r in ratios.values() if r is not None)]
        if not widths or min(widths) >= max_width:
            raise EmptySelectionError(
                f"min_faces: fewer than {min_faces} faces even in slabs {ratios}"
            )
        ratios = {k: None if r is None else _widen(r, growth) for k, r in ratios.items()}


def grid_patch(
    parent: Selection, point: Sequence[float], min_faces: int, width: float = 0.0
) -> Selection:
    """``parent``'s faces within k vertex rings of its vertex nearest ``point`` (3,) in x
    and z, for the least k at which they hold ``min_faces`` and span ``width`` metres in x.

    On a quad grid that is a square of 2k × 2k cells bounded by grid lines at every
    level of detail: a box of ratios cuts the grid that odd √2 levels turn by 45° into
    a saw-tooth, and a saw-toothed root ring pleats its limb once rounded.
    Raises `EmptySelectionError` when the rings take in all of ``parent`` first.
    """
    model = parent.model
    inside = parent.face_mask()
    ids = parent.vertex_indices()
    gap = model.vertices[ids][:, [0, 2]] - np.asarray(point, dtype=np.float64)[[0, 2]]
    near = np.zeros(model.num_vertices, dtype=bool)
    near[ids[np.argmin(np.einsum("ij,ij->i", gap, gap))]] = True
    count = 0
    while True:
        touching = inside & np.logical_or.reduceat(near[model.corners], model.offsets[:-1])
        near[model.corners[np.repeat(touching, model.face_sizes)]] = True
        held = int(np.count_nonzero(touching))
        if held >= min_faces and np.ptp(model.vertices[near, 0]) >= width:
            return parent.where(touching)
        if held == count:
            raise EmptySelectionError(f"min_faces: fewer than {min_faces} faces in {parent}")
        count = held


def _widen(r: tuple[float, float], growth: float) -> tuple[float, float]:
    lo, hi = r
    grow = max((hi - lo) * (growth - 1), 0.01)
    if hi >= 1.0:
        return (max(0.0, lo - grow), 1.0)
    if lo <= 0.0:
        return (0.0, min(1.0, hi + grow))
    return (max(0.0, lo - grow / 2), min(1.0, hi + grow / 2))


def root_band(length: float) -> float:
    """Length of a limb's root band for a first segment of ``length`` metres."""
    return min(ROOT_BAND, 0.25 * length)


def ring_lengths(
    lengths: Sequence[float],
    marks: Sequence[Mark],
    step: float | None,
    minima: Sequence[int],
    band: float | None = None,
) -> list[np.ndarray]:
    """Lengths of the extrusion rings of a limb's segments, (r_i,) per segment.

    The rings break at every outline station (``marks``) and at the root band, so
    each landmark (knee, calf, elbow, deltoid, ...) is sampled by a ring at every
    level of detail; between breaks, rings of about ``step`` (None: one per interval).
    Segment i gets at least ``minima[i]`` rings; a gap ``band`` long is one ring too.
    """
    out = []
    for i, length in enumerate(lengths):
        cuts = [0.0, length, *(f * length for k, f in marks if k == i and 0 < f < 1)]
        if i == 0:
            cuts.append(root_band(length))
        cuts = np.sort(cuts)
        cuts = cuts[np.concatenate([[True], np.diff(cuts) > MIN_RING])]  # no sliver rings
        cuts[-1] = length
        gaps = np.diff(cuts)
        longest = length / minima[i]
        reach = longest if step is None else min(step, longest)
        rings = np.maximum(1, np.ceil(gaps / reach - SPLIT_SLACK)).astype(int)
        # a band (the root's, the ankle's: `root_band` of its segment) is one ring at every
        # level of detail; other short gaps keep their rings (a small hand's palm its three)
        bands = [root_band(length)] if band is None else [root_band(length), band]
        rings[np.isclose(gaps[:, None], bands, rtol=1e-9, atol=0.0).any(axis=1)] = 1
        out.append(np.repeat(gaps / rings, rings))
    return out


def grow_limb(
    model: Model,
    footprint: Selection,
    axis: tuple[float, float, float],
    names: Sequence[str],
    rings: Sequence[np.ndarray],
    *,
    flat_root: bool = True,
) -> Selection:
    """Segments named ``names`` extruded along ``axis`` in rings of ``rings`` (metres),
    each segment a child of the one before; returns the first segment. With
    ``flat_root`` the first ring is flattened across the axis (`flatten`): on a
    footprint that leans (a sloping shoulder on a coarse torso, an egg's curved side)
    every later ring is then at one station of the outline, which would otherwise fold
    a ring whose ends lie at different stations. The footprint's inside goes along, so
    the limb's end (a hand's knuckles, a sole) is flat too."""
    direction = np.asarray(axis, dtype=np.float64)
    cap, parent = footprint, None
    for name, lengths in zip(names, rings, strict=True):
        region = cap if parent is None else within(model, parent, cap)
        cap = model.extrude(region, direction * lengths[0], label=name)
        if parent is None and flat_root:
            flatten(model, cap, direction)
        for length in lengths[1:]:
            cap = model.extrude(cap, direction * length)
        parent = name
    return model.selection(names[0])


# ---- createHead ------------------------------------------------------------------------


def grow_head(
    model: Model, footprint: Selection, head: HeadSpec, *, step: float | None, name: str, neck: str
) -> Selection:
    """A neck (named ``neck``) and a head (``name``, its child) extruded up from ``footprint``,
    with rings at the outlines' stations; the neck and head are rounded (`round_sections`)."""
    # not flattened: the neck's root barely leans, and flat, the head's sections came out
    # squarer (1.503 at 6 torso cells, test_human_shape allows 1.5)
    limb = grow_limb(model, footprint, UP, (neck, name), head.ring_lengths(step), flat_root=False)
    round_sections(model, limb, limb, UP, blend=head.ring_lengths(step)[0][0])
    return limb


def head_curves(model: Model, neck: Selection, head: HeadSpec) -> None:
    """headCurves: shape the neck and head to the `NECK` and `HEAD` outlines."""
    neck_half = 0.5 * head.neck_width
    parts = (
        NECK.scaled(neck_half, neck_half),
        HEAD.scaled(0.5 * head.head_width, 0.5 * head.head_depth),
    )
    sides, front, back = (np.concatenate(pair) for pair in zip(*parts, strict=True))
    t = stations((head.neck_length, head.head_height), NECK.stations + HEAD.stations)
    profile(model, neck, UP, t, {0: (sides, sides), 2: (front, back)}, keep_root=True)


def create_head(
    model: Model,
    footprint: Selection,
    head: HeadSpec,
    *,
    step: float | None = None,
    name: str = "head",
    neck_name: str = "neck",
) -> Selection:
    """createHead: a neck and a head grown up from ``footprint``, then shaped.

    The neck rises in one ring per ``step`` (at least 2), the head in at least 5.

    Returns
    -------
    Selection named ``name`` (a child of ``neck_name``, which is a child of the
    footprint's named ancestor).
    """
    neck = grow_head(model, footprint, head, step=step, name=name, neck=neck_name)
    head_curves(model, neck, head)
    create_face(model, model.selection(name), FaceSpec(head.head_height))
    return model.selection(name)


# ---- createArm -------------------------------------------------------------------------


def grow_arm(
    model: Model, footprint: Selection, arm: ArmSpec, out: float, *, step: float | None, prefix: str
) -> Selection:
    """Upper arm, forearm and hand extruded along ``out`` · x, each a child of the last,
    with rings at the outline's stations and a convex section (`convex_rings`); the upper
    arm and forearm are rounded."""
    names = tuple(prefix + part for part in ("arm", "forearm", "hand"))
    limb = grow_limb(model, footprint, (out, 0.0, 0.0), names, arm.ring_lengths(step))
    convex_rings(model, limb, (out, 0.0, 0.0))
    upper = limb - model.selection(prefix + "hand")
    round_sections(model, upper, limb, (out, 0.0, 0.0), blend=root_band(arm.upper))
    upper.release()
    return limb


def arm_curves(model: Model, limb: Selection, arm: ArmSpec, out: float) -> None:
    """armCurves: shape the arm to the `ARM` outline (deltoid, elbow, wrist, flat hand)."""
    half = 0.5 * arm.thickness
    thick, wide, _ = ARM.scaled(half, half)
    t = stations(arm.lengths, ARM.stations)
    outline = {1: (thick, thick), 2: (wide, wide)}
    profile(model, limb, (out, 0, 0), t, outline, keep_root=True)


def create_arm(
    model: Model,
    footprint: Selection,
    side: str,
    arm: ArmSpec,
    *,
    step: float | None = None,
    prefix: str | None = None,
) -> Selection:
    """createArm: an arm in T-pose grown sideways from ``footprint``, then shaped.

    The arm grows along +x for ``side="left"`` (the model's left) and -x for
    ``"right"``.

    Returns
    -------
    Selection named ``{prefix}arm`` ⊇ ``{prefix}forearm`` ⊇ ``{prefix}hand``;
    ``prefix`` defaults to ``side + "_"``.
    """
    if side not in SIDES:
        raise ParameterError("side", f"expected 'left' or 'right', got {side!r}")
    out = 1.0 if side == "left" else -1.0
    p = f"{side}_" if prefix is None else prefix
    limb = grow_arm(model, footprint, arm, out, step=step, prefix=p)
    arm_curves(model, limb, arm, out)
    create_hands(model, {side: model.selection(p + "hand")}, HandSpec.of(arm), prefixes={side: p})
    return limb


# ---- createLeg -------------------------------------------------------------------------


def grow_leg(
    model: Model, footprint: Selection, leg: LegSpec, *, step: float | None, name: str, prefix: str
) -> Selection:
    """Thigh (named ``name``), shin and ankle ring (``{prefix}foot``) extruded down, with
    rings at the outline's stations; the thigh and shin are rounded, and an ankle ring
    of a diamond's section (`square_diamond`) squared."""
    names = (name, prefix + "shin", prefix + "foot")
    lo, hi = footprint.bounding_box()
    rings = leg.ring_lengths(step, hi[0] - lo[0])
    limb = grow_limb(model, footprint, DOWN, names, rings)
    foot = model.selection(names[2])
    above_ankle = limb - foot
    blend = rings[0][0]  # the root band's ring
    round_sections(model, off(above_ankle, foot), limb, DOWN, blend=blend)
    square_diamond(model, foot, DOWN)
    return limb


def leg_curves(model: Model, limb: Selection, footprint: Selection, leg: LegSpec) -> None:
    """legCurves: shape the leg to the `LEG` outline, scaled by the thigh's width."""
    lo, hi = footprint.bounding_box()
    half = 0.5 * (hi[0] - lo[0] if leg.thickness is None else leg.thickness)
    sides, front, back = LEG.scaled(half, half)
    t = stations((leg.thigh, leg.shin, leg.ankle), LEG.stations)
    profile(model, limb, DOWN, t, {0: (sides, sides), 2: (front, back)}, keep_root=True)


def create_leg(
    model: Model,
    footprint: Selection,
    leg: LegSpec,
    *,
    name: str,
    step: float | None = None,
    prefix: str | None = None,
    side: str | None = None,
    max_refinements: int = 16,
) -> Selection:
    """createLeg: a leg grown down from ``footprint``, with a foot and toes pointing +z.

    1. `grow_leg` and `leg_curves`: thigh, shin and ankle ring, shaped.
    2. `grow_foot` and `foot_curves`: the ankle ring's front grows forward to the
       foot's length, shaped.
    3. `foot_model` (Algorithm 4): the toes.

    Parameters
    ----------
    model : the model holding ``footprint``
    footprint : faces at the bottom of the parent part; the leg grows from them
    leg : the sizes
    name : name of the leg selection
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
        Fewer than 1 toe, or a foot too short for its toes.
    ThresholdNotReachedError
        The toes did not reach ``toe_threshold`` faces within ``max_refinements``.
    """
    if side not in (None, *SIDES):
        raise ParameterError("side", f"expected 'left', 'right' or None, got {side!r}")
    p = f"{name}_" if prefix is None else prefix
    limb = grow_leg(model, footprint, leg, step=step, name=name, prefix=p)
    leg_curves(model, limb, footprint, leg)
    foot = model.selection(p + "foot")
    grow_foot(
        model, foot, leg.foot_length, leg.toe_length, num_toes=leg.num_toes, step=step, leg=name
    )
    ball_ring = foot_curves(model, foot)
    medial = None if side is None else (-1.0 if side == "left" else 1.0)
    foot_model(
        model,
        foot,
        leg.num_toes,
        leg.toe_threshold,
        toe_length=leg.toe_length,
        prefix=p,
        medial=medial,
        max_refinements=max_refinements,
        ball_ring=ball_ring,
    )
    return limb


def create_limbs(
    model: Model,
    arms: Mapping[str, Selection],
    legs: Mapping[str, Selection],
    arm: ArmSpec,
    leg: LegSpec,
    *,
    step: float | None,
) -> list[tuple[Selection, Model, np.ndarray]]:
    """createArm and createLeg on a figure's left footprints (``arms``, ``legs``: side ->
    footprint, mirror images across x = 0), each on its footprint's patch, and their
    mirror images on the right (`blocks.grow_parts`): the grafts for `blocks.graft`.
    """

    def one_arm(patch: Model, root: Selection, prefix: str) -> None:
        create_arm(patch, root, prefix[:-1], arm, step=step)

    def one_leg(patch: Model, root: Selection, prefix: str) -> None:
        side = prefix[:-1]
        create_leg(patch, root, leg, name=prefix + "leg", prefix=prefix, side=side, step=step)

    return [
        graft
        for footprints, grow in ((arms, one_arm), (legs, one_leg))
        for graft in grow_parts(
            model, [(f"{side}_", footprints[side], side == "right") for side in SIDES], grow
        )
    ]
