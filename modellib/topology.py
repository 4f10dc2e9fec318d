"""Connectivity derived from CSR faces, and the validity checks built on it.

`Topology` is computed once per geometry (the `Model` caches it) from
``corners`` (C,) and ``offsets`` (F + 1,). Half-edge ``c`` runs from corner
``c`` to the next corner of its face. Everything is computed with sort-and-diff
over integer edge keys (a counting sort in `grouping.edge_groups`), never with a
Python loop over faces.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numba import types

from . import grouping
from .errors import NonManifoldError, OrientationError


@dataclass(frozen=True, eq=False)
class Topology:
    """Half-edge view of a polygon mesh.

    Attributes
    ----------
    num_vertices : int
    corners : (C,) int64 vertex of each corner
    offsets : (F + 1,) int64 CSR face offsets
    """

    num_vertices: int
    corners: np.ndarray
    offsets: np.ndarray

    @property
    def num_faces(self) -> int:
        return len(self.offsets) - 1

    @cached_property
    def face_of_corner(self) -> np.ndarray:
        """(C,) int64 face of each corner."""
        return grouping.segment_ids(self.offsets)

    @cached_property
    def next_corner(self) -> np.ndarray:
        """(C,) int64 next corner of the same face (half-edge c ends at its vertex)."""
        return grouping.next_in_segment(self.offsets)

    @cached_property
    def edge_groups(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Half-edges sorted by undirected edge key: ``(order (C,), first (E,), counts (E,))``.

        Edge ``e``'s half-edges are ``order[first[e]:first[e] + counts[e]]``, ascending;
        edges are numbered by their sorted vertex pair (see `grouping.edge_groups`).
        """
        return grouping.edge_groups(self.corners, self.offsets, self.num_vertices)

    @cached_property
    def edge_of_corner(self) -> np.ndarray:
        """(C,) int64 undirected edge id of half-edge c."""
        order, _, counts = self.edge_groups
        edge_of_corner = np.empty(len(order), dtype=np.int64)
        edge_of_corner[order] = np.repeat(np.arange(len(counts), dtype=np.int64), counts)
        return edge_of_corner

    @cached_property
    def edge_face_count(self) -> np.ndarray:
        """(E,) int64 number of half-edges (faces) on each undirected edge."""
        return self.edge_groups[2]

    @property
    def num_edges(self) -> int:
        return len(self.edge_face_count)

    @cached_property
    def edges(self) -> np.ndarray:
        """(E, 2) int64 sorted vertex pairs of the undirected edges, in edge-id order."""
        order, first, _ = self.edge_groups
        out = grouping.empty((len(first), 2))
        _edge_pairs(self.corners, self.next_corner, order, first, out)
        return out

    @cached_property
    def edge_corners(self) -> np.ndarray:
        """(E, 2) int64 the first two half-edges of each edge; -1 where an edge has one."""
        order, first, counts = self.edge_groups
        out = np.full((len(first), 2), -1, dtype=np.int64)
        out[:, 0] = order[first]
        two = counts >= 2
        out[two, 1] = order[first[two] + 1]
        return out

    @cached_property
    def twin_pairs(self) -> tuple[np.ndarray, np.ndarray]:
        """``(a, b)`` (m,) int64 each: the two half-edges of every 2-face edge, in edge order."""
        order, first, counts = self.edge_groups
        start = first[counts == 2]
        return order[start], order[start + 1]

    @cached_property
    def twin(self) -> np.ndarray:
        """(C,) int64 the opposite half-edge of c on a 2-face edge, else -1."""
        order, first, counts = self.edge_groups
        twin = grouping.empty(len(self.corners))
        _twins(order, first, counts, twin)
        return twin

    @cached_property
    def boundary_edges(self) -> np.ndarray:
        """(B,) int64 ids of edges with exactly one face."""
        return np.flatnonzero(self.edge_face_count == 1)

    @cached_property
    def valence(self) -> np.ndarray:
        """(V,) int64 number of edges at each vertex."""
        return np.bincount(self.edges.ravel(), minlength=self.num_vertices)

    @cached_property
    def used_vertices(self) -> np.ndarray:
        """(V,) bool vertices referenced by some face."""
        used = np.zeros(self.num_vertices, dtype=bool)
        used[self.corners] = True
        return used

    def fan_roots(self, corner_mask: np.ndarray | None = None) -> np.ndarray:
        """One root corner per fan, for each corner in ``corner_mask``.

        Two corners at the same vertex are in one fan when their faces share an
        edge at that vertex and both corners are in ``corner_mask``. An open fan
        is a path whose last corner's outgoing edge has no masked face across
        it; that corner is the root. A closed fan is rooted at its smallest
        corner. The work is proportional to the masked corners.

        Parameters
        ----------
        corner_mask : (C,) bool or None (all corners)

        Returns
        -------
        (K,) int64 fan root of each masked corner, in ascending corner order.
        """
        num = len(self.corners)
        idx = np.arange(num, dtype=np.int64) if corner_mask is None else np.flatnonzero(corner_mask)
        nodes = np.arange(len(idx), dtype=np.int64)
        t = self.twin[idx]
        # half-edge c: v -> w; its twin w -> v ends at v, so corner next(t) sits at v.
        # Each corner has at most one such successor and (twin being an involution)
        # is the successor of at most one, so the fans are paths and cycles.
        after = self.next_corner[t]  # meaningless where t == -1, masked below
        if corner_mask is None:
            succ = np.where(t >= 0, after, nodes)
        else:
            local = np.empty(num, dtype=np.int64)
            local[idx] = nodes
            succ = np.where((t >= 0) & corner_mask[after], local[after], nodes)
        # a fan holds at most as many corners as its vertex has
        longest = int(np.bincount(self.corners[idx]).max()) if len(idx) else 0
        return idx[grouping.successor_roots(succ, longest)]

    def corner_fans(self, corner_mask: np.ndarray | None = None) -> np.ndarray:
        """Group the corners around each vertex into fans (see `fan_roots`).

        Parameters
        ----------
        corner_mask : (C,) bool or None (all corners); unmasked corners are singletons

        Returns
        -------
        (C,) int64 fan id per corner (numbered from 0 by first corner).
        """
        num = len(self.corners)
        every = np.arange(num, dtype=np.int64)
        roots = every.copy()
        roots[slice(None) if corner_mask is None else corner_mask] = self.fan_roots(corner_mask)
        smallest = np.full(num, num, dtype=np.int64)
        np.minimum.at(smallest, roots, every)
        smallest = smallest[roots]
        return (np.cumsum(smallest == every) - 1)[smallest]

    # ---- checks -----------------------------------------------------------------

    def is_closed(self) -> bool:
        """True when no edge has exactly one face (watertight)."""
        return bool(np.all(self.edge_face_count != 1))

    def is_edge_manifold(self) -> bool:
        """True when every edge has one or two faces."""
        return bool(np.all(self.edge_face_count <= 2))

    def is_vertex_manifold(self) -> bool:
        """True when the faces around every used vertex form a single fan."""
        if not self.is_edge_manifold():
            return False
        fans = self.corner_fans()
        fan_vertex = np.zeros(fans.max() + 1 if len(fans) else 0, dtype=np.int64)
        fan_vertex[fans] = self.corners
        fans_per_vertex = np.bincount(fan_vertex, minlength=self.num_vertices)
        return bool(np.all(fans_per_vertex[self.used_vertices] == 1))

    def is_manifold(self) -> bool:
        """Edge- and vertex-manifold."""
        return self.is_vertex_manifold()

    def is_consistently_oriented(self) -> bool:
        """True when every 2-face edge is traversed in opposite directions."""
        pairs = self.edge_corners[self.edge_face_count == 2]
        return bool(np.all(self.corners[pairs[:, 0]] != self.corners[pairs[:, 1]]))

    def check_edges(self, param: str, at_vertices: np.ndarray | None = None) -> None:
        """Raise unless every edge (at a vertex of ``at_vertices`` (V,) bool, else all)
        has at most two faces that traverse it in opposite directions.

        Raises
        ------
        NonManifoldError
            The first such edge with more than two faces.
        OrientationError
            The first such 2-face edge whose faces traverse it the same way.
        """
        order, first, counts = self.edge_groups
        if at_vertices is None:  # no scope: the heads are not needed
            scope, nxt = np.zeros(0, bool), np.zeros(0, np.int64)
        else:
            scope, nxt = np.ascontiguousarray(at_vertices, dtype=bool), self.next_corner
        wide, same = _bad_edges(self.corners, nxt, order, first, counts, scope)
        if wide >= 0 or same >= 0:
            e = wide if wide >= 0 else same
            h = order[first[e] : first[e] + 2]
            tail, head = self.corners[h[0]], self.corners[self.next_corner[h[0]]]
            if wide >= 0:
                raise NonManifoldError(
                    f"{param}: edge ({tail}, {head}) has {counts[e]} faces (non-manifold)"
                )
            f1, f2 = self.face_of_corner[h]
            raise OrientationError(
                f"{param}: faces {f1} and {f2} traverse their shared edge "
                f"({tail}, {head}) in the same direction"
            )

    def euler_characteristic(self) -> int:
        """V_used - E + F."""
        return int(self.used_vertices.sum()) - self.num_edges + self.num_faces

    def num_components(self) -> int:
        """Number of edge-connected face components."""
        pairs = self.edge_corners[self.edge_face_count >= 2]
        f = self.face_of_corner
        labels = grouping.connected_labels(self.num_faces, f[pairs[:, 0]], f[pairs[:, 1]])
        return int(labels.max()) + 1 if len(labels) else 0


@grouping.kernel(
    types.void(grouping.INDEX, grouping.INDEX, grouping.INDEX, grouping.INDEX, types.int64[:, ::1])
)
def _edge_pairs(corners, next_corner, order, first, out):  # pragma: no cover - compiled
    """``out`` (E, 2): each edge's (min, max) vertex, from its first half-edge."""
    for e in range(len(first)):
        h = order[first[e]]
        a, b = corners[h], corners[next_corner[h]]
        out[e, 0], out[e, 1] = min(a, b), max(a, b)


@grouping.kernel(types.void(grouping.INDEX, grouping.INDEX, grouping.INDEX, grouping.OUT_INDEX))
def _twins(order, first, counts, twin):  # pragma: no cover - compiled
    """``twin`` (C,): the other half-edge of each 2-half-edge edge, else -1."""
    twin[:] = -1
    for e in range(len(first)):
        if counts[e] == 2:
            a, b = order[first[e]], order[first[e] + 1]
            twin[a], twin[b] = b, a


@grouping.kernel(
    types.UniTuple(types.int64, 2)(
        grouping.INDEX,
        grouping.INDEX,
        grouping.INDEX,
        grouping.INDEX,
        grouping.INDEX,
        grouping.FLAGS,
    )
)
def _bad_edges(corners, next_corner, order, first, counts, scope):  # pragma: no cover
    """``(wide, same)``: the first edge (at a vertex of ``scope``, every edge when it is
    empty) with more than two half-edges, and the first 2-half-edge one whose
    half-edges run the same way; -1 for none. A wide edge ends the scan: it is
    reported first. ``next_corner`` is only read with a scope."""
    same = -1
    for e in range(len(first)):
        h = order[first[e]]
        if len(scope) and not (scope[corners[h]] or scope[corners[next_corner[h]]]):
            continue
        if counts[e] > 2:
            return e, same
        if same < 0 and counts[e] == 2 and corners[order[first[e] + 1]] == corners[h]:
            same = e
    return -1, same


def face_area_vectors(vertices: np.ndarray, corners: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Newell area vectors (F, 3): direction = outward normal, length = area (planar faces).

    Each component is half the sum of its face's terms ``p x q`` (corner and next corner),
    added as `grouping.segment_sum` adds them (zero for a face without corners).
    """
    out = grouping.empty((len(offsets) - 1, 3), np.float64)
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    corners = np.ascontiguousarray(corners, dtype=np.int64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    grouping.in_threads(
        lambda _, f0, f1: _area_vectors(vertices, corners, offsets[f0 : f1 + 1], out[f0:f1]),
        grouping.thread_ranges(offsets),
    )
    return out


@grouping.kernel(types.void(grouping.POINTS, grouping.INDEX, grouping.INDEX, types.float64[:, ::1]))
def _area_vectors(vertices, corners, offsets, out):  # pragma: no cover - compiled
    """``out`` (F, 3): `face_area_vectors` of ``vertices`` (V, 3) and CSR faces."""
    terms = np.empty((3, 8))  # the face's terms p x q, one row per component
    for f in range(len(offsets) - 1):
        lo, n = offsets[f], offsets[f + 1] - offsets[f]
        if n == 0:
            out[f, 0] = out[f, 1] = out[f, 2] = 0.0
            continue
        if terms.shape[1] < n:
            terms = np.empty((3, n))
        p = corners[lo + n - 1]
        px, py, pz = vertices[p, 0], vertices[p, 1], vertices[p, 2]
        for c in range(n):  # q is corner c, p the one before it, whose term this is
            q = corners[lo + c]
            qx, qy, qz = vertices[q, 0], vertices[q, 1], vertices[q, 2]
            t = c - 1 if c > 0 else n - 1
            terms[0, t] = py * qz - pz * qy
            terms[1, t] = pz * qx - px * qz
            terms[2, t] = px * qy - py * qx
            px, py, pz = qx, qy, qz
        for i in range(3):
            if n <= 8:  # numpy's sum of a short run: the first, then the rest from -0.0
                rest = -0.0
                for c in range(1, n):
                    rest += terms[i, c]
            else:
                rest = grouping.pairwise_sum(terms[i], 1, n - 1)
            out[f, i] = 0.5 * (terms[i, 0] + rest)


def face_normals(vertices: np.ndarray, corners: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Unit Newell normals (F, 3); zero for degenerate faces."""
    n = face_area_vectors(vertices, corners, offsets)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.divide(n, length, out=np.zeros_like(n), where=length > 0)


def fan_triangles(offsets: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Fan-triangulate every face from its slot 0.

    Returns
    -------
    triangles : (T, 3) int64 corner indices (not vertices), T = sum(size - 2)
    triangle_face : (T,) int64 face of each triangle
    """
    sizes = np.diff(offsets)
    counts = sizes - 2
    triangle_face = np.repeat(np.arange(len(sizes), dtype=np.int64), counts)
    tri_offsets = grouping.sizes_to_offsets(counts)
    local = np.arange(tri_offsets[-1], dtype=np.int64) - tri_offsets[triangle_face]
    base = offsets[triangle_face]
    triangles = np.stack([base, base + local + 1, base + local + 2], axis=1)
    return triangles, triangle_face


def signed_volume(vertices: np.ndarray, corners: np.ndarray, offsets: np.ndarray) -> float:
    """Signed volume of a closed mesh (positive when faces point outward)."""
    tri, _ = fan_triangles(offsets)
    p = vertices[corners[tri]]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)
