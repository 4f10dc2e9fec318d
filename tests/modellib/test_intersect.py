"""Self-intersection and coincident-vertex checks against closed forms and an exact oracle.

Convention under test: faces are closed sets, so two parts that touch (at a point,
along an edge, over a face) intersect, unless what they share is an edge or vertex
*index* of both. Two boxes touching at a face therefore intersect, and so do the
faces around the touching region.
"""

import itertools

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from intersect_oracle import exact_self_intersections
from scipy.spatial.transform import Rotation

from modellib import Model
from modellib.ops import intersect
from modellib.ops.intersect import coincident_vertices, self_intersections


def pairs_of(model: Model) -> set[tuple[int, int]]:
    return set(map(tuple, model.self_intersections().tolist()))


def two_boxes(center_b, cells_a=(1, 1, 1), cells_b=(1, 1, 1), size_b=(1, 1, 1)) -> Model:
    """Unit box A at the origin, box B of ``size_b`` at ``center_b``, as one model."""
    model = Model.box(cells=cells_a)
    model.append(Model.box(size=size_b, cells=cells_b, center=center_b))
    return model


def rectangle_pairs(model: Model, first_b: int) -> set[tuple[int, int]]:
    """Closed form for axis-aligned boxes: a face is a rectangle equal to its bounding
    box, so faces of A and of B meet iff their closed bounding boxes intersect."""
    boxes = [(model.vertices[f].min(0), model.vertices[f].max(0)) for f in model.faces]
    return {
        (f, g)
        for f in range(first_b)
        for g in range(first_b, model.num_faces)
        if np.all(boxes[f][0] <= boxes[g][1]) and np.all(boxes[g][0] <= boxes[f][1])
    }


# ---- two boxes: overlap, face, edge and vertex contact --------------------------------

BOX_CASES = {
    # name: (center of B, cells of A, cells of B, size of B, closed-form count or None)
    # A's three faces through its corner (0.5, 0.5, 0.5) each cross two of B's.
    "overlap": ((0.5, 0.5, 0.5), (1, 1, 1), (1, 1, 1), (1, 1, 1), 6),
    # 5 x 5 side faces around the shared square, less the 4 parallel non-touching pairs.
    "face": ((1, 0, 0), (1, 1, 1), (1, 1, 1), (1, 1, 1), 21),
    # {+x, +y, +z, -z} of A against {-x, -y, +z, -z} of B, less the 2 parallel pairs.
    "edge": ((1, 1, 0), (1, 1, 1), (1, 1, 1), (1, 1, 1), 14),
    # the three faces of each box through the shared corner.
    "vertex": ((1, 1, 1), (1, 1, 1), (1, 1, 1), (1, 1, 1), 9),
    "apart": ((1.5, 0, 0), (1, 1, 1), (1, 1, 1), (1, 1, 1), 0),
    "face, different grids": ((1, 0.25, 0.5), (2, 2, 2), (3, 1, 2), (1, 1, 1), None),
    "overlap, different grids": ((0.75, 0.3, -0.2), (2, 2, 2), (3, 1, 2), (1, 1, 1), None),
    "small box through a face": ((0, 0.5, 0), (3, 3, 3), (1, 1, 1), (0.3, 0.4, 0.3), None),
    "small box on a face": ((0, 0.6, 0), (3, 3, 3), (2, 1, 1), (0.3, 0.2, 0.3), None),
    "small box inside": ((0.1, 0, 0), (2, 2, 2), (1, 1, 1), (0.3, 0.3, 0.3), 0),
}


@pytest.mark.parametrize("name", BOX_CASES)
def test_two_boxes_give_exactly_the_faces_whose_rectangles_meet(name):
    center, cells_a, cells_b, size_b, count = BOX_CASES[name]
    model = two_boxes(center, cells_a, cells_b, size_b)
    first_b = Model.box(cells=cells_a).num_faces
    expected = rectangle_pairs(model, first_b)
    assert pairs_of(model) == expected
    if count is not None:
        assert len(expected) == count


def test_contact_just_outside_the_tolerance_is_no_intersection():
    gap = 1e-6  # far above tol * diagonal (~2e-9 here), far below any face
    assert pairs_of(two_boxes((1 + gap, 0, 0))) == set()
    assert len(pairs_of(two_boxes((1 + 1e-12, 0, 0)))) == 21  # within tolerance: contact
    assert len(two_boxes((1 + 1e-12, 0, 0)).self_intersections(tol=0.0)) == 0


# ---- single meshes that must be clean -------------------------------------------------


@pytest.mark.parametrize("cells", [(1, 1, 1), (2, 3, 4), (7, 1, 2), (16, 16, 16)])
def test_a_closed_box_grid_has_none(cells):
    model = Model.box(size=(2.0, 0.5, 1.0), cells=cells)
    assert model.self_intersections().shape == (0, 2)
    matrix = np.eye(4)
    matrix[:3, :3] = Rotation.from_euler("xyz", (0.3, -1.1, 2.0)).as_matrix()
    matrix[:3, 3] = (10.0, -3.0, 7.0)
    model.transform(matrix)
    assert model.self_intersections().shape == (0, 2)


def torus(ring: float, tube: float, n: int, m: int) -> Model:
    """A quad torus around z: ``n`` steps around the ring, ``m`` around the tube."""
    u, v = np.meshgrid(np.arange(n) * 2 * np.pi / n, np.arange(m) * 2 * np.pi / m, indexing="ij")
    rho = ring + tube * np.cos(v)
    points = np.stack([rho * np.cos(u), rho * np.sin(u), tube * np.sin(v)], -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(m), indexing="ij")

    def at(a, b):
        return (a % n) * m + b % m

    quads = np.stack([at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)], -1)
    return Model.from_arrays(points, quads.reshape(-1, 4))


@pytest.mark.parametrize(("ring", "tube", "n", "m"), [(1.0, 0.3, 24, 12), (1.0, 0.9, 40, 7)])
def test_a_torus_has_none(ring, tube, n, m):
    assert torus(ring, tube, n, m).self_intersections().shape == (0, 2)


def test_a_spindle_torus_intersects_itself():
    """Tube radius over ring radius: the inner part of the tube crosses the outer."""
    model = torus(0.3, 0.5, 17, 9)
    assert len(model.self_intersections()) > 0


# ---- a sheet folded onto itself -------------------------------------------------------


def folded_sheet(n_under: int, n_over: int, lift: float = 0.0, width: int = 1) -> Model:
    """A strip of unit width folded at x = 1: ``n_under`` cells from x = 1 to 0 at z = 0,
    then ``n_over`` cells folded back over them, at height ``lift`` (0: folded flat)."""
    ys = np.linspace(0, 1, width + 1)
    under = [(x, y, 0.0) for x in np.linspace(1, 0, n_under + 1) for y in ys]
    over = [(x, y, lift) for x in np.linspace(1, 0, n_over + 1)[1:] for y in ys]
    points = np.array(under + over)
    w = width + 1
    faces = [
        [k * w + j, (k + 1) * w + j, (k + 1) * w + j + 1, k * w + j + 1]
        for k in range(n_under)
        for j in range(width)
    ]
    top = [list(range(w))] + [
        list(range(len(under) + k * w, len(under) + (k + 1) * w)) for k in range(n_over)
    ]  # the fold line, then each row of the upper half
    faces += [
        [top[k][j + 1], top[k + 1][j + 1], top[k + 1][j], top[k][j]]
        for k in range(n_over)
        for j in range(width)
    ]
    return Model.from_arrays(points, faces)


@pytest.mark.parametrize(("n_under", "n_over", "width"), [(3, 2, 1), (3, 3, 1), (4, 3, 2)])
def test_a_sheet_folded_flat_overlaps_itself(n_under, n_over, width):
    """Closed form: a lower face and an upper face meet iff their x ranges and y ranges
    (closed) overlap; the two faces at the fold share its edge and still count."""
    model = folded_sheet(n_under, n_over, width=width)
    lower, upper = n_under * width, n_over * width
    xs_u, xs_o = np.linspace(1, 0, n_under + 1), np.linspace(1, 0, n_over + 1)
    expected = {
        (k * width + j, lower + m * width + i)
        for k, j, m, i in itertools.product(
            range(n_under), range(width), range(n_over), range(width)
        )
        if xs_u[k + 1] <= xs_o[m] and xs_o[m + 1] <= xs_u[k] and abs(i - j) <= 1
    }
    assert model.num_faces == lower + upper
    assert pairs_of(model) == expected
    assert expected == exact_self_intersections(model.vertices, model.corners, model.offsets)


def test_a_sheet_folded_sharply_but_not_flat_has_none():
    assert folded_sheet(3, 2, lift=1e-3).self_intersections().shape == (0, 2)
    assert folded_sheet(3, 2, lift=0.5, width=2).self_intersections().shape == (0, 2)


# ---- degenerate faces -----------------------------------------------------------------


def test_a_duplicated_face_intersects_its_twin():
    box = Model.box()
    faces = [list(f) for f in box.faces] + [list(box.faces[2])[::-1]]
    model = Model.from_arrays(box.vertices, faces)
    assert pairs_of(model) == {(2, 6)}


def test_a_zero_area_triangle_through_a_face_is_found():
    """A degenerate triangle (a segment) piercing the top face, and one beside the box."""
    box = Model.box(cells=(2, 1, 2))
    sliver = np.array([[0.1, 0.2, 0.1], [0.1, 0.6, 0.1], [0.1, 0.8, 0.1]])  # top at y = 0.5
    beside = sliver + (2.0, 0, 0)
    points = np.concatenate([box.vertices, sliver, beside])
    v = box.num_vertices
    faces = [list(f) for f in box.faces] + [[v, v + 1, v + 2], [v + 3, v + 4, v + 5]]
    model = Model.from_arrays(points, faces)
    pierced = [
        f
        for f, ids in enumerate(box.faces)
        if np.all(box.vertices[ids, 1] == 0.5)  # the top, cells (0, 0.5) x (0, 0.5) in x, z
        and np.all(box.vertices[ids][:, [0, 2]] >= 0.0)
    ]
    assert len(pierced) == 1
    assert pairs_of(model) == {(pierced[0], box.num_faces)}


# ---- random meshes against the exact oracle -------------------------------------------


def noisy_box(seed: int) -> Model:
    """A box grid with every vertex jittered, enough to fold some faces over others."""
    rng = np.random.default_rng(seed)
    cells = tuple(int(c) for c in rng.integers(1, 4, 3))
    box = Model.box(cells=cells)
    jitter = rng.normal(size=box.vertices.shape) * rng.uniform(0.5, 1.2) / max(cells)
    return Model(box.vertices + jitter, box.corners.copy(), box.offsets.copy())


def crumpled_sheet(seed: int, flat: bool) -> tuple[np.ndarray, list]:
    """An open grid sheet of quads and triangle pairs, jittered (in its plane when
    ``flat``) until faces fold over their neighbours, plus a few stray triangles."""
    rng = np.random.default_rng(seed)
    nx, ny = (int(n) for n in rng.integers(2, 6, 2))
    xs, ys = np.meshgrid(np.arange(nx + 1.0), np.arange(ny + 1.0), indexing="ij")
    points = np.stack([xs, ys, np.zeros_like(xs)], -1).reshape(-1, 3)
    jitter = rng.normal(size=points.shape) * rng.uniform(0.1, 0.9)
    if flat:
        jitter[:, 2] = 0
    points += jitter
    faces = []
    for i, j in itertools.product(range(nx), range(ny)):
        q = [i * (ny + 1) + j, (i + 1) * (ny + 1) + j, (i + 1) * (ny + 1) + j + 1]
        q.append(i * (ny + 1) + j + 1)
        faces += [q[:3], [q[0], q[2], q[3]]] if rng.random() < 0.3 else [q]
    faces += [list(rng.choice(len(points), 3, replace=False)) for _ in range(rng.integers(0, 3))]
    return points, faces


def assert_matches_oracle(model: Model) -> None:
    expected = exact_self_intersections(model.vertices, model.corners, model.offsets)
    assert pairs_of(model) == expected


@pytest.mark.parametrize("seed", range(12))
def test_noisy_boxes_match_the_exact_oracle(seed):
    assert_matches_oracle(noisy_box(seed))


@pytest.mark.parametrize("seed", range(12))
def test_crumpled_sheets_match_the_exact_oracle(seed):
    assert_matches_oracle(Model.from_arrays(*crumpled_sheet(seed, flat=False)))


@pytest.mark.parametrize("seed", range(12))
def test_flat_sheets_folded_in_their_plane_match_the_oracle_in_any_pose(seed):
    """Coplanar overlaps: exact in the xy plane, then rotated off the axes, where the
    plane is only flat to round-off and the tolerance must still call it a plane."""
    points, faces = crumpled_sheet(seed, flat=True)
    flat = Model.from_arrays(points, faces)
    expected = exact_self_intersections(flat.vertices, flat.corners, flat.offsets)
    assert pairs_of(flat) == expected
    rotation = Rotation.random(random_state=seed).as_matrix()
    posed = Model.from_arrays(points @ rotation.T + (3.0, -1.0, 2.0), faces)
    assert pairs_of(posed) == expected


def test_small_chunks_give_the_same_answer(monkeypatch):
    model = noisy_box(3)
    model.append(Model.box(cells=(3, 2, 2), center=(0.4, 0.2, 0.1)))
    expected = pairs_of(model)
    assert expected
    monkeypatch.setattr(intersect, "_CHUNK_PAIRS", 7)
    monkeypatch.setattr(intersect, "_CHUNK_TRIANGLE_PAIRS", 5)
    assert pairs_of(model) == expected


# ---- two cubes in random poses --------------------------------------------------------


def separation(rotation: np.ndarray, t: np.ndarray) -> float:
    """Signed separating-axis margin of unit cube A (axis-aligned, at 0) and unit cube
    B (``rotation``, at ``t``): > 0 apart by that much along the best of the 15 axes,
    < 0 overlapping. The 15 axes are exact for two boxes."""
    a, b = np.eye(3), rotation.T  # rows: each cube's axes
    axes = [*a, *b, *(np.cross(x, y) for x in a for y in b)]
    best = -np.inf
    for u in axes:
        length = np.linalg.norm(u)
        if length < 1e-9:
            continue
        u = u / length
        reach = 0.5 * (np.abs(a @ u).sum() + np.abs(b @ u).sum())
        best = max(best, abs(t @ u) - reach)
    return best


def two_cubes(rotation: np.ndarray, t: np.ndarray) -> Model:
    model = Model.box()
    cube = Model.box()
    matrix = np.eye(4)
    matrix[:3, :3], matrix[:3, 3] = rotation, t
    cube.transform(matrix)
    model.append(cube)
    return model


@given(
    angles=st.tuples(*[st.floats(-np.pi, np.pi)] * 3),
    t=st.tuples(*[st.floats(-1.8, 1.8)] * 3),
)
def test_two_cubes_in_any_pose_intersect_iff_the_solids_meet(angles, t):
    """Equal cubes cannot nest, so their surfaces meet iff the solids do, which the
    separating-axis margin decides; draws within 1e-6 of contact are ambiguous."""
    rotation = Rotation.from_euler("xyz", angles).as_matrix()
    t = np.array(t)
    margin = separation(rotation, t)
    assume(abs(margin) > 1e-6)
    found = pairs_of(two_cubes(rotation, t))
    assert bool(found) == (margin < 0)
    if np.linalg.norm(t) > np.sqrt(3):  # circumscribed spheres apart
        assert not found
    if np.abs(t).max() < 0.5:  # B's centre inside A
        assert found


@pytest.mark.parametrize("seed", range(16))
def test_two_cubes_in_generic_poses_match_the_exact_oracle(seed):
    """Face by face. Generic poses only: drawn poses (hypothesis shrinks towards exact
    angles) put faces within round-off of each other's planes, where the exact oracle
    and the tolerance rightly disagree."""
    rng = np.random.default_rng(seed)
    rotation = Rotation.random(random_state=seed).as_matrix()
    model = two_cubes(rotation, rng.uniform(-1.2, 1.2, 3))
    assert_matches_oracle(model)


# ---- coincident vertices --------------------------------------------------------------


def test_two_boxes_sharing_a_corner_position_give_exactly_that_group():
    model = two_boxes((1, 1, 1))
    groups = model.coincident_vertices()
    assert len(groups) == 1
    (group,) = list(groups)
    assert len(group) == 2 and group[0] < 8 <= group[1]
    np.testing.assert_array_equal(model.vertices[group], [[0.5, 0.5, 0.5]] * 2)
    assert groups.offsets.dtype == groups.vertices.dtype == np.int64
    np.testing.assert_array_equal(groups.sizes, [2])


def test_coincident_groups_follow_the_tolerance_and_chain():
    model = two_boxes((1, 0, 0))  # four corners shared by position
    near = two_boxes((1 + 1e-12, 0, 0))
    far = two_boxes((1 + 1e-6, 0, 0))
    assert len(model.coincident_vertices(tol=0.0)) == 4
    assert len(near.coincident_vertices()) == 4
    assert len(near.coincident_vertices(tol=0.0)) == 0
    assert len(far.coincident_vertices()) == 0
    chain = Model.from_arrays(
        [[0, 0, 0], [1e-9, 0, 0], [2e-9, 0, 0], [1, 0, 0], [0, 1, 0]],
        [[0, 3, 4], [1, 4, 3], [2, 3, 4]],
    )
    groups = chain.coincident_vertices(tol=1.0e-9)  # diagonal sqrt(2): links under 1.4e-9
    assert [g.tolist() for g in groups] == [[0, 1, 2]]


def test_unused_vertices_are_not_grouped():
    box = Model.box()
    vertices = np.concatenate([box.vertices, box.vertices[:1]])  # an unused copy of vertex 0
    model = Model(vertices, box.corners.copy(), box.offsets.copy())
    assert len(model.coincident_vertices()) == 0


# ---- the kernels' contract ------------------------------------------------------------


def test_kernels_take_plain_arrays_and_the_methods_wrap_them():
    model = two_boxes((0.5, 0.25, 0.0), cells_a=(2, 1, 1))
    pairs = self_intersections(model.vertices, model.corners, model.offsets)
    assert pairs.dtype == np.int64 and pairs.shape[1] == 2 and len(pairs)
    assert np.all(pairs[:, 0] < pairs[:, 1])
    assert len(np.unique(pairs, axis=0)) == len(pairs)
    np.testing.assert_array_equal(pairs, np.unique(pairs, axis=0))  # sorted
    np.testing.assert_array_equal(model.self_intersections(), pairs)
    groups = coincident_vertices(model.vertices, model.corners, model.offsets)
    np.testing.assert_array_equal(model.coincident_vertices().vertices, groups.vertices)


def test_empty_and_single_face_meshes():
    tri = Model.from_arrays([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    assert tri.self_intersections().shape == (0, 2)
    assert len(tri.coincident_vertices()) == 0
