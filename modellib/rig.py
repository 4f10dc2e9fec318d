"""A skeleton and skin from the part tree (paper §3.1 and §4).

The selection hierarchy is the joint tree: every part of `modellib.partition`
gets one joint, at the centre of the loop of edges where its subtree meets the
rest of the model (the root ring of the extrusion that made it), or at the
centre of its faces when it has no such loop (the root and separate pieces
such as a lid). The skin weights are bone heat with known parts (Baran and
Popović 2007): ``(L + M H) w = M H p``, with ``L`` the cotangent Laplacian,
``M`` the lumped vertex areas, ``H = 1 / d²`` (``d`` the distance to the
nearest bone) and ``p`` the share of each vertex's faces in each part.
It is solved for the subtree sums ``s_i = Σ_{k ⊆ subtree(i)} w_k``, each of
which is 0 or 1 away from its own seam, so every vertex farther than
`BAND` loop radii from every seam is pinned to its parts and only the seam
bands are solved, with one factorisation. Joints carry translations only in
the bind pose. `walk` makes a looping walk cycle (a `Clip` of joint rotations)
from a rig.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu

from .partition import ROOT_NAME, assign_parts

if TYPE_CHECKING:
    from .model import Model

#: Influences per vertex (glTF's ``JOINTS_0``/``WEIGHTS_0``).
MAX_INFLUENCES = 4
#: Half-width of the solved band around a seam, in loop radii (the blend is about one).
BAND = 1.5
#: Weights below this are dropped before renormalising.
MIN_WEIGHT = 1e-3
#: The least a band vertex weighs, as a fraction of the band's mean vertex area.
MASS_FLOOR = 1e-9
#: Weights are multiples of 1 / QUANTUM, so float32 sums of them are exact.
QUANTUM = 1 << 16
#: A loop is on a side of its parent (and its centre is pushed inward) when the
#: parent's faces along it face the extrusion direction by more than this cosine.
SIDE_COSINE = 0.5


@dataclass(frozen=True)
class Rig:
    """Joints in the part tree, and the skin of every vertex.

    Joint ``j`` is part ``j`` of `assign_parts`, so parents come before children.

    Attributes
    ----------
    names : (J,) joint names, the part names
    parents : (J,) int64 parent joint, -1 for the root (joint 0)
    joints : (J, 3) float64 joint positions in the bind pose
    indices : (V, 4) int64 joints influencing each vertex, heaviest first; unused
        slots hold joint 0
    weights : (V, 4) float64 their weights: non-negative multiples of 1 / `QUANTUM`,
        each row summing to exactly 1, zero in unused slots
    """

    names: tuple[str, ...]
    parents: np.ndarray
    joints: np.ndarray
    indices: np.ndarray
    weights: np.ndarray

    @property
    def num_joints(self) -> int:
        return len(self.names)


def build_rig(model: Model, root: str = ROOT_NAME) -> Rig:
    """The `Rig` of ``model``: a joint per part (root joint named ``root``), skin weights.

    Deterministic: a function of the model's arrays and labels only.
    """
    parts = assign_parts(model, root)
    topo, vertices, parents = model.topology, model.vertices, parts.parents
    h, t = topo.twin_pairs
    edges = np.stack([model.corners[h], model.corners[topo.next_corner[h]]], axis=1)
    edge_faces = np.stack([topo.face_of_corner[h], topo.face_of_corner[t]], axis=1)
    seam = seam_edges(edges, edge_faces, parts.face_part, parents)
    tri, tri_face = model.triangles()
    tri_part = parts.face_part[tri_face]
    area = area_vectors(vertices, tri)
    mesh = (tri, tri_part, area)
    centroids = part_centroids(vertices, tri, tri_part, area, parents)
    joints, radii = place_joints(
        vertices, mesh, seam, edges, model.face_normals(), parents, centroids
    )
    indices, weights = skin_weights(
        vertices, (tri, tri_part, np.linalg.norm(area, axis=1)), parents,
        (joints, bone_ends(joints, parents, centroids), radii), (edges[seam[0]], seam[1]),
    )  # fmt: skip
    return Rig(parts.names, parents, joints, indices, weights)


def _sums(index: np.ndarray, values: np.ndarray, num: int) -> np.ndarray:
    """Float sums (num,) or (num, k) of ``values`` (n,) or (n, k) by ``index`` (n,) in [0, num)."""
    if values.ndim == 1:
        return np.bincount(index, values, num).astype(np.float64, copy=False)
    return np.stack([_sums(index, values[:, k], num) for k in range(values.shape[1])], axis=1)


def _unit(v: np.ndarray) -> np.ndarray:
    """Rows of ``v`` (n, 3) scaled to unit length; zero rows stay zero."""
    norm = np.linalg.norm(v, axis=1, keepdims=True)
    return np.divide(v, norm, out=np.zeros_like(v), where=norm > 0)


def subtree_matrix(parents: np.ndarray) -> np.ndarray:
    """``D`` (J, J) bool: ``D[j, i]`` when joint ``j`` is ``i`` or below it.

    ``parents`` (J,) int64 must list every parent before its children.
    """
    num = len(parents)
    below = np.eye(num, dtype=bool)
    for j in range(num - 1, 0, -1):
        below[:, parents[j]] |= below[:, j]
    return below


def part_centroids(
    vertices: np.ndarray,
    tri: np.ndarray,
    tri_part: np.ndarray,
    area: np.ndarray,
    parents: np.ndarray,
) -> np.ndarray:
    """Area centroids (J, 3) of the parts' own triangles, or of their subtrees' if they have none.

    ``tri`` (T, 3) int64 triangles of ``vertices`` (V, 3), ``tri_part`` (T,) int64
    their parts, ``area`` (T, 3) their `area_vectors`; ``parents`` (J,) int64.
    """
    num = len(parents)
    size = np.linalg.norm(area, axis=1)
    corners = vertices[tri[:, 0]] + vertices[tri[:, 1]] + vertices[tri[:, 2]]
    moment = corners * (size / 3.0)[:, None]
    sums = _sums(tri_part, moment, num)
    areas = _sums(tri_part, size, num)
    below = subtree_matrix(parents).astype(np.float64)
    own = areas > 0
    sums[~own], areas[~own] = (below.T @ sums)[~own], (below.T @ areas)[~own]
    return sums / np.maximum(areas, np.finfo(np.float64).tiny)[:, None]


def seam_edges(
    edges: np.ndarray, edge_faces: np.ndarray, face_part: np.ndarray, parents: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The edges of each joint's loop: one face in the joint's subtree, one outside.

    Parameters
    ----------
    edges : (E, 2) int64 vertex pairs of the two-face edges
    edge_faces : (E, 2) int64 their two faces
    face_part : (F,) int64
    parents : (J,) int64

    Returns
    -------
    edge : (S,) int64 index into ``edges`` of each seam edge, grouped by joint
    joint : (S,) int64 its joint, ascending (an edge can be on several loops)
    outer : (S,) int64 its face outside the joint's subtree
    """
    below = subtree_matrix(parents)
    part = face_part[edge_faces]
    cross = np.flatnonzero(part[:, 0] != part[:, 1])
    joint, local = np.nonzero((below[part[cross, 0]] != below[part[cross, 1]]).T)
    edge = cross[local]
    first_inside = below[part[edge, 0], joint]
    return edge, joint, edge_faces[edge, first_inside.astype(np.int64)]


def place_joints(
    vertices: np.ndarray,
    mesh: tuple[np.ndarray, np.ndarray, np.ndarray],
    seam: tuple[np.ndarray, np.ndarray, np.ndarray],
    edges: np.ndarray,
    face_normals: np.ndarray,
    parents: np.ndarray,
    centroids: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint positions: the length-weighted centre of each loop's edge midpoints.

    A loop on a side of its parent (the parent's faces along it facing the
    extrusion direction, cosine over `SIDE_COSINE`) has its centre on the
    parent's surface, so it moves inward along the extrusion direction by its
    RMS radius ρ, or by half the way to the opposite wall τ if that is less. A
    joint without a loop sits at its part's centroid (`part_centroids`), or when
    that is outside (a hollow part) halfway through the wall behind the part's
    triangle nearest to it.

    Parameters
    ----------
    vertices : (V, 3) float64
    mesh : ``(tri (T, 3) int64, tri_part (T,) int64, area (T, 3) float64 area vectors)``
    seam : `seam_edges` ``(edge, joint, outer)``
    edges : (E, 2) int64
    face_normals : (F, 3) float64 unit normals
    parents : (J,) int64
    centroids : (J, 3) float64 `part_centroids`

    Returns
    -------
    joints : (J, 3) float64
    radii : (J,) float64 RMS loop radius, 0 for a joint without a loop
    """
    tri, tri_part, area = mesh
    edge, joint, outer = seam
    num = len(parents)
    sums = _sums(tri_part, area, num)
    directions = _unit(subtree_matrix(parents).T.astype(np.float64) @ sums)
    ends = vertices[edges[edge]]
    length = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    middle = ends.mean(axis=1)
    total = _sums(joint, length, num)
    has_loop = total > 0
    scale = np.divide(1.0, total, out=np.zeros(num), where=has_loop)
    centre = _sums(joint, length[:, None] * middle, num)
    centre *= scale[:, None]
    spread = np.sum((middle - centre[joint]) ** 2, axis=1)
    radii = np.sqrt(_sums(joint, length * spread, num) * scale)
    facing = np.einsum("ij,ij->i", face_normals[outer], directions[joint])
    side = np.flatnonzero(_sums(joint, length * facing, num) * scale > SIDE_COSINE)
    wall = first_hits(centre[side], -directions[side], 2.0 * radii[side], vertices, tri)
    centre[side] -= np.minimum(radii[side], wall / 2.0)[:, None] * directions[side]
    centre[~has_loop] = centroids[~has_loop]
    out = np.flatnonzero(~inside(centre, vertices, tri))  # rare
    if not len(out):
        return centre, radii
    near = np.empty(len(out), dtype=np.int64)
    middle = (vertices[tri[:, 0]] + vertices[tri[:, 1]] + vertices[tri[:, 2]]) / 3.0
    solid = np.einsum("ij,ij->i", area, area) > 0  # a degenerate triangle has no inward side
    for i, j in enumerate(out):  # the part's (or, for a part without faces, any) triangle
        mine = np.flatnonzero(solid & (tri_part == j))
        mine = mine if len(mine) else np.flatnonzero(solid)
        near[i] = mine[np.argmin(np.sum((middle[mine] - centre[j]) ** 2, axis=1))]
    inward = -_unit(area[near])
    wall = first_hits(middle[near], inward, np.full(len(out), np.inf), vertices, tri)
    found = np.isfinite(wall)  # else (an open mesh) the centre stays where it was
    centre[out[found]] = middle[near[found]] + inward[found] * (wall[found] / 2.0)[:, None]
    return centre, radii


#: A ray direction along no axis or diagonal, for inside tests by crossing parity.
_ODD = np.array([0.5377, 0.8414, 0.0532]) / np.linalg.norm([0.5377, 0.8414, 0.0532])


def inside(points: np.ndarray, vertices: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(P,) bool: an odd number of triangles crossed by the ray from each point along `_ODD`.

    For a closed mesh that is "inside". Points and triangles are projected onto
    the plane across `_ODD`; a point tests the triangles whose projected bounds
    hold it, exactly (barycentric signs, then the depth of the crossing).
    """
    u = _unit(np.cross(_ODD, [1.0, 0.0, 0.0])[None])[0]
    basis = np.stack([u, np.cross(_ODD, u), _ODD], axis=1)  # plane (0, 1), depth (2)
    corner = np.einsum("vi,ij->vj", vertices, basis)[tri]  # (T, 3, 3); einsum: no BLAS threads
    at = np.einsum("pi,ij->pj", points, basis)
    margin = 1e-6 * float(np.ptp(vertices, axis=0).max()) if len(vertices) else 0.0
    # the (T, P) bounds test in float32, widened by more than its round-off
    flat = [corner[:, k, :2].astype(np.float32) for k in range(3)]
    lo = np.minimum(np.minimum(flat[0], flat[1]), flat[2]) - np.float32(margin)
    hi = np.maximum(np.maximum(flat[0], flat[1]), flat[2]) + np.float32(margin)
    x32 = at[:, :2].astype(np.float32)
    near = (lo[:, 0, None] <= x32[None, :, 0]) & (hi[:, 0, None] >= x32[None, :, 0])
    near &= (lo[:, 1, None] <= x32[None, :, 1]) & (hi[:, 1, None] >= x32[None, :, 1])
    t, point = np.nonzero(near)
    a, b, c = corner[t, 0], corner[t, 1], corner[t, 2]
    x = at[point]
    twice = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    share = [
        (q[:, 0] - x[:, 0]) * (r[:, 1] - x[:, 1]) - (q[:, 1] - x[:, 1]) * (r[:, 0] - x[:, 0])
        for q, r in ((b, c), (c, a), (a, b))
    ]
    scale = np.where(twice == 0.0, 0.0, 1.0 / np.where(twice == 0.0, 1.0, twice))
    bary = [w * scale for w in share]
    hit = (twice != 0.0) & (bary[0] >= 0) & (bary[1] >= 0) & (bary[2] >= 0)
    depth = bary[0] * a[:, 2] + bary[1] * b[:, 2] + bary[2] * c[:, 2]
    hit &= depth > x[:, 2]
    return np.bincount(point[hit], minlength=len(points)) % 2 == 1


def first_hits(
    origins: np.ndarray, directions: np.ndarray, reach: np.ndarray, vertices: np.ndarray,
    tri: np.ndarray,
) -> np.ndarray:  # fmt: skip
    """Distance (R,) along each ray to the first triangle it crosses within ``reach`` (R,),
    else ``reach`` (see `ray_hits`)."""
    out = np.array(reach, dtype=np.float64)
    dist, ray = ray_hits(origins, directions, out, vertices, tri)
    np.minimum.at(out, ray, dist)
    return out


def ray_hits(
    origins: np.ndarray, directions: np.ndarray, reach: np.ndarray, vertices: np.ndarray,
    tri: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """Where the rays cross the triangles ``tri`` (T, 3) of ``vertices`` (V, 3).

    Rays start at ``origins`` (R, 3) along unit ``directions`` (R, 3) and end after
    ``reach`` (R,) (may be inf). Hits closer than 1e-9 of the mesh's size are the
    ray's own start and are skipped; a ray through an edge hits both triangles
    (this serves first hits, not crossing counts). Möller–Trumbore, over the triangles whose
    bounding box meets each ray's only.

    Returns
    -------
    dist : (H,) float64 distance of each hit along its ray
    ray : (H,) int64 its ray
    """
    reach = np.asarray(reach, dtype=np.float64)
    p = [vertices[tri[:, k]] for k in range(3)]
    span = float(np.ptp(vertices, axis=0).max()) if len(vertices) else 0.0
    ends = origins + directions * np.minimum(reach, 4.0 * span)[:, None]  # no hit is farther
    # the (T, R) box test in float32, widened by more than its round-off
    margin = 1e-6 * span
    lo = (np.minimum(np.minimum(p[0], p[1]), p[2]) - margin).astype(np.float32)
    hi = (np.maximum(np.maximum(p[0], p[1]), p[2]) + margin).astype(np.float32)
    seg_lo = np.minimum(origins, ends).astype(np.float32)
    seg_hi = np.maximum(origins, ends).astype(np.float32)
    near = np.ones((len(tri), len(origins)), dtype=bool)
    for k in range(3):  # the triangle's box meets the segment's
        near &= (lo[:, k, None] <= seg_hi[None, :, k]) & (hi[:, k, None] >= seg_lo[None, :, k])
    t, r = np.nonzero(near)
    e1, e2, d = (p[1] - p[0])[t], (p[2] - p[0])[t], directions[r]
    pvec = np.cross(d, e2)
    det = np.einsum("ij,ij->i", e1, pvec)
    inv = 1.0 / np.where(det == 0.0, 1.0, det)
    tvec = origins[r] - p[0][t]
    u = np.einsum("ij,ij->i", tvec, pvec) * inv
    qvec = np.cross(tvec, e1)
    v = np.einsum("ij,ij->i", d, qvec) * inv
    dist = np.einsum("ij,ij->i", e2, qvec) * inv
    tol = 1e-9 * span
    edge = 1e-9  # barycentric slack: a ray through a shared edge hits (on both sides)
    hit = (det != 0.0) & (u >= -edge) & (v >= -edge) & (u + v <= 1 + edge)
    hit &= (dist > tol) & (dist <= reach[r])
    return dist[hit], r[hit]


def area_vectors(vertices: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Area vectors (T, 3) of the triangles ``tri`` (T, 3) of ``vertices`` (V, 3)."""
    p, q, r = (vertices[tri[:, k]] for k in range(3))
    u, v = q - p, r - p
    return 0.5 * np.stack(
        [
            u[:, 1] * v[:, 2] - u[:, 2] * v[:, 1],
            u[:, 2] * v[:, 0] - u[:, 0] * v[:, 2],
            u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0],
        ],
        axis=1,
    )


def cotangent_laplacian(
    vertices: np.ndarray, tri: np.ndarray, area: np.ndarray, diagonal: np.ndarray
) -> sp.csr_matrix:
    """The cotangent stiffness matrix of a triangle mesh plus ``diag(diagonal)``.

    ``L_jk = -(cot α_jk + cot β_jk) / 2`` off the diagonal, rows summing to 0;
    ``area`` (T,) float64 the triangles' areas, ``diagonal`` (V,) float64.
    Returns (V, V) csr with sorted indices.
    """
    n = len(vertices)
    p = [vertices[tri[:, k]] for k in range(3)]
    twice = 2.0 * np.maximum(area, np.finfo(np.float64).tiny)
    rows, cols, half = [], [], []
    for k in range(3):  # the angle at corner k faces the edge (k + 1, k + 2)
        u, v = p[(k + 1) % 3] - p[k], p[(k + 2) % 3] - p[k]
        half.append(-0.5 * (u[:, 0] * v[:, 0] + u[:, 1] * v[:, 1] + u[:, 2] * v[:, 2]) / twice)
        rows.append(tri[:, (k + 1) % 3])
        cols.append(tri[:, (k + 2) % 3])
    row, col, off = np.concatenate(rows), np.concatenate(cols), np.concatenate(half)
    diag = diagonal - np.bincount(row, off, n) - np.bincount(col, off, n)
    every = np.arange(n)
    pairs = (np.concatenate([row, col, every]), np.concatenate([col, row, every]))
    return sp.csr_matrix((np.concatenate([off, off, diag]), pairs), shape=(n, n))


def bone_ends(joints: np.ndarray, parents: np.ndarray, centroids: np.ndarray) -> np.ndarray:
    """The far end (J, 3) of each joint's bone: the mean of its children's joints, or
    for a leaf the joint mirrored through its part's centroid (about the far cap)."""
    num = len(parents)
    child = np.flatnonzero(parents >= 0)
    counts = np.bincount(parents[child], minlength=num)
    sums = _sums(parents[child], joints[child], num)
    leaf_end = 2.0 * centroids - joints
    return np.where((counts > 0)[:, None], sums / np.maximum(counts, 1)[:, None], leaf_end)


def skin_weights(
    vertices: np.ndarray,
    mesh: tuple[np.ndarray, np.ndarray, np.ndarray],
    parents: np.ndarray,
    bones: tuple[np.ndarray, np.ndarray, np.ndarray],
    seam: tuple[np.ndarray, np.ndarray],
) -> tuple[np.ndarray, np.ndarray]:
    """Bone-heat skin weights, solved in the seam bands only.

    Outside the bands (`band_vertices`) a vertex has one part and weight 1 on its
    joint. In the bands the subtree sums solve ``(L + M H) s = M H p`` with the
    vertices outside pinned, and the weights are their differences, parent minus
    children, made a partition of 1 by `top_weights`.

    Parameters
    ----------
    vertices : (V, 3) float64
    mesh : ``(tri (T, 3) int64, tri_part (T,) int64, area (T,) float64)``
    parents : (J,) int64, parents before children
    bones : ``(joints (J, 3), ends (J, 3), radii (J,))`` bone segments and loop radii
    seam : ``(pairs (S, 2) int64 vertex pairs, joint (S,) int64 ascending)`` the loops

    Returns
    -------
    indices : (V, 4) int64 and weights : (V, 4) float64, as `top_weights`.
    """
    tri, tri_part, area = mesh
    joints, ends, radii = bones
    n, num = len(vertices), len(parents)
    own = np.zeros(n, dtype=np.int64)  # unused vertices go to the root
    own[tri.ravel()] = np.repeat(tri_part, 3)
    indices = np.zeros((n, MAX_INFLUENCES), dtype=np.int64)
    weights = np.zeros((n, MAX_INFLUENCES))
    indices[:, 0], weights[:, 0] = own, 1.0
    free = band_vertices(vertices, joints, radii, seam[0])
    if not len(free):
        return indices, weights
    local = np.full(n, -1, dtype=np.int64)
    local[free] = np.arange(len(free))
    band = np.flatnonzero(np.any(local[tri] >= 0, axis=1))
    tri, tri_part, area = tri[band], tri_part[band], area[band]
    mine = local[tri.ravel()]
    at = mine >= 0  # corners at band vertices: all their triangles are in the band
    share = np.bincount(
        mine[at] * num + np.repeat(tri_part, 3)[at], np.repeat(area, 3)[at], len(free) * num
    ).reshape(len(free), num)
    own[free] = np.argmax(share, axis=1)
    # a vertex of degenerate triangles only (a self-intersecting drawn model) has no
    # area: a floor keeps its heat, and so the system, positive definite
    mass = np.maximum(share.sum(axis=1) / 3.0, MASS_FLOOR * share.sum() / len(free))
    span = max(float(np.ptp(vertices, axis=0).max()), np.finfo(np.float64).tiny)
    heat = mass / np.maximum(_nearest_bone(vertices[free], joints, ends), 1e-3 * span) ** 2
    diagonal = np.zeros(n)
    diagonal[free] = heat
    rows = cotangent_laplacian(vertices, tri, area, diagonal)[free]  # (N, V), complete rows
    below = sp.csr_matrix(subtree_matrix(parents).astype(np.float64))
    sums = (below.T @ (share / (3.0 * mass)[:, None]).T).T  # (N, J) subtree shares of p
    outside = np.ones(n)
    outside[free] = 0.0
    onehot = sp.csr_matrix((outside, (np.arange(n), own)), shape=(n, num))
    rhs = heat[:, None] * sums - (rows @ onehot) @ below
    inner = rows[:, free].tocsc()
    table = band_columns(inner, local, seam, radii)
    valid = table >= 0
    b = np.where(valid, np.take_along_axis(rhs, np.maximum(table, 0), axis=1), 0.0)
    factor = splu(
        inner, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True}
    )  # the system is symmetric positive definite: no pivoting
    x = factor.solve(b)
    r, k = np.nonzero(valid)
    sums[r, table[r, k]] = x[r, k]
    child = np.flatnonzero(parents >= 0)
    children = sp.csr_matrix((np.ones(len(child)), (parents[child], child)), shape=(num, num))
    indices[free], weights[free] = top_weights(sums - (children @ sums.T).T)
    return indices, weights


def _nearest_bone(points: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distances (n,) from ``points`` (n, 3) to the nearest of the segments ``a``–``b``
    (each (J, 3)): Pinocchio's heat uses the nearest bone, so a big part (a trunk)
    stays stiff next to its children's joints instead of blending over its width."""
    ab = b - a
    length = np.maximum(np.einsum("jk,jk->j", ab, ab), 1e-300)
    along = np.einsum("ik,jk->ij", points, ab) - np.einsum("jk,jk->j", a, ab)  # (p - a) . ab
    square = _square_distances(points, a)  # (n, J) |p - a|²
    t = np.clip(along / length, 0.0, 1.0)
    square -= t * (2.0 * along - t * length)  # |p - a - t ab|²
    return np.sqrt(np.maximum(square.min(axis=1), 0.0))


def _square_distances(points: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """(n, m) squared distances between ``points`` (n, 3) and ``centres`` (m, 3), in their dtype.

    Coordinate by coordinate rather than by a matrix product: small products go
    to a threaded BLAS, whose threads cost more than they save on a busy machine.
    """
    out = np.zeros((len(points), len(centres)), dtype=np.result_type(points, centres))
    for k in range(3):
        gap = points[:, k, None] - centres[None, :, k]
        out += gap * gap
    return out


def band_vertices(
    vertices: np.ndarray, joints: np.ndarray, radii: np.ndarray, pairs: np.ndarray
) -> np.ndarray:
    """The solved vertices (N,) int64, ascending: on a loop (``pairs`` (S, 2) int64) or
    within `BAND` radii (``radii`` (J,), 0 without a loop) of a looped joint."""
    looped = np.flatnonzero(radii > 0)
    near = np.zeros(len(vertices), dtype=bool)
    if len(looped):
        gap = _square_distances(vertices.astype(np.float32), joints[looped].astype(np.float32))
        near = np.any(gap < ((BAND * radii[looped]) ** 2).astype(np.float32), axis=1)
    near[pairs.ravel()] = True
    return np.flatnonzero(near)


def band_columns(
    inner: sp.spmatrix, local: np.ndarray, seam: tuple[np.ndarray, np.ndarray], radii: np.ndarray
) -> np.ndarray:
    """Which joint's subtree sum each solved vertex solves in each right-hand side.

    The bands fall into connected pieces (of ``inner`` (N, N), the system between
    solved vertices). A joint's sum is solved on the piece holding its loop
    (elsewhere it is 0 or 1), and the joints of one piece take the columns 0, 1,
    ... in order, so one factorisation and a few columns serve every joint.

    Parameters
    ----------
    inner : (N, N) sparse
    local : (V,) int64 solved index of each vertex, -1 if pinned
    seam : ``(pairs (S, 2), joint (S,) ascending)``
    radii : (J,) float64, 0 for a joint without a loop

    Returns
    -------
    (N, K) int64 joint solved in column k at each solved vertex, -1 for none.
    """
    pairs, joint = seam
    looped = np.flatnonzero(radii > 0)
    _, piece = connected_components(inner, directed=False)
    at = piece[local[pairs[np.searchsorted(joint, looped), 0]]]  # (L,) piece of each loop
    order = np.argsort(at, kind="stable")
    rank = np.empty(len(looped), dtype=np.int64)
    rank[order] = np.arange(len(looped)) - np.searchsorted(at[order], at[order])
    table = np.full((piece.max() + 1, rank.max() + 1), -1, dtype=np.int64)
    table[at, rank] = looped
    return table[piece]


def top_weights(weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The `MAX_INFLUENCES` largest of each row of ``weights`` (V, J), made a partition of 1.

    Weights are clipped to [0, 1]; the largest four are kept (equal weights in
    joint order), those under `MIN_WEIGHT` dropped, and the rest renormalised and
    rounded to multiples of 1 / `QUANTUM` by largest remainder, so each row sums
    to exactly 1 in float32 as well.

    Returns
    -------
    indices : (V, 4) int64 heaviest first, unused slots 0
    weights : (V, 4) float64
    """
    n, num = weights.shape
    w = np.clip(weights, 0.0, 1.0)
    k = min(MAX_INFLUENCES, num)
    idx = np.argpartition(-w, k - 1, axis=1)[:, :k] if num > k else np.tile(np.arange(num), (n, 1))
    idx = np.pad(idx, ((0, 0), (0, MAX_INFLUENCES - k)))
    val = np.pad(np.take_along_axis(w, idx[:, :k], axis=1), ((0, 0), (0, MAX_INFLUENCES - k)))
    val[val < MIN_WEIGHT] = 0.0
    total = val.sum(axis=1)
    val[total == 0, 0], total[total == 0] = 1.0, 1.0
    scaled = val * (QUANTUM / total)[:, None]
    units = np.floor(scaled)
    deficit = QUANTUM - units.sum(axis=1)
    ahead = np.argsort(np.argsort(units - scaled, axis=1, kind="stable"), axis=1, kind="stable")
    units += ahead < deficit[:, None]
    order = np.lexsort((idx, -units), axis=1)
    units, idx = np.take_along_axis(units, order, 1), np.take_along_axis(idx, order, 1)
    return np.where(units > 0, idx, 0), units / QUANTUM


@dataclass(frozen=True)
class Clip:
    """A looping animation of joint rotations in the joints' bind frames.

    Attributes
    ----------
    name : str
    times : (K,) float64 key times in seconds, 0 to the period, the last key equal to the first
    joints : (C,) int64 the animated joints, one channel each
    rotations : (C, K, 4) float64 unit quaternions (x, y, z, w), all with w > 0
    """

    name: str
    times: np.ndarray
    joints: np.ndarray
    rotations: np.ndarray


#: The forward direction of every recipe (the human faces +z).
FORWARD = np.array([0.0, 0.0, 1.0])


def walk(
    rig: Rig,
    period: float = 1.0,
    keys: int = 16,
    leg_swing: float = 30.0,
    arm_swing: float = 20.0,
) -> Clip:
    """A walk cycle: the legs and arms at the top of the part tree swing, θ = A sin(2πt/T + φ).

    The limbs are the joints two levels below the root whose name has a ``leg`` or
    ``arm`` word (``left_leg``, ``leg_front_left``, ``leg_3``) and a child joint
    (the bone runs to the children's mean; a table's bare legs stay). Each swings about
    the axis across its bone and `FORWARD`, so legs and a T-pose's arms both
    swing fore and aft. The legs stand in rows across the body (by their forward
    position) and columns along them; the leg in row r, column k has φ = π (r + k)
    mod 2, so neighbours alternate (a human's left and right legs; a trotting
    quadruped's diagonals; the Luggage's alternating pairs along its rows). An arm
    takes the phase opposite its side's nearest leg.

    Parameters
    ----------
    rig : Rig
    period : seconds per cycle
    keys : key intervals per cycle (``keys + 1`` LINEAR keys, the last equal to the first)
    leg_swing, arm_swing : amplitudes in degrees
    """
    depth = np.zeros(rig.num_joints, dtype=np.int64)
    for j in range(1, rig.num_joints):
        depth[j] = depth[rig.parents[j]] + 1
    words = [set(name.split("_")) for name in rig.names]
    legs = [j for j in range(rig.num_joints) if depth[j] == 2 and "leg" in words[j]]
    arms = [j for j in range(rig.num_joints) if depth[j] == 2 and "arm" in words[j]]
    ends = bone_ends(rig.joints, rig.parents, rig.joints)  # a leaf's bone is empty
    phase = _leg_phases(rig.joints[legs], FORWARD)
    if legs:
        lateral = rig.joints[legs] @ np.cross(FORWARD, [0.0, 1.0, 0.0])
        for arm in arms:
            side = lateral * (rig.joints[arm] @ np.cross(FORWARD, [0.0, 1.0, 0.0])) > 0
            nearest = np.argmin(
                np.where(side, np.linalg.norm(rig.joints[legs] - rig.joints[arm], axis=1), np.inf)
            )
            phase = np.append(phase, phase[nearest] + np.pi)
    else:
        phase = np.append(phase, np.zeros(len(arms)))
    joints = np.array(legs + arms, dtype=np.int64)
    amplitude = np.radians([leg_swing] * len(legs) + [arm_swing] * len(arms))
    axis = _unit(np.cross(ends[joints] - rig.joints[joints], FORWARD))
    keep = np.linalg.norm(axis, axis=1) > 0  # a limb without a child has no bone to swing
    joints, amplitude, axis, phase = joints[keep], amplitude[keep], axis[keep], phase[keep]
    times = np.linspace(0.0, period, keys + 1)
    theta = amplitude[:, None] * np.sin(2.0 * np.pi * times[None] / period + phase[:, None])
    theta[:, -1] = theta[:, 0]  # exactly periodic
    rotations = np.concatenate(
        [axis[:, None] * np.sin(theta / 2.0)[..., None], np.cos(theta / 2.0)[..., None]], axis=2
    )
    return Clip("walk", times, joints, rotations)


def _leg_phases(feet: np.ndarray, forward: np.ndarray) -> np.ndarray:
    """φ (L,) = π ((row + column) mod 2) of legs at ``feet`` (L, 3).

    Rows split the legs by their position along ``forward`` where it spreads over
    more than a tenth of their spread across; columns rank them across within a row.
    """
    if not len(feet):
        return np.zeros(0)
    ahead = feet @ forward
    across = feet @ np.cross(forward, [0.0, 1.0, 0.0])
    rows = (
        (ahead > ahead.mean()).astype(np.int64)
        if np.ptp(ahead) > 0.1 * np.ptp(across)
        else np.zeros(len(feet), dtype=np.int64)
    )
    column = np.empty(len(feet), dtype=np.int64)
    for row in np.unique(rows):
        mine = np.flatnonzero(rows == row)
        column[mine[np.argsort(across[mine], kind="stable")]] = np.arange(len(mine))
    return np.pi * ((rows + column) % 2)
