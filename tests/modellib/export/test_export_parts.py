"""Part assignment (most specific named selection) and the crease-angle split."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import modellib
from modellib import Faces, Model, grouping
from modellib.errors import ExportError
from modellib.export import assign_parts, split_parts
from modellib.export.parts import part_meshes, root_name
from modellib.topology import face_area_vectors, face_normals


def depth(model: Model, name: str) -> int:
    d, node = 0, model.selection(name)
    while node is not None:
        d, node = d + 1, model.named_parent(node)
    return d


# ---- assignment --------------------------------------------------------------------


def test_each_face_goes_to_its_deepest_then_newest_selection(figure):
    parts = assign_parts(figure)
    created = list(figure.selections)
    masks = {n: s.face_mask() for n, s in figure.selections.items()}
    for f in range(figure.num_faces):  # reference: per face, by brute force
        holding = [n for n in created if masks[n][f]]
        expected = max(holding, key=lambda n: (depth(figure, n), created.index(n)), default=None)
        assert parts.names[parts.face_part[f]] == (expected or "model")


def test_tie_in_depth_goes_to_the_newer_selection(figure):
    parts = assign_parts(figure)
    leg = figure.selection("left_leg").face_mask()
    lower = figure.selection("lower").face_mask()
    assert depth(figure, "left_leg") == depth(figure, "lower")
    both = leg & lower
    assert both.any()
    assert np.all(np.array(parts.names)[parts.face_part[both]] != "left_leg")


def test_tree_mirrors_the_named_hierarchy(figure):
    parts = assign_parts(figure)
    assert parts.names[0] == "model" and parts.parents[0] == -1
    assert sorted(parts.names[1:]) == sorted(figure.selections)
    for i, name in enumerate(parts.names[1:], start=1):
        parent = figure.named_parent(figure.selection(name))
        assert parts.names[parts.parents[i]] == ("model" if parent is None else parent.name)
        assert parts.parents[i] < i  # parents come first
    chain = ["left_toe_1", "left_foot", "left_shin", "left_leg", "torso", "model"]
    i = parts.names.index(chain[0])
    walked = []
    while i >= 0:
        walked.append(parts.names[i])
        i = parts.parents[i]
    assert walked == chain


def test_counts_and_labels(figure):
    parts = assign_parts(figure)
    assert parts.face_counts.sum() == figure.num_faces
    assert np.array_equal(
        parts.face_counts, np.bincount(parts.face_part, minlength=parts.num_parts)
    )
    assert parts.face_counts[0] == 6  # the appended cube
    masks = {n: s.face_mask() for n, s in figure.selections.items()}
    for p in range(parts.num_parts):
        mine = parts.face_part == p
        assert parts.labels[p] == tuple(n for n, m in masks.items() if np.any(m & mine))
    assert parts.labels[0] == ()
    assert parts.face_counts[parts.names.index("left_leg")] == 0  # all won by "lower"


def test_unnamed_model_is_one_root_part():
    m = Model.box(cells=(2, 2, 2))
    parts = assign_parts(m, "box")
    assert parts.names == ("box",)
    assert np.all(parts.face_part == 0)


def test_root_name_comes_from_the_recipe_unless_taken(figure):
    assert root_name(figure) == "model"
    assert root_name(figure, {"recipe": "human"}) == "human"
    assert root_name(figure, {"recipe": "torso"}) == "all"
    assert root_name(figure, {"recipe": "not a name"}) == "model"
    with pytest.raises(ExportError, match="root"):
        assign_parts(figure, "torso")


# ---- crease split ------------------------------------------------------------------


def box_output_vertices(cells: tuple[int, int, int]) -> int:
    a, b, c = cells
    return 2 * ((a + 1) * (b + 1) + (b + 1) * (c + 1) + (c + 1) * (a + 1))


@given(cells=st.tuples(*[st.integers(1, 4)] * 3), angle=st.floats(1.0, 89.0))
@settings(max_examples=20, deadline=None)
def test_box_edges_stay_sharp(cells, angle):
    m = Model.box(cells=cells)
    meshes = part_meshes(m, assign_parts(m), angle)
    # each side of the box keeps its own grid of vertices
    assert len(meshes.positions) == box_output_vertices(cells)
    # every vertex normal is the normal of its (flat) side
    normals = face_normals(m.vertices, m.corners, m.offsets)
    corner_normals = normals[meshes.triangle_face]
    for k in range(3):
        np.testing.assert_allclose(
            meshes.normals[meshes.triangles[:, k]], corner_normals, atol=1e-12
        )


def area_weighted_normals(m: Model) -> np.ndarray:
    """Reference (V, 3) vertex normals: normalised sums of the faces' area vectors."""
    total = np.zeros((m.num_vertices, 3))
    area = face_area_vectors(m.vertices, m.corners, m.offsets)
    np.add.at(total, m.corners, np.repeat(area, m.face_sizes, axis=0))
    return total / np.linalg.norm(total, axis=1, keepdims=True)


def source_vertex(m: Model, positions: np.ndarray) -> np.ndarray:
    """The model vertex at each output position (positions are copied exactly)."""
    return np.array([np.flatnonzero(np.all(m.vertices == p, axis=1))[0] for p in positions])


def test_smooth_surface_is_not_split(blob):
    meshes = part_meshes(blob, assign_parts(blob))
    assert len(meshes.positions) == blob.num_vertices
    source = source_vertex(blob, meshes.positions)
    assert len(np.unique(source)) == blob.num_vertices
    np.testing.assert_allclose(meshes.normals, area_weighted_normals(blob)[source], atol=1e-12)


def test_flat_angle_zero_gives_face_normals_and_180_shares_all():
    m = Model.box(cells=(2, 3, 1))
    parts = assign_parts(m)
    sharp = part_meshes(m, parts, 0.0)
    smooth = part_meshes(m, parts, 180.0)
    assert len(smooth.positions) == m.num_vertices
    source = source_vertex(m, smooth.positions)
    np.testing.assert_allclose(smooth.normals, area_weighted_normals(m)[source], atol=1e-12)
    # 0: coplanar neighbours still share (angle 0), so it equals the 40° split
    assert len(sharp.positions) == box_output_vertices((2, 3, 1))


@given(a=st.floats(0, 180), b=st.floats(0, 180))
@settings(max_examples=15, deadline=None)
def test_larger_crease_angle_never_adds_vertices(a, b):
    m = Model.box(cells=(2, 2, 2))
    m.select(name="body")
    m.subdivide(levels=2, smoothness=0.7)
    parts = assign_parts(m)
    lo, hi = sorted((a, b))
    n_lo = len(part_meshes(m, parts, lo).positions)
    n_hi = len(part_meshes(m, parts, hi).positions)
    assert m.num_vertices <= n_hi <= n_lo <= len(m.corners)


def test_part_boundaries_split_vertices():
    # a flat 4 x 1 strip of quads, half in each part: the 2 vertices on the cut double
    m = Model.box(size=(4, 1, 1), cells=(4, 1, 1))
    parts = np.zeros(m.num_faces, dtype=np.int64)
    centres = np.array([m.vertices[f].mean(axis=0) for f in m.faces])
    parts[centres[:, 0] > 0] = 1
    meshes = split_parts(m.vertices, m.corners, m.offsets, parts, 2, 180.0)
    on_cut = np.count_nonzero(np.isclose(m.vertices[:, 0], 0.0))
    assert len(meshes.positions) == m.num_vertices + on_cut
    assert np.array_equal(
        np.diff(meshes.triangle_offsets), [np.sum(parts == p) * 2 for p in (0, 1)]
    )


def test_meshes_reproduce_the_model(figure):
    parts = assign_parts(figure)
    meshes = part_meshes(figure, parts)
    tri, tri_face = figure.triangles()
    assert len(meshes.triangles) == len(tri)
    # same triangles (same positions, same winding), grouped by part in face order
    order = np.argsort(parts.face_part[tri_face], kind="stable")
    np.testing.assert_array_equal(meshes.triangle_face, tri_face[order])
    np.testing.assert_array_equal(meshes.positions[meshes.triangles], figure.vertices[tri[order]])
    for p in range(parts.num_parts):
        _, _, local = meshes.part(p)
        n = meshes.vertex_offsets[p + 1] - meshes.vertex_offsets[p]
        assert local.size == 0 or (local.min() >= 0 and local.max() < n)
        faces = np.unique(
            meshes.triangle_face[meshes.triangle_offsets[p] : meshes.triangle_offsets[p + 1]]
        )
        assert np.all(parts.face_part[faces] == p)
    np.testing.assert_allclose(np.linalg.norm(meshes.normals, axis=1), 1.0, atol=1e-12)
    # a vertex normal leans toward every face using it (the crease keeps fans < 90°)
    fn = face_normals(figure.vertices, figure.corners, figure.offsets)[meshes.triangle_face]
    for k in range(3):
        assert np.all(np.einsum("ij,ij->i", meshes.normals[meshes.triangles[:, k]], fn) > 0)


def test_degenerate_faces_get_a_unit_normal():
    # a zero-area triangle alone in its part
    v = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0]], dtype=float)
    m = Model.from_arrays(v, [[0, 1, 2]])
    meshes = split_parts(m.vertices, m.corners, m.offsets, np.zeros(1, dtype=np.int64), 1)
    np.testing.assert_array_equal(meshes.normals, [[0, 1, 0]] * 3)


def test_inconsistent_neighbours_are_not_joined():
    # two triangles sharing edge 0-1 in the same direction: corners must not merge
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0]], dtype=float)
    m = Model.from_arrays(v, [[0, 1, 2], [0, 1, 3]])
    meshes = split_parts(m.vertices, m.corners, m.offsets, np.zeros(2, dtype=np.int64), 1, 180.0)
    assert len(meshes.positions) == 6
    np.testing.assert_array_equal(
        meshes.positions[meshes.triangles], m.vertices[m.corners.reshape(2, 3)]
    )


@pytest.mark.parametrize("angle", [-1.0, 180.5, float("nan"), "wide"])
def test_bad_crease_angle(angle):
    m = Model.box()
    with pytest.raises(ExportError, match="crease_angle"):
        part_meshes(m, assign_parts(m), angle)


@given(data=st.data(), n=st.integers(1, 40))
@settings(max_examples=40, deadline=None)
def test_path_roots_partitions_links_into_paths_and_cycles(data, n):
    # the crease split roots its fans with grouping.path_roots on arbitrary links
    perm = data.draw(st.permutations(range(n)))
    cuts = sorted(set(data.draw(st.lists(st.integers(1, n - 1), max_size=n)))) if n > 1 else []
    closed = data.draw(st.lists(st.booleans(), min_size=len(cuts) + 1, max_size=len(cuts) + 1))
    a, b = [], []
    for piece, cycle in zip(np.split(np.array(perm), cuts), closed, strict=True):
        a += list(piece[:-1])
        b += list(piece[1:])
        if cycle and len(piece) > 1:
            a.append(piece[-1])
            b.append(piece[0])
    a, b = np.array(a, dtype=np.int64), np.array(b, dtype=np.int64)
    roots = grouping.path_roots(n, a, b, n)
    reference = grouping.connected_labels(n, a, b)
    # the same partition: equal roots exactly when in the same component
    assert np.array_equal(
        roots[:, None] == roots[None, :], reference[:, None] == reference[None, :]
    )
    assert np.array_equal(roots[roots], roots)  # a root is its own root


def test_pinched_vertex_keeps_one_vertex_per_fan():
    # two smooth boxes touching at one corner: that vertex is two closed fans
    a = Model.box()
    pinch = int(np.flatnonzero(np.all(a.vertices == 0.5, axis=1))[0])
    other = int(np.flatnonzero(np.all(a.vertices == -0.5, axis=1))[0])
    b_ids = np.arange(8) + 8
    b_ids[other] = pinch
    vertices = np.concatenate([a.vertices, a.vertices + 1.0])
    corners = np.concatenate([a.corners, b_ids[a.corners]])
    offsets = np.concatenate([a.offsets, a.offsets[1:] + a.offsets[-1]])
    meshes = split_parts(vertices, corners, offsets, np.zeros(12, dtype=np.int64), 1, 180.0)
    assert len(meshes.positions) == 16
    at_pinch = np.flatnonzero(np.all(meshes.positions == 0.5, axis=1))
    normals = meshes.normals[at_pinch]
    np.testing.assert_allclose(np.sort(normals.sum(axis=1)), [-(3**0.5), 3**0.5])


@pytest.mark.parametrize("n", [5, 12, 40])
def test_bipyramid_apexes_are_single_fans(n):
    # apex valence n, on both sides of the walk limit; every dihedral is below 40 degrees
    ring = np.stack([np.cos(2 * np.pi * np.arange(n) / n), np.sin(2 * np.pi * np.arange(n) / n)])
    vertices = np.concatenate([np.c_[ring.T, np.zeros(n)], [[0, 0, 0.2], [0, 0, -0.2]]])
    i, j = np.arange(n), (np.arange(n) + 1) % n
    tris = np.concatenate([np.c_[i, j, np.full(n, n)], np.c_[j, i, np.full(n, n + 1)]])
    m = Model.from_arrays(vertices, Faces(tris.ravel(), np.arange(0, 6 * n + 1, 3)))
    meshes = part_meshes(m, assign_parts(m))
    for apex, z in ((n, 1.0), (n + 1, -1.0)):
        here = np.flatnonzero(np.all(meshes.positions == vertices[apex], axis=1))
        assert len(here) == 1
        np.testing.assert_allclose(meshes.normals[here[0]], [0, 0, z], atol=1e-12)


# ---- normals across part seams -----------------------------------------------------


def corner_vertex(meshes, num_vertices: int):
    """``lookup(faces (k,), vertices (k,)) -> (k,)`` output vertex of each source corner."""
    out = meshes.triangles.ravel()
    keys = np.repeat(meshes.triangle_face, 3) * num_vertices + meshes.source_vertex[out]
    order = np.argsort(keys, kind="stable")
    keys, out = keys[order], out[order]

    def lookup(faces, vertices):
        at = np.searchsorted(keys, faces * num_vertices + vertices)
        assert np.array_equal(keys[at], faces * num_vertices + vertices)
        return out[at]

    return lookup


@pytest.mark.parametrize("name", modellib.recipes.names())
def test_smooth_seams_share_their_normals(name):
    """At both ends of a seam edge flatter than 20°, the two parts' normals agree within 1°."""
    model = modellib.build(name)
    parts = assign_parts(model)
    meshes = part_meshes(model, parts)
    topo = model.topology
    h, t = topo.twin_pairs
    f, g = topo.face_of_corner[h], topo.face_of_corner[t]
    normals = model.face_normals()
    seam = (parts.face_part[f] != parts.face_part[g]) & (
        np.einsum("ij,ij->i", normals[f], normals[g]) > np.cos(np.radians(20))
    )
    assert seam.any() or name not in ("human", "egg_human", "luggage")  # these have joints
    lookup = corner_vertex(meshes, model.num_vertices)
    for end in (h, topo.next_corner[h]):
        v = model.corners[end[seam]]
        a, b = lookup(f[seam], v), lookup(g[seam], v)
        cos = np.einsum("ij,ij->i", meshes.normals[a], meshes.normals[b])
        assert np.all(cos > np.cos(np.radians(1.0))), name


def test_sharp_edges_keep_their_split():
    """A box's 90° edges stay creased: 3 normals at every corner, one per side."""
    box = Model.box()
    meshes = part_meshes(box, assign_parts(box))
    assert len(meshes.positions) == 24
    np.testing.assert_allclose(np.abs(meshes.normals).sum(axis=1), 1.0)


# ---- threads -----------------------------------------------------------------------


def exported_in(threads: int, model: Model, crease_angle: float, monkeypatch) -> tuple:
    """Every array of `part_meshes` and the face area vectors, with the work cut into
    up to ``threads`` ranges of at least 8 corners (`grouping.thread_ranges`)."""
    monkeypatch.setattr(grouping, "THREADS", threads)
    monkeypatch.setattr(grouping, "THREAD_MIN_WORK", 8)
    assert len(grouping.thread_ranges(model.offsets)) == threads + 1  # the cut is made
    meshes = part_meshes(model, assign_parts(model), crease_angle)
    areas = face_area_vectors(model.vertices, model.corners, model.offsets)
    return (*(getattr(meshes, f.name) for f in dataclasses.fields(meshes)), areas)


def pole_mesh(n: int) -> Model:
    """A bipyramid whose two apexes have valence ``n`` (past the pair-by-pair walk)."""
    angle = 2 * np.pi * np.arange(n) / n
    ring = np.c_[np.cos(angle), np.sin(angle), np.zeros(n)]
    vertices = np.concatenate([ring, [[0, 0, 0.2], [0, 0, -0.2]]])
    i, j = np.arange(n), (np.arange(n) + 1) % n
    tris = np.concatenate([np.c_[i, j, np.full(n, n)], np.c_[j, i, np.full(n, n + 1)]])
    return Model.from_arrays(vertices, tris)


@pytest.mark.parametrize("threads", [2, 3, 7])
@pytest.mark.parametrize("crease_angle", [0.0, 40.0, 180.0])
@pytest.mark.parametrize("name", [*modellib.recipes.names(), "figure", "poles"])
def test_threads_give_the_one_thread_arrays(name, crease_angle, threads, figure, monkeypatch):
    # meshes of a million triangles are cut into ranges, one per core; each range writes
    # only its own rows, so any cut must give the same arrays, bit for bit
    if name == "figure":
        model = figure
    elif name == "poles":
        model = pole_mesh(300)
    else:
        model = modellib.build(name)
    alone = exported_in(1, model, crease_angle, monkeypatch)
    cut = exported_in(threads, model, crease_angle, monkeypatch)
    assert len(alone) == len(cut)
    for a, b in zip(alone, cut, strict=True):
        assert a.dtype == b.dtype
        np.testing.assert_array_equal(a, b)
