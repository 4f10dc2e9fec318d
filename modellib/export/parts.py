"""From a labeled model to per-part triangle meshes with crease-angle normals.

Every exporter sees a model as the tree of parts of `modellib.partition`: one
part per named selection, under one root part that stands for the whole model,
each face in exactly one part (`assign_parts`). Each part is then cut into a
triangle mesh of its own whose vertices are split where the surface has a
crease, so box edges stay sharp and subdivided surfaces stay smooth
(`split_parts`). Normals are computed on the whole surface before it is
cut into parts, so a vertex on a smooth seam carries one normal in both parts.
It also holds what every writer shares: the check of the ``metadata`` mapping,
the root part's name and each part's material.
"""

from __future__ import annotations

import colorsys
import json
from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, NamedTuple

import numpy as np
from numba import njit, types

from .. import grouping
from ..errors import ExportError
from ..partition import ROOT_NAME, Parts, assign_parts
from ..selection import NAME_PATTERN
from ..topology import face_area_vectors

if TYPE_CHECKING:
    from ..model import Model

#: Default crease angle (degrees): neighbouring faces of one part whose normals differ
#: by less than this share smoothed vertex normals.
CREASE_ANGLE = 40.0
#: Fallback root name: reserved, so no selection can hold it.
RESERVED_ROOT_NAME = "all"
#: Normal given to a vertex whose faces all have zero area.
_FALLBACK_NORMAL = (0.0, 1.0, 0.0)
#: sRGB colour of the root part; the others step around the hue circle by the golden ratio.
_ROOT_COLOR = (0.8, 0.8, 0.8)
_GOLDEN = 0.6180339887498949


@dataclass(frozen=True)
class PartMaterial:
    """A matte PBR material, the same in every format.

    Attributes
    ----------
    color : (3,) float linear RGB base colour, rounded to 4 decimals
    metallic : float
    roughness : float
    """

    color: tuple[float, float, float]
    metallic: float = 0.0
    roughness: float = 0.6


def part_material(part: int) -> PartMaterial:
    """The material of part ``part``: light grey for the root (part 0), else a hue step.

    Part ``p > 0`` has hue ``p * golden ratio`` (mod 1), saturation 0.45 and value 0.9,
    so neighbouring part numbers get well-separated colours.
    """
    srgb = _ROOT_COLOR if part == 0 else colorsys.hsv_to_rgb((part * _GOLDEN) % 1.0, 0.45, 0.9)
    r, g, b = (round(_srgb_to_linear(c), 4) for c in srgb)
    return PartMaterial(color=(r, g, b))


def _srgb_to_linear(c: float) -> float:
    return c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4


def check_metadata(metadata: Mapping[str, Any] | None) -> dict[str, Any] | None:
    """A JSON copy of export ``metadata`` (None stays None), or `ExportError`."""
    if metadata is None:
        return None
    if not isinstance(metadata, Mapping):
        raise ExportError(f"metadata: expected a mapping, got {type(metadata).__name__}")
    try:
        return json.loads(json.dumps(dict(metadata), allow_nan=False))
    except (TypeError, ValueError) as err:
        raise ExportError(f"metadata: must be JSON-serialisable without NaN ({err})") from None


def root_name(model: Model, metadata: Mapping[str, Any] | None = None) -> str:
    """The root part's name: the metadata's ``recipe`` if it is a valid name, else "model".

    When a selection already holds that name the root is called "all", a name no
    selection may take.
    """
    recipe = metadata.get("recipe") if metadata else None
    name = recipe if isinstance(recipe, str) and NAME_PATTERN.fullmatch(recipe) else ROOT_NAME
    return RESERVED_ROOT_NAME if name in model.selections else name


@dataclass(frozen=True)
class PartMeshes:
    """Triangle meshes of the parts, stored one after the other.

    Part ``p`` owns vertices ``vertex_offsets[p]:vertex_offsets[p + 1]`` and
    triangles ``triangle_offsets[p]:triangle_offsets[p + 1]``.

    Attributes
    ----------
    positions : (N, 3) float64 vertex positions
    normals : (N, 3) float64 unit vertex normals
    source_vertex : (N,) int64 the model vertex each output vertex copies
    vertex_offsets : (P + 1,) int64
    triangles : (T, 3) int64 vertex ids (global, into ``positions``), CCW from outside
    triangle_offsets : (P + 1,) int64
    triangle_face : (T,) int64 source face of each triangle
    """

    positions: np.ndarray
    normals: np.ndarray
    source_vertex: np.ndarray
    vertex_offsets: np.ndarray
    triangles: np.ndarray
    triangle_offsets: np.ndarray
    triangle_face: np.ndarray

    def part(self, p: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(positions (n, 3), normals (n, 3), triangles (t, 3) local ids)`` of part ``p``."""
        v0, v1 = self.vertex_offsets[p], self.vertex_offsets[p + 1]
        t0, t1 = self.triangle_offsets[p], self.triangle_offsets[p + 1]
        return self.positions[v0:v1], self.normals[v0:v1], self.triangles[t0:t1] - v0


def check_crease_angle(crease_angle: float) -> float:
    """``crease_angle`` as a float in [0, 180] degrees, or `ExportError`."""
    try:
        angle = float(crease_angle)
    except (TypeError, ValueError):
        angle = float("nan")
    if not 0.0 <= angle <= 180.0:
        raise ExportError(
            f"crease_angle: must be a number of degrees in [0, 180], got {crease_angle!r}"
        )
    return angle


def split_parts(
    vertices: np.ndarray,
    corners: np.ndarray,
    offsets: np.ndarray,
    face_part: np.ndarray,
    num_parts: int,
    crease_angle: float = CREASE_ANGLE,
) -> PartMeshes:
    """Fan-triangulate the faces part by part, with crease-angle vertex normals.

    The corners around a vertex are joined across each edge whose two faces
    traverse it in opposite directions and have normals less than
    ``crease_angle`` apart, whatever their parts. Each connected fan of corners
    has the area-weighted mean of its faces' normals (+y when all of them have
    zero area), and becomes one output vertex per part among its faces, so the
    two sides of a smooth seam between parts share their normal.

    Parameters
    ----------
    vertices : (V, 3) float64
    corners : (C,) int64; no face repeats a vertex (as `Model` checks)
    offsets : (F + 1,) int64
    face_part : (F,) int64 part of each face, in [0, num_parts)
    num_parts : int
    crease_angle : degrees in [0, 180]

    Returns
    -------
    PartMeshes, vertices and triangles grouped by part; within a part, vertices are
    in the order of their fans' root corners (a closed fan's smallest corner, an
    open fan's last) and triangles in face order.
    """
    cos_crease = float(np.cos(np.radians(check_crease_angle(crease_angle))))
    corners = np.ascontiguousarray(corners, dtype=np.int64)
    offsets = np.ascontiguousarray(offsets, dtype=np.int64)
    face_part = np.ascontiguousarray(face_part, dtype=np.int64)
    vertices = np.ascontiguousarray(vertices, dtype=np.float64)
    num = len(corners)
    if num >= 1 << 31 or len(vertices) >= 1 << 31:  # the int32 rows overflow
        raise ExportError(f"corners: {num} corners on {len(vertices)} vertices, 2**31 or more")
    area = face_area_vectors(vertices, corners, offsets)
    by_faces = grouping.thread_ranges(offsets)
    start, ring = _corners_by_vertex(corners, offsets, len(vertices), by_faces)
    corner_piece, piece_corner, piece_normals, counts = _pieces(
        start, ring, area, cos_crease, face_part, num_parts, by_faces
    )
    del ring, start
    vertex_counts = counts.sum(axis=0)
    vid, source_vertex, positions, normals, tri_counts = _output_vertices(
        corners, offsets, face_part, vertices, corner_piece, piece_corner, piece_normals,
        counts, by_faces,
    )  # fmt: skip
    del piece_corner, piece_normals
    triangles, triangle_offsets, triangle_face = _triangles(
        corner_piece, vid, offsets, face_part, tri_counts, by_faces
    )
    return PartMeshes(
        positions=positions,
        normals=normals,
        source_vertex=source_vertex,
        vertex_offsets=grouping.sizes_to_offsets(vertex_counts),
        triangles=triangles,
        triangle_offsets=triangle_offsets,
        triangle_face=triangle_face,
    )


def _corners_by_vertex(
    corners: np.ndarray, offsets: np.ndarray, num_vertices: int, by_faces: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """Counting sort of the corners by vertex, the ranges of faces ``by_faces``
    (`grouping.thread_ranges`) in threads of their own: ``start`` (V + 1,) int64 and
    ``ring`` (C, 4) int32 (`_vertex_rows`, `_fill_by_vertex`)."""
    cursor = grouping.empty((len(by_faces) - 1, num_vertices), np.int32)
    grouping.in_threads(
        lambda i, f0, f1: _count_by_vertex(corners, offsets, f0, f1, cursor[i]), by_faces
    )
    start, ring = grouping.empty(num_vertices + 1), grouping.empty((len(corners), 4), np.int32)
    _vertex_rows(cursor, start)
    grouping.in_threads(
        lambda i, f0, f1: _fill_by_vertex(corners, offsets, f0, f1, cursor[i], ring), by_faces
    )
    return start, ring


def _pieces(
    start: np.ndarray,
    ring: np.ndarray,
    area: np.ndarray,
    cos_crease: float,
    face_part: np.ndarray,
    num_parts: int,
    by_faces: list[int],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`_crease_pieces` of ranges of vertices in threads of their own: ``corner_piece``
    (C,), ``piece_corner`` (C,), ``piece_normals`` (C, 3) and pieces (R, P) by the face
    range (``by_faces``) of their root corner, and part.

    A range's pieces are numbered from its first row, so only as many rows of the
    piece buffers are touched (and resident) as there are pieces.
    """
    num = len(ring)
    corner_piece, piece_corner = grouping.empty(num, np.int32), grouping.empty(num, np.int32)
    piece_normals = grouping.empty((num, 3), np.float64)
    parts = face_part.astype(_part_type(num_parts))

    def crease(_: int, v0: int, v1: int) -> np.ndarray:
        counts = np.zeros((len(by_faces) - 1, num_parts), dtype=np.int64)
        _crease_pieces(
            start, ring, area, cos_crease, parts, v0, v1, face_bounds,
            corner_piece, piece_corner, piece_normals, counts,
        )  # fmt: skip
        return counts

    face_bounds = np.array(by_faces, dtype=np.int64)

    counts = grouping.in_threads(crease, grouping.thread_ranges(start))
    return corner_piece, piece_corner, piece_normals, np.sum(counts, axis=0)


def _output_vertices(
    corners: np.ndarray,
    offsets: np.ndarray,
    face_part: np.ndarray,
    vertices: np.ndarray,
    corner_piece: np.ndarray,
    piece_corner: np.ndarray,
    piece_normals: np.ndarray,
    counts: np.ndarray,
    by_faces: list[int],
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """`_number_pieces` of the face ranges ``by_faces`` in threads of their own, from the
    pieces (R, P) each range roots by part: ``vid`` (C,), source vertex (N,), positions
    and normals (N, 3), and fan triangles (R, P) by range and part."""
    n = int(counts.sum())
    # each range's vertices of part p follow the earlier ranges'
    fill = grouping.sizes_to_offsets(counts.sum(axis=0))[:-1] + np.cumsum(counts, axis=0) - counts
    tri_counts = np.zeros_like(counts)
    vid, source = grouping.empty(len(corners), np.int32), grouping.empty(n)
    positions, normals = grouping.empty((n, 3), np.float64), grouping.empty((n, 3), np.float64)
    grouping.in_threads(
        lambda i, f0, f1: _number_pieces(
            corners, offsets, f0, f1, face_part, vertices, corner_piece, piece_corner,
            piece_normals, fill[i], vid, source, positions, normals, tri_counts[i],
        ),
        by_faces,
    )  # fmt: skip
    return vid, source, positions, normals, tri_counts


def _triangles(
    corner_piece: np.ndarray,
    vid: np.ndarray,
    offsets: np.ndarray,
    face_part: np.ndarray,
    tri_counts: np.ndarray,
    by_faces: list[int],
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """`_part_triangles` of the face ranges ``by_faces`` in threads of their own, from
    their triangles (R, P) by range and part: triangles (T, 3), triangle offsets (P + 1,)
    and each triangle's face (T,)."""
    triangle_offsets = grouping.sizes_to_offsets(tri_counts.sum(axis=0))
    fill = triangle_offsets[:-1] + np.cumsum(tri_counts, axis=0) - tri_counts
    triangles = grouping.empty((int(triangle_offsets[-1]), 3))
    triangle_face = grouping.empty(int(triangle_offsets[-1]))
    grouping.in_threads(
        lambda i, f0, f1: _part_triangles(
            corner_piece, vid, offsets, f0, f1, face_part, fill[i], triangles, triangle_face
        ),
        by_faces,
    )
    return triangles, triangle_offsets, triangle_face


def part_meshes(model: Model, parts: Parts, crease_angle: float = CREASE_ANGLE) -> PartMeshes:
    """`split_parts` of ``model`` by ``parts``."""
    return split_parts(
        model.vertices,
        model.corners,
        model.offsets,
        parts.face_part,
        parts.num_parts,
        crease_angle,
    )


class Exported(NamedTuple):
    """What every writer starts from: checked metadata, the part tree and its meshes."""

    extras: dict[str, Any] | None
    parts: Parts
    meshes: PartMeshes


def export_parts(
    model: Model, metadata: Mapping[str, Any] | None = None, crease_angle: float = CREASE_ANGLE
) -> Exported:
    """Check ``metadata``, assign the parts (root named by `root_name`) and split them."""
    extras = check_metadata(metadata)
    parts = assign_parts(model, root_name(model, extras))
    return Exported(extras, parts, part_meshes(model, parts, crease_angle))


_INDEX, _OUT = grouping.INDEX, grouping.OUT_INDEX
_AREAS = grouping.POINTS
_OUT_POINTS = types.float64[:, ::1]
#: int32 rows and pieces (C < 2**31, as `split_parts` checks): half the memory traffic
_RING, _OUT_RING = types.Array(types.int32, 2, "C", readonly=True), types.int32[:, ::1]
_PIECES, _OUT_PIECES = types.Array(types.int32, 1, "C", readonly=True), types.int32[::1]


@grouping.kernel(types.void(_INDEX, _INDEX, types.int64, types.int64, _OUT_PIECES))
def _count_by_vertex(corners, offsets, f0, f1, count):  # pragma: no cover - compiled
    """``count`` (V,): the corners of faces f0 <= f < f1 at each vertex."""
    count[:] = 0
    for c in range(offsets[f0], offsets[f1]):
        count[corners[c]] += 1


@grouping.kernel(types.void(types.int32[:, ::1], _OUT))
def _vertex_rows(cursor, start):  # pragma: no cover - compiled
    """From each face range's `_count_by_vertex` (rows of ``cursor`` (R, V)) to the rows
    ``start[v]:start[v + 1]`` (``start`` (V + 1,)) of vertex v's corners, and in
    ``cursor[r, v]`` the first of them range r fills."""
    start[0] = 0
    for v in range(cursor.shape[1]):
        s = start[v]
        for r in range(cursor.shape[0]):
            s, cursor[r, v] = s + cursor[r, v], s
        start[v + 1] = s


@grouping.kernel(types.void(_INDEX, _INDEX, types.int64, types.int64, _OUT_PIECES, _OUT_RING))
def _fill_by_vertex(corners, offsets, f0, f1, cursor, ring):  # pragma: no cover - compiled
    """Rows of ``ring`` (C, 4) for the corners of faces f0 <= f < f1, each at its vertex's
    ``cursor`` (V,) (`_vertex_rows`), which it advances: (corner, its face, its next
    vertex, its previous vertex). A vertex's rows are thus its corners, ascending."""
    for f in range(f0, f1):
        s, e = offsets[f], offsets[f + 1]
        for c in range(s, e):
            i = cursor[corners[c]]
            cursor[corners[c]] = i + 1
            ring[i, 0], ring[i, 1] = c, f
            ring[i, 2] = corners[c + 1 if c + 1 < e else s]
            ring[i, 3] = corners[c - 1 if c > s else e - 1]


@grouping.kernel(types.boolean(_AREAS, types.int64, types.int64, types.float64))
def _smooth(area, f, g, cos_crease):  # pragma: no cover - compiled
    """Whether faces f <= g (rows of ``area`` (F, 3)) are less than the crease apart.

    ``dot >= cos * |a_f| * |a_g|``, multiplied in this order; a zero-area face passes.
    """
    dot = area[f, 0] * area[g, 0] + area[f, 1] * area[g, 1] + area[f, 2] * area[g, 2]
    len_f = np.sqrt(area[f, 0] * area[f, 0] + area[f, 1] * area[f, 1] + area[f, 2] * area[f, 2])
    len_g = np.sqrt(area[g, 0] * area[g, 0] + area[g, 1] * area[g, 1] + area[g, 2] * area[g, 2])
    return dot >= cos_crease * len_f * len_g


@njit(inline="always")
def _fan_roots(ring, lo, k, area, cos_crease, succ, root):  # pragma: no cover - compiled
    """The fans at one vertex, for `_crease_pieces`: ``succ`` (k,) each corner's partner
    across its edge (-1 for none) in, each corner's fan successor out (itself at a crease,
    a border or a fan's end); ``root`` (k,) each corner's fan root out: a path's end, a
    cycle's smallest corner. Inlined into its caller (one call per vertex)."""
    for i in range(k):
        f, g = ring[lo + i, 1], ring[lo + succ[i], 1] if succ[i] >= 0 else 0
        if succ[i] < 0 or not _smooth(area, min(f, g), max(f, g), cos_crease):
            succ[i] = i
        root[i] = -1
    for i in range(k):  # walk to the path's end, or around the cycle for its minimum
        x, low = i, i
        while root[x] < 0 and succ[x] != x and succ[x] != i:
            x = succ[x]
            low = min(low, x)
        r = root[x] if root[x] >= 0 else (x if succ[x] == x else low)
        x = i
        while root[x] < 0:
            root[x] = r
            x = succ[x]


#: Largest vertex valence whose half-edges `_crease_pieces` matches pair by pair.
_SCAN_VALENCE = 32


@grouping.kernel(types.void(_RING, types.int64, types.int64, _OUT))
def _pole_twins(ring, lo, k, partner):  # pragma: no cover - compiled
    """`_crease_pieces`'s half-edge match at a vertex of valence k > `_SCAN_VALENCE`
    (rows ``lo:lo + k`` of ``ring``), by sorting: ``partner[:k]``."""
    by_head, by_tail = np.sort(ring[lo : lo + k, 2]), np.argsort(ring[lo : lo + k, 3])
    tails = ring[lo : lo + k, 3][by_tail]
    for i in range(k):
        w = ring[lo + i, 2]
        same = np.searchsorted(by_head, w, side="right") - np.searchsorted(by_head, w)
        first = np.searchsorted(tails, w)
        opposite = np.searchsorted(tails, w, side="right") - first
        partner[i] = by_tail[first] if same == 1 and opposite == 1 else -1


def _part_type(num_parts: int) -> type:
    """The narrowest type `_crease_pieces` takes parts in: its random reads of the
    faces' parts then mostly hit the cache."""
    return np.uint8 if num_parts <= 256 else np.int32


@grouping.kernel(
    [
        types.void(
            _INDEX, _RING, _AREAS, types.float64, types.Array(part, 1, "C", readonly=True),
            types.int64, types.int64, _INDEX, _OUT_PIECES, _OUT_PIECES, _OUT_POINTS,
            types.int64[:, ::1],
        )
        for part in (types.uint8, types.int32)
    ]
)  # fmt: skip
def _crease_pieces(
    start,
    ring,
    area,
    cos_crease,
    face_part,
    v0,
    v1,
    face_bounds,
    corner_piece,
    piece_corner,
    piece_normals,
    counts,
):  # pragma: no cover - compiled
    """Cut the corners at each vertex v0 <= v < v1 (`_corners_by_vertex`'s ``start`` and
    ``ring``) into pieces, the output vertices, numbered k = start[v0] .. start[v0] + N - 1
    vertex by vertex.

    Out: ``corner_piece`` (C,) each of those corners' piece; ``piece_corner`` (C,) each
    piece's root corner and ``piece_normals`` (C, 3) its unit normal (only rows k);
    ``counts`` (R, P) zeros in, the N pieces out by the range of faces
    ``face_bounds[r]:face_bounds[r + 1]`` ((R + 1,)) holding their root corner, and part.

    Corner c at v (half-edge v -> w) is followed in its fan by the corner d at v
    whose face has the half-edge w -> v, when the edge {v, w} has exactly those two
    half-edges and their faces are `_smooth`. A closed fan is rooted at its smallest
    corner, an open one at its last. A fan's normal is the sum of its faces' area
    vectors in corner order, divided by its length (``_FALLBACK_NORMAL`` for a zero
    sum). The corners of a fan in one part are a piece, rooted at the fan's root if
    it is in that part, else at their smallest corner.
    """
    most = 0
    for v in range(v0, v1):
        most = max(most, start[v + 1] - start[v])
    scratch = np.empty((4, most), np.int64)
    succ, root, first, piece = scratch[0], scratch[1], scratch[2], scratch[3]
    sums = np.empty((most, 3))
    n, per_range = start[v0], np.zeros_like(counts)  # the thread's own counts
    for v in range(v0, v1):
        lo, k = start[v], start[v + 1] - start[v]
        # succ[i]: the one (0 .. k - 1) whose face has the half-edge w -> v opposite
        # corner i's v -> w, where the edge {v, w} has exactly those two half-edges,
        # else -1; pair by pair here (a call per vertex costs more than the scan)
        if k > _SCAN_VALENCE:
            _pole_twins(ring, lo, k, succ)
        for i in range(k if k <= _SCAN_VALENCE else 0):
            same, opposite, succ[i] = 0, 0, -1
            head = ring[lo + i, 2]
            for m in range(k):
                same += ring[lo + m, 2] == head
                if ring[lo + m, 3] == head:
                    opposite += 1
                    succ[i] = m
            if same != 1 or opposite != 1:
                succ[i] = -1
        _fan_roots(ring, lo, k, area, cos_crease, succ, root)
        for i in range(k):
            sums[i, 0] = sums[i, 1] = sums[i, 2] = 0.0
        for i in range(k):
            for a in range(3):
                sums[root[i], a] += area[ring[lo + i, 1], a]
        for i in range(k):  # first[i]: the position of i's piece root
            r, part = root[i], face_part[ring[lo + i, 1]]
            p = r
            if part != face_part[ring[lo + r, 1]]:
                p = 0
                while root[p] != r or face_part[ring[lo + p, 1]] != part:
                    p += 1
            first[i] = p
            if p == i:
                piece[i], piece_corner[n] = n, ring[lo + i, 0]
                norm = np.sqrt(
                    sums[r, 0] * sums[r, 0] + sums[r, 1] * sums[r, 1] + sums[r, 2] * sums[r, 2]
                )
                for a in range(3):
                    piece_normals[n, a] = sums[r, a] / norm if norm > 0 else _FALLBACK_NORMAL[a]
                fr = 0
                while ring[lo + i, 1] >= face_bounds[fr + 1]:
                    fr += 1
                per_range[fr, part] += 1
                n += 1
        for i in range(k):
            corner_piece[ring[lo + i, 0]] = piece[first[i]]
    counts[:] = per_range


@grouping.kernel(
    types.void(
        _INDEX, _INDEX, types.int64, types.int64, _INDEX, _AREAS, _PIECES, _PIECES, _AREAS,
        _INDEX, _OUT_PIECES, _OUT, _OUT_POINTS, _OUT_POINTS, _OUT,
    )
)  # fmt: skip
def _number_pieces(
    corners,
    offsets,
    f0,
    f1,
    face_part,
    vertices,
    corner_piece,
    piece_corner,
    piece_normals,
    fill,
    vid,
    source,
    positions,
    normals,
    tri_counts,
):  # pragma: no cover - compiled
    """Number the pieces `_crease_pieces` roots in faces f0 <= f < f1, part by part, in
    the order of their root corners, part p's first as ``fill[p]`` (P,). ``vid`` (C,)
    gets each piece's output vertex (rows k only), which gets its source vertex (N,),
    position and normal (N, 3); ``tri_counts`` (P,): these faces' fan triangles per part.
    (Cursors and counts are the thread's own: no cache line shared with another range.)"""
    fill, tris = fill.copy(), np.zeros(len(fill), np.int64)
    for f in range(f0, f1):
        part = face_part[f]
        tris[part] += offsets[f + 1] - offsets[f] - 2
        for c in range(offsets[f], offsets[f + 1]):
            k = corner_piece[c]
            if piece_corner[k] == c:
                out = fill[part]
                fill[part] += 1
                vid[k], source[out] = out, corners[c]
                for a in range(3):
                    positions[out, a] = vertices[corners[c], a]
                    normals[out, a] = piece_normals[k, a]
    tri_counts[:] = tris


@grouping.kernel(
    types.void(
        _PIECES, _PIECES, _INDEX, types.int64, types.int64, _INDEX, _INDEX, types.int64[:, ::1],
        _OUT,
    )
)  # fmt: skip
def _part_triangles(
    corner_piece, vid, offsets, f0, f1, face_part, fill, triangles, triangle_face
):  # pragma: no cover - compiled
    """Fan triangles (T, 3) of faces f0 <= f < f1 on the corners' output vertices
    ``vid[corner_piece]`` (C,), and their faces (T,): part p's first at ``fill[p]`` (P,)
    (so in face order within a part)."""
    fill = fill.copy()  # the thread's own cursors
    for f in range(f0, f1):
        s, t = offsets[f], fill[face_part[f]]
        for i in range(offsets[f + 1] - s - 2):
            triangles[t + i, 0] = vid[corner_piece[s]]
            triangles[t + i, 1] = vid[corner_piece[s + i + 1]]
            triangles[t + i, 2] = vid[corner_piece[s + i + 2]]
            triangle_face[t + i] = f
        fill[face_part[f]] = t + offsets[f + 1] - s - 2
