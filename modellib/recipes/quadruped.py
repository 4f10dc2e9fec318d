"""A four-legged animal: the donkey of the paper's Fig. 2, from the human's own parts.

A torso block is laid out with cells under each leg, under the neck and at the
tail's root, and shaped to a barrel by the curve tool. Four legs with hooves
(one toe each by default) grow from its base by the very leg procedure the
human uses (`parts.create_leg`). The neck and the head rise straight from the
front of its back and are shaped to their outline tables while they stand
upright; the neck is then leaned forward by its angle (a shear, which is what
extruding along a slanted vector does, applied after the shaping so the
outlines could work on an upright limb) and the head rides on it unsheared.
Ears grow from the head's top and splay outwards; a tail hangs from the rump.
The legs grow last, each on its own patch, grafted back (as the Luggage's).

The animal faces +z (its feet point forward, as the human's do) and its left
is +x; it stands on y = 0, centred on x = 0 and z = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..curves import Bezier, BSpline
from ..model import Model
from ..selection import Selection
from . import fields
from .blocks import (
    FOOTPRINT_Y,
    breakpoints,
    extrude_segment,
    graft,
    grow_parts,
    ring_faces,
    smooth,
    snapped_ratios,
    stand,
)
from .outlines import Outline
from .parts import LegSpec, ankle_depth, create_leg, within
from .registry import RecipeParams, describe, param, register
from .shaping import AXIS, profile, shape_side, stations

UP, DOWN, FORWARD = (0.0, 1.0, 0.0), (0.0, -1.0, 0.0), (0.0, 0.0, 1.0)
BODY_ROWS = 4  # cells along the torso's height; the tail grows from the top row
LEG_INSET = 0.05  # of the torso's width (x) and length (z): the legs' distance from its sides
LEG_SIDE = 0.3  # of the torso's width: the side of a leg's square footprint (at most ...)
LEG_SIDE_OF_LENGTH = 0.2  # ... this fraction of its length)
SLIVER = 1 / 16  # of the leg side: a neck cut this near a leg's moves onto it (no sliver cells)
LEG_SPLIT = (0.5, 0.42, 0.08)  # thigh, shin, hoof (ankle ring): fractions of the leg length
HOOF = (0.2, 0.15)  # toe length and the foot's reach before it, as fractions of the leg side
TOE_THRESHOLD = 2  # faces each toe (the hoof's front) grows from
NECK_WIDTH = 0.45  # of the torso's width: the neck's base, three columns of cells
NECK_DEPTH = 0.65  # of the torso's height: the neck's thickness across its slant at the base
NECK_BASE_MOST = 0.4  # of the torso's length: the longest the neck's base may reach back
NECK_RINGS, HEAD_RINGS, MUZZLE_RINGS, EAR_RINGS = 3, 3, 3, 3
HEAD_HEIGHT = 0.55  # of head_size: the cranium's height
MUZZLE_LENGTH = 0.6  # of head_size: the muzzle, from the cranium's front to the nose
MUZZLE_DROOP = 50.0  # degrees the muzzle points down from the horizontal
EAR_WIDTH = 0.4  # of ear_length: an ear's width where it is widest
EAR_SPLAY = 25.0  # degrees each ear leans outwards from the vertical
# the torso's curves: Bézier control points as fractions of its half-extents (see body_curves)
FLANKS = (0.78, 1.22, 0.78)  # front view: x across the height, round flanks
BACK_LINE = (0.86, 1.14, 0.86)  # front view: the back, across the width
# the belly (polylines): at the torso's side, the legs' outer and inner edges, the middle
BELLY_ACROSS = (0.8, 1.0, 1.0, 1.1, 1.0, 1.0, 0.8)  # front view, across the width
BELLY_ALONG = (0.85, 1.0, 1.0, 1.12, 1.0, 1.0, 0.85)  # side view, from the rump to the chest
BELLY_SLOPE = 0.5  # the belly's middle falls from the legs' edges at most this steeply
CHEST = (0.8, 1.2, 0.8)  # side view: the chest, from the belly (first) up to the back
RUMP = (0.8, 1.03, 1.0)  # side view: the rump falls away below the tail
WAIST = (0.86, 1.14, 0.86)  # top view: from the rump to the chest
TAIL_ROOT = (0.3, 2)  # the tail's root: length (× the torso's height) and rings, along -z
TAIL_RINGS = 4  # rings of the hanging tail
TAIL_FLOOR = 0.2  # the tail hangs at most down to this fraction of its root's height
TAIL_LEAN = 12.0  # degrees the hanging tail leans back from the vertical

# fmt: off
NECK = Outline(  # the upright neck; reference: half its base's width (x) and depth (z)
    names=("withers", "mid-neck", "throat"),
    stations=((0, 0.0), (0, 0.5), (1, 0.0)),
    sides=(1.0, 0.9, 0.8),
    front=(1.0, 0.9, 0.78),
    back=(1.0, 0.9, 0.78),
)
HEAD = Outline(  # the cranium (its front is the throat's, see grow_neck); reference: head_size
    names=("cheeks", "poll"),
    stations=((1, 0.5), (1, 1.0)),
    sides=(0.2, 0.18),
    front=(0.0, 0.0),
    back=(0.25, 0.2),
)
MUZZLE = Outline(  # along +z; reference: half the cranium front's width (x) and height (y):
    names=("root", "nose bridge", "nose"),  # here "front" is the top (+y), "back" the chin
    stations=((0, 0.0), (0, 0.45), (0, 1.0)),
    sides=(1.0, 0.88, 0.75),
    front=(1.0, 0.88, 0.72),
    back=(1.0, 0.85, 0.7),
)
EAR = Outline(  # reference: half the ear's width, EAR_WIDTH × ear_length / 2
    names=("root", "widest", "upper ear", "tip"),
    stations=((0, 0.0), (0, 0.35), (0, 0.7), (0, 1.0)),
    sides=(1.0, 1.0, 0.85, 0.35),
    front=(1.0, 0.6, 0.5, 0.3),
    back=(1.0, 0.6, 0.5, 0.3),
)
TAIL = Outline(  # the hanging tail; reference: half the root's width (x and z alike)
    names=("dock", "tail", "switch", "tip"),
    stations=((0, 0.0), (0, 0.4), (0, 0.85), (0, 1.0)),
    sides=(0.8, 0.45, 0.8, 0.35),
    front=(0.8, 0.45, 0.8, 0.35),
    back=(0.8, 0.45, 0.8, 0.35),
)
# fmt: on


class QuadrupedParams(RecipeParams):
    """Parameters of the quadruped (a donkey by default)."""

    body_length: float = fields.metres(1.2, 0.6, 2.0, "Torso length, chest to rump (z)")
    body_height: float = fields.metres(0.5, 0.25, 0.9, "Torso height, belly to back")
    body_width: float = fields.metres(0.4, 0.2, 0.8, "Torso width (x)")
    leg_length: float = fields.metres(0.65, 0.25, 1.2, "Leg length, torso to floor")
    neck_length: float = fields.metres(0.5, 0.15, 1.0, "Neck length along its slant")
    neck_angle: float = param(
        45.0, ge=30.0, le=90.0, description="Neck rise above the horizontal", unit="°", step=1.0
    )
    head_size: float = fields.metres(0.5, 0.2, 0.8, "Head size, poll to muzzle")
    ear_length: float = fields.metres(0.22, 0.05, 0.4, "Ear length")
    tail_length: float = fields.metres(
        0.45, 0.1, 0.8, "Tail length (it hangs no lower than a fifth of its root's height)"
    )
    num_toes: int = fields.num_toes(1)
    smooth_levels: int = fields.smooth_levels(2, most=3)

    def estimate_faces(self) -> int:
        """Upper estimate of the face count: the torso is laid out (nothing is grown);
        every extrusion ring adds its footprint's boundary faces (`ring_faces`; an ear's
        footprint is part of the neck's and has no more, the hanging tail grows from one
        face, four per ring), each leg adds `LegSpec.faces`, and each smoothing level at
        most doubles the count."""
        model, feet = layout(self)
        neck = ring_faces(feet.neck) * (NECK_RINGS + HEAD_RINGS + MUZZLE_RINGS)
        ears = 2 * ring_faces(feet.neck) * EAR_RINGS
        tail = ring_faces(feet.tail) * TAIL_ROOT[1] + 4 * TAIL_RINGS
        leg = leg_spec(self)
        legs = sum(leg.faces(ring, ring, None) for ring in map(ring_faces, feet.legs.values()))
        return (model.num_faces + neck + ears + tail + legs) * 2**self.smooth_levels


def leg_side(p: QuadrupedParams) -> float:
    """Side of each leg's square footprint (m)."""
    return min(LEG_SIDE * p.body_width, LEG_SIDE_OF_LENGTH * p.body_length)


def leg_span(p: QuadrupedParams) -> tuple[tuple[float, float], tuple[float, float]]:
    """Where the legs' footprints lie on the torso block: ``((inner, outer) |x| from its
    centre line, (near, far) z from its nearer end)`` in metres."""
    side = leg_side(p)
    x_out, z_in = p.body_width / 2 - LEG_INSET * p.body_width, LEG_INSET * p.body_length
    return (x_out - side, x_out), (z_in, z_in + side)


def neck_base(p: QuadrupedParams) -> float:
    """How far the neck's base reaches back from the torso's front (m): deep enough for a
    neck `NECK_DEPTH` of the torso's height thick across its slant."""
    slant = math.sin(math.radians(p.neck_angle))
    return min(NECK_DEPTH * p.body_height / slant, NECK_BASE_MOST * p.body_length)


def leg_spec(p: QuadrupedParams) -> LegSpec:
    """The human's leg in a donkey's proportions: `LEG_SPLIT` of the leg length, a foot
    that barely reaches past the ankle (a hoof) and ``num_toes`` short toes."""
    side = leg_side(p)
    thigh, shin, hoof = (f * p.leg_length for f in LEG_SPLIT)
    toe, reach = (f * side for f in HOOF)
    return LegSpec(
        thigh=thigh,
        shin=shin,
        ankle=hoof,
        foot_length=ankle_depth(side) + toe + reach,
        toe_length=toe,
        num_toes=p.num_toes,
        toe_threshold=TOE_THRESHOLD,
        thickness=side,
    )


@dataclass(frozen=True)
class Footprints:
    """Where the limbs grow from on the bare torso block."""

    legs: dict[str, Selection]  # leg name -> a 2 × 2-cell square on the base
    neck: Selection  # the front of the back, cut in thirds across and in quarters along
    ears: list[Selection]  # the neck's outer thirds, back quarter (left, right): extrusion
    # moves these faces up to the head's top, where the ears grow from them (the side
    # walls it makes inherit the label too, so an ear takes its faces on that top)
    tail: Selection  # the middle third's width, at the top of the rump


def layout(p: QuadrupedParams) -> tuple[Model, Footprints]:
    """The torso block (x: width, y: height, z: length, front at +z) and its footprints.

    The breakpoints put two columns and two rows of cells under each leg, cut the
    neck's base in thirds across (the middle one's width is also the tail's) and
    in quarters along, and give the height `BODY_ROWS` rows; a neck cut within
    `SLIVER` of the leg side of a leg's moves onto it (`snap`). The block stands at
    the leg length above the floor, the neck's base reaching back from its front.
    """
    w, h, length = p.body_width, p.body_height, p.body_length
    (x_in, x_out), (z_in, z_out) = leg_span(p)
    legs_x = [s * x for s in (-1, 1) for x in (x_in, (x_in + x_out) / 2, x_out)]
    least = SLIVER * leg_side(p)
    neck_x = snap([f * NECK_WIDTH * w for f in (1 / 6, 1 / 2)], legs_x, least)
    xs = breakpoints(-w / 2, w / 2, *legs_x, *neck_x, *-neck_x)
    back_legs = [z_in, (z_in + z_out) / 2, z_out]
    front_legs = [length - z for z in back_legs]
    base = neck_base(p)
    neck_z = snap([length - f * base for f in (1.0, 0.75, 0.5)], front_legs, least)
    zs = breakpoints(0.0, length, *back_legs, *front_legs, *neck_z)
    ys = p.leg_length + h * np.arange(BODY_ROWS + 1) / BODY_ROWS
    model = Model.block(xs, ys, zs)
    torso = model.select(name="torso")
    cells = snapped_ratios
    legs = {}
    for end, (z0, z1) in (("front", front_legs[::-2]), ("back", back_legs[::2])):
        for sign, flank in ((1, "left"), (-1, "right")):
            x0, x1 = sorted((sign * x_in, sign * x_out))
            legs[f"leg_{end}_{flank}"] = torso.select(
                x=cells(xs, x0, x1), y=FOOTPRINT_Y, z=cells(zs, z0, z1)
            )
    half_neck = NECK_WIDTH * w / 2
    neck = torso.select(
        x=cells(xs, -half_neck, half_neck), y=(0.99, 1.0), z=cells(zs, length - base, length)
    )
    tail = torso.select(
        x=cells(xs, -half_neck / 3, half_neck / 3), y=(1 - 1 / BODY_ROWS, 1.0), z=(0.0, 0.01)
    )
    third = (neck_x[1] - neck_x[0]) / (2 * neck_x[1])  # the neck's outer thirds, back quarter
    quarter = (neck_z[1] - neck_z[0]) / (length - neck_z[0])
    ears = [neck.select(x=x, z=(0.0, quarter)) for x in ((1 - third, 1.0), (0.0, third))]
    return model, Footprints(legs, neck, ears, tail)


def snap(cuts: list[float], onto: list[float], least: float) -> np.ndarray:
    """``cuts`` (n,), each moved onto the nearest of ``onto`` if nearer than ``least``:
    a cut just beside a leg's edge made a sliver of cells there that folded once smoothed."""
    cuts, onto = np.asarray(cuts), np.asarray(onto)
    near = onto[np.abs(cuts[:, None] - onto).argmin(axis=1)]
    return np.where(np.abs(near - cuts) < least, near, cuts)


def body_curves(model: Model, torso: Selection, p: QuadrupedParams) -> None:
    """Shape the block to a barrel (Algorithm 3's curves, from three views).

    The belly first, while the grid is the layout's: it hangs lower between the legs
    (front and side views) and rises at the torso's edges, but not under a leg, so
    that every leg's footprint stays flat and its hoof on the floor. Then the flanks
    and the back round across (front view), the chest rounds and the rump falls
    away below the tail's root, so the hanging tail clears it (side view), and the
    waist narrows to the chest and the rump (top view); these move no footprint
    off its plane. Each curve's reach is a fraction of the torso's current extent
    on its side, so it is the factor the proportional rule scales by; the belly's
    middle hangs at most `BELLY_SLOPE` of its run from the legs' edges below them (a
    tall narrow torso's belly, a fraction of its height, fell so steeply beside the
    legs that their thighs, rounded wider than their footprints, cut into it).
    """
    w, length = p.body_width, p.body_length
    (x_in, x_out), (z_in, z_out) = leg_span(p)
    lo, hi = torso.bounding_box()
    c = (lo + hi) / 2
    x, y, z = 0, 1, 2

    def curve(across: int, along: int, sign: float, at: np.ndarray, reach) -> None:
        """Shape side ``sign`` of axis ``along`` to a curve over axis ``across``: a
        polyline through ``reach`` at ``at`` (3 points: a Bézier over the whole box)."""
        lo, hi = torso.bounding_box()
        extent = (hi if sign > 0 else lo)[along] - c[along]
        points = np.zeros((len(at), 3))
        points[:, across] = at
        points[:, along] = c[along] + extent * np.asarray(reach)
        line = Bezier(points) if len(at) == 3 else BSpline(points, degree=1)
        projection = AXIS[3 - across - along]
        shape_side(
            model, torso, line, projection, AXIS[along], side=sign * AXIS[along],
            centre=float(c[along]),
        )  # fmt: skip

    def ends(axis: int) -> np.ndarray:
        """The torso's current ends and middle along ``axis``."""
        lo, hi = torso.bounding_box()
        return np.array([lo[axis], c[axis], hi[axis]])

    def belly(reach: tuple[float, ...], run: float) -> np.ndarray:
        """The belly's ``reach`` with its middle at most `BELLY_SLOPE` × ``run`` below
        the legs' footprints (reach 1)."""
        drop = BELLY_SLOPE * run / (c[y] - torso.bounding_box()[0][y])
        reach = np.array(reach)
        reach[len(reach) // 2] = min(reach[len(reach) // 2], 1.0 + drop)
        return reach

    across = np.array([-w / 2, -x_out, -x_in, 0.0, x_in, x_out, w / 2])
    curve(x, y, -1.0, across, belly(BELLY_ACROSS, x_in))
    along = np.array([0.0, z_in, z_out, length / 2, length - z_out, length - z_in, length])
    curve(z, y, -1.0, along + lo[2], belly(BELLY_ALONG, length / 2 - z_out))
    for sign in (1.0, -1.0):
        curve(y, x, sign, ends(y), FLANKS)
        curve(z, x, sign, ends(z), WAIST)
    curve(x, y, 1.0, ends(x), BACK_LINE)
    curve(y, z, 1.0, ends(y), CHEST)
    curve(y, z, -1.0, ends(y), RUMP)


def grow_neck(model: Model, footprint: Selection, p: QuadrupedParams) -> Selection:
    """The neck (named ``neck``) and the cranium (``head``, its child) grown straight up
    from ``footprint`` and shaped to the `NECK` and `HEAD` outlines; the cranium's front
    stays as far forward as the throat's, one plane, for the muzzle to grow from.
    Returns the cranium's top (the footprint's faces, moved up by the extrusions)."""
    rise = p.neck_length * math.sin(math.radians(p.neck_angle))
    height = HEAD_HEIGHT * p.head_size
    cap = extrude_segment(model, footprint, (0, rise, 0), NECK_RINGS, "neck")
    top = extrude_segment(model, within(model, "neck", cap), (0, height, 0), HEAD_RINGS, "head")
    lo, hi = footprint.bounding_box()
    neck = NECK.scaled((hi[0] - lo[0]) / 2, (hi[2] - lo[2]) / 2)
    sides, _, back = HEAD.scaled(p.head_size, p.head_size)
    head = (sides, np.full(len(sides), neck[1][-1]), back)
    sides, front, back = (np.concatenate(pair) for pair in zip(neck, head, strict=True))
    t = stations((rise, height), NECK.stations + HEAD.stations)
    profile(model, model.selection("neck"), UP, t, {0: (sides, sides), 2: (front, back)},
            keep_root=True)  # fmt: skip
    return top


def grow_muzzle(model: Model, p: QuadrupedParams) -> None:
    """The muzzle (named ``muzzle``, a child of ``head``) grown forward from the
    cranium's front, shaped to the `MUZZLE` outline, then tipped down by `MUZZLE_DROOP`
    (a shear y -= tan(droop) (z - front) of its vertices: the cranium's front stays)."""
    head = model.selection("head")
    root = head.select(z=(0.98, 1.0), facing=((0.0, 0.0, 1.0), 0.7))
    lo, hi = root.bounding_box()
    length = MUZZLE_LENGTH * p.head_size
    extrude_segment(model, root, (0, 0, length), MUZZLE_RINGS, "muzzle")
    muzzle = model.selection("muzzle")
    tilt = math.radians(MUZZLE_DROOP)  # the shear thins the muzzle by cos(droop) across
    sides, top, under = MUZZLE.scaled((hi[0] - lo[0]) / 2, (hi[1] - lo[1]) / 2 / math.cos(tilt))
    t = stations((length,), MUZZLE.stations)
    profile(model, muzzle, FORWARD, t, {0: (sides, sides), 1: (top, under)}, keep_root=True)
    model.transform(shear(1, 2, -math.tan(tilt), hi[2]), muzzle)


def lean_neck(model: Model, base: float, p: QuadrupedParams) -> None:
    """Lean the upright neck forward to ``neck_angle``: a shear z += cot(angle) (y - base)
    of its vertices, undone above the throat for the head's, which rides on it unsheared.

    The neck's rings stay at their heights, so the throat ring (shared by neck and head)
    is the only place the two maps meet, and it moves the same under both: every head
    vertex moves by cot(angle) × the neck's rise. The root ring, on the back's gentle
    arch, moves by at most cot(angle) × the arch's drop there.
    """
    k = 1.0 / math.tan(math.radians(p.neck_angle))
    throat = base + p.neck_length * math.sin(math.radians(p.neck_angle))
    model.transform(shear(2, 1, k, base), model.selection("neck"))
    model.transform(shear(2, 1, -k, throat), model.selection("head"))


def shear(moved: int, by: int, factor: float, pivot: float) -> np.ndarray:
    """(4, 4) affine shear: coordinate ``moved`` += ``factor`` × (coordinate ``by`` -
    ``pivot``); points at ``by = pivot`` stay, and the map keeps volumes and orientation."""
    matrix = np.eye(4)
    matrix[moved, by] = factor
    matrix[moved, 3] = -factor * pivot
    return matrix


def grow_ears(model: Model, footprints: list[Selection], p: QuadrupedParams) -> None:
    """Ears ``ear_left`` and ``ear_right`` (children of ``head``) grown up from
    ``footprints``, shaped to the `EAR` outline and splayed outwards by `EAR_SPLAY`."""
    splay = math.tan(math.radians(EAR_SPLAY))
    for footprint, (side, sign) in zip(footprints, (("left", 1.0), ("right", -1.0)), strict=True):
        name = f"ear_{side}"
        root = float(footprint.bounding_box()[1][1])
        up = (0.0, p.ear_length, 0.0)
        extrude_segment(model, within(model, "head", footprint), up, EAR_RINGS, name)
        ear = model.selection(name)
        half = EAR_WIDTH * p.ear_length / 2
        sides, front, back = EAR.scaled(half, half)
        t = stations((p.ear_length,), EAR.stations)
        profile(model, ear, UP, t, {0: (sides, sides), 2: (front, back)}, keep_root=True)
        model.transform(shear(0, 1, sign * splay, root), ear)


def grow_tail(model: Model, footprint: Selection, p: QuadrupedParams) -> None:
    """The tail (named ``tail``): a short root out of the rump, then, from the underside
    of its far ring, a hanging part shaped to the `TAIL` outline (thin, with a switch)."""
    length, rings = TAIL_ROOT
    root = length * p.body_height
    extrude_segment(model, footprint, (0, 0, -root), rings, "tail")
    tail = model.selection("tail")
    lo, hi = tail.bounding_box()
    under = tail.select(y=(0.0, 0.0), z=(0.0, 0.6), facing=(DOWN, 0.7))  # the far ring's
    drop = min(p.tail_length, (1 - TAIL_FLOOR) * lo[1])
    extrude_segment(model, within(model, "tail", under), (0, -drop, 0), TAIL_RINGS)
    hanging = tail.select(y=(0.0, drop / (hi[1] - lo[1] + drop)), z=(0.0, 0.6))
    w = (hi[0] - lo[0]) / 2
    sides, front, back = TAIL.scaled(w, w)
    t = stations((drop,), TAIL.stations)
    profile(model, hanging, DOWN, t, {0: (sides, sides), 2: (front, back)}, keep_root=True)
    # z += tan(lean) (y - root): the lower, the farther back
    model.transform(shear(2, 1, math.tan(math.radians(TAIL_LEAN)), lo[1]), hanging)


@register(name="quadruped", title="Quadruped (donkey)", version=1, params=QuadrupedParams)
def build_quadruped(p: QuadrupedParams) -> Model:
    """A donkey: a barrel torso on the human's four legs, a leaning neck, a head with
    ears, and a tail (the four-legged model of the paper's Fig. 2).

    The legs come last: one grows on its own footprint patch and the others are its
    copies (`blocks.grow_parts`, as the Luggage's), grafted back (`blocks.graft`), so
    that the legs cost one leg's steps, not the whole animal's.
    """
    model, feet = layout(p)
    body_curves(model, model.selection("torso"), p)
    base = float(feet.neck.bounding_box()[1][1])
    top = grow_neck(model, feet.neck, p)
    lean_neck(model, base, p)
    grow_muzzle(model, p)
    grow_ears(model, [ear & top for ear in feet.ears], p)
    grow_tail(model, feet.tail, p)
    leg = leg_spec(p)

    # one leg grown, the others its copies: the right legs mirror images, with toes
    # numbered from the inside of each foot
    def one_leg(patch: Model, root: Selection, name: str) -> None:
        create_leg(patch, root, leg, name=name, side=name.rsplit("_", 1)[1])

    parts = [(name, footprint, name.endswith("right")) for name, footprint in feet.legs.items()]
    model = graft(model, grow_parts(model, parts, one_leg))
    smooth(model, p.smooth_levels)
    stand(model, centre_z=True)
    return model


def quadruped_measures(p: QuadrupedParams, model: Model) -> dict[str, float]:
    """The animal's own sizes: its height at the withers (the top of its back) and its
    length from the nose to the tail."""
    back = model.selection("torso")
    for part in (*leg_names(), "neck", "tail"):
        back = back - model.selection(part)
    lo, hi = model.vertices.min(axis=0), model.vertices.max(axis=0)
    return {
        "withers_height": float(back.bounding_box()[1][1]),
        "length": float(hi[2] - lo[2]),
    }


def leg_names() -> tuple[str, ...]:
    """The legs' part names, front first, the model's left (+x) first."""
    return tuple(f"leg_{end}_{flank}" for end in ("front", "back") for flank in ("left", "right"))


GROUPS = {
    "Body": ("body_length", "body_height", "body_width"),
    "Legs": ("leg_length", "num_toes"),
    "Neck and head": ("neck_length", "neck_angle", "head_size", "ear_length"),
    "Tail": ("tail_length",),
}
PRESETS = {
    "foal": {
        "body_length": 0.8, "body_height": 0.35, "body_width": 0.28, "leg_length": 0.6,
        "neck_length": 0.35, "head_size": 0.36, "ear_length": 0.16, "tail_length": 0.3,
    },
    "llama": {"neck_length": 0.8, "neck_angle": 80.0, "head_size": 0.35, "ear_length": 0.16},
    "dachshund": {
        "body_length": 0.9, "body_height": 0.3, "body_width": 0.25, "leg_length": 0.25,
        "neck_length": 0.2, "neck_angle": 35.0, "head_size": 0.3, "ear_length": 0.1,
        "tail_length": 0.3, "num_toes": 4,
    },
}  # fmt: skip

describe("quadruped", groups=GROUPS, presets=PRESETS, measures=quadruped_measures)
