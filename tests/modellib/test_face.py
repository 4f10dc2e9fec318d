"""A face on the head (issue 14 item 5; `modellib.recipes.face`).

Measured on the model's own parts: the part tree, the nose standing out of the face
around it, the chin and jaw line in the head's side outline, the ears standing out
of the head's sides, and the whole figure as a solid around them.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from solids import check_parts, check_solid

from modellib import Model, recipes
from modellib.errors import ThresholdNotReachedError
from modellib.recipes.face import FaceSpec, create_face

DETAIL = [{}, {"smooth_levels": 0}, {"torso_cells": 2}, {"torso_cells": 24}]
FACE_PARTS = ("face", "nose", "chin", "left_ear", "right_ear")


def human(**values) -> Model:
    return recipes.build("human", **values)


def vertices(model: Model, name: str) -> np.ndarray:
    return model.vertices[model.selection(name).vertex_indices()]


def nose_proud(model: Model) -> float:
    """How far the nose's tip stands in front of the face beside it: the head's vertices
    (less the nose's) at the nose's heights, to the side of the nose."""
    nose = model.selection("nose")
    lo, hi = nose.bounding_box()
    half = max(-lo[0], hi[0])
    head = model.selection("head").vertex_indices()
    beside = model.vertices[np.setdiff1d(head, nose.vertex_indices())]
    near = (np.abs(beside[:, 0]) >= half) & (beside[:, 1] >= lo[1]) & (beside[:, 1] <= hi[1])
    return float(hi[2] - beside[near, 2].max())


def side_outline(model: Model, n: int = 40) -> np.ndarray:
    """(k, 2) the front of the side view near the middle (|x| < 1 cm): for slabs of the
    head's height from just under it to its top, (height as a fraction of the head's
    from its bottom, the front's reach z)."""
    lo, hi = model.selection("head").bounding_box()
    v = vertices(model, "neck")  # the neck's part tree holds the head and its face
    v = v[np.abs(v[:, 0]) < 0.01]
    edges = np.linspace(lo[1] - 0.02, hi[1], n + 1)
    out = []
    for a, b in itertools.pairwise(edges):
        z = v[(v[:, 1] >= a) & (v[:, 1] < b), 2]
        if len(z):
            out.append(((0.5 * (a + b) - lo[1]) / (hi[1] - lo[1]), z.max()))
    return np.array(out)


# ---- the part tree -------------------------------------------------------------------------


@pytest.mark.parametrize("values", DETAIL)
def test_the_head_holds_a_face_with_nose_and_chin_and_two_ears(values):
    model = human(**values)
    head = model.hierarchy()["torso"]["neck"]["head"]
    assert head == {"face": {"nose": {}, "chin": {}}, "left_ear": {}, "right_ear": {}}
    check_parts(model)


# ---- the nose ------------------------------------------------------------------------------


@pytest.mark.parametrize("values", DETAIL)
def test_the_nose_stands_a_centimetre_proud_of_the_face(values):
    assert nose_proud(human(**values)) >= 0.01


def test_the_nose_is_centred_between_mouth_and_brow():
    model = human()
    lo, hi = model.selection("nose").bounding_box()
    head_lo, head_hi = model.selection("head").bounding_box()
    assert lo[0] == pytest.approx(-hi[0], abs=1e-9)
    t = (np.array([lo[1], hi[1]]) - head_lo[1]) / (head_hi[1] - head_lo[1])
    assert 0.25 <= t[0] < t[1] <= 0.75, t
    assert hi[0] - lo[0] <= 0.5 * (head_hi[0] - head_lo[0])


# ---- chin and jaw in the side outline ------------------------------------------------------


@pytest.mark.parametrize("values", [{}, {"torso_cells": 24}])
def test_the_side_outline_has_a_chin_forward_of_the_mouth_and_the_jaw_line(values):
    outline = side_outline(human(**values))
    t, z = outline.T
    low = (t > 0.05) & (t < 0.3)
    chin = np.argmax(np.where(low, z, -np.inf))
    above = (t > t[chin]) & (t < 0.4)
    mouth = z[above].min()
    bottom = z[np.argmin(np.abs(t))]  # where the head meets the neck
    assert z[chin] - mouth >= 0.003, "a chin: the outline falls back above it"
    assert z[chin] - bottom >= 0.015, "a jaw line: the outline runs back under the chin"
    nose = z[(t > 0.4) & (t < 0.65)].max()
    assert nose - z[chin] >= 0.01, "the nose stands out further than the chin"


# ---- the ears ------------------------------------------------------------------------------


@pytest.mark.parametrize("values", DETAIL)
def test_the_ears_stand_out_of_the_sides_and_mirror_each_other(values):
    model = human(**values)
    head = model.selection("head")
    head_lo, head_hi = head.bounding_box()
    for side, out in (("left", 1.0), ("right", -1.0)):
        ear = model.selection(f"{side}_ear")
        lo, hi = ear.bounding_box()
        rest = model.vertices[np.setdiff1d(head.vertex_indices(), ear.vertex_indices())]
        band = (rest[:, 1] >= lo[1]) & (rest[:, 1] <= hi[1]) & (out * rest[:, 0] > 0)
        reach = (hi[0] if out > 0 else -lo[0]) - np.abs(rest[band, 0]).max()
        assert reach >= 0.005, (side, reach)
        height = ((lo[1] + hi[1]) / 2 - head_lo[1]) / (head_hi[1] - head_lo[1])
        assert 0.3 <= height <= 0.8, (side, height)
        assert (lo[2] + hi[2]) / 2 < (head_lo[2] + head_hi[2]) / 2, "behind the middle"
    (llo, lhi), (rlo, rhi) = (model.selection(f"{s}_ear").bounding_box() for s in ("left", "right"))
    np.testing.assert_allclose(rlo, lhi * (-1, 1, 1) * (1, 0, 0) + llo * (0, 1, 1), atol=1e-9)
    np.testing.assert_allclose(rhi, llo * (-1, 1, 1) * (1, 0, 0) + lhi * (0, 1, 1), atol=1e-9)


# ---- the whole figure ----------------------------------------------------------------------


@pytest.mark.parametrize("values", DETAIL)
def test_the_face_is_a_valid_part_of_one_solid(values):
    model = human(**values)
    check_solid(model)
    mask = np.zeros(model.num_faces, dtype=bool)
    for name, sel in model.selections.items():
        if name in FACE_PARTS:
            mask |= sel.face_mask()
    head = model.selection("head").face_mask()
    assert not np.any(mask & ~head), "the face parts lie in the head"
    assert not mask[model.self_intersections()].any(), "the face's faces intersect"


# ---- create_face alone ---------------------------------------------------------------------


def box_head(cells: tuple[int, int, int] = (1, 5, 1)) -> tuple[Model, object]:
    model = Model.box((0.16, 0.225, 0.19), cells=cells, center=(0.0, 0.1125, 0.0))
    return model, model.select(name="head")


def test_create_face_on_a_box_head():
    model, head = box_head()
    nose = create_face(model, head, FaceSpec(0.225))
    assert nose.name == "nose"
    assert model.hierarchy() == {
        "head": {"face": {"nose": {}, "chin": {}}, "left_ear": {}, "right_ear": {}}
    }
    assert model.is_closed() and model.is_manifold() and model.is_consistently_oriented()
    assert len(model.self_intersections()) == 0
    assert nose.bounding_box()[1][2] - 0.095 == pytest.approx(0.11 * 0.225, abs=1e-9)


def test_create_face_raises_when_the_front_cannot_be_refined_enough():
    model, head = box_head()  # a front one face wide needs two levels for the nose
    with pytest.raises(ThresholdNotReachedError, match="nose or chin"):
        create_face(model, head, FaceSpec(0.225), max_refinements=1)


def test_face_spec_rejects_a_flat_head():
    with pytest.raises(ValueError, match="positive"):
        FaceSpec(-1.0)
