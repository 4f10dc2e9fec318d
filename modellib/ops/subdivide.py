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
from typing import NamedTuple

import numpy as np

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
    vertices = np.asarray(vertices, dtype=np.float64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise InvalidMeshError(f"vertices: expected shape (V, 3), got {vertices.shape}")
    corners = np.asarray(corners, dtype=np.int64)
    offsets = np.asarray(offsets, dtype=np.int64)
    num_vertices = len(vertices)
    num_faces = len(offsets) - 1
    topo = Topology(num_vertices, corners, offsets) if topology is None else topology
    sizes = np.diff(offsets)
    diagonal = _check_diagonal(diagonal, sizes)
    in_r = _region_mask(region, num_faces)
    h0, h1, two, a0, b0 = _checked_edges(topo, sizes)
    regions = _split_by_region(topo, offsets, in_r)
    faces = _new_faces(topo, in_r, (h0, h1, two, a0, b0), num_vertices)
    if in_r is None:
        out_corners, out_offsets = faces.corners, faces.offsets
    else:
        out_corners = np.concatenate([corners[regions.kept_corner], faces.corners])
        kept_offsets = regions.kept_offsets
        out_offsets = np.concatenate([kept_offsets, kept_offsets[-1] + faces.offsets[1:]])
    kept = regions.kept_faces
    parents = np.empty((len(kept) + len(faces.face), 2), dtype=np.int64)
    parents[: len(kept)] = kept[:, None]
    parents[len(kept) :, 0] = faces.face
    parents[len(kept) :, 1] = faces.other
    out_vertices = _new_positions(
        vertices, topo, in_r, diagonal, regions, _boundary_vertices(topo, h0[~two]), s, weights
    )
    out_diagonal = np.concatenate([diagonal[kept], faces.quad])
    return Sqrt2Result(out_vertices, out_corners, out_offsets, parents, out_diagonal)


class _Regions(NamedTuple):
    """R's faces and the kept faces (outside R) as CSR selections of the input."""

    r_corner: np.ndarray | slice  # (C_R,) corners of R's faces, in order
    r_offsets: np.ndarray  # (|R| + 1,)
    kept_faces: np.ndarray  # (F - |R|,) ascending
    kept_corner: np.ndarray  # corners of the kept faces, in order
    kept_offsets: np.ndarray


def _split_by_region(topo: Topology, offsets: np.ndarray, in_r: np.ndarray | None) -> _Regions:
    if in_r is None:
        none = np.empty(0, np.int64)
        return _Regions(slice(None), offsets, none, none, np.zeros(1, np.int64))
    r_corner, r_offsets = grouping.select_segments(offsets, in_r)
    kept_corner, kept_offsets = grouping.select_segments(offsets, ~in_r)
    return _Regions(r_corner, r_offsets, np.flatnonzero(~in_r), kept_corner, kept_offsets)


class _EdgeFaces(NamedTuple):
    """The faces one √2 step makes, one per edge touching R, in edge-key order."""

    corners: np.ndarray  # (C_new,)
    offsets: np.ndarray  # (n + 1,)
    face: np.ndarray  # (n,) the R face holding the edge's emitted half-edge
    other: np.ndarray  # (n,) the second parent (== face for a triangle)
    quad: np.ndarray  # (n,) bool: a quad between two R faces


def _new_faces(
    topo: Topology, in_r: np.ndarray | None, edges: tuple[np.ndarray, ...], num_vertices: int
) -> _EdgeFaces:
    """The quad ``(a, p_F2, b, p_F1)`` or triangle ``(a, b, p_F)`` of every edge touching R.

    ``edges`` is `_checked_edges`'s ``(h0, h1, two, a0, b0)``; face points are numbered
    from ``num_vertices`` in the order of R's faces.
    """
    h0, h1, two, a0, b0 = edges
    foc = topo.face_of_corner
    num_faces = topo.num_faces
    if in_r is None:
        face_point = np.arange(num_vertices, num_vertices + num_faces, dtype=np.int64)
        emit = slice(None)
        quad = two
        h, a, b = h0, a0, b0
    else:
        face_point = np.full(num_faces, -1, dtype=np.int64)
        face_point[in_r] = num_vertices + np.arange(np.count_nonzero(in_r), dtype=np.int64)
        r0 = in_r[foc[h0]]
        r1 = two & in_r[foc[h1]]
        emit = np.flatnonzero(r0 | r1)
        quad = r0[emit] & r1[emit]
        own = r0[emit]  # the R face holds h0 (a0 -> b0), else h1 (b0 -> a0)
        h = np.where(own, h0[emit], h1[emit])
        a = np.where(own, a0[emit], b0[emit])
        b = np.where(own, b0[emit], a0[emit])
    face = foc[h]
    other = foc[h1[emit]]  # F2 of an interior-R edge (meaningless elsewhere)
    p_own = face_point[face]
    new = np.empty((len(face), 4), dtype=np.int64)
    new[:, 0] = a
    new[:, 3] = p_own
    if quad.all():
        new[:, 1] = face_point[other]
        new[:, 2] = b
        offsets = np.arange(0, 4 * len(face) + 1, 4, dtype=np.int64)
        return _EdgeFaces(new.reshape(-1), offsets, face, other, quad)
    # triangles (a, b, p_F): slot 1 holds b, slot 2 p_F, slot 3 is dropped
    new[:, 1] = np.where(quad, face_point[other], b)
    new[:, 2] = np.where(quad, b, p_own)
    slot = np.ones(new.shape, dtype=bool)
    slot[:, 3] = quad
    offsets = grouping.sizes_to_offsets(3 + quad.astype(np.int64))
    return _EdgeFaces(new[slot], offsets, face, np.where(quad, other, face), quad)


def _new_positions(
    vertices: np.ndarray,
    topo: Topology,
    in_r: np.ndarray | None,
    diagonal: np.ndarray,
    regions: _Regions,
    on_boundary: np.ndarray,
    s: float,
    weights: dict[int, float],
) -> np.ndarray:
    """(V + |R|, 3) the old vertices under the vertex rule, then R's face points.

    ``on_boundary`` lists the vertices of the mesh-boundary edges, which stay put.
    One pass per coordinate: the values at R's corners give the face sums and, read
    at each corner's successor, the 1-ring sums of the vertex rule.
    """
    corners, offsets = topo.corners, topo.offsets
    num_vertices = len(vertices)
    r_vertex = corners[regions.r_corner]
    r_offsets = regions.r_offsets
    r_sizes = np.diff(r_offsets)
    r_next = topo.next_corner if in_r is None else grouping.next_in_segment(r_offsets)
    out_vertices = np.empty((num_vertices + len(r_sizes), 3))
    moved, points = out_vertices[:num_vertices], out_vertices[num_vertices:]
    moved[:] = vertices
    if s > 0.0:
        fixed = np.concatenate([on_boundary, corners[regions.kept_corner]])
        moving, keep_w, ring_w = _vertex_weights(r_vertex, fixed, num_vertices, s, weights)
    for k in range(3):
        coord = np.ascontiguousarray(vertices[:, k])
        at_corner = coord.take(r_vertex)
        points[:, k] = grouping.segment_sum(at_corner, r_offsets) / r_sizes
        if s > 0.0:
            ring = np.bincount(r_vertex, weights=at_corner.take(r_next), minlength=num_vertices)
            moved[moving, k] = keep_w * coord[moving] + ring_w * ring[moving]
    if s < 1.0:
        r_faces = slice(None) if in_r is None else in_r
        flat = np.flatnonzero(diagonal[r_faces])
        if len(flat):
            start = offsets[:-1][r_faces][flat]
            mid = 0.5 * (
                vertices.take(corners[start], axis=0) + vertices.take(corners[start + 2], axis=0)
            )
            points[flat] = mid if s == 0.0 else (1.0 - s) * mid + s * points[flat]
    return out_vertices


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


def _boundary_vertices(topo: Topology, half_edges: np.ndarray) -> np.ndarray:
    """(2 B,) int64 both end vertices of the given (B,) half-edges."""
    return np.concatenate([topo.corners[half_edges], topo.corners[topo.next_corner[half_edges]]])


def _vertex_weights(
    tail: np.ndarray, fixed: np.ndarray, num_vertices: int, s: float, weights: dict[int, float]
) -> tuple[np.ndarray | slice, np.ndarray, np.ndarray]:
    """The vertices that move under the vertex rule and its two weights.

    ``tail`` (H,) holds the start vertex of every half-edge of R's faces and ``fixed``
    the vertices on a mesh boundary or in a face outside R. A vertex of R that is not
    fixed moves: all its outgoing half-edges lie in R's faces, so their count is its
    valence n and their heads summed give its full 1-ring ``Σ v_j``.

    Returns
    -------
    moving : (M,) int64 vertex ids, or a full slice when every vertex moves
    keep_w : (M,) float64 ``1 - s β_n``
    ring_w : (M,) float64 ``s β_n / n``
    """
    valence = np.bincount(tail, minlength=num_vertices)
    eligible = valence > 0
    eligible[fixed] = False
    moving = np.flatnonzero(eligible)
    n = valence[moving]
    table = np.full(int(n.max()) + 1 if len(n) else 1, DEFAULT_BETA)
    for valence_n, weight in weights.items():
        if valence_n < len(table):
            table[valence_n] = weight
    w = s * table[n]
    if len(moving) == num_vertices:  # uniform on a closed mesh: no gathers needed
        moving = slice(None)
    return moving, 1.0 - w, w / n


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


def _checked_edges(topo: Topology, sizes: np.ndarray) -> tuple[np.ndarray, ...]:
    """Validate the mesh and return, per edge, ``(h0, h1, two, a0, b0)``.

    ``h0``/``h1`` are its first and second half-edge (``h1 == h0`` on a 1-face edge, so
    it can be used as an index), ``two`` marks 2-face edges and half-edge ``h0`` runs
    from vertex ``a0`` to ``b0``; after the checks, ``h1`` runs from ``b0`` to ``a0``.
    """
    if len(sizes) and sizes.min() < 3:
        f = int(np.argmax(sizes < 3))
        raise InvalidFaceError(f"corners: face {f} has {sizes[f]} corners, fewer than 3")
    topo.check_edges("corners")
    ec = topo.edge_corners
    h0 = ec[:, 0]
    two = topo.edge_face_count == 2
    h1 = np.where(two, ec[:, 1], h0)
    a0 = topo.corners[h0]
    return h0, h1, two, a0, topo.corners[topo.next_corner[h0]]
