"""Face-region extrusion (paper §3.2, §4.2; spec §2.3): the kernel behind `Model.extrude`.

The region's faces are displaced by a vector and become the caps; one side
quad per region-boundary half-edge fills the gap. Vertices on the region
boundary get one copy per fan of region faces around them (so two region faces
touching only at a vertex stay vertex-manifold); vertices inside the region are
moved in place. A closed component wholly inside the region has no boundary
and is simply translated.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..checks import region_mask, vector3
from ..grouping import sizes_to_offsets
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
    topology : `Topology` of these faces, computed when None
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
    num_vertices = len(vertices)
    num_faces = len(offsets) - 1
    in_region = region_mask(region, num_faces)
    topo = Topology(num_vertices, corners, offsets) if topology is None else topology

    face = topo.face_of_corner
    nxt = topo.next_corner
    twin = topo.twin
    region_corner = in_region[face]
    rc = np.flatnonzero(region_corner)
    v_rc = corners[rc]
    t = twin[rc]
    has_twin = t >= 0
    at_region = np.zeros(num_vertices, dtype=bool)
    at_region[v_rc] = True
    topo.check_edges("region", at_region)

    # boundary half-edges: region corners whose edge has no region face on the other side
    twin_face = face[t]
    interior = has_twin & in_region[twin_face]
    boundary = rc[~interior]
    # A vertex on a boundary half-edge or also used by a non-region face (a bowtie)
    # stays where it is, and each fan of region corners around it (a run joined by
    # region-interior edges) gets its own displaced copy; every other region vertex
    # is moved in place.
    split = np.zeros(num_vertices, dtype=bool)
    split[corners[~region_corner]] = True
    split[corners[boundary]] = True
    copy = split[v_rc]
    copied = rc[copy]
    fan_mask = np.zeros(len(corners), dtype=bool)
    fan_mask[copied] = True
    _, first, inverse = np.unique(topo.fan_roots(fan_mask), return_index=True, return_inverse=True)
    num_sides = len(boundary)
    out_corners = np.empty(len(corners) + 4 * num_sides, dtype=np.int64)
    new_corners = out_corners[: len(corners)]
    new_corners[:] = corners
    new_corners[copied] = num_vertices + inverse
    moved = np.zeros(num_vertices, dtype=bool)
    moved[v_rc[~copy]] = True
    new_vertices = np.concatenate([vertices, vertices[corners[copied[first]]] + d])
    np.add(vertices, d, out=new_vertices[:num_vertices], where=moved[:, None])

    after = nxt[boundary]
    sides = out_corners[len(corners) :].reshape(num_sides, 4)
    sides[:, 0] = corners[boundary]
    sides[:, 1] = corners[after]
    sides[:, 2] = new_corners[after]
    sides[:, 3] = new_corners[boundary]
    out_offsets = np.concatenate(
        [offsets, offsets[-1] + 4 * np.arange(1, num_sides + 1, dtype=np.int64)]
    )
    return ExtrudeResult(
        vertices=new_vertices,
        corners=out_corners,
        offsets=out_offsets,
        parents=np.concatenate([np.arange(num_faces, dtype=np.int64), face[boundary]]),
        diagonal=np.concatenate(
            [np.zeros(num_faces, bool) if diagonal is None else diagonal, np.zeros(num_sides, bool)]
        ),
        caps=np.flatnonzero(in_region),
        sides=np.arange(num_faces, num_faces + num_sides, dtype=np.int64),
        translated_components=_closed_pieces(
            in_region, np.diff(offsets), twin_face, interior & (rc < t), face[boundary]
        ),
    )


def _closed_pieces(
    in_region: np.ndarray,
    sizes: np.ndarray,
    twin_face: np.ndarray,
    links: np.ndarray,
    touched: np.ndarray,
) -> int:
    """Number of edge-connected region pieces without a boundary half-edge.

    ``sizes`` (F,) are the face sizes; per region corner (K,, ascending),
    ``twin_face`` is the face across its edge and ``links`` marks one half-edge
    of each region-interior edge; ``touched`` lists the faces with a boundary
    half-edge. When every region face is touched there is no piece without
    boundary and no graph search is needed.
    """
    from scipy.sparse import csr_array
    from scipy.sparse.csgraph import connected_components

    deep = in_region.copy()
    deep[touched] = False
    if not deep.any():
        return 0
    region_faces = np.flatnonzero(in_region)
    num = len(region_faces)
    local = np.empty(len(in_region), dtype=np.int64)
    local[region_faces] = np.arange(num, dtype=np.int64)
    rows = np.repeat(np.arange(num, dtype=np.int64), sizes[region_faces])[links]
    indptr = sizes_to_offsets(np.bincount(rows, minlength=num))
    graph = csr_array((np.ones(len(rows)), local[twin_face[links]], indptr), shape=(num, num))
    num_pieces, piece = connected_components(graph, directed=False)
    bounded = np.zeros(num_pieces, dtype=bool)
    bounded[piece[local[touched]]] = True
    return int(num_pieces - np.count_nonzero(bounded))
