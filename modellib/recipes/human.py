"""The human of Experiment 1 (paper Algorithm 1, §5, §6.1; spec §5.2, §5.8).

A torso block grown by extrusion (Algorithm 2) is shaped to curves
(Algorithm 3); the neck and head, both arms (T-pose) and both legs with feet
and toes (Algorithm 4) are extruded from selections taken on it by the paper's
percentages, and each is shaped to its own outline curves. The left arm and leg
are built; the right ones are their mirror images (`parts.create_limbs`).
Proportions are in head units (height / heads_tall, Loomis), so every slider
keeps a plausible figure; an optional √2 smoothing pass sets the level of
detail together with the torso's cell count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydantic import model_validator

from ..errors import ParameterError
from ..model import Model
from ..selection import Selection
from . import fields
from .blocks import FOOTPRINT_Y, graft, patch_of, smooth, stand
from .face import face_faces_bound
from .hand import hand_faces_bound
from .parts import (
    SIDES,
    ArmSpec,
    HeadSpec,
    LegSpec,
    ankle_depth,
    create_head,
    create_limbs,
)
from .registry import RecipeParams, describe, param, register
from .torso import TorsoGrid, TorsoShape, create_torso, torso_curves, torso_grid

MIN_TORSO_HEADS = 1.0  # the torso must stay at least a head tall
MIN_FOOT_HEADS = 0.1  # the foot must reach at least this far in front of the ankle
ARM_ROOT = 2.0  # height of the arm's footprint (shoulder to armpit), in arm thicknesses
# Algorithm 1's selections on the bare torso, as ratios of its box. The seed's headSel
# takes x 17.5–82.5 %: 2 of its 4 columns at 6 cells but 20 of 32 at 48, so the neck
# would widen with the detail; the middle half (25–75 %) is whole columns at every
# level of detail (the width has an even number of columns, 4 or more; a multiple of 4
# at the defaults), and the same half-width at each.
HEAD_X, HEAD_Y = (0.25, 0.75), (0.99, 1.0)
ARM_X = {"left": (0.99, 1.0), "right": (0.0, 0.01)}  # leftArmSel, rightArmSel
LEG_X = {"left": (0.5, 1.0), "right": (0.0, 0.5)}  # leftLegSel, rightLegSel (y: 0–1 %)


class HumanParams(RecipeParams):
    """Parameters of the human; lengths in heads are multiples of height / heads_tall."""

    height: float = fields.metres(1.8, 1.0, 2.3, "Overall height")
    heads_tall: float = fields.heads(
        8.0, 6.0, 9.0, "Height in head lengths (8: Loomis ideal, 7.5: average)", step=0.1
    )
    leg_ratio: float = fields.fraction(0.5, 0.4, 0.6, "Crotch height as a fraction of the height")
    knee_ratio: float = fields.fraction(
        0.5, 0.35, 0.65, "Knee height as a fraction of the crotch height"
    )
    torso_width: float = fields.heads(1.77, 1.2, 2.5, "Torso width at the shoulders")
    torso_depth: float = fields.heads(1.28, 0.8, 1.8, "Depth of the torso block before shaping")
    neck_length: float = fields.heads(0.33, 0.1, 0.7, "Neck length (pit of the neck to chin)")
    neck_width: float = fields.heads(0.5, 0.3, 0.8, "Neck width")
    head_width: float = fields.heads(0.7, 0.5, 1.0, "Head width")
    head_depth: float = fields.heads(0.85, 0.6, 1.2, "Head depth (front to back)")
    upper_arm: float = fields.heads(1.3, 0.9, 1.7, "Upper arm, shoulder to elbow")
    forearm: float = fields.heads(1.1, 0.8, 1.5, "Forearm, elbow to wrist")
    hand: float = fields.heads(0.75, 0.5, 1.0, "Hand length")
    arm_thickness: float = fields.heads(0.45, 0.35, 0.6, "Arm thickness at the shoulder")
    foot_length: float = fields.heads(1.15, 0.7, 1.5, "Foot length, heel to toe tips")
    foot_height: float = fields.heads(0.3, 0.15, 0.5, "Ankle height above the sole")
    num_toes: int = fields.num_toes(5)
    toe_threshold: int = fields.toe_threshold()
    toe_length: float = fields.heads(0.18, 0.05, 0.4, "Toe length")
    waist: float = fields.fraction(0.72, 0.5, 1.0, "Waist width, fraction of the torso width")
    hips: float = fields.fraction(0.86, 0.6, 1.0, "Hip width, fraction of the torso width")
    belly: float = fields.fraction(
        0.0, -0.1, 0.4, "Abdomen forward of a flat front, fraction of the depth"
    )
    buttocks: float = fields.fraction(
        0.1, 0.0, 0.4, "Buttocks behind a flat back, fraction of the depth"
    )
    shoulder_slope: float = fields.heads(
        0.15, 0.0, 0.4, "Drop of the shoulder tips below the neck base"
    )
    torso_cells: int = param(
        6, ge=2, le=48, description="Cells along the torso height (level of detail)",
        unit="cells", step=1,
    )  # fmt: skip
    smooth_levels: int = fields.smooth_levels(2, most=4)
    smoothness: float = fields.fraction(
        1.0, 0.0, 1.0, "Smoothing of those levels (0: flat, 1: smooth)", step=0.05
    )
    chest: float = fields.fraction(
        1.0, 0.7, 1.25, "Chest in front of the centre line, fraction of the half-depth"
    )

    @property
    def head_unit(self) -> float:
        """One head length in metres."""
        return self.height / self.heads_tall

    @property
    def torso_heads(self) -> float:
        """Torso height (crotch to shoulders) in heads."""
        return self.heads_tall * (1 - self.leg_ratio) - self.neck_length - 1.0

    @property
    def ankle_depth(self) -> float:
        """Depth of the ankle ring at the sole in heads (the thigh is half the hips wide)."""
        return ankle_depth(self.hips * self.torso_width / 2)

    def leg_spec(self, crotch: float, head: float) -> LegSpec:
        """The leg for a crotch at ``crotch`` above the floor and a head of ``head``
        (in metres: ``crotch = height · leg_ratio`` and ``head = head_unit``; in
        heads: ``heads_tall · leg_ratio`` and 1)."""
        knee = crotch * self.knee_ratio
        return LegSpec(
            thigh=crotch - knee,
            shin=knee - self.foot_height * head,
            ankle=self.foot_height * head,
            foot_length=self.foot_length * head,
            toe_length=self.toe_length * head,
            num_toes=self.num_toes,
            toe_threshold=self.toe_threshold,
        )

    @model_validator(mode="after")
    def _proportions_fit(self) -> HumanParams:
        if self.torso_heads < MIN_TORSO_HEADS:
            raise ParameterError(
                "leg_ratio",
                f"legs of {self.leg_ratio} of the height with a neck of "
                f"{self.neck_length} heads leave a torso of {self.torso_heads:.3g} heads; "
                f"at least {MIN_TORSO_HEADS} is needed",
            )
        fields.check_foot_reach(
            self.foot_length, self.toe_length, self.ankle_depth, MIN_FOOT_HEADS, "heads"
        )
        return self

    def estimate_faces(self) -> int:
        """An upper estimate of the face count, from the plan alone (no mesh is built).

        Every extrusion ring adds one face per footprint boundary edge (a footprint of
        a × b torso cells has 2 (a + b)), with the rings the specs give; the legs add
        their feet and toes (`LegSpec.faces`), and each smoothing level at most doubles
        the count (a √2 step makes one face per edge).
        """
        plan = Plan.of(self)
        g, u = plan.grid, plan.step
        head = 2 * (_cells_within(HEAD_X, g.nx) + g.nz) * sum(plan.head.rings(u))
        arm = 2 * (plan.arm_rows + plan.arm_cols) * sum(plan.arm.rings(u))
        k = g.nx // 2  # the torso columns under one leg
        leg = plan.leg.faces(2 * (k + g.nz), k, u)
        head += face_faces_bound(2 * (_cells_within(HEAD_X, g.nx) + g.nz))
        rows, cols = plan.arm_rows, plan.arm_cols
        arm += hand_faces_bound(rows * cols, 2 * (rows + cols))
        return (g.num_faces + head + 2 * (arm + leg)) * 2**self.smooth_levels


@dataclass(frozen=True)
class Plan:
    """What the build derives from the parameters: sizes in metres and cell counts."""

    h: float  # one head
    crotch: float
    torso_height: float
    grid: TorsoGrid
    step: float  # one torso cell: the length of one extrusion ring everywhere
    arm_rows: int
    arm_cols: int
    shape: TorsoShape
    head: HeadSpec
    arm: ArmSpec
    leg: LegSpec

    @classmethod
    def of(cls, p: HumanParams) -> Plan:
        h = p.head_unit
        height = p.torso_heads * h
        grid = torso_grid(p.torso_width * h, height, p.torso_depth * h, p.torso_cells)
        step = height / grid.ny
        # the arm grows from the torso's whole side, shoulder to armpit: twice its
        # thickness tall (so its ring has 8 vertices or more from 6 cells up, and the
        # same size in metres at every level of detail)
        rows = min(grid.ny, max(1, round(ARM_ROOT * p.arm_thickness * h / step)))
        cols = grid.nz
        crotch = p.height * p.leg_ratio
        shape = TorsoShape(
            waist=p.waist,
            hips=p.hips,
            belly=p.belly,
            buttocks=p.buttocks,
            shoulder_slope=p.shoulder_slope * h,
            chest=p.chest,
        )
        head = HeadSpec(
            neck_length=p.neck_length * h,
            neck_width=p.neck_width * h,
            head_height=h,
            head_width=p.head_width * h,
            head_depth=p.head_depth * h,
        )
        arm = ArmSpec(
            upper=p.upper_arm * h,
            fore=p.forearm * h,
            hand=p.hand * h,
            thickness=p.arm_thickness * h,
        )
        return cls(
            h, crotch, height, grid, step, rows, cols, shape, head, arm, p.leg_spec(crotch, h)
        )

    @property
    def arm_band(self) -> dict[str, tuple[float, float]]:
        """y and z ratios of the arms' footprints: the top ``arm_rows`` rows and the middle
        ``arm_cols`` columns of the torso's side."""
        g = self.grid
        return {
            "y": (1 - self.arm_rows / g.ny, 1.0),
            "z": ((g.nz - self.arm_cols) / (2 * g.nz), (g.nz + self.arm_cols) / (2 * g.nz)),
        }


@dataclass(frozen=True)
class Footprints:
    """Algorithm 1's selections: where the head, the arms and the legs grow from."""

    head: Selection
    arms: dict[str, Selection]
    legs: dict[str, Selection]

    @classmethod
    def on(cls, torso: Selection, plan: Plan) -> Footprints:
        """The footprints on the bare torso block (spec §5.2), by the paper's ratios."""
        return cls(
            head=torso.select(x=HEAD_X, y=HEAD_Y),
            arms={side: torso.select(x=ARM_X[side], **plan.arm_band) for side in SIDES},
            legs={side: torso.select(x=LEG_X[side], y=FOOTPRINT_Y) for side in SIDES},
        )


def _cells_within(ratios: tuple[float, float], n: int) -> int:
    """Cells of an ``n``-cell row that a selection by ``ratios`` takes whole."""
    return math.floor(ratios[1] * n + 1e-9) - math.ceil(ratios[0] * n - 1e-9)


@register(name="human", title="Human", version=1, params=HumanParams)
def build_human(p: HumanParams) -> Model:
    """A human figure in T-pose: torso, neck and head, arms, legs, feet and toes (Experiment 1).

    The steps of Algorithm 1, in the order that keeps every limb's footprint on the
    bare block: createTorso; the head, arm and leg selections on it; torsoCurves;
    then createHead, createArm and createLeg, each of which grows its limb and then
    shapes it to its own curves (headCurves, armCurves, legCurves), since a foot
    grows from its shaped leg. The seed shapes everything last; here the limbs
    grow from the shaped torso.
    """
    plan = Plan.of(p)
    model, torso, _ = create_torso(
        p.torso_width * plan.h, plan.torso_height, p.torso_depth * plan.h, p.torso_cells,
        bottom=plan.crotch,
    )  # fmt: skip
    footprints = Footprints.on(torso, plan)
    torso_curves(model, torso, plan.shape)
    # each limb grows on its footprint's patch, grafted back: its steps cost the limb's
    # size, not the body's; the right arm and leg are the left's mirror images
    grafts = []
    patch, head, used = patch_of(model, footprints.head)
    create_head(patch, head, plan.head, step=plan.step)
    grafts.append((footprints.head, patch, used))
    grafts += create_limbs(
        model, footprints.arms, footprints.legs, plan.arm, plan.leg, step=plan.step
    )
    model = graft(model, grafts)
    smooth(model, p.smooth_levels, p.smoothness)
    stand(model)
    return model


GROUPS = {
    "Body": ("height", "heads_tall"),
    "Torso": (
        "torso_width",
        "torso_depth",
        "waist",
        "hips",
        "belly",
        "buttocks",
        "shoulder_slope",
        "chest",
    ),
    "Head": ("neck_length", "neck_width", "head_width", "head_depth"),
    "Arms": ("upper_arm", "forearm", "hand", "arm_thickness"),
    "Legs": ("leg_ratio", "knee_ratio"),
    "Feet": ("foot_length", "foot_height", "num_toes", "toe_length"),
    "Detail": ("toe_threshold", "torso_cells", "smooth_levels", "smoothness"),
}
# Starting points in the spirit of MakeHuman's macros (age, weight, proportions).
PRESETS = {
    "average man": {
        "height": 1.75,
        "heads_tall": 7.5,
        "torso_width": 1.85,
        "upper_arm": 1.2,
        "forearm": 1.0,
        "hand": 0.72,
        "waist": 0.76,
    },
    "average woman": {
        "height": 1.62,
        "heads_tall": 7.3,
        "torso_width": 1.6,
        "torso_depth": 1.2,
        "neck_width": 0.44,
        "upper_arm": 1.17,
        "forearm": 0.98,
        "hand": 0.7,
        "arm_thickness": 0.4,
        "foot_length": 1.05,
        "waist": 0.68,
        "hips": 1.0,
        "buttocks": 0.18,
        "shoulder_slope": 0.2,
    },
    "child": {
        "height": 1.2,
        "heads_tall": 6.0,
        "leg_ratio": 0.44,
        "torso_width": 1.45,
        "neck_length": 0.2,
        "head_width": 0.8,
        "head_depth": 0.95,
        "upper_arm": 1.0,
        "forearm": 0.8,
        "hand": 0.55,
        "foot_length": 0.95,
        "waist": 0.85,
        "hips": 0.9,
        "belly": 0.1,
    },
    "tall and thin": {
        "height": 2.0,
        "heads_tall": 8.5,
        "leg_ratio": 0.52,
        "torso_width": 1.55,
        "torso_depth": 1.0,
        "neck_length": 0.4,
        "neck_width": 0.42,
        "upper_arm": 1.45,
        "forearm": 1.2,
        "hand": 0.8,
        "arm_thickness": 0.35,
        "waist": 0.65,
        "hips": 0.8,
    },
    "heavy": {
        "height": 1.75,
        "heads_tall": 7.5,
        "torso_width": 2.2,
        "torso_depth": 1.7,
        "neck_width": 0.65,
        "upper_arm": 1.1,
        "forearm": 0.95,
        "hand": 0.7,
        "arm_thickness": 0.6,
        "waist": 0.95,
        "hips": 0.98,
        "belly": 0.35,
        "buttocks": 0.25,
    },
}


def human_measures(p: HumanParams, model: Model) -> dict[str, float]:
    """Height (sole to crown) and arm span (fingertip to fingertip in the T-pose), as built (m)."""
    extent = model.vertices.max(axis=0) - model.vertices.min(axis=0)
    return {"height": float(extent[1]), "arm_span": float(extent[0])}


describe("human", groups=GROUPS, presets=PRESETS, measures=human_measures)
