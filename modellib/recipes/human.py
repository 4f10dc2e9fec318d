"""The human of Experiment 1 (paper Algorithm 1, §5, §6.1; spec §5.2, §5.8).

A torso block grown by extrusion (Algorithm 2) is shaped to curves
(Algorithm 3); the neck and head, both arms (T-pose) and both legs with feet
and toes (Algorithm 4) are extruded from selections taken on it by the paper's
percentages, and each is shaped to its own outline curves. Both sides are built
by the same calls with mirrored directions, with no mirroring step.
Proportions are in head units (height / heads_tall, Loomis), so every slider
keeps a plausible figure; an optional √2 smoothing pass sets the level of
detail together with the torso's cell count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pydantic import model_validator

from ..model import Model
from .parts import (
    ARM_RINGS,
    FOOT_RINGS,
    HEAD_RINGS,
    LEG_RINGS,
    ankle_depth,
    create_arm,
    create_head,
    create_leg,
    steps_for,
    toe_faces_bound,
)
from .registry import RecipeParams, param, register
from .torso import TorsoGrid, TorsoShape, create_torso, torso_curves, torso_grid

MIN_TORSO_HEADS = 1.0  # the torso must stay at least a head tall
MIN_FOOT_HEADS = 0.1  # the foot must reach at least this far in front of the ankle


class HumanParams(RecipeParams):
    """Parameters of the human; lengths in heads are multiples of height / heads_tall."""

    height: float = param(1.80, ge=1.0, le=2.3, description="Overall height", unit="m", step=0.01)
    heads_tall: float = param(
        8.0, ge=6.0, le=9.0, description="Height in head lengths (8: Loomis ideal, 7.5: average)",
        unit="heads", step=0.1,
    )  # fmt: skip
    leg_ratio: float = param(
        0.5, ge=0.4, le=0.6, description="Crotch height as a fraction of the height",
        unit="", step=0.01,
    )  # fmt: skip
    knee_ratio: float = param(
        0.5, ge=0.35, le=0.65, description="Knee height as a fraction of the crotch height",
        unit="", step=0.01,
    )  # fmt: skip
    torso_width: float = param(
        1.77, ge=1.2, le=2.5, description="Torso width at the shoulders", unit="heads", step=0.01
    )
    torso_depth: float = param(
        1.28, ge=0.8, le=1.8, description="Depth of the torso block before shaping",
        unit="heads", step=0.01,
    )  # fmt: skip
    neck_length: float = param(
        0.33, ge=0.1, le=0.7, description="Neck length (pit of the neck to chin)",
        unit="heads", step=0.01,
    )  # fmt: skip
    neck_width: float = param(
        0.5, ge=0.3, le=0.8, description="Neck width", unit="heads", step=0.01
    )
    head_width: float = param(
        0.7, ge=0.5, le=1.0, description="Head width", unit="heads", step=0.01
    )
    head_depth: float = param(
        0.85, ge=0.6, le=1.2, description="Head depth (front to back)", unit="heads", step=0.01
    )
    upper_arm: float = param(
        1.3, ge=0.9, le=1.7, description="Upper arm, shoulder to elbow", unit="heads", step=0.01
    )
    forearm: float = param(
        1.1, ge=0.8, le=1.5, description="Forearm, elbow to wrist", unit="heads", step=0.01
    )
    hand: float = param(0.75, ge=0.5, le=1.0, description="Hand length", unit="heads", step=0.01)
    arm_thickness: float = param(
        0.45, ge=0.25, le=0.8, description="Arm thickness at the shoulder", unit="heads", step=0.01
    )
    foot_length: float = param(
        1.15, ge=0.7, le=1.5, description="Foot length, heel to toe tips", unit="heads", step=0.01
    )
    foot_height: float = param(
        0.3, ge=0.15, le=0.5, description="Ankle height above the sole", unit="heads", step=0.01
    )
    num_toes: int = param(5, ge=1, le=10, description="Toes per foot", unit="toes", step=1)
    toe_threshold: int = param(
        4, ge=1, le=64, description="Faces every toe is grown from (Algorithm 4 threshold)",
        unit="faces", step=1,
    )  # fmt: skip
    toe_length: float = param(
        0.18, ge=0.05, le=0.4, description="Toe length", unit="heads", step=0.01
    )
    waist: float = param(
        0.72, ge=0.5, le=1.0, description="Waist width, fraction of the torso width",
        unit="", step=0.01,
    )  # fmt: skip
    hips: float = param(
        0.86, ge=0.6, le=1.0, description="Hip width, fraction of the torso width",
        unit="", step=0.01,
    )  # fmt: skip
    belly: float = param(
        0.0, ge=-0.1, le=0.4, description="Abdomen forward of a flat front, fraction of the depth",
        unit="", step=0.01,
    )  # fmt: skip
    buttocks: float = param(
        0.1, ge=0.0, le=0.4, description="Buttocks behind a flat back, fraction of the depth",
        unit="", step=0.01,
    )  # fmt: skip
    shoulder_slope: float = param(
        0.15, ge=0.0, le=0.4, description="Drop of the shoulder tips below the neck base",
        unit="heads", step=0.01,
    )  # fmt: skip
    torso_cells: int = param(
        6, ge=2, le=48, description="Cells along the torso height (level of detail)",
        unit="cells", step=1,
    )  # fmt: skip
    smooth_levels: int = param(
        2, ge=0, le=4, description="√2 subdivision levels applied at the end (level of detail)",
        unit="levels", step=1,
    )  # fmt: skip
    smoothness: float = param(
        1.0, ge=0.0, le=1.0, description="Smoothing of those levels (0: flat, 1: smooth)",
        unit="", step=0.05,
    )  # fmt: skip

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

    @model_validator(mode="after")
    def _proportions_fit(self) -> HumanParams:
        if self.torso_heads < MIN_TORSO_HEADS:
            raise ValueError(
                f"leg_ratio: legs of {self.leg_ratio} of the height with a neck of "
                f"{self.neck_length} heads leave a torso of {self.torso_heads:.3g} heads; "
                f"at least {MIN_TORSO_HEADS} is needed"
            )
        reach = self.foot_length - self.toe_length - self.ankle_depth
        if reach < MIN_FOOT_HEADS:
            raise ValueError(
                f"foot_length: {self.foot_length} heads leaves {reach:.3g} heads in front of "
                f"the ankle ({self.ankle_depth:.3g} heads deep) before toes of "
                f"{self.toe_length}; at least {MIN_FOOT_HEADS} is needed"
            )
        return self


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

    @classmethod
    def of(cls, p: HumanParams) -> Plan:
        h = p.head_unit
        height = p.torso_heads * h
        grid = torso_grid(p.torso_width * h, height, p.torso_depth * h, p.torso_cells)
        step = height / grid.ny
        rows = min(grid.ny, max(1, round(p.arm_thickness * h / step)))
        cols = _centred_cells(grid.nz, p.arm_thickness * grid.nz / p.torso_depth)
        return cls(h, p.height * p.leg_ratio, height, grid, step, rows, cols)


def estimate_faces(p: HumanParams) -> int:
    """An upper estimate of the face count, from the plan alone (no mesh is built).

    Every extrusion ring adds one face per footprint boundary edge, the toes add at
    most `toe_faces_bound` per foot and each smoothing level at most doubles the count
    (a √2 step makes one face per edge).
    """
    plan = Plan.of(p)
    g, h, u = plan.grid, plan.h, plan.step
    head_cols = math.floor(0.825 * g.nx + 1e-9) - math.ceil(0.175 * g.nx - 1e-9)
    head_steps = sum(map(steps_for, (p.neck_length * h, h), (u, u), HEAD_RINGS))
    head = 2 * (head_cols + g.nz) * head_steps
    arm_lengths = (p.upper_arm * h, p.forearm * h, p.hand * h)
    arm_steps = sum(map(steps_for, arm_lengths, (u, u, u), ARM_RINGS))
    arm = 2 * (plan.arm_rows + plan.arm_cols) * arm_steps
    knee = plan.crotch * p.knee_ratio
    leg_lengths = (plan.crotch - knee, knee - p.foot_height * h, 0.0)
    leg_steps = sum(map(steps_for, leg_lengths, (u, u, u), LEG_RINGS))
    k = g.nx // 2
    leg = 2 * (k + g.nz) * leg_steps
    foot = (2 * k + 2) * steps_for(p.foot_length * h, u, FOOT_RINGS)
    toes = toe_faces_bound(p.num_toes, p.toe_threshold, k)
    base = g.num_faces + head + 2 * (arm + leg + foot + toes)
    return base * 2**p.smooth_levels


@register(
    name="human",
    title="Human",
    version=1,
    params=HumanParams,
    estimate_faces=estimate_faces,
)
def build_human(p: HumanParams) -> Model:
    """A human figure in T-pose: torso, neck and head, arms, legs, feet and toes (Experiment 1)."""
    plan = Plan.of(p)
    h, g, step = plan.h, plan.grid, plan.step
    model, torso, _ = create_torso(
        p.torso_width * h, plan.torso_height, p.torso_depth * h, p.torso_cells, bottom=plan.crotch
    )
    # every child footprint is taken on the bare block (spec §5.2), by the paper's ratios
    head_sel = torso.select(x=(0.175, 0.825), y=(0.99, 1.0))
    band = {
        "y": (1 - plan.arm_rows / g.ny, 1.0),
        "z": ((g.nz - plan.arm_cols) / (2 * g.nz), (g.nz + plan.arm_cols) / (2 * g.nz)),
    }
    arm_sels = {"left": torso.select(x=(0.99, 1.0), **band),
                "right": torso.select(x=(0.0, 0.01), **band)}  # fmt: skip
    leg_sels = {"left": torso.select(x=(0.5, 1.0), y=(0.0, 0.01)),
                "right": torso.select(x=(0.0, 0.5), y=(0.0, 0.01))}  # fmt: skip
    torso_curves(
        model,
        torso,
        TorsoShape(
            waist=p.waist,
            hips=p.hips,
            belly=p.belly,
            buttocks=p.buttocks,
            shoulder_slope=p.shoulder_slope * h,
        ),
    )
    create_head(
        model,
        head_sel,
        neck_length=p.neck_length * h,
        neck_width=p.neck_width * h,
        head_height=h,
        head_width=p.head_width * h,
        head_depth=p.head_depth * h,
        step=step,
    )
    for side in ("left", "right"):
        create_arm(
            model,
            arm_sels[side],
            side,
            upper=p.upper_arm * h,
            fore=p.forearm * h,
            hand=p.hand * h,
            thickness=p.arm_thickness * h,
            step=step,
        )
    knee = plan.crotch * p.knee_ratio
    for side in ("left", "right"):
        create_leg(
            model,
            leg_sels[side],
            name=f"{side}_leg",
            prefix=f"{side}_",
            side=side,
            thigh=plan.crotch - knee,
            shin=knee - p.foot_height * h,
            ankle=p.foot_height * h,
            foot_length=p.foot_length * h,
            num_toes=p.num_toes,
            toe_threshold=p.toe_threshold,
            toe_length=p.toe_length * h,
            step=step,
        )
    if p.smooth_levels:
        model.subdivide(smoothness=p.smoothness, levels=p.smooth_levels)
    lo, hi = model.vertices.min(axis=0), model.vertices.max(axis=0)
    model.translate((-(lo[0] + hi[0]) / 2, -lo[1], 0.0))
    return model


def _centred_cells(n: int, want: float) -> int:
    """Cells of a band centred in ``n`` cells: nearest to ``want``, same parity as n, >= 1."""
    k = max(1, min(n, round(want)))
    if (n - k) % 2:
        k = k + 1 if k < n else k - 1
    return max(k, 1)
