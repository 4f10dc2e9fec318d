"""The egg-shaped human of Experiment 3 (paper §6.3, spec §5.5): base-shape independence.

The torso is a box (the seed's "parabollepeped", read as a parallelepiped)
smoothed by √2 subdivision into an egg, scaled to its size and tapered towards
the top by shaping its sides to straight lines. The arms and legs are grown
from it by the very procedures the human uses (`parts.create_arm`,
`parts.create_leg`); there is no head ("Humpty-Dumpty") and no torso shaping.
"""

from __future__ import annotations

import math

import numpy as np
from pydantic import model_validator

from ..curves import Bezier
from ..errors import ParameterError
from ..model import Model
from ..selection import Selection
from . import fields
from .blocks import graft, ring_faces, smooth, stand
from .hand import hand_faces_bound
from .parts import (
    SIDES,
    ArmSpec,
    LegSpec,
    ankle_depth,
    create_limbs,
    grid_patch,
    select_at_least,
)
from .registry import RecipeParams, describe, param, register
from .shaping import AXIS, shape_side

EGG_CELLS = (1, 1, 1)  # a cube rounds into an ovoid; the spec's 2×3×2 stays a rounded box
ARM_SPLIT = (0.42, 0.36, 0.22)  # upper arm, forearm, hand: fractions of the arm length
LEG_SPLIT = (0.5, 0.42, 0.08)  # thigh, shin, ankle: fractions of the leg length
MIN_FOOT = 0.02  # metres the foot must reach in front of the ankle before its toes
# a leg's footprint centres this fraction of the egg's base width from the middle, and at
# least LEG_CLEAR of the thigh's width, so the upper thighs (0.94 of it wide, LEG) keep
# apart: they met at 0.23 of the base alone (a thigh 0.47 of a deep egg's width)
LEG_APART = 0.23
LEG_CLEAR = 0.55
# a thigh is at most this fraction of the egg's width: two such upper thighs, LEG_CLEAR
# apart, span the egg's whole width
LEGS_SPAN = 0.5
# a leg's footprint spans at least this share of its thigh's width in x: the root band
# flares the thigh out from it, and over a small one on the egg's curved bottom (thick
# legs, fine levels) that flare ran into the egg around it
LEG_ROOT = 0.5
# an arm is at most this fraction of the egg's height: its deltoid, 1.3 times as thick,
# spans the egg's side, and on a tapered egg the side below it bulges out into the arm
# (drawn: 0.17 m arms on an egg 0.25 m high, tapered by 0.43)
ARMS_SPAN = 0.5
ARM_FACING = 0.7  # an arm's footprint faces sideways within 45°
ARM_BAND = (0.4, 0.75)  # of the egg's height: the band whose middle the arms grow from
# and its faces rise at most 25° (the sine of it): on a steeply tapered or a flat, wide egg
# the band's middle faces up by 35-45°, the side below it bulges out, and the shoulder's
# underside, flaring from the footprint to the deltoid, ran into it (60-94 pairs drawn at
# tapers 0.45-0.5; none drawn below 25°), so there the band moves down the side; at most
# as steeply as that underside leaves the footprint too (`shoulder_rise`)
ARM_RISE = math.sin(math.radians(25.0))
ARM_GROWTH = 1.2  # and widens 1.2 times per try until it holds ``min_faces``
ARM_SLAB = 0.1  # half the footprint's first y slab, of the band; its z slab as many metres


class EggParams(RecipeParams):
    """Parameters of the egg-shaped human."""

    egg_width: float = fields.metres(0.45, 0.2, 1.0, "Egg width")
    egg_height: float = fields.metres(0.65, 0.2, 1.0, "Egg height")
    egg_depth: float = fields.metres(0.4, 0.2, 1.0, "Egg depth")
    taper: float = fields.fraction(0.15, 0.0, 0.5, "Narrowing of the egg towards its top")
    levels: int = param(
        8, ge=8, le=11, description="√2 subdivision levels that round the box into an egg",
        unit="levels", step=1,
    )  # fmt: skip
    min_faces: int = param(
        4, ge=1, le=16, description="Faces each limb is grown from", unit="faces", step=1
    )
    arm_length: float = fields.metres(0.6, 0.2, 1.0, "Arm length, shoulder to fingertips")
    arm_thickness: float = fields.metres(
        0.08, 0.03, 0.2, "Arm thickness at the shoulder", step=0.005
    )
    leg_length: float = fields.metres(0.7, 0.2, 1.2, "Leg length, egg to sole")
    leg_thickness: float = fields.metres(0.09, 0.04, 0.22, "Thigh width at the egg", step=0.005)
    foot_length: float = fields.metres(0.24, 0.11, 0.4, "Foot length, heel to toe tips")
    num_toes: int = fields.num_toes(5)
    toe_threshold: int = fields.toe_threshold()
    toe_length: float = fields.metres(0.04, 0.01, 0.1, "Toe length", step=0.005)
    smooth_levels: int = fields.smooth_levels(1, most=3)

    @model_validator(mode="after")
    def _foot_fits(self) -> EggParams:
        ankle = ankle_depth(self.leg_thickness)
        fields.check_foot_reach(self.foot_length, self.toe_length, ankle, MIN_FOOT, "m")
        return self

    @model_validator(mode="after")
    def _legs_fit(self) -> EggParams:
        most = LEGS_SPAN * self.egg_width
        if self.leg_thickness > most:
            raise ParameterError(
                "leg_thickness",
                f"{self.leg_thickness} m thighs meet between the legs of an egg "
                f"{self.egg_width} m wide; at most {most:.3g} m (half its width)",
            )
        return self

    @model_validator(mode="after")
    def _arms_fit(self) -> EggParams:
        most = ARMS_SPAN * self.egg_height
        if self.arm_thickness > most:
            raise ParameterError(
                "arm_thickness",
                f"{self.arm_thickness} m arms run into an egg {self.egg_height} m high "
                f"below their shoulders; at most {most:.3g} m (half its height)",
            )
        return self

    @property
    def arm(self) -> ArmSpec:
        """The arm: `ARM_SPLIT` of its length."""
        upper, fore, hand = (f * self.arm_length for f in ARM_SPLIT)
        return ArmSpec(upper=upper, fore=fore, hand=hand, thickness=self.arm_thickness)

    @property
    def leg(self) -> LegSpec:
        """The leg: `LEG_SPLIT` of its length, the foot and toes."""
        thigh, shin, ankle = (f * self.leg_length for f in LEG_SPLIT)
        return LegSpec(
            thigh=thigh,
            shin=shin,
            ankle=ankle,
            foot_length=self.foot_length,
            toe_length=self.toe_length,
            num_toes=self.num_toes,
            toe_threshold=self.toe_threshold,
            thickness=self.leg_thickness,
        )

    def estimate_faces(self) -> int:
        """An upper estimate of the face count: the egg and its footprints are built (a few
        ms), the limbs counted as rings of footprint-outline faces (`ring_faces`, with at
        most that many across an ankle's front, `LegSpec.faces`), and each smoothing
        level at most doubles the count."""
        model, arms, legs, step = egg_and_footprints(self)
        arm, leg = self.arm, self.leg
        total = model.num_faces
        for side in SIDES:
            total += ring_faces(arms[side]) * sum(arm.rings(step))
            total += hand_faces_bound(arms[side].num_faces, ring_faces(arms[side]))
            ring = ring_faces(legs[side])
            total += leg.faces(ring, ring, step)
        return total * 2**self.smooth_levels


def create_egg(p: EggParams, bottom: float) -> Model:
    """The egg: a cube subdivided smooth, tapered towards its top, scaled to size.

    The taper shapes the x and z sides to straight lines from full width at the
    bottom to ``1 - taper`` of it at the top (``vertices="proportional"``).

    Returns a model whose named selection ``"egg"`` holds every face; the egg's box
    is ``egg_width × egg_height × egg_depth`` with its bottom at ``bottom``.
    """
    model = Model.box((1.0, 1.0, 1.0), cells=EGG_CELLS)
    model.subdivide(smoothness=1.0, levels=p.levels)
    egg = model.select(name="egg")
    lo, hi = egg.bounding_box()
    if p.taper > 0:
        for axis in (0, 2):
            across = 2 - axis  # the projection: z for the x sides, x for the z sides
            for sign in (1.0, -1.0):
                points = np.zeros((2, 3))
                points[:, 1] = lo[1], hi[1]
                points[:, axis] = sign * hi[axis], sign * hi[axis] * (1 - p.taper)
                line = Bezier(points)
                shape_side(
                    model, egg, line, AXIS[across], AXIS[axis], side=sign * AXIS[axis], centre=0.0
                )
        lo, hi = egg.bounding_box()
    size = np.array([p.egg_width, p.egg_height, p.egg_depth])
    scale = np.eye(4)
    scale[:3, :3] = np.diag(size / (hi - lo))
    scale[:3, 3] = np.array([0.0, bottom + p.egg_height / 2, 0.0]) - (lo + hi) / 2 * size / (
        hi - lo
    )
    model.transform(scale)
    return model


def shoulder_rise(arm: ArmSpec) -> float:
    """The sine of the angle at which the ``arm``'s shoulder leaves a footprint across its
    axis, at the least: the deltoid's distance from the root over its half-thickness (a
    thick arm's short upper arm flares nearly flat along the egg: 13° drawn, where a side
    rising 16° below the footprint ran into it)."""
    along, half = arm.deltoid
    return math.sin(math.atan2(along, half))


def arm_band(model: Model, egg: Selection, rise: float) -> Selection:
    """The faces at `ARM_BAND` of the ``egg``'s height, the band moved down its side as
    far as it takes for the arm's slab (0.5 ± `ARM_SLAB` of the band) to end below the
    top of the faces along the egg's middle (across z's centre line, facing +x within
    `ARM_FACING`) that rise at most ``rise`` (a sine)."""
    lo, hi = egg.bounding_box()
    starts = model.offsets[:-1]
    y, z = model.vertices[model.corners, 1], model.vertices[model.corners, 2]
    middle = (lo[2] + hi[2]) / 2
    normals = model.face_normals()
    sideways = (
        egg.face_mask()
        & (np.minimum.reduceat(z, starts) <= middle)
        & (np.maximum.reduceat(z, starts) >= middle)
        & (normals[:, 0] >= ARM_FACING)
        & (normals[:, 1] <= rise)
    )
    top = (np.maximum.reduceat(y, starts)[sideways].max() - lo[1]) / (hi[1] - lo[1])
    bottom, ceiling = ARM_BAND
    shift = max(0.0, bottom + (0.5 + ARM_SLAB) * (ceiling - bottom) - top)
    return egg.select(y=(bottom - shift, ceiling - shift))


def egg_and_footprints(p: EggParams) -> tuple[Model, dict, dict, float]:
    """The egg and the limb footprints on it: ``(model, arms, legs, step)``.

    Arms grow from sideways faces at 40–60 % of the egg's band `arm_band` in y and as
    many metres about its middle in z, the footprint widened until it holds
    ``min_faces`` faces; legs from a square of grid cells (`grid_patch`) on either side
    of the bottom, `LEG_APART` of its width or `LEG_CLEAR` of the thigh's from the
    middle, holding ``min_faces`` faces and `LEG_ROOT` of the thigh's width; ``step`` is
    the ring length, about one egg face.
    """
    model = create_egg(p, bottom=p.leg_length)
    egg = model.selection("egg")
    n = p.min_faces
    band = arm_band(model, egg, min(ARM_RISE, shoulder_rise(p.arm)))
    # a compact patch facing sideways (not a slab at the widest x, which a taper moves
    # below the band), square in metres and widened in small steps: a footprint much
    # wider than the arm (a strip along a deep egg) pleats its rings as the arm narrows
    lo, hi = band.bounding_box()
    half = ARM_SLAB * (hi[1] - lo[1]) / p.egg_depth
    arms = {side: select_at_least(band, n, y=(0.5 - ARM_SLAB, 0.5 + ARM_SLAB),
                                  z=(0.5 - half, 0.5 + half),
                                  facing=((out, 0.0, 0.0), ARM_FACING), growth=ARM_GROWTH,
                                  connected=True)
            for side, out in (("left", 1.0), ("right", -1.0))}  # fmt: skip
    base = egg.select(y=(0.0, 0.2))
    lo, hi = base.bounding_box()
    apart = max(LEG_APART * (hi[0] - lo[0]), LEG_CLEAR * p.leg_thickness)
    middle = (lo + hi) / 2
    legs = {side: grid_patch(base, middle + (out * apart, 0.0, 0.0), n,
                             width=LEG_ROOT * p.leg_thickness)
            for side, out in (("left", 1.0), ("right", -1.0))}  # fmt: skip
    return model, arms, legs, p.egg_height / 2 ** (p.levels / 2)


@register(name="egg_human", title="Egg-shaped human", version=1, params=EggParams)
def build_egg_human(p: EggParams) -> Model:
    """Humpty-Dumpty: the human's arms and legs on an egg-shaped torso, no head (Experiment 3)."""
    model, arms, legs, step = egg_and_footprints(p)
    # each left limb grows on its footprint's patch (its steps cost the limb's size), and
    # the right limbs are their mirror images
    grafts = create_limbs(model, arms, legs, p.arm, p.leg, step=step)
    model = graft(model, grafts)
    smooth(model, p.smooth_levels)
    stand(model)
    return model


GROUPS = {
    "Egg": ("egg_width", "egg_height", "egg_depth", "taper"),
    "Arms": ("arm_length", "arm_thickness"),
    "Legs": ("leg_length", "leg_thickness"),
    "Feet": ("foot_length", "num_toes", "toe_length"),
    "Detail": ("levels", "min_faces", "toe_threshold", "smooth_levels"),
}
PRESETS = {
    "humpty dumpty": {"egg_width": 0.6, "egg_height": 0.8, "egg_depth": 0.55, "leg_length": 0.5},
    "long legs": {
        "egg_width": 0.35,
        "egg_height": 0.45,
        "egg_depth": 0.3,
        "arm_length": 0.7,
        "leg_length": 1.0,
        "leg_thickness": 0.07,
    },
}

describe("egg_human", groups=GROUPS, presets=PRESETS)
