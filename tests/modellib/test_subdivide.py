"""√2 subdivision: the kernel's topology, geometry and checks, and Model.subdivide.

Edge counts and classifications are recomputed here from plain Python sets of
vertex pairs, independently of `Topology`, and the M2222 mask is built from its
four direction factors, independently of the subdivision rules.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.signal import convolve2d

from modellib import Model
from modellib.errors import (
    EmptySelectionError,
    InvalidMeshError,
    MeshTooLargeError,
    NonManifoldError,
    OrientationError,
    SelectionError,
    ThresholdNotReachedError,
)
from modellib.ops.subdivide import predict_num_faces, sqrt2_step
from modellib.topology import Topology, face_normals, signed_volume

# ---- meshes and independent bookkeeping --------------------------------------------


def box(cells=(1, 1, 1)):
    m = Model.box(cells=cells)
    return m.vertices.copy(), m.corners.copy(), m.offsets.copy(), np.zeros(m.num_faces, bool)


def grid(nx, ny):
    """Open planar grid of nx * ny unit quads in z = 0, normals +z."""
    ij = np.arange((nx + 1) * (ny + 1)).reshape(nx + 1, ny + 1)
    quads = np.stack([ij[:-1, :-1], ij[1:, :-1], ij[1:, 1:], ij[:-1, 1:]], axis=-1)
    x, y = np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0), indexing="ij")
    v = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    corners = quads.reshape(-1).astype(np.int64)
    return v, corners, np.arange(0, len(corners) + 1, 4), np.zeros(nx * ny, bool)


def from_faces(v, faces):
    m = Model.from_arrays(v, faces)
    return m.vertices.copy(), m.corners.copy(), m.offsets.copy(), np.zeros(m.num_faces, bool)


def hex_prism():
    ang = np.arange(6) * np.pi / 3
    ring = np.stack([np.cos(ang), np.zeros(6), np.sin(ang)], axis=1)
    v = np.concatenate([ring, ring + (0, 1, 0)])
    sides = [[i, i + 6, (i + 1) % 6 + 6, (i + 1) % 6] for i in range(6)]
    mesh = from_faces(v, [list(range(6)), list(range(11, 5, -1)), *sides])
    assert signed_volume(*mesh[:3]) == pytest.approx(6 * np.sqrt(3) / 4)  # outward
    return mesh


def octahedron():
    v = np.concatenate([np.eye(3), -np.eye(3)])
    faces = []
    for sx in (0, 3):
        for sy in (1, 4):
            for sz in (2, 5):
                tri = [sx, sy, sz]
                if (sx == 3) ^ (sy == 4) ^ (sz == 5):
                    tri = tri[::-1]
                faces.append(tri)
    mesh = from_faces(v, faces)
    assert signed_volume(*mesh[:3]) == pytest.approx(4 / 3)  # outward
    return mesh


def faces_of(corners, offsets):
    return [tuple(corners[offsets[f] : offsets[f + 1]].tolist()) for f in range(len(offsets) - 1)]


def edge_faces(corners, offsets):
    """{(lo, hi): [(face, a, b), ...]} for every directed half-edge a -> b."""
    out = {}
    for f, face in enumerate(faces_of(corners, offsets)):
        for a, b in zip(face, face[1:] + face[:1], strict=True):
            out.setdefault((min(a, b), max(a, b)), []).append((f, a, b))
    return out


def check_valid(v, corners, offsets, closed=None):
    """Edge-manifold, consistently oriented, finite; optionally closed."""
    em = edge_faces(corners, offsets)
    assert all(len(h) <= 2 for h in em.values())
    assert all(h[0][1] != h[1][1] for h in em.values() if len(h) == 2)
    if closed is not None:
        assert all(len(h) == 2 for h in em.values()) == closed
    assert np.all(np.isfinite(v))
    return em


def euler(corners, offsets):
    return len(set(corners.tolist())) - len(edge_faces(corners, offsets)) + len(offsets) - 1


def step(mesh, **kw):
    r = sqrt2_step(*mesh, **kw)
    return (r.vertices, r.corners, r.offsets, r.diagonal), r


def random_region(rng, num_faces):
    region = rng.random(num_faces) < rng.uniform(0.1, 0.9)
    region[rng.integers(num_faces)] = True
    return region


def pre_refined(rng, mesh):
    """The mesh after one adaptive flat step: diagonal flags, triangles, mixed valences."""
    return step(mesh, region=random_region(rng, len(mesh[2]) - 1), smoothness=0.0)[0]


MESHES = {
    "cube": lambda rng: box(),
    "box": lambda rng: box(tuple(rng.integers(1, 4, 3))),
    "grid": lambda rng: grid(*rng.integers(1, 5, 2)),
    "prism": lambda rng: hex_prism(),
    "octahedron": lambda rng: octahedron(),
    "refined box": lambda rng: pre_refined(rng, box(tuple(rng.integers(1, 3, 3)))),
    "refined grid": lambda rng: pre_refined(rng, grid(*rng.integers(2, 4, 2))),
}
mesh_names = st.sampled_from(sorted(MESHES))
seeds = st.integers(0, 2**32 - 1)


# ---- topology ----------------------------------------------------------------------


def test_cube_counts_double_from_the_first_level():
    mesh = box()
    for level in range(7):
        v, corners, offsets, _ = mesh
        em = check_valid(v, corners, offsets, closed=True)
        faces = 6 * 2**level
        assert (len(set(corners.tolist())), len(offsets) - 1, len(em)) == (
            faces + 2,
            faces,
            2 * faces,
        )
        if level == 1:
            assert (len(v), len(offsets) - 1, len(em)) == (14, 12, 24)
        if level:
            assert np.all(np.diff(offsets) == 4)
        mesh = step(mesh)[0]


@given(st.tuples(*[st.integers(1, 4)] * 3), st.floats(0, 1), seeds)
def test_closed_quad_box_doubles_exactly(cells, s, seed):
    mesh = box(cells)
    if seed % 2:
        mesh = step(mesh, smoothness=s)[0]  # also from a mesh of √2 quads
    v, corners, offsets, _ = mesh
    em = edge_faces(corners, offsets)
    out, _ = step(mesh, smoothness=s)
    em2 = check_valid(out[0], out[1], out[2], closed=True)
    assert len(out[2]) - 1 == 2 * (len(offsets) - 1) == len(em)
    assert len(out[0]) == len(v) + len(offsets) - 1
    assert len(em2) == 2 * len(em)
    assert np.all(np.diff(out[2]) == 4) and np.all(out[3])
    assert euler(out[1], out[2]) == euler(corners, offsets) == 2


@settings(max_examples=60)
@given(mesh_names, seeds, st.booleans())
def test_counting_identities_and_untouched_faces(name, seed, uniform):
    rng = np.random.default_rng(seed)
    mesh = MESHES[name](rng)
    v, corners, offsets, diagonal = mesh
    num_faces = len(offsets) - 1
    region = np.ones(num_faces, bool) if uniform else random_region(rng, num_faces)
    em = edge_faces(corners, offsets)
    in_r = [sum(bool(region[f]) for f, _, _ in h) for h in em.values()]
    e_int = sum(1 for h, k in zip(em.values(), in_r, strict=True) if len(h) == 2 and k == 2)
    e_bd = sum(1 for k in in_r if k == 1)
    sizes = np.diff(offsets)
    size_r = int(sizes[region].sum())
    assert size_r == 2 * e_int + e_bd
    num_r = int(region.sum())
    closed = all(len(h) == 2 for h in em.values())

    out, r = step(mesh, region=None if uniform else region, smoothness=float(rng.random()))
    v2, c2, o2, d2 = out
    em2 = check_valid(v2, c2, o2, closed=closed)
    assert len(v2) == len(v) + num_r
    assert len(o2) - 1 == num_faces - num_r + e_int + e_bd
    assert len(em2) == len(em) - e_int + size_r
    assert euler(c2, o2) == euler(corners, offsets)
    assert predict_num_faces(Topology(len(v), corners, offsets), region) == len(o2) - 1

    # untouched faces first, unchanged, in order; their vertices do not move
    kept = np.flatnonzero(~region)
    new_faces = faces_of(c2, o2)
    assert new_faces[: len(kept)] == [faces_of(corners, offsets)[f] for f in kept]
    np.testing.assert_array_equal(r.parents[: len(kept)], np.stack([kept, kept], axis=1))
    np.testing.assert_array_equal(d2[: len(kept)], diagonal[kept])
    still = sorted({i for f in kept for i in faces_of(corners, offsets)[f]})
    np.testing.assert_array_equal(v2[still], v[still])

    # new faces: one per edge touching R, in edge-key order; quads hold the old edge
    # in slots 0 and 2 and are flagged (F1: the lower face); triangles keep their R
    # face's half-edge
    touched = sorted(e for e, k in zip(em, in_r, strict=True) if k)
    assert len(new_faces) - len(kept) == len(touched)
    point = {f: len(v) + i for i, f in enumerate(np.flatnonzero(region))}
    for face, e, par, flag in zip(
        new_faces[len(kept) :], touched, r.parents[len(kept) :], d2[len(kept) :], strict=True
    ):
        halves = [(f, a, b) for f, a, b in em[e] if region[f]]
        if len(halves) == 2:
            (f1, a, b), (f2, _, _) = halves
            assert face == (a, point[f2], b, point[f1]) and flag
            assert tuple(par) == (f1, f2)
        else:
            ((f, a, b),) = halves
            assert face == (a, b, point[f]) and not flag
            assert tuple(par) == (f, f)


@given(st.integers(1, 5), st.integers(1, 5), st.floats(0, 1))
def test_open_grid_uniform_keeps_its_boundary(nx, ny, s):
    mesh = grid(nx, ny)
    em = edge_faces(mesh[1], mesh[2])
    boundary = {e for e, h in em.items() if len(h) == 1}
    out, _ = step(mesh, smoothness=s)
    em2 = check_valid(out[0], out[1], out[2], closed=False)
    sizes = np.diff(out[2])
    assert len(sizes) == len(em)
    assert np.count_nonzero(sizes == 3) == len(boundary)
    assert np.all((sizes == 3) | (sizes == 4))
    assert {e for e, h in em2.items() if len(h) == 1} == boundary
    on_boundary = sorted({i for e in boundary for i in e})
    np.testing.assert_array_equal(out[0][on_boundary], mesh[0][on_boundary])


@settings(max_examples=15)
@given(st.tuples(*[st.integers(1, 3)] * 3), seeds, st.integers(2, 4))
def test_adaptive_refinement_of_a_closed_box_stays_closed(cells, seed, levels):
    rng = np.random.default_rng(seed)
    m = Model.box(cells=cells)
    sel = m.root.select(x=(0, rng.uniform(0.3, 1)))  # holds the x = 0 side at least
    m.subdivide(sel, smoothness=float(rng.random()), levels=levels)
    check_valid(m.vertices, m.corners, m.offsets, closed=True)
    assert euler(m.corners, m.offsets) == 2


def test_ngon_prism_and_triangles_become_all_quads():
    for mesh, (v, f, e) in ((hex_prism(), (12, 8, 18)), (octahedron(), (6, 8, 12))):
        assert (len(mesh[0]), len(mesh[2]) - 1, len(edge_faces(mesh[1], mesh[2]))) == (v, f, e)
        out, _ = step(mesh)
        em = check_valid(out[0], out[1], out[2], closed=True)
        assert len(out[0]) == v + f and len(out[2]) - 1 == e and len(em) == 2 * e
        assert np.all(np.diff(out[2]) == 4)
        assert euler(out[1], out[2]) == 2
        assert signed_volume(*out[:3]) > 0  # still outward


# ---- geometry ----------------------------------------------------------------------


@settings(max_examples=15)
@given(st.tuples(*[st.integers(1, 3)] * 3), seeds)
def test_flat_keeps_vertices_bbox_and_volume(cells, seed):
    rng = np.random.default_rng(seed)
    size = rng.uniform(0.5, 2, 3)
    mesh = box(cells)
    mesh = (mesh[0] * size, *mesh[1:])
    volume = np.prod(size)
    for _ in range(4):
        num_faces = len(mesh[2]) - 1
        region = None if rng.random() < 0.5 else random_region(rng, num_faces)
        out, _ = step(mesh, region=region, smoothness=0.0)
        np.testing.assert_array_equal(out[0][: len(mesh[0])], mesh[0])
        # face points are centroids of planar faces: on the bbox up to one rounding
        ulp = 4 * np.finfo(float).eps * np.abs(mesh[0]).max()
        np.testing.assert_allclose(out[0].min(axis=0), mesh[0].min(axis=0), rtol=0, atol=ulp)
        np.testing.assert_allclose(out[0].max(axis=0), mesh[0].max(axis=0), rtol=0, atol=ulp)
        assert signed_volume(*out[:3]) == pytest.approx(volume, rel=1e-12)
        mesh = out


@settings(max_examples=40)
@given(mesh_names, seeds, st.booleans())
def test_smooth_points_stay_in_the_old_bounding_box(name, seed, uniform):
    rng = np.random.default_rng(seed)
    v, corners, offsets, diagonal = MESHES[name](rng)
    v = v + rng.normal(scale=0.1, size=v.shape)
    region = None if uniform else random_region(rng, len(offsets) - 1)
    out, _ = step((v, corners, offsets, diagonal), region=region, smoothness=1.0)
    tol = 1e-12 * np.abs(v).max()
    assert np.all(out[0] >= v.min(axis=0) - tol) and np.all(out[0] <= v.max(axis=0) + tol)


@settings(max_examples=20)
@given(st.integers(1, 4), st.integers(1, 4), st.floats(0, 1), seeds)
def test_planar_mesh_stays_planar(nx, ny, s, seed):
    rng = np.random.default_rng(seed)
    mesh = grid(nx, ny)
    v = mesh[0] + np.c_[rng.uniform(-0.3, 0.3, (len(mesh[0]), 2)), np.zeros(len(mesh[0]))]
    normal = rng.normal(size=3)
    normal /= np.linalg.norm(normal)
    basis = np.linalg.qr(np.c_[normal, rng.normal(size=(3, 2))])[0]
    rotation = np.c_[basis[:, 1], basis[:, 2], basis[:, 0]]  # z = 0 -> plane of `normal`
    mesh = (v @ rotation.T + 0.7 * normal, *mesh[1:])
    for _ in range(3):
        region = None if rng.random() < 0.5 else random_region(rng, len(mesh[2]) - 1)
        mesh, _ = step(mesh, region=region, smoothness=s)
        np.testing.assert_allclose(mesh[0] @ normal, 0.7, atol=1e-12)


@settings(max_examples=30)
@given(mesh_names, seeds, st.booleans(), st.floats(0, 1))
def test_affine_invariance(name, seed, uniform, s):
    rng = np.random.default_rng(seed)
    v, corners, offsets, diagonal = MESHES[name](rng)
    v = v + rng.normal(scale=0.1, size=v.shape)
    a = rng.normal(size=(3, 3)) + 2 * np.eye(3)
    t = rng.normal(size=3)
    region = None if uniform else random_region(rng, len(offsets) - 1)
    beta = {3: 0.3, 4: 0.5, 5: 0.6}
    out, _ = step((v, corners, offsets, diagonal), region=region, smoothness=s, beta=beta)
    moved, _ = step(
        (v @ a.T + t, corners, offsets, diagonal), region=region, smoothness=s, beta=beta
    )
    scale = np.abs(moved[0]).max()
    np.testing.assert_allclose(moved[0], out[0] @ a.T + t, rtol=0, atol=1e-12 * scale)
    np.testing.assert_array_equal(moved[1], out[1])


def m2222_mask():
    """Dyadic mask of the four-direction box spline: 4 * prod over the directions
    (1,0), (0,1), (1,1), (1,-1), each twice, of the averaging factor (1 + z^xi) / 2."""
    factors = [
        np.array([[1], [1]]) / 2,
        np.array([[1, 1]]) / 2,
        np.array([[1, 0], [0, 1]]) / 2,
        np.array([[0, 1], [1, 0]]) / 2,
    ]
    mask = np.array([[4.0]])
    for f in factors * 2:
        mask = convolve2d(mask, f)
    return mask


def test_two_regular_steps_give_the_m2222_mask():
    mask = m2222_mask()
    assert mask.shape == (7, 7) and np.count_nonzero(mask) == 37
    assert mask.sum() == pytest.approx(4.0)
    np.testing.assert_array_equal(mask, mask[::-1, :])
    np.testing.assert_array_equal(mask, mask.T)

    n = 12
    v, corners, offsets, diagonal = grid(n, n)
    centre = n // 2 * (n + 1) + n // 2
    v[centre, 2] = 1.0
    out, _ = step(step((v, corners, offsets, diagonal))[0])
    nodes = 2 * out[0][:, :2]
    on_lattice = np.all(np.abs(nodes - np.round(nodes)) < 1e-9, axis=1)
    ij = np.round(nodes[on_lattice]).astype(int) - n + 3  # the impulse sits at mask[3, 3]
    expected = np.zeros(len(ij))
    inside = np.all((ij >= 0) & (ij < 7), axis=1)
    expected[inside] = mask[ij[inside, 0], ij[inside, 1]]
    np.testing.assert_allclose(out[0][on_lattice, 2], expected, rtol=0, atol=1e-15)
    assert np.all(out[0][~on_lattice, 2] == 0)  # boundary triangle points, far away
    # every tap of the mask is a vertex of the refined grid, exactly once
    window = ij[inside]
    assert len(window) == 49 and len({tuple(p) for p in window.tolist()}) == 49


def test_normals_at_a_valence_3_vertex_converge():
    mesh = box()
    deviations = []
    for level in range(1, 13):
        mesh, _ = step(mesh)
        if level % 2 == 0:
            v, corners, offsets, _ = mesh
            ring = np.flatnonzero(np.add.reduceat(corners == 0, offsets[:-1]))  # vertex 0
            normals = face_normals(v, corners, offsets)[ring]
            mean = normals.sum(axis=0) / np.linalg.norm(normals.sum(axis=0))
            deviations.append(np.degrees(np.arccos(np.clip(normals @ mean, -1, 1))).max())
    assert np.all(np.diff(deviations) < 0)
    assert deviations[-1] < 0.2 * deviations[0]


def test_beta_table_changes_only_its_valence():
    mesh = box()  # every vertex has valence 3
    plain, _ = step(mesh)
    same, _ = step(mesh, beta={4: 0.9, 5: 0.1})
    np.testing.assert_array_equal(plain[0], same[0])
    fixed, _ = step(mesh, beta={3: 0.0})
    np.testing.assert_array_equal(fixed[0][:8], mesh[0][:8])
    np.testing.assert_array_equal(fixed[0][8:], plain[0][8:])  # face points: centroids


def test_output_is_deterministic():
    rng = np.random.default_rng(7)
    mesh = MESHES["refined box"](rng)
    region = random_region(rng, len(mesh[2]) - 1)
    a, ra = step(mesh, region=region, smoothness=0.4)
    b, rb = step(tuple(np.copy(x) for x in mesh), region=region.copy(), smoothness=0.4)
    for x, y in zip((*a, ra.parents), (*b, rb.parents), strict=True):
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes()
    # the uniform fast path equals the adaptive path with every face selected
    c, rc = step(mesh, smoothness=0.4)
    d, rd = step(mesh, region=np.ones(len(mesh[2]) - 1, bool), smoothness=0.4)
    for x, y in zip((*c, rc.parents), (*d, rd.parents), strict=True):
        assert x.dtype == y.dtype and x.tobytes() == y.tobytes()


# ---- Model.subdivide: labels, levels, budget ------------------------------------------


def labelled_box():
    m = Model.box(cells=(3, 3, 3))
    top = m.select(y=(0.99, 1.0), name="top")
    top.select(x=(0, 0.5), name="top_left")
    m.select(x=(0.99, 1.0), name="right")
    return m


def edges_touching(m, mask):
    em = edge_faces(m.corners, m.offsets)
    return sum(1 for h in em.values() if any(mask[f] for f, _, _ in h))


@pytest.mark.parametrize("policy", ["union", "intersection"])
def test_labels_follow_parents_and_keep_the_hierarchy(policy):
    m = labelled_box()
    before = {n: s.face_mask().copy() for n, s in m.selections.items()}
    em = edge_faces(m.corners, m.offsets)
    m.subdivide(levels=1, label_policy=policy)
    for name, mask in before.items():
        if policy == "union":
            want = sum(1 for h in em.values() if any(mask[f] for f, _, _ in h))
        else:
            want = sum(1 for h in em.values() if all(mask[f] for f, _, _ in h))
        assert m.selection(name).num_faces == want
    for _ in range(2):
        for name, sel in m.selections.items():
            parent = m.named_parent(sel)
            if parent is not None:
                assert np.all(parent.face_mask()[sel.face_mask()]), name
        m.subdivide(m.selection("top"), smoothness=0.5, label_policy=policy)


def test_adaptive_levels_refine_what_the_previous_level_made():
    m = labelled_box()
    top = m.selection("top")
    outside = ~top.face_mask()
    kept = [f for f, keep in zip(faces_of(m.corners, m.offsets), outside, strict=True) if keep]
    for _ in range(3):
        new_count = edges_touching(m, top.face_mask())
        m.subdivide(top, smoothness=1.0)
        assert top.num_faces == new_count  # every new face carries the label ...
        assert faces_of(m.corners, m.offsets)[: len(kept)] == kept  # ... and only those
        assert not top.face_mask()[: len(kept)].any()
    assert m.is_closed() and m.is_consistently_oriented() and m.euler_characteristic() == 2


@given(st.tuples(*[st.integers(1, 3)] * 3), st.integers(0, 4), st.booleans())
def test_predicted_face_count_is_exact_over_levels(cells, levels, adaptive):
    m = Model.box(cells=cells)
    sel = m.select(x=(0, 0.5)) if adaptive else None  # holds the x = 0 side at least
    region = None if sel is None else sel.face_mask()
    predicted = predict_num_faces(m.topology, region, levels)
    m.subdivide(sel, levels=levels, max_faces=predicted)
    assert m.num_faces == predicted


def test_max_faces_raises_before_any_work():
    m = labelled_box()
    before = (m.vertices.copy(), m.corners.copy(), m.selection("top").num_faces)
    with pytest.raises(MeshTooLargeError, match="max_faces"):
        m.subdivide(levels=3, max_faces=54 * 4 - 1)  # 54 faces -> 108 edges -> 432
    with pytest.raises(MeshTooLargeError, match="max_faces"):
        m.subdivide(levels=2, max_faces=54 * 4 - 1)
    assert np.array_equal(m.vertices, before[0]) and np.array_equal(m.corners, before[1])
    assert m.selection("top").num_faces == before[2]
    m.subdivide(levels=2, max_faces=54 * 4)
    assert m.num_faces == 54 * 4


def test_refine_until_reaches_the_threshold_flat():
    m = Model.box(size=(2, 1, 1), cells=(2, 1, 1))
    toe = m.select(z=(0.99, 1.0), name="toe")
    assert toe.num_faces == 2
    others = ~toe.face_mask()
    levels = m.refine_until(toe, 30)
    assert toe.num_faces >= 30 and levels >= 1
    # one level fewer was not enough: the count before the last level is below 30
    check = Model.box(size=(2, 1, 1), cells=(2, 1, 1))
    again = check.select(z=(0.99, 1.0))
    check.subdivide(again, smoothness=0.0, levels=levels - 1)
    assert again.num_faces < 30
    assert m.signed_volume() == pytest.approx(2.0, rel=1e-12)
    assert m.is_closed() and m.is_consistently_oriented()
    assert m.num_faces == int(others.sum()) + toe.num_faces
    assert m.refine_until(toe, toe.num_faces) == 0
    with pytest.raises(ThresholdNotReachedError, match="min_faces"):
        m.refine_until(toe, 10**6, max_levels=2)
    for bad in (
        {"min_faces": 0},
        {"min_faces": 2.5},
        {"min_faces": True},
        {"min_faces": 5, "max_levels": -1},
    ):
        with pytest.raises(ValueError):
            m.refine_until(toe, **bad)


# ---- bad input ---------------------------------------------------------------------


def test_kernel_rejects_bad_meshes():
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [0, -1, 0.5]], float)
    fin = from_faces(v, [[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(NonManifoldError, match="non-manifold"):
        sqrt2_step(*fin)
    v, corners, offsets, diagonal = box()
    flipped = corners.copy()
    flipped[:4] = flipped[:4][::-1]
    with pytest.raises(OrientationError, match="same direction"):
        sqrt2_step(v, flipped, offsets, diagonal)
    with pytest.raises(InvalidMeshError, match="vertices"):
        sqrt2_step(v[:, :2], corners, offsets, diagonal)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"smoothness": -0.1}, ValueError, "smoothness"),
        ({"smoothness": 1.5}, ValueError, "smoothness"),
        ({"smoothness": float("nan")}, ValueError, "smoothness"),
        ({"smoothness": "1"}, ValueError, "smoothness"),
        ({"beta": [0.5]}, ValueError, "beta"),
        ({"beta": {4: 1.5}}, ValueError, "beta"),
        ({"beta": {4: float("nan")}}, ValueError, "beta"),
        ({"beta": {0: 0.5}}, ValueError, "beta"),
        ({"beta": {2.5: 0.5}}, ValueError, "beta"),
        ({"region": np.zeros(6, bool)}, EmptySelectionError, "region"),
        ({"region": np.zeros(5, bool)}, ValueError, "region"),
        ({"region": np.array([6])}, ValueError, "region"),
        ({"region": np.array([0.5])}, ValueError, "region"),
    ],
)
def test_kernel_bad_parameters(kwargs, error, match):
    with pytest.raises(error, match=match):
        sqrt2_step(*box(), **kwargs)


def test_kernel_bad_diagonal_flags():
    v, corners, offsets, _ = octahedron()
    with pytest.raises(ValueError, match="diagonal"):
        sqrt2_step(v, corners, offsets, np.ones(8, bool))
    with pytest.raises(ValueError, match="diagonal"):
        sqrt2_step(v, corners, offsets, np.zeros(7, bool))


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"levels": -1}, ValueError, "levels"),
        ({"levels": 1.0}, ValueError, "levels"),
        ({"levels": True}, ValueError, "levels"),
        ({"smoothness": 2.0, "levels": 0}, ValueError, "smoothness"),
        ({"beta": {3: -1.0}, "levels": 0}, ValueError, "beta"),
        ({"label_policy": "both"}, ValueError, "label_policy"),
        ({"max_faces": 10}, MeshTooLargeError, "max_faces"),
        ({"max_faces": 1.5e6}, ValueError, "max_faces"),
    ],
)
def test_model_bad_parameters(kwargs, error, match):
    m = Model.box()
    with pytest.raises(error, match=match):
        m.subdivide(**kwargs)
    assert m.num_faces == 6


def test_model_rejects_foreign_and_empty_selections():
    m, other = Model.box(), Model.box()
    with pytest.raises(SelectionError, match="another model"):
        m.subdivide(other.root)
    empty = m.select(x=(0.2, 0.3), y=(0.2, 0.3))
    assert empty.num_faces == 0
    with pytest.raises(EmptySelectionError):
        m.subdivide(empty)
    assert m.num_faces == 6
