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
from dataclasses import dataclass

import numpy as np

from ..errors import EmptySelectionError, ParameterError
from ..model import Model
from ..selection import Selection
from .blocks import extrude_segment, steps_for
from .foot import FOOT_RINGS, foot_curves, foot_model, grow_foot, toe_faces_bound
from .outlines import ARM, HEAD, LEG, NECK
from .shaping import profile, stations

# Fewest extrusion rings per segment, so every outline has rings to act on.
HEAD_RINGS = (2, 5)  # neck, head
ARM_RINGS = (2, 2, 3)  # upper arm, forearm, hand
LEG_RINGS = (3, 3, 1)  # thigh, shin, ankle (always one ring)
SIDES = ("left", "right")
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

    def rings(self, step: float | None) -> tuple[int, int]:
        """Extrusion rings of the neck and the head for rings of about ``step``."""
        return (
            steps_for(self.neck_length, step, HEAD_RINGS[0]),
            steps_for(self.head_height, step, HEAD_RINGS[1]),
        )


@dataclass(frozen=True)
class ArmSpec:
    """Sizes of an arm in metres (createArm): segment lengths and the shoulder's thickness."""

    upper: float
    fore: float
    hand: float
    thickness: float

    @property
    def lengths(self) -> tuple[float, float, float]:
        return (self.upper, self.fore, self.hand)

    def rings(self, step: float | None) -> tuple[int, ...]:
        """Extrusion rings of the upper arm, forearm and hand."""
        return tuple(map(steps_for, self.lengths, (step,) * 3, ARM_RINGS))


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

    def rings(self, step: float | None) -> tuple[int, int, int]:
        """Extrusion rings of the thigh, the shin and the ankle (always one)."""
        lengths = (self.thigh, self.shin, 0.0)
        return tuple(map(steps_for, lengths, (step,) * 3, LEG_RINGS))  # type: ignore[return-value]

    def faces(self, ring: int, front: int, step: float | None) -> int:
        """Upper estimate of the faces `create_leg` adds to a footprint whose rings add
        ``ring`` faces, with at most ``front`` faces across the ankle's front."""
        foot = (2 * front + 2) * steps_for(self.foot_length, step, FOOT_RINGS)
        toes = toe_faces_bound(self.num_toes, self.toe_threshold, front)
        return ring * sum(self.rings(step)) + foot + toes


def ankle_depth(thickness: float) -> float:
    """Depth of the ankle ring at the sole for a leg of hip width ``thickness``."""
    return (LEG.front[-1] + LEG.back[-1]) * thickness / 2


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


# ---- createHead ------------------------------------------------------------------------


def grow_head(
    model: Model, footprint: Selection, head: HeadSpec, *, step: float | None, name: str, neck: str
) -> Selection:
    """A neck (named ``neck``) and a head (``name``, its child) extruded up from ``footprint``."""
    neck_rings, head_rings = head.rings(step)
    cap = extrude_segment(model, footprint, (0, head.neck_length, 0), neck_rings, neck)
    extrude_segment(model, within(model, neck, cap), (0, head.head_height, 0), head_rings, name)
    return model.selection(neck)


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
    return model.selection(name)


# ---- createArm -------------------------------------------------------------------------


def grow_arm(
    model: Model, footprint: Selection, arm: ArmSpec, out: float, *, step: float | None, prefix: str
) -> Selection:
    """Upper arm, forearm and hand extruded along ``out`` · x, each a child of the last."""
    cap, parent = footprint, None
    parts = zip(("arm", "forearm", "hand"), arm.lengths, arm.rings(step), strict=True)
    for part, length, rings in parts:
        region = cap if parent is None else within(model, parent, cap)
        cap = extrude_segment(model, region, (out * length, 0, 0), rings, prefix + part)
        parent = prefix + part
    return model.selection(prefix + "arm")


def arm_curves(model: Model, limb: Selection, arm: ArmSpec, out: float) -> None:
    """armCurves: shape the arm to the `ARM` outline (deltoid, elbow, wrist, flat hand)."""
    half = 0.5 * arm.thickness
    thick, wide, _ = ARM.scaled(half, half)
    t = stations(arm.lengths, ARM.stations)
    profile(model, limb, (out, 0, 0), t, {1: (thick, thick), 2: (wide, wide)}, keep_root=True)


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
    limb = grow_arm(
        model, footprint, arm, out, step=step, prefix=f"{side}_" if prefix is None else prefix
    )
    arm_curves(model, limb, arm, out)
    return limb


# ---- createLeg -------------------------------------------------------------------------


def grow_leg(
    model: Model, footprint: Selection, leg: LegSpec, *, step: float | None, name: str, prefix: str
) -> Selection:
    """Thigh (named ``name``), shin and ankle ring (``{prefix}foot``) extruded down."""
    thigh, shin, ankle = leg.rings(step)
    shin_name, foot_name = prefix + "shin", prefix + "foot"
    cap = extrude_segment(model, footprint, (0, -leg.thigh, 0), thigh, name)
    cap = extrude_segment(model, within(model, name, cap), (0, -leg.shin, 0), shin, shin_name)
    extrude_segment(model, within(model, shin_name, cap), (0, -leg.ankle, 0), ankle, foot_name)
    return model.selection(name)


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
    grow_foot(model, foot, leg.foot_length, leg.toe_length, step=step, leg=name)
    foot_curves(model, foot)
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
    )
    return limb
