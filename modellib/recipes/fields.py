"""Parameter fields and checks that several recipes declare alike.

Each factory returns a fresh `param` field, so a recipe keeps its own field
order (the order of its sliders) while the bounds, description, unit and step
of a shared parameter have one home; `heads`, `metres` and `fraction` give
each unit its slider step. Level-of-detail parameters (`toe_threshold`,
`smooth_levels`, `leg_segments`, `detail`) are in the "Detail" group.
"""

from __future__ import annotations

from typing import Any

from ..errors import ParameterError
from .registry import DETAIL_GROUP, param


def heads(default: float, lo: float, hi: float, description: str, *, step: float = 0.01) -> Any:
    """A length in head units (height / heads_tall) from ``lo`` to ``hi``."""
    return param(default, ge=lo, le=hi, description=description, unit="heads", step=step)


def metres(default: float, lo: float, hi: float, description: str, *, step: float = 0.01) -> Any:
    """A length in metres from ``lo`` to ``hi``."""
    return param(default, ge=lo, le=hi, description=description, unit="m", step=step)


def fraction(default: float, lo: float, hi: float, description: str, *, step: float = 0.01) -> Any:
    """A ratio (no unit) from ``lo`` to ``hi``."""
    return param(default, ge=lo, le=hi, description=description, unit="", step=step)


def num_toes(default: int) -> Any:
    """Toes per foot (Algorithm 4)."""
    return param(default, ge=1, le=10, description="Toes per foot", unit="toes", step=1)


def toe_threshold() -> Any:
    """Algorithm 4's threshold: the faces every toe grows from."""
    return param(
        4, ge=1, le=64, description="Faces every toe is grown from (Algorithm 4 threshold)",
        unit="faces", step=1, group=DETAIL_GROUP,
    )  # fmt: skip


def smooth_levels(default: int, most: int) -> Any:
    """√2 levels over the finished model (the level of detail)."""
    description = "√2 subdivision levels applied at the end (level of detail)"
    return detail(default, 0, most, description, unit="levels")


def detail(default: int, lo: int, hi: int, description: str, *, unit: str) -> Any:
    """An integer level-of-detail count (cells, segments, levels) in the "Detail" group."""
    return param(
        default, ge=lo, le=hi, description=description, unit=unit, step=1, group=DETAIL_GROUP
    )


def leg_segments() -> Any:
    """Extrusion rings of a furniture leg."""
    return detail(3, 1, 12, "Extrusion segments per leg (detail)", unit="segments")


def leg_thickness(default: float, most: float) -> Any:
    """Side of a furniture leg's square section."""
    return metres(default, 0.02, most, "Side of the square legs", step=0.005)


def leg_inset(default: float, most: float, slab: str) -> Any:
    """Distance of a furniture leg from the edges of its ``slab`` ("top", "seat")."""
    return metres(default, 0.0, most, f"Distance of the legs from the {slab}'s edges", step=0.005)


def check_legs_fit(inset: float, thickness: float, length: float, width: float, slab: str) -> None:
    """Raise `ParameterError` on ``leg_inset`` unless two legs fit across the ``slab``."""
    if 2 * (inset + thickness) >= min(length, width):
        raise ParameterError(
            "leg_inset",
            f"2 × (leg_inset + leg_thickness) must be less than the {slab}'s "
            f"smaller side ({min(length, width)} m)",
        )


def check_foot_reach(
    foot_length: float, toe_length: float, ankle: float, minimum: float, unit: str
) -> None:
    """Raise `ParameterError` on ``foot_length`` unless the foot reaches ``minimum`` in
    front of an ankle ``ankle`` deep before its toes (all in ``unit``)."""
    reach = foot_length - toe_length - ankle
    if reach < minimum:
        raise ParameterError(
            "foot_length",
            f"{foot_length} {unit} leaves {reach:.3g} {unit} in front of the ankle "
            f"({ankle:.3g} {unit} deep) before toes of {toe_length} {unit}; "
            f"at least {minimum} {unit} is needed",
        )
