"""Model construction, validation, reading and the mesh checks."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from modellib import Faces, Model
from modellib.errors import InvalidFaceError, InvalidMeshError

cells = st.tuples(*[st.integers(1, 6)] * 3)
sizes = st.tuples(*[st.floats(0.1, 10.0)] * 3)


@given(cells, sizes)
def test_box_is_a_closed_outward_quad_box(n, size):
    nx, ny, nz = n
    m = Model.box(size=size, cells=n, center=(1.0, -2.0, 3.0))
    assert m.num_faces == 2 * (nx * ny + ny * nz + nx * nz)
    assert np.all(m.face_sizes == 4)
    assert m.is_closed() and m.is_manifold() and m.is_consistently_oriented()
    assert m.euler_characteristic() == 2
    assert m.num_components() == 1
    assert m.signed_volume() == pytest.approx(np.prod(size), rel=1e-12)
    lo, hi = m.vertices.min(axis=0), m.vertices.max(axis=0)
    np.testing.assert_allclose(hi - lo, size, rtol=1e-12)
    np.testing.assert_allclose((hi + lo) / 2, (1.0, -2.0, 3.0), atol=1e-12)
    # outward: every face normal points away from the centre
    centers = np.add.reduceat(m.vertices[m.corners], m.offsets[:-1]) / 4
    assert np.all(np.einsum("ij,ij->i", m.face_normals(), centers - (1.0, -2.0, 3.0)) > 0)
    # V - E + F = 2 with E = 2F for a closed quad mesh
    assert m.num_vertices == m.num_faces + 2


def test_block_breakpoints_give_exact_coordinates():
    xs, ys, zs = [0, 0.1, 0.35, 1.0], [0, 2.0], [-1, 0, 0.5]
    m = Model.block(xs, ys, zs)
    for axis, b in enumerate((xs, ys, zs)):
        assert set(np.unique(m.vertices[:, axis])) == set(b)
    assert m.signed_volume() == pytest.approx(1.0 * 2.0 * 1.5)


def test_from_arrays_accepts_ngons_triangles_and_csr():
    # hexagonal prism: two hexagons and six quads
    ang = np.arange(6) * np.pi / 3
    ring = np.stack([np.cos(ang), np.zeros(6), np.sin(ang)], axis=1)
    v = np.concatenate([ring, ring + (0, 1, 0)])
    bottom = list(range(6))
    top = list(range(11, 5, -1))
    sides = [[i, i + 6, (i + 1) % 6 + 6, (i + 1) % 6] for i in range(6)]
    m = Model.from_arrays(v, [bottom, top, *sides])
    assert sorted(m.face_sizes.tolist()) == [4] * 6 + [6, 6]
    assert m.is_closed() and m.is_consistently_oriented() and m.euler_characteristic() == 2
    area = 6 * np.sqrt(3) / 4
    assert abs(m.signed_volume()) == pytest.approx(area)
    again = Model.from_arrays(m.vertices, m.faces)
    np.testing.assert_array_equal(again.corners, m.corners)
    tris = Model.from_arrays(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]],
        np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]),
    )
    assert tris.is_closed() and tris.signed_volume() == pytest.approx(1 / 6)


def test_reading_api():
    m = Model.box(cells=(2, 1, 1))
    assert not m.vertices.flags.writeable
    with pytest.raises(ValueError):
        m.vertices[0, 0] = 5.0
    assert len(m.faces) == m.num_faces == 10
    assert [len(f) for f in m.faces] == [4] * 10
    np.testing.assert_array_equal(m.faces[3], m.corners[12:16])
    assert isinstance(m.faces, Faces)
    tri, tri_face = m.triangles()
    assert tri.shape == (20, 3) and np.bincount(tri_face).tolist() == [2] * 10
    tm = m.to_trimesh()
    assert tm.is_watertight and tm.volume == pytest.approx(1.0)
    assert m.topology.valence.sum() == 2 * m.topology.num_edges


def test_copy_is_independent():
    m = Model.box(cells=(2, 2, 2))
    m.select(y=(0.99, 1), name="top").select(x=(0, 0.5), name="top_left")
    c = m.copy()
    assert c.hierarchy() == m.hierarchy() == {"top": {"top_left": {}}}
    c.translate((1, 0, 0))
    assert m.vertices[:, 0].min() == -0.5 and c.vertices[:, 0].min() == 0.5
    np.testing.assert_array_equal(
        c.selection("top").face_indices(), m.selection("top").face_indices()
    )


def test_transform_and_translate():
    m = Model.box()
    top = m.select(y=(0.99, 1))
    m.translate((0, 1, 0), selection=top)
    assert m.signed_volume() == pytest.approx(2.0)
    m.transform(np.diag([2.0, 1.0, 1.0]))
    assert m.signed_volume() == pytest.approx(4.0)
    with pytest.raises(ValueError, match="determinant"):
        m.transform(np.diag([-1.0, 1.0, 1.0]))
    with pytest.raises(ValueError, match="offset"):
        m.translate((np.nan, 0, 0))


def test_append_keeps_named_hierarchy():
    a = Model.box()
    a.select(y=(0.99, 1), name="a_top")
    b = Model.box(center=(3, 0, 0))
    b.select(name="b").select(y=(0.99, 1), name="b_top")
    appended = a.append(b)
    assert appended.num_faces == 6
    assert a.hierarchy() == {"a_top": {}, "b": {"b_top": {}}}
    assert a.num_components() == 2 and a.euler_characteristic() == 4
    assert a.selection("b_top").num_faces == 1
    assert a.signed_volume() == pytest.approx(2.0)


BAD_FACES = [
    ([[0, 1]], "face 0 has fewer than 3"),
    ([[0, 1, 2], [0, 1, 9]], "face 1 has a vertex index out of range"),
    ([[0, 1, 2], [0, 1, -1]], "face 1 has a vertex index out of range"),
    ([[0, 1, 2], [3, 1, 3]], "face 1 repeats a vertex"),
]


@pytest.mark.parametrize(("faces", "message"), BAD_FACES)
def test_from_arrays_names_the_first_bad_face(faces, message):
    v = np.eye(4, 3)
    with pytest.raises(InvalidFaceError, match=message):
        Model.from_arrays(v, faces)


def test_from_arrays_rejects_non_finite_and_bad_shapes():
    v = np.eye(4, 3)
    v[3, 1] = np.nan
    with pytest.raises(ValueError, match="face 1 uses a vertex with non-finite"):
        Model.from_arrays(v, [[0, 1, 2], [1, 2, 3]])
    with pytest.raises(InvalidMeshError, match="vertices"):
        Model.from_arrays(np.zeros((4, 2)), [[0, 1, 2]])


@pytest.mark.parametrize(
    ("kwargs", "param"),
    [
        ({"size": (1, 0, 1)}, "size"),
        ({"size": (1, np.inf, 1)}, "size"),
        ({"cells": (1, 0, 1)}, "cells"),
        ({"cells": (1, 1.5, 1)}, "cells"),
        ({"center": (0, 0)}, "center"),
    ],
)
def test_box_bad_input(kwargs, param):
    with pytest.raises(ValueError, match=param):
        Model.box(**kwargs)
