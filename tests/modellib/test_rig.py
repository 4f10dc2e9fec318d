"""The rig of every recipe: a joint per part, inside the solid, and a valid skin."""

from __future__ import annotations

import numpy as np
import pytest

from modellib import Model, recipes
from modellib.partition import assign_parts
from modellib.rig import MAX_INFLUENCES, QUANTUM, build_rig, subtree_matrix, top_weights

RIGGED = ["human", "egg_human", "quadruped", "luggage"]


def winding_numbers(points: np.ndarray, vertices: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Generalised winding numbers (P,) of ``points`` (P, 3) (Van Oosterom–Strackee)."""
    a, b, c = (vertices[tri[:, k]][None] - points[:, None] for k in range(3))
    la, lb, lc = (np.linalg.norm(x, axis=2) for x in (a, b, c))
    det = np.einsum("pti,pti->pt", a, np.cross(b, c))
    den = la * lb * lc + np.einsum("pti,pti->pt", a, b) * lc
    den += np.einsum("pti,pti->pt", b, c) * la + np.einsum("pti,pti->pt", c, a) * lb
    return np.arctan2(det, den).sum(axis=1) / (2.0 * np.pi)


@pytest.fixture(scope="module", params=recipes.names())
def built(request):
    model = recipes.build(request.param)
    return request.param, model, build_rig(model)


def test_every_part_has_a_joint_in_the_part_tree(built):
    _, model, rig = built
    parts = assign_parts(model)
    assert rig.names == parts.names
    np.testing.assert_array_equal(rig.parents, parts.parents)
    assert rig.joints.shape == (len(parts.names), 3)
    assert np.isfinite(rig.joints).all()


def test_joints_are_inside_the_solid(built):
    name, model, rig = built
    tri, _ = model.triangles()
    w = winding_numbers(rig.joints, model.vertices, tri)
    outside = [rig.names[j] for j in np.flatnonzero(w < 0.5)]
    assert not outside, (name, outside)


def test_every_vertex_is_weighted(built):
    _, model, rig = built
    w, idx = rig.weights, rig.indices
    assert w.shape == idx.shape == (model.num_vertices, MAX_INFLUENCES)
    assert (w >= 0).all() and (idx >= 0).all() and (idx < rig.num_joints).all()
    np.testing.assert_array_equal(w.astype(np.float32).sum(axis=1, dtype=np.float32), 1.0)
    np.testing.assert_array_equal(w * QUANTUM, np.round(w * QUANTUM))
    assert (np.diff(w, axis=1) <= 0).all(), "heaviest first"
    assert (idx[w == 0] == 0).all(), "unused slots hold joint 0"
    used = np.where(w > 0, idx, -1 - np.arange(MAX_INFLUENCES))
    assert (np.sort(used, axis=1)[:, 1:] != np.sort(used, axis=1)[:, :-1]).all(), "no repeats"


def test_vertices_follow_their_parts(built):
    """A vertex's heaviest joint is its own part's, its parent's or a child's."""
    _, model, rig = built
    parts = assign_parts(model)
    tri, tri_face = model.triangles()
    own = np.zeros(model.num_vertices, dtype=np.int64)
    own[tri.ravel()] = np.repeat(parts.face_part[tri_face], 3)
    below = subtree_matrix(rig.parents)
    top = rig.indices[:, 0]
    related = below[top, own] | below[own, top] | (rig.parents[own] == rig.parents[top])
    assert related.mean() == 1.0


@pytest.mark.parametrize("name", RIGGED)
def test_the_rig_is_deterministic(name):
    a, b = build_rig(recipes.build(name)), build_rig(recipes.build(name))
    for field in ("joints", "indices", "weights", "parents"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def test_a_model_without_selections_has_one_root_joint():
    box = Model.box(cells=(2, 2, 2))
    rig = build_rig(box)
    assert rig.names == ("model",)
    np.testing.assert_allclose(rig.joints, [[0.0, 0.0, 0.0]], atol=1e-12)
    np.testing.assert_array_equal(rig.weights[:, 0], 1.0)


def test_top_weights_keep_four_and_sum_to_one_exactly():
    third = 1 / 3
    w = np.array([[0.5, 0.3, 0.2, 0, 0], [0.1, 0.1, 0.1, 0.1, 0.6], [third, third, third, 0, 0]])
    idx, val = top_weights(w)
    assert idx[1, 0] == 4 and val[1, 0] > val[1, 1]
    np.testing.assert_array_equal(val.sum(axis=1), 1.0)
    np.testing.assert_array_equal(val[2] * QUANTUM, [21846, 21845, 21845, 0])
    np.testing.assert_array_equal(idx[2], [0, 1, 2, 0])
