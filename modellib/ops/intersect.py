"""Self-intersection and coincident-vertex checks of a polygon mesh (pure kernels).

`self_intersections` reports the pairs of faces that meet other than along the
edges and vertices they share, and `coincident_vertices` the groups of distinct
used vertices at one position. Both take the CSR arrays (``vertices`` (V, 3),
``corners`` (C,), ``offsets`` (F + 1,)) and one length tolerance ``tol`` relative
to the diagonal of the used vertices' bounding box.

The face check runs in four vectorised stages:

1. **Certified vertices.** At a vertex ``v`` whose faces form one
   consistently oriented fan (closed, or one open chain), pick the direction
   ``d`` = the sum of its corners' turn vectors. When every face of the fan
   projects along ``d`` to a convex polygon of positive orientation and the
   projected corner angles at ``v`` sum to one turn (closed fan, below 3π since
   the sum is a multiple of 2π) or to less than one turn (open chain), the
   projected faces tile disjoint sectors around ``v``. Two faces of the fan then
   meet only at ``v`` or along their shared edge, and every face pair sharing
   such a vertex is settled without a geometric test (exactly: the tolerance
   plays no part there). On a clean mesh this settles almost every pair the
   broad phase finds; fans that fail (folds, blades, non-convex or twisted
   faces, non-manifold edges) leave their pairs to the narrow phase.
2. **Broad phase.** Face bounding boxes, grown by the tolerance, are registered
   in a uniform grid; each overlapping pair is emitted once, from the lowest
   cell both boxes cover, in chunks of bounded size.
3. **Triangle pairs.** The remaining face pairs expand to the pairs of their
   fan triangles (from slot 0, as the exporters write them). Triangles of one
   face are never paired.
4. **Narrow phase**, by the vertex *indices* the two triangles share (shared
   positions with distinct indices are tested like any other contact):

   - 3 shared: a duplicated triangle, always an intersection.
   - 2 shared (edge ``ab``, opposite vertices ``c`` and ``d``): an
     intersection only when folded flat, i.e. ``d`` is on the other's plane and
     ``c`` and ``d`` lie on one side of ``ab``.
   - 1 shared (``v``): the intersection is a segment from ``v`` whose far end
     lies on an opposite edge, so test ``[a1, b1]`` against the second triangle
     and ``[a2, b2]`` against the first (CGAL's rule).
   - 0 shared: Möller's test (1997). Reject when one triangle lies strictly on
     one side of the other's plane; otherwise the first triangle's section by
     the second's plane (a point, a segment, or the whole triangle when
     coplanar) is tested against the second triangle within its plane.

   Distances to planes within ``eps`` snap to 0, and the in-plane test is a
   separating-axis test (each edge's direction and in-plane normal) that needs
   a gap over ``eps`` to separate, so triangles are closed sets: contact at a
   point, along an edge or over a face all count. A degenerate triangle (height
   at most ``eps``) gets any plane through its longest edge, which keeps every
   rejection sound.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np

from .. import grouping
from ..topology import Topology, fan_triangles

#: Default length tolerance, relative to the used vertices' bounding-box diagonal.
DEFAULT_TOL = 1e-9
#: Angle margin (radians) of the vertex certificate's strict inequalities.
_ANGLE_MARGIN = 1e-6
#: At most this many raw broad-phase pairs are held at once.
_CHUNK_PAIRS = 1 << 21
#: At most this many triangle pairs go through the narrow phase at once.
_CHUNK_TRIANGLE_PAIRS = 1 << 17
#: The broad phase registers at most this many grid cells per face on average.
_CELLS_PER_FACE = 3.0
#: Faces' first this many corners are compared when settling certified pairs.
_MAX_CORNERS = 8
#: Sub-cells per grid cell and axis in the broad phase's int32 box masks (3 * _SUB + 3 <= 31).
_SUB = 9


@dataclass(frozen=True)
class VertexGroups:
    """Groups of vertex ids in CSR form: group ``g`` is ``vertices[offsets[g]:offsets[g + 1]]``.

    Attributes
    ----------
    offsets : (G + 1,) int64 group offsets, ``offsets[0] == 0``
    vertices : (K,) int64 vertex ids, ascending within each group; groups are
        ordered by their smallest id
    """

    offsets: np.ndarray
    vertices: np.ndarray

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def __getitem__(self, g: int) -> np.ndarray:
        return self.vertices[self.offsets[g] : self.offsets[g + 1]]

    def __iter__(self) -> Iterator[np.ndarray]:
        return (self[g] for g in range(len(self)))

    @property
    def sizes(self) -> np.ndarray:
        """(G,) int64 vertices per group."""
        return np.diff(self.offsets)


def length_tolerance(vertices: np.ndarray, corners: np.ndarray, tol: float) -> float:
    """``tol`` times the bounding-box diagonal of the vertices that ``corners`` use."""
    if len(corners) == 0:
        return 0.0
    mask = np.zeros(len(vertices), dtype=bool)
    mask[corners] = True
    used = vertices[mask]
    return float(tol * np.linalg.norm(used.max(axis=0) - used.min(axis=0)))


def coincident_vertices(
    vertices: np.ndarray, corners: np.ndarray, offsets: np.ndarray, tol: float = DEFAULT_TOL
) -> VertexGroups:
    """Groups of two or more distinct used vertices at one position.

    Two used vertices are linked when they lie within ``eps = tol * diagonal``
    of each other (the used vertices' bounding-box diagonal); a group is a
    connected component of links, so a chain of close vertices is one group.

    Parameters
    ----------
    vertices : (V, 3) float
    corners : (C,) int64 vertex of each face corner
    offsets : (F + 1,) int64 CSR face offsets (unused; part of the mesh signature)
    tol : float, relative tolerance (0 for exactly equal positions)

    Returns
    -------
    VertexGroups, ordered by smallest vertex id; empty when no two vertices meet.
    """
    from scipy.spatial import cKDTree

    del offsets
    used = np.unique(np.asarray(corners, dtype=np.int64))
    eps = length_tolerance(vertices, used, tol)
    pairs = cKDTree(vertices[used]).query_pairs(eps, output_type="ndarray")
    if len(pairs) == 0:
        return VertexGroups(np.zeros(1, dtype=np.int64), np.zeros(0, dtype=np.int64))
    labels = grouping.connected_labels(len(used), pairs[:, 0], pairs[:, 1])
    sizes = np.bincount(labels)
    members = np.flatnonzero(sizes[labels] > 1)  # ascending, so groups keep id order
    order = np.argsort(labels[members], kind="stable")
    members = members[order]
    group_sizes = sizes[sizes > 1]
    return VertexGroups(grouping.sizes_to_offsets(group_sizes), used[members])


def self_intersections(
    vertices: np.ndarray,
    corners: np.ndarray,
    offsets: np.ndarray,
    tol: float = DEFAULT_TOL,
    topology: Topology | None = None,
) -> np.ndarray:
    """Pairs of faces that intersect other than along their shared edges and vertices.

    Parameters
    ----------
    vertices : (V, 3) float
    corners : (C,) int64 vertex of each face corner
    offsets : (F + 1,) int64 CSR face offsets
    tol : float, contact tolerance relative to the used vertices' bounding-box
        diagonal; parts closer than about ``tol * diagonal`` count as touching
    topology : the mesh's `Topology` when already built, else built here

    Returns
    -------
    (P, 2) int64 face pairs ``(f, g)`` with ``f < g``, unique, sorted by ``f`` then ``g``.
    """
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    corners = np.ascontiguousarray(corners, dtype=np.int64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    if len(offsets) < 3:
        return np.zeros((0, 2), dtype=np.int64)
    here = [np.ascontiguousarray(vertices[:, k])[corners] for k in range(3)]  # corner positions
    lo, hi = _face_boxes(here, offsets)
    eps = float(tol * np.linalg.norm([b.max() - a.min() for a, b in zip(lo, hi, strict=True)]))
    for k in range(3):
        lo[k] -= eps
        hi[k] += eps
    if topology is None:
        topology = Topology(len(vertices), corners, offsets)
    certified = _certified_corners(here, corners, offsets, topology)
    suspects = []
    for fa, fb in _box_pairs(lo, hi):
        keep = np.flatnonzero(~_share_certified(certified, fa, fb))
        fa, fb = fa[keep], fb[keep]
        keep = np.flatnonzero(_boxes_overlap(lo, hi, fa, fb))
        suspects.append(np.stack([fa[keep], fb[keep]], axis=1).astype(np.int64))
    pairs = np.concatenate(suspects) if suspects else np.zeros((0, 2), dtype=np.int64)
    if len(pairs) == 0:
        return pairs
    tri, _ = fan_triangles(offsets)
    tri_vertex = corners[tri]
    tri_start = grouping.sizes_to_offsets(np.diff(offsets) - 2)
    counts = np.diff(tri_start)
    work = grouping.sizes_to_offsets(counts[pairs[:, 0]] * counts[pairs[:, 1]])
    hit = np.zeros(len(pairs), dtype=bool)
    for p0, p1 in _chunks(work, _CHUNK_TRIANGLE_PAIRS):
        pair, ta, tb = _triangle_pairs(tri_start, pairs[p0:p1, 0], pairs[p0:p1, 1])
        meet = _triangles_intersect(vertices, tri_vertex, ta, tb, eps)
        hit[p0 + pair[meet]] = True
    found = pairs[hit]
    return found[np.lexsort((found[:, 1], found[:, 0]))]


# ---- stage 1: certified vertices ---------------------------------------------------


def _certified_corners(
    here: list[np.ndarray], corners: np.ndarray, offsets: np.ndarray, topology: Topology
) -> np.ndarray:
    """The certified vertex at each face's first corners.

    ``here`` holds the corners' positions, three (C,) columns.

    Returns
    -------
    (k, F) int32, ``k = min(max face size, _MAX_CORNERS)``: row ``i`` holds the
    vertex of every face's corner ``i`` where that vertex is certified (module
    docstring, stage 1), else -1 (also where a face has no corner ``i``).
    """
    nv = topology.num_vertices
    sizes = np.diff(offsets)
    nxt = topology.next_corner
    prv = np.arange(-1, len(nxt) - 1, dtype=np.int64)
    prv[offsets[:-1]] = offsets[1:] - 1
    a = [h[nxt] - h for h in here]  # to the next corner
    b = [x[prv] for x in a]  # from the previous corner (minus the edge to it)
    turn = _cross(b, a)  # along the face normal at a convex corner
    ab = -_dot(a, b)  # the two edge vectors' dot product
    # a face's direction: the sum of its corners' turn vectors
    normal = [np.repeat(n, sizes) for n in _unit([grouping.segment_sum(t, offsets) for t in turn])]
    cos_spread, face_ok = _face_shape(turn, normal, ab, offsets)
    # a vertex's direction: the sum of its corners' turn vectors
    d = [n[corners] for n in _unit([np.bincount(corners, t, nv) for t in turn])]
    cos_tilt = _dot(normal, d)
    del normal
    sin_spread = np.sqrt(np.maximum(1 - cos_spread * cos_spread, 0))
    sin_tilt = np.sqrt(np.maximum(1 - cos_tilt * cos_tilt, 0))
    # spread + tilt < pi/2 - margin, as cos(spread + tilt) > sin(margin)
    corner_ok = np.repeat(face_ok, sizes) & (cos_tilt > 0)
    corner_ok &= np.repeat(cos_spread, sizes) * cos_tilt - np.repeat(
        sin_spread, sizes
    ) * sin_tilt > np.sin(_ANGLE_MARGIN)
    theta = np.arctan2(_dot(turn, d), ab + _dot(a, d) * _dot(b, d))  # projected corner angle
    total = np.bincount(corners, theta, nv)
    ends = _fan_ends(corners, prv, topology, corner_ok)
    failed = np.bincount(corners, ~corner_ok, nv)
    vertex_ok = (failed == 0) & (
        ((ends == 0) & (total < 3 * np.pi)) | ((ends == 2) & (total < 2 * np.pi - _ANGLE_MARGIN))
    )
    return _padded(np.where(vertex_ok[corners], corners, -1), offsets)


def _fan_ends(
    corners: np.ndarray, prv: np.ndarray, topology: Topology, corner_ok: np.ndarray
) -> np.ndarray:
    """(V,) float the open ends (boundary edges) at each vertex.

    Clears ``corner_ok`` (C,) bool in place at corners on an edge with more than
    two faces or whose two faces traverse it the same way.
    """
    count = topology.edge_face_count
    ec = topology.edge_corners
    bad = (count > 2) | ((count == 2) & (corners[ec[:, 0]] == corners[ec[:, 1]]))
    e_out = topology.edge_of_corner
    if bad.any():
        corner_ok &= ~(bad[e_out] | bad[e_out[prv]])
    if not np.any(count == 1):
        return np.zeros(topology.num_vertices)
    open_ends = (count[e_out] == 1) * 1.0 + (count[e_out[prv]] == 1)
    return np.bincount(corners, open_ends, topology.num_vertices)


def _face_shape(
    turn: list[np.ndarray], normal: list[np.ndarray], ab: np.ndarray, offsets: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """How far each face is from a convex planar polygon.

    Parameters
    ----------
    turn, normal : three (C,) columns each: the corner normals ``a x b`` and the
        unit direction of each corner's face
    ab : (C,) the dot products ``a . b`` of each corner's two edge vectors

    Returns
    -------
    cos_spread : (F,) cosine of the largest angle between a corner normal and the
        face's direction
    ok : (F,) bool every corner turns the same way as the face's direction
        (spread below pi/2) and, with five or more corners, the corners wind once
    """
    length = np.sqrt(_dot(turn, turn))
    along = _dot(turn, normal)
    cos = np.divide(along, length, out=np.full(len(along), -1.0), where=length > 0)
    cos_spread = np.minimum.reduceat(cos, offsets[:-1])
    ok = cos_spread > np.sin(_ANGLE_MARGIN)  # a zero turn or direction gives cos <= 0
    sizes = np.diff(offsets)
    if np.any(sizes >= 5):  # triangles and quads whose corners all turn left wind once
        interior = np.arctan2(along, ab)
        winding = grouping.segment_sum(interior, offsets) - (sizes - 2) * np.pi
        ok &= np.abs(winding) < np.pi / 2
    return cos_spread, ok


def _padded(values: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """(k, F) int32 the per-corner ``values`` of each face's first ``k`` corners, -1 padded.

    ``k = min(max face size, _MAX_CORNERS)``; one contiguous row per corner slot.
    """
    sizes = np.diff(offsets)
    k = int(min(sizes.max(), _MAX_CORNERS))
    out = np.full((k, len(sizes)), -1, dtype=np.int32)
    for i in range(k):
        has = sizes > i
        out[i, has] = values[offsets[:-1][has] + i]
    return out


def _share_certified(certified: np.ndarray, fa: np.ndarray, fb: np.ndarray) -> np.ndarray:
    """(P,) bool: faces ``fa`` and ``fb`` share a certified vertex (rows of `_padded`)."""
    fa, fb = fa.astype(np.intp), fb.astype(np.intp)
    a = [row[fa] for row in certified]
    b = [row[fb] for row in certified]
    for col in b:
        col[col < 0] = -2  # padding never matches padding
    out = np.zeros(len(fa), dtype=bool)
    for col_a in a:
        for col_b in b:
            out |= col_a == col_b
    return out


def _columns(v: np.ndarray) -> list[np.ndarray]:
    """The three contiguous columns of ``v`` (n, 3)."""
    return [np.ascontiguousarray(v[:, k]) for k in range(3)]


def _dot(a: list[np.ndarray], b: list[np.ndarray]) -> np.ndarray:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross(a: list[np.ndarray], b: list[np.ndarray]) -> list[np.ndarray]:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _unit(v: list[np.ndarray]) -> list[np.ndarray]:
    """Columns ``v`` scaled to unit length per row; zero rows stay zero."""
    length = np.sqrt(_dot(v, v))
    scale = np.divide(1.0, length, out=np.zeros_like(length), where=length > 0)
    return [c * scale for c in v]


# ---- stage 2: broad phase ----------------------------------------------------------


def _face_boxes(
    here: list[np.ndarray], offsets: np.ndarray
) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Per-face bounding boxes ``(lo, hi)``, three (F,) columns each, from the corner
    positions ``here`` (three (C,) columns)."""
    lo = [np.minimum.reduceat(p, offsets[:-1]) for p in here]
    hi = [np.maximum.reduceat(p, offsets[:-1]) for p in here]
    return lo, hi


def _grid(
    lo: list[np.ndarray], hi: list[np.ndarray]
) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
    """Place the boxes in a uniform grid.

    The cell size starts at 1.5 times the median box extent and grows until the
    boxes cover at most ``_CELLS_PER_FACE`` cells each on average.

    Returns
    -------
    g_lo, g_hi : three (F,) float columns each: the box corners in cell units
    span : three (F,) int64 columns: the cells each box covers per axis
    """
    extent = np.maximum(np.maximum(hi[0] - lo[0], hi[1] - lo[1]), hi[2] - lo[2])
    size = 1.5 * float(np.median(extent))
    if not size > 0:
        size = float(extent.max()) or 1.0
    origin = [float(c.min()) for c in lo]
    while True:
        g_lo = [(c - o) / size for c, o in zip(lo, origin, strict=True)]
        g_hi = [(c - o) / size for c, o in zip(hi, origin, strict=True)]
        span = [
            np.floor(h).astype(np.int64) - np.floor(g).astype(np.int64) + 1
            for g, h in zip(g_lo, g_hi, strict=True)
        ]
        if (span[0] * span[1] * span[2]).sum() <= _CELLS_PER_FACE * len(lo[0]):
            return g_lo, g_hi, span
        size *= 1.5


def _register(
    g_lo: list[np.ndarray], g_hi: list[np.ndarray], span: list[np.ndarray]
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One entry per (face, covered cell), expanded one axis at a time.

    Returns
    -------
    face : (M,) int32 the face of each entry, ascending
    key : (M,) int64 the cell's linear index
    word : (M,) int32 the box within the cell: bits ``SUB k .. SUB k + SUB - 1``
        mark the sub-cells (``_SUB`` per cell) it covers on axis ``k``, rounded
        outwards, and bit ``3 SUB + k`` says the cell is the box's first on axis ``k``
    """
    full = np.int32((1 << _SUB) - 1)
    face = np.arange(len(span[0]), dtype=np.int32)
    key = np.zeros(len(face), dtype=np.int64)
    word = np.zeros(len(face), dtype=np.int32)
    for k in range(3):
        first = np.floor(g_lo[k]).astype(np.int64)
        # the box's sub-cells: from its low end in its first cell, to its high end in its last
        a = np.clip(np.floor((g_lo[k] - first) * _SUB).astype(np.int32), 0, _SUB - 1)
        b = np.floor((g_hi[k] - first - (span[k] - 1)) * _SUB).astype(np.int32)
        b = np.clip(b, 0, _SUB - 1)
        from_low = full & ~((np.int32(1) << a) - 1)
        to_high = (np.int32(2) << b) - 1
        n = span[k][face]
        face, key, word = np.repeat(face, n), np.repeat(key, n), np.repeat(word, n)
        step = np.arange(len(face), dtype=np.int64) - np.repeat(
            grouping.sizes_to_offsets(n)[:-1], n
        )
        at_first = step == 0
        at_last = step == np.repeat(n, n) - 1
        key *= int((first + span[k]).max())
        key += first[face] + step
        lane = np.where(at_first, from_low[face], full) & np.where(at_last, to_high[face], full)
        word |= lane << np.int32(_SUB * k)
        word |= at_first.astype(np.int32) << np.int32(3 * _SUB + k)
    return face, key, word


def _box_pairs(
    lo: list[np.ndarray], hi: list[np.ndarray]
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    """Chunks of face pairs whose boxes may overlap: ``(fa, fb)`` (P,) int32, ``fa < fb``.

    Every overlapping pair is emitted exactly once, from the lowest cell both
    boxes cover: the cell that is, on every axis, the first cell of one of the
    two boxes. The overlap is tested on the sub-cell masks, so a few pairs less
    than a sub-cell apart come too.
    """
    face, key, word = _register(*_grid(lo, hi))
    order, key = grouping.stable_argsort(key)
    face, word = face[order], word[order]
    starts = np.flatnonzero(np.diff(key, prepend=-1))
    sizes = np.diff(starts, append=len(key))
    entry = np.arange(len(key), dtype=np.intp)
    partners = np.repeat(starts + sizes, sizes) - entry - 1
    begin = grouping.sizes_to_offsets(partners)
    home = np.int32(7 << (3 * _SUB))
    lanes = [np.int32(((1 << _SUB) - 1) << (_SUB * k)) for k in range(3)]
    for e0, e1 in _chunks(begin, _CHUNK_PAIRS):
        n = partners[e0:e1]
        # entry i pairs with i + 1 .. i + n: j = (pair index) - (i's first pair) + i + 1
        j = np.arange(begin[e1] - begin[e0], dtype=np.intp)
        j += np.repeat(entry[e0:e1] + 1 - (begin[e0:e1] - begin[e0]), n)
        wi = np.repeat(word[e0:e1], n)
        wj = word[j]
        keep = ((wi | wj) & home) == home
        wi &= wj
        for lane in lanes:
            keep &= (wi & lane) != 0
        k = np.flatnonzero(keep)
        yield np.repeat(face[e0:e1], n)[k], face[j[k]]


def _chunks(begin: np.ndarray, size: int) -> list[tuple[int, int]]:
    """Split items ``0 .. n`` into runs ``(i0, i1)`` of about ``size`` work each.

    ``begin`` (n + 1,) are the offsets of the items' work; an item with more work
    than ``size`` is a run of its own, and items without work are skipped.
    """
    total = int(begin[-1])
    if total == 0:
        return []
    cut = np.unique(np.searchsorted(begin, np.arange(0, total, size), "right") - 1)
    ends = np.append(cut[1:], len(begin) - 1)
    return list(zip(cut.tolist(), ends.tolist(), strict=True))


def _boxes_overlap(
    lo: list[np.ndarray], hi: list[np.ndarray], fa: np.ndarray, fb: np.ndarray
) -> np.ndarray:
    """(P,) bool: the boxes of faces ``fa`` and ``fb`` overlap."""
    keep = np.ones(len(fa), dtype=bool)
    for k in range(3):
        keep &= (lo[k][fa] <= hi[k][fb]) & (lo[k][fb] <= hi[k][fa])
    return keep


# ---- stages 3 and 4: triangle pairs and the narrow phase ----------------------------


def _triangle_pairs(
    tri_start: np.ndarray, fa: np.ndarray, fb: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Every fan triangle of ``fa[k]`` against every one of ``fb[k]``.

    Returns
    -------
    pair : (Q,) int64 the face pair ``k`` of each triangle pair
    ta, tb : (Q,) int64 the two triangles
    """
    na = tri_start[fa + 1] - tri_start[fa]
    nb = tri_start[fb + 1] - tri_start[fb]
    n = na * nb
    pair = np.repeat(np.arange(len(fa), dtype=np.int64), n)
    r = np.arange(len(pair), dtype=np.int64) - np.repeat(grouping.sizes_to_offsets(n)[:-1], n)
    nb_q = nb[pair]
    return pair, tri_start[fa][pair] + r // nb_q, tri_start[fb][pair] + r % nb_q


def _triangles_intersect(
    vertices: np.ndarray, tri_vertex: np.ndarray, ta: np.ndarray, tb: np.ndarray, eps: float
) -> np.ndarray:
    """(Q,) bool: triangles ``ta`` and ``tb`` meet beyond the vertices they share.

    ``tri_vertex`` (T, 3) holds each triangle's vertex ids; the pairs are
    classified by how many ids they share (module docstring, stage 4). The
    narrow phase works on arrays laid out with the pair last: a triangle is
    (3 corners, 3 coordinates, Q), a vector (3, Q).
    """
    ia, ib = tri_vertex[ta], tri_vertex[tb]
    same = ia[:, :, None] == ib[:, None, :]  # (Q, 3, 3)
    shared = same.sum(axis=(1, 2))
    out = shared == 3
    local = np.zeros(len(tri_vertex), dtype=np.int64)  # each involved triangle's slot
    local[ta] = 1
    local[tb] = 1
    tris = np.flatnonzero(local)
    local[tris] = np.arange(len(tris))
    la, lb = local[ta], local[tb]
    points = np.ascontiguousarray(vertices[tri_vertex[tris]].transpose(1, 2, 0))
    normal, height = _planes(points, eps)
    for count, test in ((2, _folded), (1, _vertex_contact), (0, _contact)):
        q = np.flatnonzero(shared == count)
        if len(q) == 0:
            continue
        a, b = points[:, :, la[q]], points[:, :, lb[q]]
        if count:
            a = _rotated(a, same[q].any(axis=2), count)
            b = _rotated(b, same[q].any(axis=1), count)
        planes = (normal[:, la[q]], height[la[q]], normal[:, lb[q]], height[lb[q]])
        out[q] = test(a, b, planes, eps)
    return out


def _planes(p: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals (3, n) and smallest heights (n,) of triangles ``p`` (3, 3, n).

    A degenerate triangle (height at most ``eps``) gets the normal of some plane
    through its longest edge (any plane when it is a point), which contains it to
    within ``eps``, so every test against that plane stays sound.
    """
    e = p[[1, 2, 0]] - p  # (3 edges, 3, n)
    lengths = np.sqrt((e * e).sum(axis=1))  # (3, n)
    longest = lengths.max(axis=0)
    n = _cross3(e[0], -e[2])
    area2 = np.sqrt((n * n).sum(axis=0))
    height = np.divide(area2, longest, out=np.zeros_like(area2), where=longest > 0)
    flat = np.flatnonzero(height <= eps)
    if len(flat):
        s = e[np.argmax(lengths[:, flat], axis=0), :, flat].T  # (3, k) longest edges
        axis = np.eye(3)[:, np.argmin(np.abs(s), axis=0)]
        fallback = _cross3(s, axis)
        fallback[2, np.all(fallback == 0, axis=0)] = 1.0
        n[:, flat] = fallback
    return _unit3(n), height


def _rotated(p: np.ndarray, shared: np.ndarray, count: int) -> np.ndarray:
    """Rotate triangles ``p`` (3, 3, Q) without changing their orientation.

    With one ``shared`` (Q, 3) vertex it moves to slot 0; with two, the
    unshared vertex moves to slot 2.
    """
    start = np.argmax(shared, axis=1) if count == 1 else (np.argmin(shared, axis=1) + 1) % 3
    take = (start + np.arange(3)[:, None]) % 3  # (3, Q)
    return np.take_along_axis(p, take[:, None, :], axis=0)


def _folded(a: np.ndarray, b: np.ndarray, planes: tuple, eps: float) -> np.ndarray:
    """Triangles sharing edge ``a[0] a[1]`` (opposite vertices ``a[2]``, ``b[2]``) meet
    beyond it iff folded flat: one opposite vertex is within ``eps`` of the other
    triangle's plane, and ``b[2]`` lies over ``eps`` from the edge on the side of
    ``a[2]``."""
    na, _, nb, _ = planes
    p, c, d = a[0], a[2], b[2]
    edge = a[1] - p
    d_off = np.abs(_dot3(na, d - p))
    c_off = np.abs(_dot3(nb, c - b[0]))
    side = _unit3(_cross3(edge, _cross3(edge, c - p)))  # in a's plane, away from c
    beyond = -_dot3(side, d - p) > eps
    return ((d_off <= eps) | (c_off <= eps)) & beyond


def _vertex_contact(a: np.ndarray, b: np.ndarray, planes: tuple, eps: float) -> np.ndarray:
    """Triangles sharing vertex ``a[0] == b[0]`` meet beyond it iff the edge opposite
    it in one meets the other triangle."""
    na, _, nb, _ = planes
    out = _segment_meets(a[1], a[2], b, nb, eps)
    rest = np.flatnonzero(~out)
    out[rest] = _segment_meets(b[1][:, rest], b[2][:, rest], a[:, :, rest], na[:, rest], eps)
    return out


def _segment_meets(
    p: np.ndarray, q: np.ndarray, tri: np.ndarray, n: np.ndarray, eps: float
) -> np.ndarray:
    """(Q,) bool: segment ``p q`` (3, Q) meets triangle ``tri`` (3, 3, Q) of unit normal
    ``n`` (3, Q) within ``eps``: its section by the plane (nothing, a point, or the
    segment itself when within ``eps`` of the plane) against the triangle in it."""
    dp = _snap(_dot3(n, p - tri[0]), eps)
    dq = _snap(_dot3(n, q - tri[0]), eps)
    out = dp * dq <= 0
    k = np.flatnonzero(out)
    dp, dq, p, q = dp[k], dq[k], p[:, k], q[:, k]
    t = np.divide(dp, dp - dq, out=np.zeros_like(dp), where=dp != dq)
    x = p + (q - p) * t
    both = (dp == 0) & (dq == 0)
    shape = np.stack([np.where(both, p, x), np.where(both, q, x), x])
    out[k] = ~_separated(n[:, k], shape, tri[:, :, k], eps)
    return out


def _contact(a: np.ndarray, b: np.ndarray, planes: tuple, eps: float) -> np.ndarray:
    """(Q,) bool: triangles ``a`` and ``b`` (3, 3, Q), sharing no vertex, meet within ``eps``.

    Möller's plane rejections, then ``a``'s section by ``b``'s plane against ``b``
    in that plane; ``b`` is made the better-shaped triangle of the two first.
    """
    na, ha, nb, hb = planes
    swap = ha > hb
    a, b = np.where(swap, b, a), np.where(swap, a, b)
    na, nb = np.where(swap, nb, na), np.where(swap, na, nb)
    du = _snap(np.stack([_dot3(nb, a[k] - b[0]) for k in range(3)]), eps)  # (3, Q)
    out = ~_one_side(du)
    k = np.flatnonzero(out)
    dv = _snap(np.stack([_dot3(na[:, k], b[j][:, k] - a[0][:, k]) for j in range(3)]), eps)
    out[k] = ~_one_side(dv)
    k = np.flatnonzero(out)
    section = _section(a[:, :, k], du[:, k])
    out[k] = ~_separated(nb[:, k], section, b[:, :, k], eps)
    return out


def _section(p: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Triangles ``p`` (3, 3, Q) cut by a plane, from signed distances ``d`` (3, Q).

    No triangle lies strictly on one side. Returns (3, 3, Q): the triangle itself
    where all ``d`` are 0, else the section segment ``(x, y, y)``. Möller's
    isolated vertex ``i`` is one whose sign differs from both others' (or a vertex
    on the plane when none does); the ends are on its edges to the other two.
    """
    s = np.sign(d)
    lone = (s != 0) & (np.roll(s, -1, axis=0) != s) & (np.roll(s, -2, axis=0) != s)
    i = np.where(lone.any(axis=0), np.argmax(lone, axis=0), np.argmax(s == 0, axis=0))
    cols = np.arange(d.shape[1])
    pi, di = p[i, :, cols].T, d[i, cols]
    ends = []
    for step in (1, 2):
        j = (i + step) % 3
        dj = d[j, cols]
        t = np.divide(di, di - dj, out=np.zeros_like(di), where=di != dj)
        ends.append(pi + (p[j, :, cols].T - pi) * t)
    out = np.stack([ends[0], ends[1], ends[1]])
    flat = np.all(s == 0, axis=0)
    out[:, :, flat] = p[:, :, flat]
    return out


def _one_side(d: np.ndarray) -> np.ndarray:
    """(Q,) bool: the snapped distances ``d`` (3, Q) are all positive or all negative."""
    return np.all(d > 0, axis=0) | np.all(d < 0, axis=0)


def _snap(d: np.ndarray, eps: float) -> np.ndarray:
    """Distances within ``eps`` of 0 set to 0."""
    return np.where(np.abs(d) <= eps, 0.0, d)


def _dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row-wise dot product of vectors (3, Q)."""
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def _cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of vectors (3, Q)."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _unit3(v: np.ndarray) -> np.ndarray:
    """Vectors (3, Q) scaled to unit length; zero vectors stay zero."""
    length = np.sqrt(_dot3(v, v))
    return v * np.divide(1.0, length, out=np.zeros_like(length), where=length > 0)


def _separated(n: np.ndarray, s: np.ndarray, t: np.ndarray, eps: float) -> np.ndarray:
    """(Q,) bool: shapes ``s`` and ``t`` (3, 3, Q), both in the plane of unit normal ``n``
    (3, Q), are over ``eps`` apart along some axis.

    The axes are each edge's in-plane normal and its direction (the separating
    axes of two convex polygons, degenerate ones included), ``t``'s edges first;
    pairs drop out as soon as one axis separates them. Coordinates are taken
    relative to ``t[0]`` to keep the round-off relative to the shapes' size.
    """
    s = s - t[0]
    t = t - t[0]
    sep = np.zeros(s.shape[2], dtype=bool)
    live = np.arange(s.shape[2])
    for which, k, normal in itertools.product((1, 0), range(3), (True, False)):
        shape = t if which else s
        edge = shape[(k + 1) % 3] - shape[k]
        u = _unit3(_cross3(n, edge) if normal else edge)
        ps = [_dot3(u, s[m]) for m in range(3)]
        pt = [_dot3(u, t[m]) for m in range(3)]
        gap = np.maximum(
            np.minimum(np.minimum(pt[0], pt[1]), pt[2])
            - np.maximum(np.maximum(ps[0], ps[1]), ps[2]),
            np.minimum(np.minimum(ps[0], ps[1]), ps[2])
            - np.maximum(np.maximum(pt[0], pt[1]), pt[2]),
        )
        hit = gap > eps
        if hit.any():
            sep[live[hit]] = True
            keep = ~hit
            live, s, t, n = live[keep], s[:, :, keep], t[:, :, keep], n[:, keep]
    return sep
