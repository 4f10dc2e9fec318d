"""A face on the head: a nose, a chin standing out of the jaw line, and two ears
(issue 14 item 5), made with the paper's tools.

`create_face` works on a head already grown and shaped by `parts.create_head`
(rings up its height, its front facing +z, symmetric about x = 0):

1. **Patches.** Two bands of the head's front are selected by bounding-box ratios:
   the nose's, from the mouth to the brow, and the chin's, at the bottom. Both are
   flat-subdivided together (√2, smoothness 0, so the surface keeps its shape) until
   the nose's and the chin's slabs across them each hold a face (Algorithm 4's loop);
   on a front split down its middle one level does it, and the face on the middle
   edge is a diamond there.
2. **Chin and nose.** Both are extruded forward together by the chin's depth, then
   the nose again to its own (their footprints first shaped narrower across, the
   faces around them following), and the nose is shaped to a wedge (flush at the
   bridge, proudest at the tip). In the side outline
   the chin stands forward of the mouth above it and of the jaw line, which runs
   back and down to the neck.
3. **Ears.** The middle of each side of the head at eye-to-nose height (selected
   before the nose changes the head's box, widened until it holds a face) is
   extruded outward by one ring, by the same call with mirrored directions.

The parts are named ``face`` (the refined front patches) with its children ``nose``
and ``chin``, and ``left_ear`` and ``right_ear``, children of the head.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..curves import BSpline
from ..errors import ParameterError, ThresholdNotReachedError
from ..model import Model
from ..selection import Selection
from .hand import largest_pieces
from .shaping import AXIS, DEGREE, shape_side

# the patches face forward within 45°, or wider cones where a deep or narrow head's
# outline leaves its front rounded
FRONT_CONES = (0.7, 0.4, 0.1)
# bands of the head's height (from its bottom) and slabs across its width
# the nose's patch, from the mouth to the brow (the first band that holds a face; the
# head's rings fall at other heights where the shoulders slope steeply) ...
NOSE_Y = ((0.36, 0.64), (0.3, 0.7), (0.24, 0.76))
# ... and the nose's slab across it: a quarter of the head's width, or, where that holds
# no face, half (the diamond on the middle edge of a front two faces wide)
NOSE_X = ((0.37, 0.63), (0.24, 0.76))
CHIN_Y = ((0.0, 0.24), (0.0, 0.3), (0.0, 0.36))  # the chin's patch at the head's bottom ...
CHIN_X = ((0.3, 0.7), (0.24, 0.76))  # ... and its slabs
NOSE_DEPTH = 0.11  # of the head's height: how far the nose's tip stands out of the face
CHIN_DEPTH = 0.06  # and the chin
NOSE_BRIDGE = 0.25  # the bridge (top of the nose) stands out this fraction of the tip
NOSE_WIDTH = 0.45  # the nose's footprint is narrowed to this fraction across (x) ...
CHIN_WIDTH = 0.75  # ... and the chin's
# the ears: a band of the head's height behind the middle of its depth, the first pair that
# holds a face (a coarse head's side is one face across its depth)
EAR_BOXES = (((0.36, 0.7), (0.05, 0.5)), ((0.3, 0.76), (0.0, 0.55)), ((0.24, 0.8), (0.0, 1.0)))
EAR_DEPTH = 0.04  # of the head's height
MAX_REFINEMENTS = 3  # a front of one column needs 2
FACE_BOUND = 3  # `face_faces_bound`'s calibrated factor


def face_faces_bound(ring: int) -> int:
    """Upper estimate of the faces `create_face` adds to a head whose rings add ``ring``
    faces: `FACE_BOUND` × (a ring and 16).

    The patches' refinement depends on the mesh, so the factor is calibrated: over 300
    drawn human parameter sets the most a face added was 1.56 times the sum (a margin of
    1.9); the slider-end and drawn-set tests check that the estimate bounds the model.
    """
    return FACE_BOUND * (ring + 16)


@dataclass(frozen=True)
class FaceSpec:
    """The head a face is made for: its height in metres (chin to crown)."""

    head_height: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.head_height) and self.head_height > 0):
            raise ParameterError("head_height", f"must be positive, got {self.head_height!r}")


def _ratios(sel: Selection, box: tuple[np.ndarray, np.ndarray], band: tuple) -> tuple:
    """``band`` (fractions of ``box``'s height) as y ratios of ``sel``'s own box."""
    lo, hi = box
    slo, shi = sel.bounding_box()
    ext = max(shi[1] - slo[1], 1e-12)
    ends = ((lo[1] + f * (hi[1] - lo[1]) - slo[1]) / ext for f in band)
    a, b = (min(max(r, 0.0), 1.0) for r in ends)
    return (a, b)


def front_patch(
    head: Selection, bands: tuple[tuple[float, float], ...]
) -> tuple[Selection, tuple[float, float]]:
    """The faces of ``head`` facing forward in the first of ``bands`` (y ratios) and of
    `FRONT_CONES` that holds a face across the head's middle (x = its centre, where the
    nose and chin grow), and that band. Raises `ParameterError` when none does."""
    lo, hi = head.bounding_box()
    for band in bands:
        for min_cos in FRONT_CONES:
            sel = head.select(y=band, facing=((0.0, 0.0, 1.0), min_cos))
            if sel.num_faces and _spans_middle(sel, lo, hi):
                return sel, band
            sel.release()
    raise ParameterError("head", f"the head has no face facing forward in the bands {bands}")


def _spans_middle(sel: Selection, lo: np.ndarray, hi: np.ndarray) -> bool:
    """Whether some face of ``sel`` overlaps the middle tenth of the head's width (about
    x = the centre of ``lo``, ``hi``) across."""
    model = sel.model
    centre, reach = 0.5 * (lo[0] + hi[0]), 0.05 * (hi[0] - lo[0])
    x = model.vertices[model.corners, 0]
    starts = model.offsets[:-1]
    overlaps = (np.minimum.reduceat(x, starts) <= centre + reach) & (
        np.maximum.reduceat(x, starts) >= centre - reach
    )
    return bool(np.any(overlaps & sel.face_mask()))


def _first_holding(patch: Selection, slabs: tuple, band: tuple[float, float]) -> Selection:
    """``patch.select(x=slab, y=band)`` for the first of ``slabs`` that holds a face (the
    last one's, possibly empty, when none does)."""
    for slab in slabs[:-1]:
        sel = patch.select(x=slab, y=band)
        if sel.num_faces:
            return sel
        sel.release()
    return patch.select(x=slabs[-1], y=band)


def feature_patches(
    model: Model, head: Selection, max_refinements: int
) -> tuple[Selection, Selection]:
    """The nose's and the chin's footprints on the front of ``head``, refined until
    both hold a face: ``(nose, chin)``, disjoint, children of the two patches together,
    which are named ``face`` (the front where the features grow)."""
    box = head.bounding_box()
    slabs = {"nose": NOSE_X, "chin": CHIN_X}
    patches = {"nose": front_patch(head, NOSE_Y), "chin": front_patch(head, CHIN_Y)}
    both = patches["nose"][0] | patches["chin"][0]
    face = head.where(both.face_mask(), name="face")
    for level in range(max_refinements + 1):
        found = {
            name: _first_holding(patch, slabs[name], _ratios(patch, box, band))
            for name, (patch, band) in patches.items()
        }
        found["chin"] = found["chin"] - found["nose"]
        if all(sel.num_faces for sel in found.values()):
            break
        for sel in found.values():
            sel.release()
        if level == max_refinements:
            raise ThresholdNotReachedError(
                f"head: no face for the nose or chin after {max_refinements} levels"
            )
        model.subdivide(both, smoothness=0.0)
    both.release()
    for patch, _ in patches.values():
        patch.release()
    # one edge-connected piece each, so no two of its faces meet only at a vertex
    pieces = largest_pieces(model, [found["nose"], found["chin"]])
    return face.where(pieces[0]), face.where(pieces[1])


def narrow(model: Model, nose: Selection, chin: Selection) -> None:
    """Shape the nose's and the chin's footprints narrower across x (to `NOSE_WIDTH` and
    `CHIN_WIDTH`), about the head's middle, both sides by mirrored calls; the faces
    around them stretch to follow."""
    both = nose | chin
    reach = float(np.abs(np.concatenate(both.bounding_box())[[0, 3]]).max())
    heights = [float(np.mean(s.bounding_box(), axis=0)[1]) for s in (chin, nose)]
    for sign in (1.0, -1.0):
        line = np.zeros((2, 3))
        line[:, 1] = heights
        line[:, 0] = sign * reach * np.array([CHIN_WIDTH, NOSE_WIDTH])
        curve = BSpline(line, degree=DEGREE)
        shape_side(model, both, curve, AXIS[2], AXIS[0], side=sign * AXIS[0], centre=0.0)
    both.release()


def wedge(model: Model, nose: Selection, root: float, depth: float) -> None:
    """Shape the nose's front (seen from the side) to a line from the bridge, ``NOSE_BRIDGE``
    of ``depth`` out of ``root``, down to the tip, ``depth`` out."""
    lo, hi = nose.bounding_box()
    line = np.array([[0.0, lo[1], root + depth], [0.0, hi[1], root + NOSE_BRIDGE * depth]])
    shape_side(
        model, nose, BSpline(line, degree=DEGREE), AXIS[0], AXIS[2], side=AXIS[2], centre=root
    )


def ear_footprints(head: Selection) -> dict[str, Selection]:
    """The faces on each side of ``head`` where an ear grows: those facing that side in
    the first of `EAR_BOXES` that holds any (no entry for a side where none does)."""
    ears = {}
    for side, out, x in (("left", 1.0, (0.6, 1.0)), ("right", -1.0, (0.0, 0.4))):
        for y, z in EAR_BOXES:
            sel = head.select(x=x, y=y, z=z, facing=((out, 0.0, 0.0), 0.7))
            if sel.num_faces:
                ears[side] = sel
                break
            sel.release()
    return ears


def create_face(
    model: Model,
    head: Selection,
    spec: FaceSpec,
    *,
    ears: bool = True,
    max_refinements: int = MAX_REFINEMENTS,
) -> Selection:
    """A nose, a chin and (with ``ears``, where they fit) two ears on ``head``.

    Returns the named ``nose`` selection (a child of ``face``, the front patches it
    and the ``chin`` grow from, a child of ``head``). Raises
    `ThresholdNotReachedError` when the nose's or the chin's patch holds no face
    after ``max_refinements`` levels.
    """
    sides = ear_footprints(head) if ears else {}
    nose, chin = feature_patches(model, head, max_refinements)
    narrow(model, nose, chin)
    root = nose.bounding_box()[1][2]
    chin_depth, nose_depth = CHIN_DEPTH * spec.head_height, NOSE_DEPTH * spec.head_height
    caps = model.extrude(nose | chin, (0.0, 0.0, chin_depth))
    model.extrude(caps & nose, (0.0, 0.0, nose_depth - chin_depth))
    named = nose.select(name="nose")
    chin.select(name="chin")
    wedge(model, named, root, nose_depth)
    for side, ear in sides.items():
        out = 1.0 if side == "left" else -1.0
        model.extrude(ear, (out * EAR_DEPTH * spec.head_height, 0.0, 0.0))
        ear.select(name=f"{side}_ear")
    return named
