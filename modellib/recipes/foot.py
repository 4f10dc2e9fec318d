"""The foot and its toes (paper Algorithm 4, FootModel; spec §5.3).

A leg's ankle ring grows a foot forward (`grow_foot`), the foot is shaped to
its outline (`foot_curves`), and `foot_model` grows the toes from its front,
refining the toe region until every toe has enough faces to grow from.
"""

from __future__ import annotations

import numpy as np

from ..curves import BSpline
from ..errors import ParameterError, ThresholdNotReachedError
from ..model import Model
from ..selection import Selection
from .blocks import extrude_segment, steps_for
from .outlines import FOOT
from .shaping import AXIS, DEGREE, profile, shape_side

FOOT_RINGS = 2  # fewest rings from the ankle's front to the toe end
FORWARD = (0.0, 0.0, 1.0)
# the ankle ring's front: faces within 45° of +z, or within wider cones where a limb
# grown from a curved footprint leaves its front ring tilted
FRONT_CONES = (0.7, 0.4, 0.1)
TOE_END = (0.75, 1.0)  # Algorithm 4: the toes grow from the foot's front 25 % (z) ...
TOE_HEIGHT = (0.0, 0.4)  # ... and its bottom 40 % (y)
TOE_FACING = 0.7  # toe faces face +z within 45°
TOE_GAP = 0.1  # of a toe slab, off each side, so that no two toes share a vertex


def toe_faces_bound(num_toes: int, threshold: int, end_faces: int) -> int:
    """Upper estimate of the faces `foot_model` adds to one foot.

    ``32 n t + 16 n² + 8 k + 100`` for n toes of threshold t on a toe end of k faces:
    twice the most measured over n <= 10, t <= 64 and the human's detail range (the
    refinement stops at the first level where every toe slab is full enough).
    """
    n, t = num_toes, threshold
    return 32 * n * t + 16 * n * n + 8 * end_faces + 100


def grow_foot(
    model: Model,
    foot: Selection,
    foot_length: float,
    toe_length: float,
    *,
    step: float | None,
    leg: str,
) -> None:
    """Extrude the front of the ankle ring ``foot`` forward, so that with toes of
    ``toe_length`` the foot measures ``foot_length`` from the heel, in one ring per
    ``step`` (at least `FOOT_RINGS`).

    Raises `ParameterError` when the ankle is already too deep for that, or has no
    faces facing forward (``leg`` names the leg in the message).
    """
    lo, hi = foot.bounding_box()
    forward = foot_length - toe_length - (hi[2] - lo[2])
    if forward <= 0:
        raise ParameterError(
            "foot_length",
            f"{foot_length:.4g} m is too short for toes of {toe_length:.4g} m "
            f"behind an ankle {hi[2] - lo[2]:.4g} m deep",
        )
    for min_cos in FRONT_CONES:
        front = foot.select(z=(0.5, 1.0), facing=(FORWARD, min_cos))
        if front.num_faces:
            break
    else:
        raise ParameterError("thickness", f"the ankle of {leg} has no faces facing forward")
    extrude_segment(model, front, (0, 0, forward), steps_for(forward, step, FOOT_RINGS))


def foot_curves(model: Model, foot: Selection) -> None:
    """Shape ``foot`` (heel at min z) to the `FOOT` outline: widths relative to the
    ankle ring's width (front view) and a top sloping down to the toes (side view)."""
    lo, hi = foot.bounding_box()
    width = 0.5 * (hi[0] - lo[0]) * np.asarray(FOOT.sides)
    height = hi[1] - lo[1]
    top = height * np.asarray(FOOT.top) - 0.5 * height
    heel_t = np.asarray(FOOT.stations)
    profile(model, foot, FORWARD, heel_t, {0: (width, width)})
    lo, hi = foot.bounding_box()
    mid = 0.5 * (lo[1] + hi[1])
    points = np.zeros((len(heel_t), 3))
    points[:, 2] = lo[2] + heel_t * (hi[2] - lo[2])
    points[:, 1] = mid + top
    shape_side(
        model, foot, BSpline(points, degree=DEGREE), AXIS[0], AXIS[1], side=AXIS[1], centre=mid
    )


def _count(value: object, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ParameterError(name, f"must be an integer >= 1, got {value!r}")


def toe_slabs(num_toes: int, medial: float | None) -> np.ndarray:
    """(n, 2) x ratios of the toes across the toe region, numbered from the ``medial``
    side (-1: -x, +1: +x, None: from -x), each shrunk by `TOE_GAP` on both sides."""
    size = 1.0 / num_toes
    gap = TOE_GAP * size
    order = range(num_toes) if medial != 1.0 else range(num_toes - 1, -1, -1)
    return np.array([(i * size + gap, (i + 1) * size - gap) for i in order])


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

    The toe region is the foot's front-facing faces in its bottom `TOE_HEIGHT` and
    front `TOE_END` of its box; toe ``i`` is the ``i``-th of `toe_slabs` across it.
    While some toe holds fewer than ``threshold`` faces, the toe region (while it is
    empty, the foot's whole front end) is flat-subdivided (√2, smoothness 0, so the
    surface is unchanged) and the toes are selected again. Each toe is then extruded
    +z by ``toe_length`` and named ``{prefix}toe_{i}``.

    Returns
    -------
    list of the named toe selections, each a child of ``foot``.
    """
    _count(num_toes, "num_toes")
    _count(threshold, "toe_threshold")
    facing = (FORWARD, TOE_FACING)
    slabs = toe_slabs(num_toes, medial)
    toe_end = foot.select(z=TOE_END, facing=facing)  # labels follow its refinement
    if not toe_end.num_faces:  # a foot whose front is tilted (a wide, short egg's legs)
        facing = None
        toe_end = foot.select(z=TOE_END)
    for level in range(max_refinements + 1):
        region = foot.select(y=TOE_HEIGHT, z=TOE_END, facing=facing)
        # the toes are disjoint parts of the region: fewer faces than n t leave one short
        if region.num_faces >= num_toes * threshold:
            toes = [region.select(x=tuple(slab)) for slab in slabs]
            if min(toe.num_faces for toe in toes) >= threshold:
                break
            for toe in toes:
                toe.release()
        if level < max_refinements:
            model.subdivide(region if region.num_faces else toe_end, smoothness=0.0)
    else:
        raise ThresholdNotReachedError(
            f"toe_threshold: some of the {num_toes} toes hold fewer than {threshold} "
            f"faces after {max_refinements} refinements"
        )
    all_toes = toes[0]
    for toe in toes[1:]:
        all_toes = all_toes | toe
    model.extrude(all_toes, (0.0, 0.0, toe_length))  # the toes share no vertex (the gaps)
    for i, toe in enumerate(toes, start=1):  # each toe's label now spans its cap and sides
        toe.select(name=f"{prefix}toe_{i}")
    return [model.selection(f"{prefix}toe_{i}") for i in range(1, num_toes + 1)]
