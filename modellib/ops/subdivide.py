"""√2 subdivision of polygon meshes, uniform or adaptive (spec §1; Li, Ma & Bao 2004).

One step puts a point inside every face of the refine set R and replaces every
edge that touches R by one new face: a quad ``(a, p_F2, b, p_F1)`` when both of
its faces are in R, a triangle ``(a, b, p_F)`` when only one is (a mesh
boundary or the border of R, so no T-junction can appear). Faces outside R are
copied unchanged. Positions blend a flat and a smooth rule,
``P = (1 - s) P0 + s P1``, reading old positions only. This module owns the
kernel `sqrt2_step`, the level loop `subdivide` with its face budget, the
face-count prediction `predict_num_faces` and the checks of its parameters.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from numbers import Real

import numpy as np
from numba import types

from .. import grouping
from ..checks import count, region_mask
from ..errors import EmptySelectionError, InvalidFaceError, InvalidMeshError, MeshTooLargeError
from ..topology import Topology

DEFAULT_BETA = 0.5
"""β_n of the smooth vertex rule for every valence not in the caller's table (spec §1.4)."""


@dataclass(frozen=True, eq=False)
class Sqrt2Result:
    """One √2 step's output.

    Attributes
    ----------
    vertices : (V + R, 3) float64 old vertices (moved) then one face point per face of R
    corners : (C',) int64
    offsets : (F' + 1,) int64 untouched faces first, in their old order, then the new
        faces in edge-key order
    parents : (F', 2) int64 source faces of each output face; both columns equal when
        the face has one parent (a copied face or a triangle)
    diagonal : (F',) bool True for the quads made by this step, whose slots 0 and 2 are
        the old edge; copied faces keep their flag
    """

    vertices: np.ndarray
    corners: np.ndarray
    offsets: np.ndarray
    parents: np.ndarray
    diagonal: np.ndarray


def sqrt2_step(
    vertices: np.ndarray,
    corners: np.ndarray,
    offsets: np.ndarray,
    diagonal: np.ndarray,
    region: np.ndarray | None = None,
    smoothness: float = 1.0,
    beta: Mapping[int, float] | None = None,
    topology: Topology | None = None,
) -> Sqrt2Result:
    """Apply one level of √2 subdivision to the faces of ``region``.

    Topology (spec §1.3): an edge a-b with both faces in R becomes the quad
    ``(a, p_F2, b, p_F1)``, where F1 is the lower-numbered face and holds the
    half-edge a -> b; an edge with one face F in R becomes the triangle
    ``(a, b, p_F)``. Geometry (§1.4), from old positions only: a face point is the
    centroid (smooth) blended with, for a `diagonal` quad, the midpoint of slots 0
    and 2 (flat); an old vertex that is off the mesh boundary and has all its faces
    in R moves to ``(1 - s β_n) v + (s β_n / n) Σ v_j`` over its n edge-neighbours;
    every other old vertex stays bit-identical.

    Parameters
    ----------
    vertices : (V, 3) float64
    corners : (C,) int64
    offsets : (F + 1,) int64
    diagonal : (F,) bool quads whose slots 0 and 2 are the diagonal of a previous step
    region : (F,) bool mask or (k,) int face indices of R; None refines every face
    smoothness : s in [0, 1]; 0 keeps the old surface (flat), 1 applies the full rules
    beta : valence n -> β_n of the vertex rule; missing valences use `DEFAULT_BETA`
    topology : `Topology` of these arrays, built here when None

    Returns
    -------
    Sqrt2Result

    Raises
    ------
    ValueError
        ``smoothness`` outside [0, 1] or NaN, a bad ``beta`` table or a bad ``region``.
    EmptySelectionError
        ``region`` holds no face.
    InvalidFaceError, NonManifoldError, OrientationError
        A face with fewer than 3 corners, an edge with more than two faces, or two
        faces traversing their shared edge in the same direction.
    """
    s = check_smoothness(smoothness)
    weights = check_beta(beta)
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise InvalidMeshError(f"vertices: expected shape (V, 3), got {vertices.shape}")
    corners = np.ascontiguousarray(corners, dtype=np.int64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    num_vertices = len(vertices)
    num_faces = len(offsets) - 1
    topo = Topology(num_vertices, corners, offsets) if topology is None else topology
    sizes = np.diff(offsets)
    diagonal = _check_diagonal(diagonal, sizes)
    in_r = _region_mask(region, num_faces)
    _check_faces(topo, sizes)
    if in_r is None:
        face_point, kept = np.zeros(0, np.int64), np.zeros(0, np.int64)
    else:
        face_point = np.full(num_faces, -1, dtype=np.int64)
        face_point[in_r] = num_vertices + np.arange(np.count_nonzero(in_r), dtype=np.int64)
        kept = np.flatnonzero(~in_r)
    order, first, counts = topo.edge_groups
    uniform = int(sizes[0]) if len(sizes) and np.all(sizes == sizes[0]) else 0
    links = (np.zeros(0, np.int64),) * 2 if uniform else (topo.face_of_corner, topo.next_corner)
    mesh = (corners, offsets, order, first, counts, face_point, kept, diagonal)
    args = (*mesh, num_vertices, uniform, *links)
    num_new, num_corners = _new_faces(*args, *_no_faces())  # count, then fill
    out_corners = grouping.empty(num_corners)
    out_offsets = grouping.empty(num_new + 1)
    parents = grouping.empty((num_new, 2))
    out_diagonal = grouping.empty(num_new, bool)
    out_diagonal[:] = False
    _new_faces(*args, out_corners, out_offsets, parents, out_diagonal)
    out_vertices = _new_positions(vertices, topo, in_r, diagonal, s, weights)
    return Sqrt2Result(out_vertices, out_corners, out_offsets, parents, out_diagonal)


def _no_faces() -> tuple[np.ndarray, ...]:
    """Empty outputs: `_new_faces` then only counts."""
    none = np.zeros(0, np.int64)
    return none, none, np.zeros((0, 2), np.int64), np.zeros(0, bool)


@grouping.kernel(
    types.UniTuple(types.int64, 2)(
        *(grouping.INDEX,) * 7,
        grouping.FLAGS,
        types.int64,
        types.int64,
        grouping.INDEX,
        grouping.INDEX,
        grouping.OUT_INDEX,
        grouping.OUT_INDEX,
        types.int64[:, ::1],
        types.boolean[::1],
    )
)
def _new_faces(
    corners,
    offsets,
    order,
    first,
    counts,
    face_point,
    kept,
    diagonal,
    num_vertices,
    uniform,
    face_of,
    nxt,
    out,
    out_offsets,
    parents,
    flags,
):  # pragma: no cover - compiled
    """The faces of one step: the ``kept`` faces (outside R) as they are, then one new
    face per edge touching R, in edge order (`Topology.edge_groups`).

    Edge e with first half-edge h0 (a -> b, in face F1) and, on a 2-face edge, second
    h1 (in F2) makes the quad ``(a, p_F2, b, p_F1)`` when both faces are in R, else the
    triangle ``(a, b, p_F)`` of its one R face F, ``a -> b`` being F's half-edge.
    ``face_point`` (F,) numbers R's face points, -1 outside R; empty when R is every
    face (face f's point is then ``V + f``). With faces of ``uniform`` corners each (0
    when sizes differ) a corner's face and successor are arithmetic, else they come
    from ``face_of`` and ``nxt`` (C,).

    Returns ``(F', C')``, the output's face and corner counts; with outputs of those
    sizes (else empty) it also fills the corners (C',), offsets (F' + 1,), parents
    (F', 2) and √2 flags (F',, zeros on entry) of the faces.
    """
    every = len(face_point) == 0
    fill = len(out_offsets) > 0
    if every and not fill:  # the count alone: a quad per 2-face edge, else a triangle
        at = 0
        for e in range(len(first)):
            at += 4 if counts[e] == 2 else 3
        return len(first), at
    i, at = 0, 0
    if fill:
        out_offsets[0] = 0
    for f in kept:
        for c in range(offsets[f], offsets[f + 1] if fill else offsets[f]):
            out[at + c - offsets[f]] = corners[c]
        at += offsets[f + 1] - offsets[f]
        if fill:
            out_offsets[i + 1] = at
            parents[i, 0], parents[i, 1], flags[i] = f, f, diagonal[f]
        i += 1
    for e in range(len(first)):
        h0 = order[first[e]]
        h1 = order[first[e] + 1] if counts[e] == 2 else h0
        f0 = h0 // uniform if uniform else face_of[h0]
        f1 = h1 // uniform if uniform else face_of[h1]
        p0 = num_vertices + f0 if every else face_point[f0]
        p1 = num_vertices + f1 if every else face_point[f1]
        r0, r1 = p0 >= 0, counts[e] == 2 and p1 >= 0
        if not (r0 or r1):
            continue
        if fill:
            a = corners[h0]
            if uniform:
                b = corners[h0 + 1 if (h0 + 1) % uniform else h0 + 1 - uniform]
            else:
                b = corners[nxt[h0]]
            if r0 and r1:
                out[at], out[at + 1], out[at + 2], out[at + 3] = a, p1, b, p0
                parents[i, 0], parents[i, 1], flags[i] = f0, f1, True
            else:  # a triangle on the R face's own half-edge
                if r0:
                    own, point = f0, p0
                else:
                    own, point, a, b = f1, p1, b, a
                out[at], out[at + 1], out[at + 2] = a, b, point
                parents[i, 0], parents[i, 1] = own, own
        at += 4 if r0 and r1 else 3
        i += 1
        if fill:
            out_offsets[i] = at
    return i, at


def _new_positions(
    vertices: np.ndarray,
    topo: Topology,
    in_r: np.ndarray | None,
    diagonal: np.ndarray,
    s: float,
    weights: dict[int, float],
) -> np.ndarray:
    """(V + |R|, 3) the old vertices under the vertex rule, then R's face points.

    Vertices on a mesh-boundary edge or in a face outside R stay put. The sums add in
    numpy's order (`grouping.segment_sum` for the face points, a per-vertex running sum
    over R's corners for the 1-rings), so the result is the same to the last bit.
    """
    order, first, counts = topo.edge_groups
    h = order[first[counts == 1]]  # half-edges of the mesh boundary
    on_boundary = np.zeros(0, np.int64)
    if len(h):
        on_boundary = np.concatenate([topo.corners[h], topo.corners[topo.next_corner[h]]])
    table = np.full(max(weights, default=0) + 1, DEFAULT_BETA)
    for valence_n, weight in weights.items():
        table[valence_n] = weight
    num_r = topo.num_faces if in_r is None else int(np.count_nonzero(in_r))
    out = grouping.empty((len(vertices) + num_r, 3), np.float64)
    fixed = np.zeros(len(vertices), bool)
    fixed[on_boundary] = True
    _positions(
        vertices,
        topo.corners,
        topo.offsets,
        np.zeros(0, bool) if in_r is None else in_r,
        diagonal,
        s,
        table,
        out,
        fixed,
        np.zeros(len(vertices), np.int32),
    )
    return out


@grouping.kernel(
    types.void(
        grouping.POINTS,
        grouping.INDEX,
        grouping.INDEX,
        grouping.FLAGS,
        grouping.FLAGS,
        types.float64,
        types.Array(types.float64, 1, "C", readonly=True),
        types.float64[:, ::1],
        types.boolean[::1],
        types.int32[::1],
    )
)
def _positions(
    vertices, corners, offsets, in_r, diagonal, s, table, out, fixed, valence
):  # pragma: no cover - compiled
    """`_new_positions`'s work into ``out`` (V + |R|, 3), one pass over R's corners;
    ``in_r`` empty for every face; ``fixed`` (V,) marks the mesh-boundary vertices and
    gains those of faces outside R; ``valence`` (V,) zeros is scratch."""
    num_vertices, num_faces = len(vertices), len(offsets) - 1
    every = len(in_r) == 0
    ring = out[:num_vertices]  # holds the 1-ring sums until the vertex rule replaces them
    ring[:] = 0.0
    buf = np.empty((3, 8))  # the face's corner positions, one row per coordinate
    j = num_vertices
    for f in range(num_faces):
        lo, hi = offsets[f], offsets[f + 1]
        n = hi - lo
        if not (every or in_r[f]):
            for c in range(lo, hi):
                fixed[corners[c]] = True
            continue
        if buf.shape[1] < n:
            buf = np.empty((3, n))
        for c in range(lo, hi):
            for k in range(3):
                buf[k, c - lo] = vertices[corners[c], k]
        for k in range(3):  # the centroid, as grouping.segment_sum adds it
            if n <= 8:  # numpy's sum of a short run: the first, then the rest from -0.0
                rest = -0.0
                for i in range(1, n):
                    rest += buf[k, i]
            else:
                rest = grouping.pairwise_sum(buf[k], 1, n - 1)
            out[j, k] = (buf[k, 0] + rest) / n
            if s < 1.0 and diagonal[f]:  # blended with the midpoint of slots 0 and 2
                mid = 0.5 * (buf[k, 0] + buf[k, 2])
                out[j, k] = mid if s == 0.0 else (1.0 - s) * mid + s * out[j, k]
        j += 1
        for i in range(n if s > 0.0 else 0):  # 1-ring sums: each corner's successor
            v = corners[lo + i]
            valence[v] += 1
            for k in range(3):
                ring[v, k] += buf[k, i + 1 if i + 1 < n else 0]
    for v in range(num_vertices):  # (1 - s beta_n) v + (s beta_n / n) sum v_j, or kept
        n = valence[v]
        if s == 0.0 or n == 0 or fixed[v]:
            for k in range(3):
                ring[v, k] = vertices[v, k]
            continue
        w = s * (table[n] if n < len(table) else DEFAULT_BETA)
        keep_w, ring_w = 1.0 - w, w / n
        for k in range(3):
            ring[v, k] = keep_w * vertices[v, k] + ring_w * ring[v, k]


def subdivide(
    vertices: np.ndarray,
    corners: np.ndarray,
    offsets: np.ndarray,
    diagonal: np.ndarray,
    region: np.ndarray | None = None,
    levels: int = 1,
    smoothness: float = 1.0,
    beta: Mapping[int, float] | None = None,
    max_faces: int = 2_000_000,
    topology: Topology | None = None,
) -> Iterator[Sqrt2Result]:
    """``levels`` √2 steps on ``region``, each refining the faces the previous step made.

    Every argument and the face budget are checked here, before any work; the
    steps then run one by one as the returned iterator is consumed, so a caller
    can carry per-face data (labels) across each step's ``parents``.

    Parameters
    ----------
    vertices, corners, offsets, diagonal, smoothness, beta, topology : as for `sqrt2_step`
    region : (F,) bool mask or (k,) int face indices; None refines every face
    levels : int >= 0
    max_faces : int, the most faces the final mesh may have

    Returns
    -------
    Iterator of the ``levels`` `Sqrt2Result`, in order.

    Raises
    ------
    MeshTooLargeError
        The final face count, predicted exactly by `predict_num_faces`, exceeds
        ``max_faces``.
    """
    levels = count(levels, "levels", 0)
    count(max_faces, "max_faces", 0)
    check_smoothness(smoothness)
    check_beta(beta)
    if levels == 0:
        return iter(())
    topo = Topology(len(vertices), corners, offsets) if topology is None else topology
    in_r = _region_mask(region, len(offsets) - 1)
    predicted = predict_num_faces(topo, in_r, levels)
    if predicted > max_faces:
        raise MeshTooLargeError(
            f"max_faces: {levels} levels would make {predicted} faces, over max_faces={max_faces}"
        )

    def steps(vertices, corners, offsets, diagonal, in_r, topology):
        for _ in range(levels):  # a step's new faces, after its kept ones, are the next R
            step = sqrt2_step(
                vertices, corners, offsets, diagonal, in_r, smoothness, beta, topology
            )
            yield step
            vertices, corners, offsets = step.vertices, step.corners, step.offsets
            diagonal, topology = step.diagonal, Topology(len(vertices), corners, offsets)
            if in_r is not None:
                kept = len(in_r) - int(np.count_nonzero(in_r))
                in_r = np.zeros(len(offsets) - 1, dtype=bool)
                in_r[kept:] = True

    return steps(vertices, corners, offsets, diagonal, in_r, topo)


def predict_num_faces(topology: Topology, region: np.ndarray | None = None, levels: int = 1) -> int:
    """Face count after ``levels`` `sqrt2_step` calls on ``region``, without doing them.

    One step makes ``F' = (F - |R|) + E_R`` faces, where ``E_R`` counts the edges with
    at least one face in R (``F' = E`` uniformly). If each later step refines exactly
    the faces the previous step made (always true uniformly, and for a selection
    carried across by labels, since every new face has its parents in R), the edges
    touching R double per step and ``F_L = (F - |R|) + E_R 2^(L-1)`` exactly.

    Parameters
    ----------
    topology : `Topology` of the mesh
    region : (F,) bool mask or (k,) int face indices; None means every face
    levels : int >= 0

    Returns
    -------
    int
    """
    if count(levels, "levels", 0) == 0:
        return topology.num_faces
    in_r = _region_mask(region, topology.num_faces)
    if in_r is None:
        return topology.num_edges << (levels - 1)
    ec = topology.edge_corners
    foc = topology.face_of_corner
    touches = in_r[foc[ec[:, 0]]] | ((ec[:, 1] >= 0) & in_r[foc[ec[:, 1]]])
    edges_r = int(np.count_nonzero(touches))
    return topology.num_faces - int(np.count_nonzero(in_r)) + (edges_r << (levels - 1))


def check_smoothness(smoothness: float) -> float:
    """Return ``smoothness`` as a float; ValueError unless it is a number in [0, 1]."""
    if isinstance(smoothness, bool) or not isinstance(smoothness, Real):
        raise ValueError(f"smoothness: expected a number in [0, 1], got {smoothness!r}")
    s = float(smoothness)
    if not 0.0 <= s <= 1.0:  # also rejects NaN
        raise ValueError(f"smoothness: must lie in [0, 1], got {smoothness!r}")
    return s


def check_beta(beta: Mapping[int, float] | None) -> dict[int, float]:
    """Validate a β table for the smooth vertex rule.

    Parameters
    ----------
    beta : valence n (int >= 1) -> β_n (a finite number in [0, 1]); None for none

    Returns
    -------
    dict int -> float; valences not in it use `DEFAULT_BETA`.

    Raises
    ------
    ValueError
        ``beta`` is not a mapping, has a non-integer or non-positive key, or a weight
        that is not a number in [0, 1].
    """
    if beta is None:
        return {}
    if not isinstance(beta, Mapping):
        raise ValueError(f"beta: expected a mapping valence -> weight, got {type(beta).__name__}")
    weights = {}
    for n, weight in beta.items():
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"beta: valence keys must be integers >= 1, got {n!r}")
        if (
            isinstance(weight, bool)
            or not isinstance(weight, Real)
            or not math.isfinite(weight)
            or not 0.0 <= weight <= 1.0
        ):
            raise ValueError(
                f"beta: weight of valence {n} must be a number in [0, 1], got {weight!r}"
            )
        weights[int(n)] = float(weight)
    return weights


# ---- helpers ------------------------------------------------------------------------


def _check_diagonal(diagonal: np.ndarray, sizes: np.ndarray) -> np.ndarray:
    diagonal = np.asarray(diagonal)
    if diagonal.dtype != bool or diagonal.shape != sizes.shape:
        raise ValueError(
            f"diagonal: expected a ({len(sizes)},) bool array, "
            f"got {diagonal.dtype} of shape {diagonal.shape}"
        )
    bad = np.flatnonzero(diagonal & (sizes != 4))
    if len(bad):
        raise ValueError(f"diagonal: face {bad[0]} is flagged but has {sizes[bad[0]]} corners")
    return diagonal


def _region_mask(region: np.ndarray | None, num_faces: int) -> np.ndarray | None:
    """(F,) bool mask of R, or None for every face; raises on a bad or empty region."""
    if region is None:
        if num_faces == 0:
            raise EmptySelectionError("region: the mesh has no faces")
        return None
    return region_mask(region, num_faces)


def _check_faces(topo: Topology, sizes: np.ndarray) -> None:
    """Raise unless every face has 3 or more corners and every edge at most two faces,
    traversed in opposite directions."""
    if len(sizes) and sizes.min() < 3:
        f = int(np.argmax(sizes < 3))
        raise InvalidFaceError(f"corners: face {f} has {sizes[f]} corners, fewer than 3")
    topo.check_edges("corners")
