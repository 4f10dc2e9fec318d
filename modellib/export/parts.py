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

from .. import grouping
from ..errors import ExportError
from ..partition import ROOT_NAME, Parts, assign_parts
from ..selection import NAME_PATTERN
from ..topology import Topology, face_area_vectors, fan_triangles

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
    topology: Topology | None = None,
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
    corners : (C,) int64
    offsets : (F + 1,) int64
    face_part : (F,) int64 part of each face, in [0, num_parts)
    num_parts : int
    crease_angle : degrees in [0, 180]
    topology : the `Topology` of these faces, if already computed

    Returns
    -------
    PartMeshes, vertices and triangles grouped by part; within a part, vertices are
    in the order of their fans' root corners (see `grouping.path_roots`) and
    triangles in face order.
    """
    cos_crease = np.cos(np.radians(check_crease_angle(crease_angle)))
    topo = topology if topology is not None else Topology(len(vertices), corners, offsets)
    # per-axis columns (3, F): 1-D gathers are about twice as fast as row gathers
    area = np.ascontiguousarray(face_area_vectors(vertices, corners, offsets).T)
    length = np.sqrt(area[0] * area[0] + area[1] * area[1] + area[2] * area[2])
    face = topo.face_of_corner
    fan = _fan_roots(
        corners,
        topo.next_corner,
        *_smooth_links(topo, corners, area, length, cos_crease),
        len(vertices),
    )
    fan_id, num_fans = _compact(fan)
    fan_normals = _fan_normals(fan_id, face, area, num_fans)
    corner_vertex, roots, root_part = _number_fans(
        _part_fans(fan, face_part[face], num_parts), face, face_part, num_parts
    )
    normals = fan_normals[fan_id[roots]]
    del fan, fan_id  # (C,): drop them before the per-corner work below

    face_order = _stable_order(face_part, num_parts)
    triangles, tri_face = _part_triangles(corner_vertex, offsets, face_order)
    tri_counts = np.bincount(face_part, weights=np.diff(offsets) - 2, minlength=num_parts)
    return PartMeshes(
        positions=vertices[corners[roots]],
        normals=normals,
        source_vertex=corners[roots],
        vertex_offsets=grouping.sizes_to_offsets(np.bincount(root_part, minlength=num_parts)),
        triangles=triangles,
        triangle_offsets=grouping.sizes_to_offsets(tri_counts.astype(np.int64)),
        triangle_face=tri_face,
    )


def part_meshes(model: Model, parts: Parts, crease_angle: float = CREASE_ANGLE) -> PartMeshes:
    """`split_parts` of ``model`` by ``parts``, reusing the model's cached topology."""
    return split_parts(
        model.vertices,
        model.corners,
        model.offsets,
        parts.face_part,
        parts.num_parts,
        crease_angle,
        topology=model.topology,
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


def _stable_order(keys: np.ndarray, num_keys: int) -> np.ndarray:
    """Stable argsort of small non-negative ints (radix sort on 16-bit keys)."""
    dtype = np.uint16 if num_keys <= np.iinfo(np.uint16).max + 1 else np.int64
    return np.argsort(keys.astype(dtype), kind="stable")


def _smooth_links(
    topo: Topology,
    corners: np.ndarray,
    area: np.ndarray,
    length: np.ndarray,
    cos_crease: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The twin half-edges ``(h, t)`` (m,) int64 of the edges the crease split keeps smooth.

    An edge is smooth when its two faces traverse it in opposite directions and
    have area vectors (``area`` (3, F), ``length`` (F,)) less than the crease
    angle apart; a zero-area face joins its neighbours.
    """
    h, t = topo.twin_pairs
    f, g = topo.face_of_corner[h], topo.face_of_corner[t]
    dot = area[0][f] * area[0][g]
    for k in (1, 2):
        dot += area[k][f] * area[k][g]
    bound = (cos_crease * length)[f]
    bound *= length[g]
    smooth = dot >= bound
    smooth &= corners[t] == corners[topo.next_corner[h]]  # consistently oriented
    return h[smooth], t[smooth]


def _compact(roots: np.ndarray) -> tuple[np.ndarray, int]:
    """Number the distinct values of ``roots`` (C,), each its own root, in ascending order.

    Returns ``(ids (C,) int64, count)``.
    """
    is_root = np.zeros(len(roots), dtype=bool)
    is_root[roots] = True
    first = np.flatnonzero(is_root)
    ids = np.empty(len(roots), dtype=np.int64)
    ids[first] = np.arange(len(first), dtype=np.int64)
    return ids[roots], len(first)


def _part_fans(fan: np.ndarray, corner_part: np.ndarray, num_parts: int) -> np.ndarray:
    """Root corner (C,) of each corner's piece of its fan within its part.

    A fan whose corners all lie in its root's part stays whole; the corners of a
    fan in other parts are grouped by (fan, part), each group rooted at its
    smallest corner.
    """
    seam = np.flatnonzero(corner_part != corner_part[fan])
    if not len(seam):
        return fan
    order, keys = grouping.stable_argsort(fan[seam] * np.int64(num_parts) + corner_part[seam])
    starts = np.ones(len(keys), dtype=bool)
    np.not_equal(keys[1:], keys[:-1], out=starts[1:])
    smallest = seam[order][starts]  # the stable sort keeps each group's corners ascending
    pieces = fan.copy()
    pieces[seam[order]] = np.repeat(smallest, np.diff(np.append(np.flatnonzero(starts), len(keys))))
    return pieces


def _number_fans(
    fan: np.ndarray, face: np.ndarray, face_part: np.ndarray, num_parts: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Number the fans part by part, in the order of their root corners.

    Parameters
    ----------
    fan : (C,) int64 root corner of each corner's fan
    face : (C,) int64 face of each corner
    face_part : (F,) int64 part of each face

    Returns
    -------
    corner_vertex : (C,) int64 output vertex of each corner
    roots : (N,) int64 root corner of each output vertex
    root_part : (N,) int64 part of each output vertex, ascending
    """
    is_root = np.zeros(len(fan), dtype=bool)
    is_root[fan] = True  # a fan's root is its own root
    roots = np.flatnonzero(is_root)  # (N,) one corner per fan
    order = _stable_order(face_part[face[roots]], num_parts)
    roots = roots[order]
    vertex_of_root = np.empty(len(fan), dtype=np.int64)
    vertex_of_root[roots] = np.arange(len(roots), dtype=np.int64)
    return vertex_of_root[fan], roots, face_part[face[roots]]


def _fan_normals(
    corner_vertex: np.ndarray, face: np.ndarray, area: np.ndarray, n: int
) -> np.ndarray:
    """Unit sums (n, 3) of the area vectors ``area`` (3, F) of each output vertex's corners.

    ``corner_vertex`` and ``face`` (C,) int64 give each corner's output vertex and
    face; a vertex whose faces all have zero area gets ``_FALLBACK_NORMAL``.
    """
    weights = np.empty(len(face))  # one buffer for the three columns
    sums = [
        np.bincount(corner_vertex, weights=np.take(area[k], face, out=weights), minlength=n)
        for k in range(3)
    ]
    norm = np.sqrt(sums[0] * sums[0] + sums[1] * sums[1] + sums[2] * sums[2])
    normals = np.empty((n, 3))
    for k in range(3):
        fallback = np.full(n, _FALLBACK_NORMAL[k])
        normals[:, k] = np.divide(sums[k], norm, out=fallback, where=norm > 0)
    return normals


#: Largest vertex valence whose fan `_fan_roots` checks by walking it.
_WALK_VALENCE = 8


def _fan_roots(
    corners: np.ndarray, nxt: np.ndarray, h: np.ndarray, t: np.ndarray, num_vertices: int
) -> np.ndarray:
    """Root corner of the fan of each corner, fans being joined across smooth edges.

    Half-edge ``c`` runs v -> w; when it is joined to its twin ``u`` (w -> v), the
    corner ``next(u)`` at v follows ``c`` in its fan, so the fans are the disjoint
    paths and cycles of `grouping.successor_roots`, and so are the roots. Most
    vertices have every corner joined and a single closed fan, rooted at its
    smallest corner: walking the fan from any corner of the vertex finds that
    corner and checks the fan is single (it returns to its start only after
    visiting every corner of the vertex). Only the corners of the other vertices
    go through pointer doubling.

    Parameters
    ----------
    corners : (C,) int64
    nxt : (C,) int64 next corner of the same face
    h, t : (m,) int64 the twin half-edges of each smooth edge
    num_vertices : int

    Returns
    -------
    (C,) int64 root corner of each corner's fan (as `grouping.successor_roots`).
    """
    num = len(corners)
    succ = np.arange(num, dtype=np.int64)
    start = np.zeros(num_vertices, dtype=np.int64)
    start[corners] = succ  # any corner of each vertex
    linked = np.zeros(num, dtype=bool)
    linked[h] = linked[t] = True
    succ[h] = nxt[t]
    succ[t] = nxt[h]
    valence = np.bincount(corners, minlength=num_vertices)
    general = valence > _WALK_VALENCE
    general[corners[~linked]] = True  # an open fan
    walked = np.flatnonzero(~general & (valence > 0))
    first = start[walked]
    need = valence[walked]
    at, low, single = first, first, np.ones(len(walked), dtype=bool)
    for step in range(1, int(need.max()) if len(walked) else 0):
        at = succ[at]
        low = np.minimum(low, at)
        single &= (at != first) | (need <= step)
    general[walked[~single]] = True
    start[walked] = low
    roots = start[corners]
    sub = np.flatnonzero(general[corners])  # whole vertices, closed under succ
    if len(sub):
        local = np.empty(num, dtype=np.int64)
        local[sub] = np.arange(len(sub), dtype=np.int64)
        longest = int(valence[general].max())
        roots[sub] = sub[grouping.successor_roots(local[succ[sub]], longest)]
    return roots


def _part_triangles(
    corner_vertex: np.ndarray, offsets: np.ndarray, face_order: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Fan triangles of the faces taken in ``face_order``.

    Returns
    -------
    triangles : (T, 3) int64 output vertices (``corner_vertex`` of the corners)
    triangle_face : (T,) int64 source face of each triangle
    """
    sizes = np.diff(offsets)
    if len(sizes) and np.all(sizes == sizes[0]):  # one face size: a (F, k) grid of corners
        k = int(sizes[0])
        grid = np.take(corner_vertex.reshape(-1, k), face_order, axis=0)
        fan = np.arange(1, k - 1)
        slots = np.stack([np.zeros_like(fan), fan, fan + 1], axis=1).ravel()  # (3 (k - 2),)
        return np.take(grid, slots, axis=1).reshape(-1, 3), np.repeat(face_order, k - 2)
    sizes = sizes[face_order]
    slots, tri_rank = fan_triangles(grouping.sizes_to_offsets(sizes))
    shift = offsets[face_order] - (np.cumsum(sizes) - sizes)  # (F,) slot -> corner
    return corner_vertex[slots + shift[tri_rank, None]], face_order[tri_rank]
