"""Building steps the recipes share: grid blocks, runs of extrusion rings, placing.

`breakpoints` and `snapped_ratios` lay out a grid block with one cell under
each leg or wall (table, chair, Luggage); `slab` and `grow_legs` make the
table's and chair's top on four legs; `extrude_segment` grows a run of rings
(every limb, leg and back); `ring_faces` is what one ring adds, which the face
estimates count; `smooth` and `stand` finish a model on the ground.

`patch_of` and `graft` grow a part apart from a large model: the part's
footprint is copied out as a small model of its own, the part grows on it (each
step costs the patch's size, not the whole model's), and `graft` puts every
grown patch back in place of its footprint, welded along the footprint's
boundary. A recipe with many parts (the Luggage's legs) is then linear in its
parts, not quadratic.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence

import numpy as np
from scipy.spatial import cKDTree

from .. import grouping
from ..model import Model
from ..selection import Selection

MIN_CELL = 1e-4  # metres: cuts closer than this merge, so no sliver cells appear
FOOTPRINT_Y = (0.0, 0.01)  # the seed's bottom slab: legs grow from a block's bottom 1 %


def breakpoints(*cuts: float) -> np.ndarray:
    """Sorted breakpoints (n,) from cut positions; cuts within `MIN_CELL` of the
    previous kept one are dropped (the last cut, the far end, is always kept)."""
    values = np.sort(np.asarray(cuts, dtype=np.float64))
    kept = [values[-1]]
    for v in values[-2::-1]:  # a handful of cuts, from the far end down
        if kept[-1] - v >= MIN_CELL:
            kept.append(v)
    if kept[-1] != values[0]:
        kept[-1] = values[0]  # keep the near end exactly
    return np.array(kept[::-1])


def snapped_ratios(cuts: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    """Ratios of the breakpoints nearest to ``lo`` and ``hi`` along ``cuts`` (n,)."""
    extent = cuts[-1] - cuts[0]
    nearest = [cuts[np.argmin(np.abs(cuts - v))] for v in (lo, hi)]
    return ((nearest[0] - cuts[0]) / extent, (nearest[1] - cuts[0]) / extent)


def leg_cuts(extent: float, inset: float, thickness: float) -> list[float]:
    """Cut positions along one axis for legs ``inset`` from both ends."""
    return [0.0, inset, inset + thickness, extent - inset - thickness, extent - inset, extent]


def block_faces(nx: int, ny: int, nz: int) -> int:
    """Faces of a closed grid block of ``nx × ny × nz`` cells, ``2 (nx ny + ny nz + nz nx)``."""
    return 2 * (nx * ny + ny * nz + nz * nx)


def steps_for(length: float, step: float | None, minimum: int) -> int:
    """Extrusion steps for a segment: about ``length / step``, at least ``minimum``."""
    if step is None:
        return minimum
    return max(minimum, math.ceil(length / step - 1e-9))


def extrude_segment(
    model: Model, region: Selection, vector: Sequence[float], steps: int, name: str | None = None
) -> Selection:
    """Extrude ``region`` by ``vector`` in ``steps`` equal steps (one ring of side quads each).

    With ``name``, the first step's new faces form that named selection; the later
    steps inherit it through the labels. Returns the caps of the last step.
    """
    v = np.asarray(vector, dtype=np.float64) / steps
    caps = model.extrude(region, v, label=name)
    for _ in range(steps - 1):
        caps = model.extrude(caps, v)
    return caps


def ring_faces(region: Selection) -> int:
    """Faces one extrusion ring of ``region`` adds: its region-boundary half-edges."""
    topo = region.model.topology
    inside = region.face_mask()
    rc = np.flatnonzero(inside[topo.face_of_corner])
    twin = topo.twin[rc]
    return int(np.count_nonzero((twin < 0) | ~inside[topo.face_of_corner[twin]]))


def slab(
    length: float,
    width: float,
    thickness: float,
    top_height: float,
    leg_thickness: float,
    leg_inset: float,
    *,
    name: str,
    extra_z_cuts: tuple[float, ...] = (),
) -> tuple[Model, Selection, list[Selection]]:
    """A slab (x: length, z: width) whose top is at ``top_height``, and its leg footprints.

    Returns the model, the named slab selection and the four footprints on its
    bottom (front-left first), each one cell of the grid, all taken before any leg
    grows (legs join the slab's bounding box).
    """
    xs = breakpoints(*leg_cuts(length, leg_inset, leg_thickness))
    zs = breakpoints(*leg_cuts(width, leg_inset, leg_thickness), *extra_z_cuts)
    model = Model.block(xs - length / 2, [top_height - thickness, top_height], zs - width / 2)
    top = model.select(name=name)
    reach = leg_inset + leg_thickness
    near_x, near_z = snapped_ratios(xs, leg_inset, reach), snapped_ratios(zs, leg_inset, reach)
    far_x = snapped_ratios(xs, length - reach, length - leg_inset)
    far_z = snapped_ratios(zs, width - reach, width - leg_inset)
    corners = [(far_x, far_z), (near_x, far_z), (far_x, near_z), (near_x, near_z)]
    return model, top, [top.select(x=x, y=FOOTPRINT_Y, z=z) for x, z in corners]


def grow_legs(model: Model, feet: Sequence[Selection], length: float, segments: int) -> None:
    """Legs ``leg_1`` … grown down by ``length`` from ``feet`` in ``segments`` rings each."""
    for i, foot in enumerate(feet, start=1):
        extrude_segment(model, foot, (0.0, -length, 0.0), segments, f"leg_{i}")


def smooth(model: Model, levels: int, smoothness: float = 1.0) -> None:
    """``levels`` uniform √2 steps over the whole model (none for 0)."""
    if levels:
        model.subdivide(smoothness=smoothness, levels=levels)


def stand(model: Model, *, centre_z: bool = False) -> None:
    """Translate ``model`` onto y = 0, centred on x = 0 (and on z = 0 with ``centre_z``)."""
    lo, hi = model.vertices.min(axis=0), model.vertices.max(axis=0)
    dz = -(lo[2] + hi[2]) / 2 if centre_z else 0.0
    model.translate((-(lo[0] + hi[0]) / 2, -lo[1], dz))


CONTEXT = "graft_context"  # the faces around a patch's footprint, dropped by `graft`
GrowPart = Callable[[Model, Selection, str], object]  # grows a part: (patch, root, prefix)


def patch_of(model: Model, region: Selection) -> tuple[Model, Selection, np.ndarray]:
    """The faces of ``region``, with the faces around it, as a model of their own.

    The faces sharing a vertex with ``region`` come along as context (a part's root
    ring is where it meets its parent's faces), named `CONTEXT`; `graft` drops them.

    Returns the patch, ``region`` as a selection of the patch, and ``used`` (k,) int:
    the model's index of each patch vertex (``model.vertices[used] == patch.vertices``).
    """
    inside = region.face_mask()
    near = np.zeros(model.num_vertices, dtype=bool)
    near[model.corners[np.repeat(inside, model.face_sizes)]] = True
    touching = np.logical_or.reduceat(near[model.corners], model.offsets[:-1])
    corner_index, offsets = grouping.select_segments(model.offsets, touching)
    used, inverse = np.unique(model.corners[corner_index], return_inverse=True)
    patch = Model(model.vertices[used], inverse.astype(np.int64), offsets)
    patch.root.where(~inside[touching], CONTEXT)
    return patch, patch.root.where(inside[touching]), used


def _named_masks(model: Model, keep: np.ndarray) -> list[tuple[str, str | None, np.ndarray]]:
    """(name, nearest named parent, mask over the ``keep`` faces) of every named
    selection but `CONTEXT`, in creation order."""
    found = []
    for name, selection in model.selections.items():
        if name != CONTEXT:
            parent = model.named_parent(selection)
            mask = selection.face_mask()[keep]
            found.append((name, None if parent is None else parent.name, mask))
    return found


def graft(model: Model, grafts: Sequence[tuple[Selection, Model, np.ndarray]]) -> Model:
    """``model`` with each region's faces replaced by its grown patch, as a new model.

    Each graft is ``(region, patch, used)`` with ``patch, _, used = patch_of(model,
    region)``, grown since from the patch's region. The growth must keep the
    patch's first ``len(used)`` vertices (the tools append new vertices; ValueError
    if what grew meets the context elsewhere): they are welded to the model's, and
    take the patch's positions (those of its grown faces: a context vertex keeps the
    model's, or another patch's). The patch's `CONTEXT` faces are dropped. A patch's
    top-level named selections hang under the region's nearest named selection, and
    every named selection holding the whole region holds the part too (as faces
    grown there inherit the region's labels). Unused vertices are dropped.
    """
    removed = np.zeros(model.num_faces, dtype=bool)
    vertices = [model.vertices.copy()]
    corners = []
    sizes = []
    total = model.num_vertices
    keeps = []
    for region, patch, used in grafts:
        removed |= region.face_mask()
        keep = ~patch.selection(CONTEXT).face_mask()
        keeps.append(keep)
        context = patch.corners[np.repeat(~keep, patch.face_sizes)]
        if context.size and context.max() >= len(used):
            raise ValueError("graft: the grown part meets its context at new vertices")
        index = np.concatenate([used, total + np.arange(patch.num_vertices - len(used))])
        # only the vertices of what grew: a context vertex may be another patch's, moved
        # there (a footprint's inside, carried to a limb's tip, is in a neighbour's context)
        grown = patch.corners[np.repeat(keep, patch.face_sizes)]
        own = np.zeros(len(used), dtype=bool)
        own[grown[grown < len(used)]] = True
        vertices[0][used[own]] = patch.vertices[: len(used)][own]
        vertices.append(patch.vertices[len(used) :])
        part_index, part_offsets = grouping.select_segments(patch.offsets, keep)
        corners.append(index[patch.corners[part_index]])
        sizes.append(np.diff(part_offsets))
        total += patch.num_vertices - len(used)
    kept_index, kept_offsets = grouping.select_segments(model.offsets, ~removed)
    corners = [model.corners[kept_index], *corners]
    sizes = [np.diff(kept_offsets), *sizes]
    used_vertices, flat = np.unique(np.concatenate(corners), return_inverse=True)
    merged = Model(
        np.concatenate(vertices)[used_vertices],
        flat.astype(np.int64),
        grouping.sizes_to_offsets(np.concatenate(sizes)),
    )
    _carry_names(model, merged, ~removed, grafts, keeps)
    return merged


def grow_parts(
    model: Model, parts: Sequence[tuple[str, Selection, bool]], grow: GrowPart
) -> list[tuple[Selection, Model, np.ndarray]]:
    """Grafts of one part built once and placed on every footprint of ``parts``.

    ``parts`` is ``(prefix, footprint, mirrored)`` of each place. The first part grows
    on its footprint's patch (`patch_of`) by ``grow(patch, root, prefix)``, and every
    name it makes starts with its prefix. Each other part is its copy (`copy_graft`)
    carried by a translation from footprint to footprint, after the mirror x -> -x
    if ``mirrored``: a figure's right leg is its left leg's mirror image, the
    Luggage's legs are one leg's translates. Where that does not carry the first
    footprint onto the part's own, the part grows there the same way instead.
    """
    (first, footprint, flip), *others = parts
    patch, root, used = patch_of(model, footprint)
    grow(patch, root, first)
    grafts = [(footprint, patch, used)]
    centre = np.mean(footprint.bounding_box(), axis=0)
    for prefix, region, mirrored in others:
        matrix = np.eye(4)
        matrix[0, 0] = -1.0 if mirrored != flip else 1.0
        matrix[:3, 3] = np.mean(region.bounding_box(), axis=0) - matrix[:3, :3] @ centre
        copy = copy_graft(model, grafts[0], region, matrix, (first, prefix))
        if copy is None:
            patch, root, used = patch_of(model, region)
            grow(patch, root, prefix)
            copy = (region, patch, used)
        grafts.append(copy)
    return grafts


def copy_graft(
    model: Model,
    grown: tuple[Selection, Model, np.ndarray],
    region: Selection,
    matrix: np.ndarray,
    rename: tuple[str, str],
) -> tuple[Selection, Model, np.ndarray] | None:
    """The graft ``grown = (footprint, patch, used)`` carried by ``matrix`` (4, 4) affine,
    det ±1 (a mirror image reverses the faces) onto ``region``, or None if ``matrix``
    does not carry the footprint's vertices onto ``region``'s.

    Only the grown faces come along (the copy's `CONTEXT` is empty). ``rename`` is
    ``(old, new)``: every name in ``patch`` but `CONTEXT` starts with ``old``, which
    becomes ``new``.
    """
    _, patch, used = grown
    keep = ~patch.selection(CONTEXT).face_mask()
    corner_index, offsets = grouping.select_segments(patch.offsets, keep)
    corners = patch.corners[corner_index]
    roots = np.unique(corners[corners < len(used)])  # the footprint's vertices, (r,)
    linear, shift = matrix[:3, :3], matrix[:3, 3]
    target = region.vertex_indices()
    images = model.vertices[used[roots]] @ linear.T + shift
    distance, nearest = cKDTree(model.vertices[target]).query(images)
    tol = 1e-9 * max(1.0, float(np.linalg.norm(model.diagonal)))
    if len(roots) != len(target) or distance.max() > tol or len(np.unique(nearest)) < len(target):
        return None
    index = np.full(patch.num_vertices, -1, dtype=np.int64)
    index[roots] = np.arange(len(roots))
    index[len(used) :] = len(roots) + np.arange(patch.num_vertices - len(used))
    vertices = np.concatenate([patch.vertices[roots], patch.vertices[len(used) :]])
    corners = index[corners]
    if np.linalg.det(linear) < 0:
        corners = corners[grouping.reversed_segments(offsets)]
    image = Model(vertices @ linear.T + shift, corners, offsets)
    image.root.where(np.zeros(image.num_faces, dtype=bool), CONTEXT)
    old, new = rename
    for name, parent, mask in _named_masks(patch, keep):
        if not name.startswith(old):
            raise ValueError(f"rename: {name!r} does not start with {old!r}")
        home = image.root if parent is None else image.selection(new + parent[len(old) :])
        home.where(mask, new + name[len(old) :])
    return region, image, target[nearest]


def _carry_names(
    model: Model,
    merged: Model,
    kept: np.ndarray,
    grafts: Sequence[tuple[Selection, Model, np.ndarray]],
    keeps: Sequence[np.ndarray],
) -> None:
    """The named selections of ``model`` (kept faces, plus the parts grown in them)
    and of each patch, recreated on ``merged`` in creation order."""
    starts = np.cumsum([int(kept.sum()), *(int(keep.sum()) for keep in keeps)])
    spans = list(itertools.pairwise(starts))

    def make(name: str, parent: str | None, mask: np.ndarray) -> None:
        (merged.root if parent is None else merged.selection(parent)).where(mask, name)

    for name, parent, mask in _named_masks(model, np.ones(model.num_faces, dtype=bool)):
        full = np.zeros(merged.num_faces, dtype=bool)
        full[: starts[0]] = mask[kept]
        for (region, _, _), (lo, hi) in zip(grafts, spans, strict=True):
            full[lo:hi] = bool(np.all(mask[region.face_mask()]))
        make(name, parent, full)
    for (region, patch, _), keep, (lo, hi) in zip(grafts, keeps, spans, strict=True):
        home = model.named_parent(region) if region.name is None else region
        for name, parent, mask in _named_masks(patch, keep):
            full = np.zeros(merged.num_faces, dtype=bool)
            full[lo:hi] = mask
            make(name, parent if parent is not None else getattr(home, "name", None), full)
