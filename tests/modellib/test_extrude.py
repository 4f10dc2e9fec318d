"""Face-region extrusion: the `extrude_faces` kernel and `Model.extrude` (spec §2)."""

import warnings

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from modellib import Model
from modellib.errors import (
    DuplicateSelectionNameError,
    EmptySelectionError,
    NonManifoldError,
    OrientationError,
    SelectionError,
)
from modellib.ops.extrude import extrude_faces
from modellib.topology import Topology, face_area_vectors, signed_volume

vectors = st.tuples(*[st.floats(-2.0, 2.0)] * 3).filter(lambda d: np.linalg.norm(d) > 1e-3)
small_cells = st.tuples(*[st.integers(1, 3)] * 3)


# ---- independent oracles (plain Python over face tuples) ---------------------------


def face_lists(corners, offsets):
    return [
        tuple(int(x) for x in corners[offsets[i] : offsets[i + 1]]) for i in range(len(offsets) - 1)
    ]


def half_edges(face):
    return [(face[i], face[(i + 1) % len(face)]) for i in range(len(face))]


def num_edges(faces):
    return len({frozenset(e) for f in faces for e in half_edges(f)})


def region_boundary_half_edges(faces, region):
    inside = {e for f, r in zip(faces, region, strict=True) if r for e in half_edges(f)}
    return [e for e in sorted(inside) if (e[1], e[0]) not in inside]


def boundary_corners(faces, region):
    """Count (vertex, fan) pairs on the region boundary, fans found by plain union-find."""
    boundary = region_boundary_half_edges(faces, region)
    touched = {v for e in boundary for v in e}
    count = 0
    for v in sorted(touched):
        at_v = [i for i, f in enumerate(faces) if region[i] and v in f]
        parent = {i: i for i in at_v}

        def root(i, parent=parent):
            while parent[i] != i:
                i = parent[i]
            return i

        for i in at_v:
            for j in at_v:
                if any(
                    (v, w) in half_edges(faces[i])
                    for w in faces[j]
                    if (w, v) in half_edges(faces[j])
                ):
                    parent[root(i)] = root(j)
        fans = {root(i) for i in at_v if any(v in e for e in half_edges(faces[i]) if e in boundary)}
        count += len(fans)
    return count


def check_mesh(vertices, corners, offsets, chi, closed):
    topo = Topology(len(vertices), corners, offsets)
    assert topo.is_manifold()
    assert topo.is_consistently_oriented()
    assert topo.is_closed() == closed
    assert topo.euler_characteristic() == chi
    assert topo.used_vertices.all()


def open_grid(n=3):
    """An n x n quad grid in the z = 0 plane, faces CCW seen from +z."""
    ij = np.stack(np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"), -1)
    vertices = np.concatenate([ij.reshape(-1, 2).astype(float), np.zeros(((n + 1) ** 2, 1))], 1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    quads = np.stack([idx[:-1, :-1], idx[1:, :-1], idx[1:, 1:], idx[:-1, 1:]], -1).reshape(-1, 4)
    return Model.from_arrays(vertices, quads)


def hexagon_prism(radius=1.0, height=2.0):
    """A prism on a regular hexagon in the y = 0 plane: two hexagons and six quads."""
    t = np.arange(6) * np.pi / 3
    ring = np.stack([radius * np.cos(t), np.zeros(6), radius * np.sin(t)], 1)
    vertices = np.concatenate([ring, ring + (0, height, 0)])
    # increasing angle runs clockwise seen from +y, so the bottom keeps it, the top reverses
    faces = [list(range(11, 5, -1)), list(range(6))]
    faces += [[(i + 1) % 6, i, i + 6, (i + 1) % 6 + 6] for i in range(6)]
    return Model.from_arrays(vertices, faces)


HEX_AREA = 3 * np.sqrt(3) / 2


# ---- kernel properties --------------------------------------------------------------


@settings(max_examples=40, deadline=None)
@given(small_cells, vectors, st.data())
def test_any_face_subset_of_a_box_keeps_a_closed_oriented_manifold(cells, d, data):
    m = Model.box(cells=cells)
    v, c, o = m.vertices, m.corners, m.offsets
    region = np.array(
        data.draw(st.lists(st.booleans(), min_size=m.num_faces, max_size=m.num_faces))
    )
    assume(region.any())
    out = extrude_faces(v, c, o, region, d)

    faces = face_lists(c, o)
    boundary = region_boundary_half_edges(faces, region)
    e_b, c_b = len(boundary), boundary_corners(faces, region)
    assert len(out.offsets) - 1 == m.num_faces + e_b
    assert len(out.vertices) == m.num_vertices + c_b
    assert num_edges(face_lists(out.corners, out.offsets)) == num_edges(faces) + e_b + c_b
    assert c_b == e_b
    check_mesh(out.vertices, out.corners, out.offsets, chi=2, closed=True)

    np.testing.assert_array_equal(out.caps, np.flatnonzero(region))
    np.testing.assert_array_equal(out.sides, np.arange(m.num_faces, m.num_faces + e_b))
    np.testing.assert_array_equal(out.parents[: m.num_faces], np.arange(m.num_faces))
    assert out.translated_components == (1 if region.all() else 0)

    # positions: untouched faces keep vertices and positions; caps are old + d exactly
    d = np.asarray(d)
    face = np.repeat(np.arange(m.num_faces), m.face_sizes)
    keep = ~region[face]
    np.testing.assert_array_equal(out.corners[: len(c)][keep], c[keep])
    np.testing.assert_array_equal(out.vertices[c[keep]], v[c[keep]])
    cap_corners = out.corners[: len(c)][~keep]
    np.testing.assert_array_equal(out.vertices[cap_corners], v[c[~keep]] + d)
    # side quads (a, b, b', a') on boundary half-edges a -> b of their parent face
    sides = out.corners[len(c) :].reshape(-1, 4)
    assert {(a, b) for a, b in sides[:, :2].tolist()} == set(boundary)
    for (a, b, _, _), parent in zip(sides.tolist(), out.parents[out.sides], strict=True):
        assert region[parent] and (a, b) in half_edges(faces[parent])
    np.testing.assert_array_equal(out.vertices[sides[:, :2]], v[sides[:, :2]])
    np.testing.assert_array_equal(out.vertices[sides[:, 3]], v[sides[:, 0]] + d)
    np.testing.assert_array_equal(out.vertices[sides[:, 2]], v[sides[:, 1]] + d)

    # volume change: the region's swept prisms, (sum of area vectors) . d
    area = face_area_vectors(v, c, o)[region].sum(axis=0)
    assert signed_volume(out.vertices, out.corners, out.offsets) == pytest.approx(
        1.0 + area @ d, abs=1e-9
    )


@settings(max_examples=40, deadline=None)
@given(
    st.tuples(*[st.integers(1, 5)] * 3),
    st.tuples(*[st.floats(0.2, 5.0)] * 3),
    st.integers(0, 5),
    vectors,
    st.data(),
)
def test_planar_region_volume_change_is_area_times_normal_component(cells, size, side, d, data):
    axis, high = side // 2, side % 2 == 1
    u, w = (axis + 1) % 3, (axis + 2) % 3
    u0 = data.draw(st.integers(0, cells[u] - 1))
    u1 = data.draw(st.integers(u0 + 1, cells[u]))
    w0 = data.draw(st.integers(0, cells[w] - 1))
    w1 = data.draw(st.integers(w0 + 1, cells[w]))
    m = Model.box(size=size, cells=cells)
    # region from face centroids: the cells [u0, u1) x [w0, w1) of the chosen side
    cell = np.asarray(size) / cells
    centers = np.add.reduceat(m.vertices[m.corners], m.offsets[:-1]) / 4
    local = (centers + np.asarray(size) / 2) / cell
    plane = size[axis] / 2 if high else -size[axis] / 2
    region = (
        np.isclose(centers[:, axis], plane)
        & (local[:, u] > u0)
        & (local[:, u] < u1)
        & (local[:, w] > w0)
        & (local[:, w] < w1)
    )
    count = (u1 - u0) * (w1 - w0)
    assert region.sum() == count
    normal = np.zeros(3)
    normal[axis] = 1.0 if high else -1.0
    before = m.signed_volume()
    out = extrude_faces(m.vertices, m.corners, m.offsets, region, d)
    expected = count * cell[u] * cell[w] * (normal @ np.asarray(d))
    after = signed_volume(out.vertices, out.corners, out.offsets)
    assert after - before == pytest.approx(expected, abs=1e-9 * max(1.0, np.prod(size)))
    check_mesh(out.vertices, out.corners, out.offsets, chi=2, closed=True)


@pytest.mark.parametrize(("dx", "volume"), [(0.5, 1.5), (-0.5, 0.5)])
def test_unit_cube_face_extrusion_volume(dx, volume):
    m = Model.box(center=(0.5, 0.5, 0.5))
    caps = m.extrude(m.select(x=(1, 1)), (dx, 0, 0))
    assert m.signed_volume() == pytest.approx(volume, abs=1e-15)
    assert (m.num_faces, m.num_vertices) == (10, 12)
    assert m.is_closed() and m.is_manifold() and m.is_consistently_oriented()
    assert m.euler_characteristic() == 2
    assert caps.num_faces == 1 and caps.sides.num_faces == 4
    lo, hi = caps.bounding_box()
    assert lo[0] == hi[0] == 1 + dx


def test_checkerboard_faces_touching_at_vertices_stay_vertex_manifold():
    m = Model.box(cells=(4, 1, 4), center=(0, 0, 0))
    top = m.select(y=(1, 1)).face_mask()
    centers = np.add.reduceat(m.vertices[m.corners], m.offsets[:-1]) / 4
    i = np.floor((centers[:, 0] + 0.5) * 4).astype(int)
    k = np.floor((centers[:, 2] + 0.5) * 4).astype(int)
    region = top & ((i + k) % 2 == 0)
    assert region.sum() == 8
    out = extrude_faces(m.vertices, m.corners, m.offsets, region, (0, 0.3, 0))
    # no two region faces share an edge: 4 sides and 4 fresh vertices per face
    assert len(out.offsets) - 1 == m.num_faces + 4 * 8
    assert len(out.vertices) == m.num_vertices + 4 * 8
    check_mesh(out.vertices, out.corners, out.offsets, chi=2, closed=True)


def test_stacked_extrusions_chain_through_the_caps():
    m = Model.box(center=(0.5, 0.5, 0.5))
    base = m.select(z=(1, 1))
    caps = base
    for level in range(1, 4):
        caps = m.extrude(caps, (0, 0, 0.25))
        assert caps.num_faces == 1
        assert m.signed_volume() == pytest.approx(1 + 0.25 * level, abs=1e-14)
        assert m.num_faces == 6 + 4 * level
    assert caps.parent.parent.parent is base
    lo, hi = caps.bounding_box()
    np.testing.assert_array_equal([lo[2], hi[2]], [1.75, 1.75])
    assert m.is_closed() and m.is_manifold() and m.euler_characteristic() == 2


def test_whole_closed_component_is_translated_with_a_warning():
    m = Model.box()
    other = Model.box(center=(3, 0, 0))
    second = m.append(other)
    before = m.vertices.copy()
    with pytest.warns(UserWarning, match="1 closed component"):
        caps = m.extrude(second, (0, 2, 0))
    assert caps.translated_components == 1
    assert caps.sides.num_faces == 0
    assert m.num_faces == 12 and m.num_vertices == 16
    np.testing.assert_array_equal(m.vertices[:8], before[:8])
    np.testing.assert_array_equal(m.vertices[8:], before[8:] + (0, 2, 0))
    assert m.signed_volume() == pytest.approx(2.0)
    # a region with boundary in the other component: no translation, no warning
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert m.extrude(m.select(x=(0, 0)), (-1, 0, 0)).translated_components == 0


def test_bowtie_vertex_the_translated_component_detaches():
    a = Model.box(center=(0.5, 0.5, 0.5))
    b = Model.box(center=(1.5, 1.5, 1.5))
    shared_a, shared_b = vertex_at(a, (1, 1, 1)), vertex_at(b, (1, 1, 1))
    keep = np.arange(8) != shared_b
    index_b = np.full(8, -1)
    index_b[keep] = 8 + np.arange(7)
    index_b[shared_b] = shared_a
    vertices = np.concatenate([a.vertices, b.vertices[keep]])
    faces = face_lists(a.corners, a.offsets) + [
        tuple(index_b[list(f)]) for f in face_lists(b.corners, b.offsets)
    ]
    m = Model.from_arrays(vertices, faces)
    assert not m.is_manifold()  # the two cubes meet at one vertex
    region = np.arange(12) < 6
    out = extrude_faces(m.vertices, m.corners, m.offsets, region, (-1, 0, 0))
    assert out.translated_components == 1
    assert len(out.offsets) - 1 == 12 and len(out.vertices) == 15 + 1
    check_mesh(out.vertices, out.corners, out.offsets, chi=4, closed=True)
    np.testing.assert_array_equal(out.vertices[out.corners[24:]], m.vertices[m.corners[24:]])
    np.testing.assert_array_equal(
        out.vertices[out.corners[:24]], m.vertices[m.corners[:24]] + (-1, 0, 0)
    )


def test_bowtie_vertex_with_region_on_both_sides_keeps_the_side_walls_in_place():
    # a lone quad (open, so all four edges are boundary) shares a corner with a cube
    cube = Model.box(center=(0.5, 0.5, 0.5))
    corner = vertex_at(cube, (1, 1, 1))
    vertices = np.concatenate([cube.vertices, [(2, 1, 1), (2, 2, 1), (1, 2, 1)]])
    faces = [*face_lists(cube.corners, cube.offsets), (corner, 8, 9, 10)]
    m = Model.from_arrays(vertices, faces)
    out = extrude_faces(m.vertices, m.corners, m.offsets, np.ones(7, bool), (0, 0, 0.5))
    assert out.translated_components == 1  # the cube; the quad has four sides
    assert len(out.offsets) - 1 == 7 + 4
    # the shared vertex keeps its place for the quad's walls; both fans get copies
    assert len(out.vertices) == 11 + 4 + 1
    sides = out.corners[len(m.corners) :].reshape(-1, 4)
    np.testing.assert_array_equal(out.vertices[sides[:, :2]], m.vertices[sides[:, :2]])
    np.testing.assert_array_equal(
        out.vertices[out.corners[: len(m.corners)]], m.vertices[m.corners] + (0, 0, 0.5)
    )
    check_mesh(out.vertices, out.corners, out.offsets, chi=2 + 1, closed=False)


def test_open_grid_all_and_center():
    m = open_grid(3)
    boundary = {frozenset(e) for e in m.topology.edges[m.topology.boundary_edges].tolist()}
    out = extrude_faces(m.vertices, m.corners, m.offsets, np.ones(9, bool), (0, 0, 1))
    assert (len(out.offsets) - 1, len(out.vertices)) == (9 + 12, 16 + 12)
    check_mesh(out.vertices, out.corners, out.offsets, chi=1, closed=False)
    t = Topology(len(out.vertices), out.corners, out.offsets)
    assert {frozenset(e) for e in t.edges[t.boundary_edges].tolist()} == boundary
    assert out.translated_components == 0

    center = np.zeros(9, bool)
    center[4] = True
    out = extrude_faces(m.vertices, m.corners, m.offsets, center, (0, 0, -0.5))
    assert (len(out.offsets) - 1, len(out.vertices)) == (9 + 4, 16 + 4)
    check_mesh(out.vertices, out.corners, out.offsets, chi=1, closed=False)


@pytest.mark.parametrize("d", [(0, 0.5, 0), (0.3, 1.0, -0.2), (0, -0.5, 0)])
def test_hexagon_cap_of_a_prism(d):
    m = hexagon_prism()
    assert m.signed_volume() == pytest.approx(HEX_AREA * 2.0)
    top = m.select(y=(1, 1))
    assert top.num_faces == 1 and m.face_sizes[top.face_indices()[0]] == 6
    caps = m.extrude(top, d)
    assert (m.num_faces, m.num_vertices) == (14, 18)
    assert caps.sides.num_faces == 6
    assert m.signed_volume() == pytest.approx(HEX_AREA * (2.0 + d[1]), abs=1e-12)
    assert m.is_closed() and m.is_manifold() and m.is_consistently_oriented()
    assert m.euler_characteristic() == 2


def test_region_as_indices_and_determinism():
    m = Model.box(cells=(3, 2, 2))
    idx = m.select(x=(0.3, 1), y=(1, 1)).face_indices()
    mask = np.zeros(m.num_faces, bool)
    mask[idx] = True
    runs = [
        extrude_faces(m.vertices, m.corners, m.offsets, r, (0.1, 0.4, 0)) for r in (idx, mask, mask)
    ]
    for other in runs[1:]:
        for field in ("vertices", "corners", "offsets", "parents", "caps", "sides"):
            np.testing.assert_array_equal(getattr(runs[0], field), getattr(other, field))


# ---- Model.extrude: labels and selections -------------------------------------------


def test_labels_are_inherited_and_the_named_label_is_a_child():
    m = Model.box(cells=(2, 2, 2))
    torso = m.select(name="torso")
    arm_base = torso.select(x=(1, 1), y=(0.5, 1), name="arm_base")
    faces_before = m.num_faces
    caps = m.extrude(arm_base, (0.4, 0, 0), label="arm")
    arm = m.selection("arm")
    assert arm.parent is arm_base and caps.parent is arm_base and caps.sides.parent is arm_base
    new = np.zeros(m.num_faces, bool)
    new[faces_before:] = True
    np.testing.assert_array_equal(arm.face_mask(), caps.face_mask() | caps.sides.face_mask())
    np.testing.assert_array_equal(caps.sides.face_mask(), new)
    # new geometry inherits the region's labels
    assert torso.face_mask().all()
    assert np.all(arm_base.face_mask()[new])
    assert arm_base.num_faces == 2 + 6  # its 2 faces (now caps) and their 6 sides
    # child ⊆ parent for every named pair, and for the anonymous results
    for sel in [*m.selections.values(), caps, caps.sides]:
        parent = sel.parent.face_mask()
        assert not np.any(sel.face_mask() & ~parent)
    # the caps chain: extruding them again is a child of the caps
    tip = m.extrude(caps, (0.4, 0, 0), label="hand")
    assert m.selection("hand").parent is caps and tip.parent is caps
    assert np.all(m.selection("arm").face_mask()[m.selection("hand").face_mask()])
    assert m.is_closed() and m.is_manifold() and m.euler_characteristic() == 2


def grid_torso(nx, ny, nz, size):
    """Algorithm 2: one cell, then extrude front, right and bottom faces cell by cell."""
    step = np.asarray(size) / (nx, ny, nz)
    m = Model.box(size=step)
    for _ in range(nz - 1):
        m.extrude(m.select(z=(1, 1)), (0, 0, step[2]))
    for _ in range(nx - 1):
        m.extrude(m.select(x=(1, 1)), (step[0], 0, 0))
    for _ in range(ny - 1):
        m.extrude(m.select(y=(0, 0)), (0, -step[1], 0))
    return m, step


def lattice_faces(m, origin, step):
    """Faces as sorted rows of integer lattice points, each rotated to start at its smallest."""
    ijk = np.rint((m.vertices - origin) / step).astype(np.int64)
    np.testing.assert_allclose(m.vertices, origin + ijk * step, atol=1e-12)
    key = (ijk[:, 0] * 1000 + ijk[:, 1]) * 1000 + ijk[:, 2]
    quads = key[m.corners].reshape(-1, 4)
    start = np.argmin(quads, axis=1)
    rolled = np.take_along_axis(quads, (start[:, None] + np.arange(4)) % 4, axis=1)
    return rolled[np.lexsort(rolled.T[::-1])]


def test_torso_by_85_extrusions_equals_the_grid_block():
    nx, ny, nz = 28, 40, 20
    size = (0.398, 0.611, 0.288)
    m, step = grid_torso(nx, ny, nz, size)
    faces = 2 * (nx * ny + ny * nz + nx * nz)
    assert m.num_faces == faces and m.num_vertices == faces + 2
    assert np.all(m.face_sizes == 4)
    assert m.is_closed() and m.is_manifold() and m.is_consistently_oriented()
    assert m.euler_characteristic() == 2
    lo, hi = m.vertices.min(axis=0), m.vertices.max(axis=0)
    np.testing.assert_allclose(hi - lo, size, atol=1e-12)
    assert m.signed_volume() == pytest.approx(np.prod(size), rel=1e-12)
    xs, ys, zs = (lo[i] + step[i] * np.arange(n + 1) for i, n in enumerate((nx, ny, nz)))
    block = Model.block(xs, ys, zs)
    np.testing.assert_array_equal(lattice_faces(m, lo, step), lattice_faces(block, lo, step))


# ---- bad input ------------------------------------------------------------------------


def cube_with(extra_vertices, extra_faces, flip=None):
    m = Model.box(center=(0.5, 0.5, 0.5))
    faces = face_lists(m.corners, m.offsets)
    if flip is not None:
        faces[flip] = faces[flip][::-1]
    return Model.from_arrays(
        np.concatenate([m.vertices, np.reshape(extra_vertices, (-1, 3))]), faces + extra_faces
    )


@pytest.mark.parametrize(
    "vector",
    [(1, 0), [[1, 0, 0]], "abc", (np.nan, 0, 0), (0, np.inf, 0), (0, 0, 0), None],
)
def test_bad_vector_names_the_parameter(vector):
    m = Model.box()
    with pytest.raises(ValueError, match="vector"):
        extrude_faces(m.vertices, m.corners, m.offsets, np.ones(6, bool), vector)
    with pytest.raises(ValueError, match="vector"):
        m.extrude(m.select(x=(1, 1)), vector)
    assert m.num_faces == 6


@pytest.mark.parametrize("region", [np.ones(5, bool), np.ones((6, 1), bool), [7], [0.5]])
def test_bad_region_names_the_parameter(region):
    m = Model.box()
    with pytest.raises(ValueError, match="region"):
        extrude_faces(m.vertices, m.corners, m.offsets, region, (1, 0, 0))


def test_empty_region_raises():
    m = Model.box()
    with pytest.raises(EmptySelectionError):
        extrude_faces(m.vertices, m.corners, m.offsets, np.zeros(6, bool), (1, 0, 0))
    with pytest.raises(EmptySelectionError):
        m.extrude(m.select(x=(0.2, 0.8)), (1, 0, 0))


def vertex_at(m, point):
    return int(np.flatnonzero(np.all(m.vertices == point, axis=1))[0])


@pytest.mark.parametrize(
    ("edge", "raises"),
    [
        (((1, 0, 0), (1, 1, 0)), True),  # an edge of the region face
        (((1, 0, 0), (0, 0, 0)), True),  # an edge that touches a region vertex
        (((0, 0, 0), (0, 1, 0)), False),  # far from the region
    ],
)
def test_non_manifold_edge_in_or_around_the_region_raises(edge, raises):
    cube = Model.box(center=(0.5, 0.5, 0.5))
    a, b = (vertex_at(cube, p) for p in edge)
    fin = cube_with([(0.5, 0.4, 0.5), (0.5, 0.6, 0.5)], [[a, b, 9, 8]])
    region = fin.select(x=(1, 1))
    assert region.num_faces == 1
    if raises:
        with pytest.raises(NonManifoldError, match="3 faces"):
            fin.extrude(region, (1, 0, 0))
    else:
        assert fin.extrude(region, (1, 0, 0)).sides.num_faces == 4


def test_inconsistent_orientation_at_the_region_raises():
    m = Model.box(center=(0.5, 0.5, 0.5))
    x1 = m.select(x=(1, 1)).face_indices()[0]
    y1 = m.select(y=(1, 1)).face_indices()[0]
    flipped = cube_with(np.zeros((0, 3)), [], flip=y1)
    region = np.zeros(6, bool)
    region[x1] = True
    with pytest.raises(OrientationError, match="same direction"):
        extrude_faces(flipped.vertices, flipped.corners, flipped.offsets, region, (1, 0, 0))


def test_model_level_bad_input():
    m, other = Model.box(), Model.box()
    with pytest.raises(SelectionError, match="another model"):
        m.extrude(other.select(x=(1, 1)), (1, 0, 0))
    m.select(name="taken")
    with pytest.raises(DuplicateSelectionNameError):
        m.extrude(m.select(x=(1, 1)), (1, 0, 0), label="taken")
    assert m.num_faces == 6


@settings(max_examples=30, deadline=None)
@given(small_cells, st.floats(0.0, 1.0), st.integers(0, 2**32 - 1))
def test_corner_fans_match_a_general_graph_search(cells, density, seed):
    # the fans the extrusion relies on, against the graph components (themselves checked
    # against scipy's in test_grouping)
    from modellib.grouping import connected_labels

    topo = Model.box(cells=cells).topology
    mask = np.random.default_rng(seed).random(len(topo.corners)) < density
    c = np.flatnonzero(topo.twin >= 0)
    a, b = c, topo.next_corner[topo.twin[c]]
    keep = mask[a] & mask[b]
    expected = connected_labels(len(topo.corners), a[keep], b[keep])
    np.testing.assert_array_equal(topo.corner_fans(mask), expected)
    np.testing.assert_array_equal(topo.corner_fans(), connected_labels(len(topo.corners), a, b))
    # fan roots: one masked corner per fan, at the fan's vertex
    masked = np.flatnonzero(mask)
    roots = topo.fan_roots(mask)
    np.testing.assert_array_equal(topo.corners[roots], topo.corners[masked])
    local = np.searchsorted(masked, roots)
    assert np.all(masked[local] == roots)
    by_root = connected_labels(len(masked), np.arange(len(masked)), local)
    np.testing.assert_array_equal(by_root, np.unique(expected[mask], return_inverse=True)[1])
