"""Face-region extrusion (paper §3.2, §4.2; spec §2.3): the kernel behind `Model.extrude`.

The region's faces are displaced by a vector and become the caps; one side
quad per region-boundary half-edge fills the gap. Vertices on the region
boundary get one copy per fan of region faces around them (so two region faces
touching only at a vertex stay vertex-manifold); vertices inside the region are
moved in place. A closed component wholly inside the region has no boundary
and is simply translated.

The work is proportional to the region plus one pass over the mesh's corners:
the region's twins come from a hash table of the half-edges at region vertices
(numba kernels, style rule 6), not from the whole mesh's edge sort, and no
output depends on edge ids.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import types

from .. import grouping
from ..checks import region_mask, vector3
from ..topology import Topology


@dataclass(frozen=True)
class ExtrudeResult:
    """Output of `extrude_faces`.

    Attributes
    ----------
    vertices : (V', 3) float64, the old vertices (region-interior ones moved) then the copies
    corners, offsets : CSR faces; the old faces keep their indices, the side quads follow
    parents : (F',) int64 source face of every output face (itself for old faces, the
        region face of its boundary half-edge for a side quad)
    diagonal : (F',) bool the √2 flags (see `sqrt2_step`) carried to the old faces; a side
        quad is never one
    caps : (R,) int64 output indices of the displaced region faces, ascending
    sides : (S,) int64 output indices of the side quads, ``F .. F + S - 1``
    translated_components : number of region pieces without boundary, moved without sides
    """

    vertices: np.ndarray
    corners: np.ndarray
    offsets: np.ndarray
    parents: np.ndarray
    diagonal: np.ndarray
    caps: np.ndarray
    sides: np.ndarray
    translated_components: int


def extrude_faces(
    vertices: np.ndarray,
    corners: np.ndarray,
    offsets: np.ndarray,
    region: np.ndarray,
    vector: np.ndarray,
    topology: Topology | None = None,
    diagonal: np.ndarray | None = None,
) -> ExtrudeResult:
    """Extrude the faces of ``region`` by ``vector``.

    Parameters
    ----------
    vertices : (V, 3) float64
    corners : (C,) int64 vertex of each face corner
    offsets : (F + 1,) int64 CSR face offsets
    region : (F,) bool mask or (R,) int face indices of the faces to extrude
    vector : (3,) finite, non-zero displacement
    topology : `Topology` of these faces; only consulted to name a bad edge
    diagonal : (F,) bool √2 flags of the faces (see `sqrt2_step`); None for none

    Returns
    -------
    ExtrudeResult
        For a region with ``E_b`` boundary half-edges and ``C_b`` boundary
        corners (``C_b == E_b`` on a manifold region): ``F' = F + E_b``,
        ``V' = V + C_b`` and ``E' = E + E_b + C_b``. Side quad ``(a, b, b', a')``
        follows boundary half-edge ``a -> b`` (in corner order), so orientation
        is kept for outward and inward vectors alike.

    Raises
    ------
    EmptySelectionError
        ``region`` holds no face.
    ValueError
        ``vector`` is not a finite non-zero 3-vector, or ``region`` is malformed.
    NonManifoldError
        An edge at a region vertex has more than two faces.
    OrientationError
        A region edge is traversed in the same direction by both of its faces.
    """
    d = vector3(vector, "vector")
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    corners = np.ascontiguousarray(corners, dtype=np.int64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    num_vertices = len(vertices)
    num_faces = len(offsets) - 1
    in_region = np.ascontiguousarray(region_mask(region, num_faces))
    slot, num_rc = _scope(corners, offsets, in_region, num_vertices)
    local = _region_twins(corners, offsets, in_region, slot, num_rc)
    if local.bad:  # an edge with 3+ faces or a same-way pair: let the edge sort name it
        topo = Topology(num_vertices, corners, offsets) if topology is None else topology
        topo.check_edges("region", slot >= 0)
    boundary = local.twin < 0
    border = local.corner[boundary]
    # A vertex on a boundary half-edge or also used by a non-region face (a bowtie)
    # stays where it is, and each fan of region corners around it (a run joined by
    # region-interior edges) gets its own displaced copy; every other region vertex
    # is moved in place.
    split = local.split
    split[corners[border]] = True
    fan = _fan_ids(local.next, local.twin, corners, local.corner, split)
    out_vertices = grouping.empty((num_vertices + int(fan.max(initial=-1)) + 1, 3), np.float64)
    out_corners = grouping.empty(len(corners) + 4 * len(border))
    out_vertices[:num_vertices] = vertices
    out_corners[: len(corners)] = corners
    _displace(vertices, corners, local.corner, fan, d, out_vertices, out_corners)
    after = local.corner[local.next[boundary]]
    num_sides = len(border)
    sides = out_corners[len(corners) :].reshape(num_sides, 4)
    sides[:, 0] = corners[border]
    sides[:, 1] = corners[after]
    sides[:, 2] = out_corners[after]
    sides[:, 3] = out_corners[border]
    caps = np.flatnonzero(in_region)
    parents = grouping.empty(num_faces + num_sides)
    out_offsets = grouping.empty(num_faces + num_sides + 1)
    _extend(offsets, caps[local.face[boundary]], parents, out_offsets)
    out_diagonal = grouping.empty(num_faces + num_sides, bool)
    out_diagonal[:] = False
    if diagonal is not None:
        out_diagonal[:num_faces] = diagonal
    return ExtrudeResult(
        vertices=out_vertices,
        corners=out_corners,
        offsets=out_offsets,
        parents=parents,
        diagonal=out_diagonal,
        caps=caps,
        sides=np.arange(num_faces, num_faces + num_sides, dtype=np.int64),
        translated_components=_closed_pieces(local.face, local.twin, boundary, len(caps)),
    )


@grouping.kernel(
    types.Tuple((types.int32[::1], types.int64))(
        grouping.INDEX, grouping.INDEX, grouping.FLAGS, types.int64
    )
)
def _scope(corners, offsets, in_region, num_vertices):  # pragma: no cover - compiled
    """``(slot, K)``: a compact number (V,) for each vertex of a region face, -1 for the
    others, and the number of region corners. Only the region's corners are read."""
    slot = np.full(num_vertices, -1, np.int32)
    num, num_slots = 0, 0
    for f in range(len(in_region)):
        if in_region[f]:
            num += offsets[f + 1] - offsets[f]
            for c in range(offsets[f], offsets[f + 1]):
                if slot[corners[c]] < 0:
                    slot[corners[c]] = num_slots
                    num_slots += 1
    return slot, num


class _Local(NamedTuple):
    """The region's corners (K,), ascending, and their links, by local index."""

    corner: np.ndarray  # (K,) corner id
    next: np.ndarray  # (K,) local index of the next corner of the same face
    face: np.ndarray  # (K,) local index of the face (among the region's, ascending)
    twin: np.ndarray  # (K,) local index of the opposite half-edge when its face is in the
    # region (a region-interior edge), else -1 (a region-boundary half-edge)
    split: np.ndarray  # (V,) bool the region vertices also in faces outside the region
    bad: bool  # an edge at a region vertex has 3+ half-edges, or 2 running the same way


@grouping.kernel(
    types.int64(types.Array(types.int32, 1, "C", readonly=True), types.int64, types.int64)
)
def _bucket(slot, a, b):  # pragma: no cover - compiled
    """The bucket of half-edge a -> b: the slot of its region end, the lower one's if both."""
    if slot[a] >= 0 and (slot[b] < 0 or a < b):
        return slot[a]
    return slot[b]


@grouping.kernel(
    types.boolean(types.int64[::1], types.int64[::1], types.int64[::1], types.int64[::1])
)
def _match(far, owner, start, twin):  # pragma: no cover - compiled
    """Pair the half-edges of equal far end in each bucket ``[start[i], start[i + 1])``
    into ``twin``; True when an edge has 3+ half-edges or two leaving the same end."""
    for at in range(len(start) - 1):
        lo, hi = start[at], start[at + 1]
        if hi - lo > 32:  # a pole: sorted by far end, instead of comparing every pair
            by = np.argsort(far[lo:hi] >> 1, kind="mergesort")
            far[lo:hi] = far[lo:hi][by]
            owner[lo:hi] = owner[lo:hi][by]
        for i in range(lo, hi):
            if far[i] < 0:  # already paired
                continue
            mate = -1
            for j in range(i + 1, hi):
                if far[j] >> 1 == far[i] >> 1:
                    if mate >= 0 or far[j] == far[i]:
                        return True
                    mate = j
                elif hi - lo > 32:
                    break
            if mate >= 0:
                if owner[i] >= 0 and owner[mate] >= 0:
                    twin[owner[i]], twin[owner[mate]] = owner[mate], owner[i]
                far[mate] = -1
    return False


def _region_twins(
    corners: np.ndarray, offsets: np.ndarray, in_region: np.ndarray, slot: np.ndarray, num: int
) -> _Local:
    """`_Local` of the region's ``num`` corners, ``slot`` being `_scope`'s numbering.

    Every half-edge with an end at a region vertex goes into the bucket of that end
    (of the lower-numbered end when both are), by a counting sort over the compact
    numbers ``slot``; twins are then equal far ends in one bucket.
    """
    start = np.zeros(int(slot.max()) + 2, np.int64)
    split = np.zeros(len(slot), bool)
    touching = np.zeros(len(in_region), bool)
    _count_buckets(corners, offsets, in_region, slot, start, split, touching)
    far = grouping.empty(start[-1])
    owner = grouping.empty(start[-1])
    local = (grouping.empty(num), grouping.empty(num), grouping.empty(num))
    _fill_buckets(corners, offsets, in_region, slot, touching, start, far, owner, *local)
    twin = grouping.empty(num)
    twin[:] = -1
    bad = _match(far, owner, start, twin)
    return _Local(*local, twin, split, bad)


_SLOTS = types.Array(types.int32, 1, "C", readonly=True)
_BLOCK = 64  # corners per block of `_count_buckets`' region-vertex test


@grouping.kernel(
    types.void(
        grouping.INDEX,
        grouping.INDEX,
        grouping.FLAGS,
        _SLOTS,
        grouping.OUT_INDEX,
        types.boolean[::1],
        types.boolean[::1],
    )
)
def _count_buckets(corners, offsets, in_region, slot, start, split, touching):  # pragma: no cover
    """The one pass over the whole mesh: bucket sizes into ``start`` (zeros, then the
    bucket offsets), the region vertices also used by faces outside the region into
    ``split`` and, into ``touching``, those faces with a half-edge at a region vertex.

    The corners are read in blocks of `_BLOCK` by a vectorised test for a region vertex;
    only the faces overlapping a block that has one are visited, in ascending order."""
    f = 0  # the next face not yet visited
    for block in range(0, len(corners), _BLOCK):
        end = min(block + _BLOCK, len(corners))
        hit = False
        for c in range(block, end):
            hit |= slot[corners[c]] >= 0
        if not hit:
            continue
        f = max(f, np.searchsorted(offsets, block, side="right") - 1)
        while f < len(in_region) and offsets[f] < end:
            lo, hi = offsets[f], offsets[f + 1]
            for c in range(lo, hi):
                a, b = corners[c], corners[c + 1 if c + 1 < hi else lo]
                if slot[a] < 0 and slot[b] < 0:
                    continue
                if not in_region[f]:
                    touching[f] = True
                    split[a] |= slot[a] >= 0
                start[_bucket(slot, a, b) + 1] += 1
            f += 1
    for i in range(len(start) - 1):
        start[i + 1] += start[i]


@grouping.kernel(
    types.void(
        grouping.INDEX,
        grouping.INDEX,
        grouping.FLAGS,
        _SLOTS,
        grouping.FLAGS,
        grouping.INDEX,
        *(grouping.OUT_INDEX,) * 5,
    )
)
def _fill_buckets(
    corners, offsets, in_region, slot, touching, start, far, owner, corner, nxt, face
):  # pragma: no cover - compiled
    """Scatter the bucketed half-edges: ``far`` (2 x far end + 1 when it leaves the
    bucket's vertex) and ``owner`` (its local index, -1 outside the region); and the
    region corners' `_Local` ``corner``, ``nxt`` and ``face``."""
    fill = start[:-1].copy()
    k, r = 0, 0
    for f in range(len(in_region)):
        if not (in_region[f] or touching[f]):
            continue
        lo, hi = offsets[f], offsets[f + 1]
        for c in range(lo, hi):
            a, b = corners[c], corners[c + 1 if c + 1 < hi else lo]
            if slot[a] < 0 and slot[b] < 0:
                continue
            at = _bucket(slot, a, b)
            i = fill[at]
            fill[at] += 1
            out_of = slot[a] == at
            far[i] = 2 * (b if out_of else a) + out_of
            owner[i] = k + c - lo if in_region[f] else -1
        if in_region[f]:
            for c in range(lo, hi):
                corner[k + c - lo] = c
                nxt[k + c - lo] = k + c + 1 - lo if c + 1 < hi else k
                face[k + c - lo] = r
            k, r = k + hi - lo, r + 1


@grouping.kernel(
    grouping.OUT_INDEX(
        grouping.INDEX, grouping.INDEX, grouping.INDEX, grouping.INDEX, grouping.FLAGS
    )
)
def _fan_ids(nxt, twin, corners, local_corner, split):  # pragma: no cover - compiled
    """(K,) the copy each region corner's vertex gets, -1 where it moves in place: a
    corner is copied when its vertex is ``split``.

    Corner l at vertex v, on half-edge v -> w, links to the corner at v after its
    twin w -> v (``nxt[twin[l]]``) when both are copied: the links form paths and
    cycles, the fans. A fan's root is its path's last corner, or its cycle's smallest;
    copies are numbered by ascending root (`Topology.fan_roots`, on local indices).
    """
    num = len(nxt)
    root = np.full(num, -1, np.int64)  # becomes the answer
    path = np.empty(num, np.int64)
    copy = np.empty(num, np.bool_)
    for i in range(num):
        copy[i] = split[corners[local_corner[i]]]
    for start in range(num):
        if not copy[start] or root[start] >= 0:
            continue
        length, node, found = 0, start, -1
        while True:
            path[length] = node
            length += 1
            t = twin[node]
            succ = nxt[t] if t >= 0 and copy[nxt[t]] else node
            if succ == node:  # the path's end
                found = node
                break
            if root[succ] >= 0:  # joins a walked path
                found = root[succ]
                break
            if succ == start:  # a cycle: its smallest corner
                found = start
                for i in range(length):
                    found = min(found, path[i])
                break
            node = succ
        for i in range(length):
            root[path[i]] = found
    n = 0  # now path[r] numbers each root r (root[r] == r) in ascending order
    for i in range(num):
        if root[i] == i:
            path[i] = n
            n += 1
    for i in range(num):
        if root[i] >= 0:
            root[i] = path[root[i]]
    return root


@grouping.kernel(
    types.void(
        grouping.POINTS,
        grouping.INDEX,
        grouping.INDEX,
        grouping.INDEX,
        types.Array(types.float64, 1, "C", readonly=True),
        types.float64[:, ::1],
        grouping.OUT_INDEX,
    )
)
def _displace(vertices, corners, local_corner, fan, d, out, out_corners):  # pragma: no cover
    """Move the region in ``out`` (V + copies, 3) and ``out_corners``, which hold copies
    of the vertices and corners: a region vertex without copies moves by ``d``; copy i
    sits at its vertex plus ``d``, and the copied corners point at it (``V + i``)."""
    num_vertices = len(vertices)
    moved = np.zeros(num_vertices, np.bool_)
    for i in range(len(fan)):
        v = corners[local_corner[i]]
        if fan[i] < 0:
            if not moved[v]:
                moved[v] = True
                for k in range(3):
                    out[v, k] = vertices[v, k] + d[k]
        else:
            out_corners[local_corner[i]] = num_vertices + fan[i]
            for k in range(3):
                out[num_vertices + fan[i], k] = vertices[v, k] + d[k]


@grouping.kernel(types.int64(grouping.INDEX, grouping.INDEX, grouping.FLAGS, types.int64))
def _closed_pieces(face, twin, boundary, num_faces):  # pragma: no cover - compiled
    """Number of edge-connected region pieces without a boundary half-edge.

    ``face`` (K,) and ``twin`` (K,) are `_Local`'s, ``boundary`` (K,) marks the
    boundary half-edges and ``num_faces`` counts the region's faces; a union-find
    over the region-interior edges joins the faces.
    """
    touched = np.zeros(num_faces, np.bool_)
    for i in range(len(face)):
        if boundary[i]:
            touched[face[i]] = True
    deep = False
    for f in range(num_faces):
        deep |= not touched[f]
    if not deep:  # every face has a boundary half-edge
        return 0
    parent = np.arange(num_faces)
    for i in range(len(face)):
        if twin[i] > i:
            grouping.union(parent, face[i], face[twin[i]])
    bounded = np.zeros(num_faces, np.bool_)
    for f in range(num_faces):
        a = f
        while parent[a] != a:
            a = parent[a]
        bounded[a] |= touched[f]
    pieces = 0
    for f in range(num_faces):
        pieces += parent[f] == f and not bounded[f]
    return pieces


@grouping.kernel(types.void(grouping.INDEX, grouping.INDEX, grouping.OUT_INDEX, grouping.OUT_INDEX))
def _extend(offsets, side_parents, parents, out_offsets):  # pragma: no cover - compiled
    """Parents (F + S,): each old face its own, then ``side_parents`` (S,); offsets
    (F + S + 1,): the old ones, then one quad per side."""
    num_faces = len(offsets) - 1
    for f in range(num_faces):
        parents[f] = f
    out_offsets[: num_faces + 1] = offsets
    for i in range(len(side_parents)):
        parents[num_faces + i] = side_parents[i]
        out_offsets[num_faces + 1 + i] = offsets[-1] + 4 * (i + 1)
