"""The egg-shaped human of Experiment 3 (paper §6.3, spec §5.5): base-shape independence.

The torso is a box (the seed's "parabollepeped", read as a parallelepiped)
smoothed by √2 subdivision into an egg, scaled to its size and tapered towards
the top by shaping its sides to straight lines. The arms and legs are grown
from it by the very procedures the human uses (`parts.create_arm`,
`parts.create_leg`); there is no head ("Humpty-Dumpty") and no torso shaping.
"""

from __future__ import annotations

import numpy as np
from pydantic import model_validator

from ..curves import Bezier
from ..model import Model
from .parts import (
    ARM_RINGS,
    FOOT_RINGS,
    LEG_RINGS,
    SAMPLES,
    TOL,
    ankle_depth,
    boundary_edges,
    create_arm,
    create_leg,
    select_at_least,
    steps_for,
    toe_faces_bound,
)
from .registry import RecipeParams, param, register

EGG_CELLS = (1, 1, 1)  # a cube rounds into an ovoid; the spec's 2×3×2 stays a rounded box
ARM_SPLIT = (0.42, 0.36, 0.22)  # upper arm, forearm, hand: fractions of the arm length
LEG_SPLIT = (0.5, 0.42, 0.08)  # thigh, shin, ankle: fractions of the leg length
MIN_FOOT = 0.02  # metres the foot must reach in front of the ankle before its toes


class EggParams(RecipeParams):
    """Parameters of the egg-shaped human."""

    egg_width: float = param(0.45, ge=0.2, le=1.0, description="Egg width", unit="m", step=0.01)
    egg_height: float = param(0.65, ge=0.2, le=1.0, description="Egg height", unit="m", step=0.01)
    egg_depth: float = param(0.40, ge=0.2, le=1.0, description="Egg depth", unit="m", step=0.01)
    taper: float = param(
        0.15, ge=0.0, le=0.5, description="Narrowing of the egg towards its top",
        unit="", step=0.01,
    )  # fmt: skip
    levels: int = param(
        8, ge=8, le=11, description="√2 subdivision levels that round the box into an egg",
        unit="levels", step=1,
    )  # fmt: skip
    min_faces: int = param(
        4, ge=1, le=16, description="Faces each limb is grown from", unit="faces", step=1
    )
    arm_length: float = param(
        0.6, ge=0.2, le=1.0, description="Arm length, shoulder to fingertips", unit="m", step=0.01
    )
    arm_thickness: float = param(
        0.08, ge=0.03, le=0.2, description="Arm thickness at the shoulder", unit="m", step=0.005
    )
    leg_length: float = param(
        0.7, ge=0.2, le=1.2, description="Leg length, egg to sole", unit="m", step=0.01
    )
    leg_thickness: float = param(
        0.09, ge=0.04, le=0.3, description="Thigh width at the egg", unit="m", step=0.005
    )
    foot_length: float = param(
        0.24, ge=0.1, le=0.4, description="Foot length, heel to toe tips", unit="m", step=0.01
    )
    num_toes: int = param(5, ge=1, le=10, description="Toes per foot", unit="toes", step=1)
    toe_threshold: int = param(
        4, ge=1, le=64, description="Faces every toe is grown from (Algorithm 4 threshold)",
        unit="faces", step=1,
    )  # fmt: skip
    toe_length: float = param(0.04, ge=0.01, le=0.1, description="Toe length", unit="m", step=0.005)
    smooth_levels: int = param(
        1, ge=0, le=3, description="√2 subdivision levels applied at the end (level of detail)",
        unit="levels", step=1,
    )  # fmt: skip

    @model_validator(mode="after")
    def _foot_fits(self) -> EggParams:
        reach = self.foot_length - self.toe_length - ankle_depth(self.leg_thickness)
        if reach < MIN_FOOT:
            raise ValueError(
                f"foot_length: {self.foot_length} m leaves {reach:.3g} m in front of the "
                f"ankle ({ankle_depth(self.leg_thickness):.3g} m deep) before toes of "
                f"{self.toe_length} m; at least {MIN_FOOT} m is needed"
            )
        return self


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
                model.shape_to_curve(
                    egg,
                    Bezier(points),
                    np.eye(3)[across],
                    np.eye(3)[axis],
                    vertices="proportional",
                    side=sign * np.eye(3)[axis],
                    centre=0.0,
                    samples=SAMPLES,
                    tol=TOL,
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


def egg_and_footprints(p: EggParams) -> tuple[Model, dict, dict, float]:
    """The egg and the limb footprints on it: ``(model, arms, legs, step)``.

    Arms grow from the sides at 40–60 % of the egg's middle band, legs from
    downward faces on either side of the bottom, each footprint widened until it
    holds ``min_faces`` faces; ``step`` is the ring length, about one egg face.
    """
    model = create_egg(p, bottom=p.leg_length)
    egg = model.selection("egg")
    n = p.min_faces
    band = egg.select(y=(0.4, 0.75))
    arms = {"left": select_at_least(band, n, x=(0.98, 1.0), y=(0.4, 0.6)),
            "right": select_at_least(band, n, x=(0.0, 0.02), y=(0.4, 0.6))}  # fmt: skip
    base = egg.select(y=(0.0, 0.2))
    down = ((0.0, -1.0, 0.0), 0.5)
    # at most 30 % wide, so the two footprints never meet at the centre line
    legs = {side: select_at_least(base, n, x=x, z=(0.42, 0.58), facing=down, max_width=0.3)
            for side, x in (("left", (0.66, 0.8)), ("right", (0.2, 0.34)))}  # fmt: skip
    return model, arms, legs, p.egg_height / 2 ** (p.levels / 2)


def estimate_faces(p: EggParams) -> int:
    """An upper estimate of the face count: the egg and its footprints are built (a few
    ms), the limbs counted as rings of footprint-outline faces, the toes bounded by
    `toe_faces_bound`, and each smoothing level at most doubles the count."""
    model, arms, legs, step = egg_and_footprints(p)
    steps = [step] * 3
    arm_steps = sum(map(steps_for, (f * p.arm_length for f in ARM_SPLIT), steps, ARM_RINGS))
    thigh, shin, _ = (f * p.leg_length for f in LEG_SPLIT)
    leg_steps = sum(map(steps_for, (thigh, shin, 0.0), steps, LEG_RINGS))
    total = model.num_faces
    for side in ("left", "right"):
        arm, leg = boundary_edges(arms[side]), boundary_edges(legs[side])
        total += arm * arm_steps + leg * leg_steps
        total += (2 * leg + 2) * steps_for(p.foot_length, step, FOOT_RINGS)
        total += toe_faces_bound(p.num_toes, p.toe_threshold, leg)
    return total * 2**p.smooth_levels


@register(
    name="egg_human",
    title="Egg-shaped human",
    version=1,
    params=EggParams,
    estimate_faces=estimate_faces,
)
def build_egg_human(p: EggParams) -> Model:
    """Humpty-Dumpty: the human's arms and legs on an egg-shaped torso, no head (Experiment 3)."""
    model, arms, legs, step = egg_and_footprints(p)
    for side in ("left", "right"):
        create_arm(
            model,
            arms[side],
            side,
            upper=ARM_SPLIT[0] * p.arm_length,
            fore=ARM_SPLIT[1] * p.arm_length,
            hand=ARM_SPLIT[2] * p.arm_length,
            thickness=p.arm_thickness,
            step=step,
        )
    for side in ("left", "right"):
        create_leg(
            model,
            legs[side],
            name=f"{side}_leg",
            prefix=f"{side}_",
            side=side,
            thigh=LEG_SPLIT[0] * p.leg_length,
            shin=LEG_SPLIT[1] * p.leg_length,
            ankle=LEG_SPLIT[2] * p.leg_length,
            foot_length=p.foot_length,
            num_toes=p.num_toes,
            toe_threshold=p.toe_threshold,
            toe_length=p.toe_length,
            thickness=p.leg_thickness,
            step=step,
        )
    if p.smooth_levels:
        model.subdivide(smoothness=1.0, levels=p.smooth_levels)
    lo, hi = model.vertices.min(axis=0), model.vertices.max(axis=0)
    model.translate((-(lo[0] + hi[0]) / 2, -lo[1], 0.0))
    return model
