"""Self-intersection check at 10k, 100k and 1M faces, and the recipes' counts (issue 13).

The timed mesh is a closed cube sphere: a box grid of quads pushed onto the
unit sphere, so every quad is curved (non-planar) and the check has to certify
a fan at every vertex; a flat box grid of the same size is timed too. Each time
is `modellib.ops.intersect.self_intersections` on plain arrays, topology built
inside the call (the `Model` method reuses its cached topology and is faster).

The peer, when ``pymeshlab`` is importable, is MeshLab's
``compute_selection_by_self_intersections_per_face`` (vcglib's
``Clean::SelfIntersections``) on the same mesh fan-triangulated, timed in the
same interleaved run; the mesh is loaded into its ``MeshSet`` outside the timing.
pymeshlab is GPL and is not a dependency: ``pip install pymeshlab`` to add the
peer and the second opinion on the recipes.

The recipe rows count, at each recipe's defaults, the faces involved in an
intersection by our check (figure) and by pymeshlab (peer figure, its selected
triangles mapped back to their faces). The tools differ on purpose in three
ways: MeshLab never reports two triangles that share an edge (a fold flat onto
itself), tests a shared-vertex pair on a segment halfway to the shared vertex,
and has no contact tolerance; the row name gives the triangle-level agreement.
"""

from __future__ import annotations

import numpy as np

from modellib import Model, grouping, recipes
from modellib import build as build_recipe
from modellib.ops import intersect
from modellib.topology import fan_triangles

from .timing import measure_interleaved, print_rows, row

TARGET_SECONDS = 0.2  # at about 100k faces


def cube_sphere(faces: int) -> Model:
    """A closed quad sphere of about ``faces`` curved faces (6 n^2)."""
    n = max(1, round((faces / 6) ** 0.5))
    box = Model.box(size=(2.0, 2.0, 2.0), cells=(n, n, n))
    v = box.vertices / np.linalg.norm(box.vertices, axis=1, keepdims=True)
    return Model(v, box.corners.copy(), box.offsets.copy())


def flat_box(faces: int) -> Model:
    n = max(1, round((faces / 6) ** 0.5))
    return Model.box(cells=(n, n, n))


def _meshlab(model: Model):
    """A pymeshlab MeshSet holding ``model`` fan-triangulated, or None without pymeshlab."""
    try:
        import pymeshlab
    except ImportError:
        return None
    tri, _ = model.triangles()
    meshes = pymeshlab.MeshSet()
    meshes.add_mesh(pymeshlab.Mesh(vertex_matrix=model.vertices, face_matrix=tri))
    return meshes


def _meshlab_selected(meshes) -> np.ndarray:
    """(T,) bool the triangles MeshLab finds in a self-intersection."""
    meshes.compute_selection_by_self_intersections_per_face()
    return meshes.current_mesh().face_selection_array().astype(bool)


def _timing_rows(name: str, model: Model, runs: int) -> list[dict]:
    v, c, o = model.vertices, model.corners, model.offsets
    cases = [(lambda: intersect.self_intersections(v, c, o), None)]
    meshes = _meshlab(model)
    if meshes is not None:
        cases.append((lambda: _meshlab_selected(meshes), None))
    near_target = 50_000 <= model.num_faces <= 200_000
    if near_target:  # the Model method, its topology already cached
        _ = model.topology.edge_corners
        cases.append((model.self_intersections, None))
    timings = measure_interleaved(cases, runs=runs)
    found = len(intersect.self_intersections(v, c, o))
    size = f"{model.num_faces / 1e3:.0f}k faces"
    rows = [
        row(
            f"self_intersections, {name}, {size} ({found} pairs)",
            timings[0].median,
            "s",
            spread=timings[0].spread,
            peer="pymeshlab self-intersecting faces" if meshes is not None else "pymeshlab absent",
            peer_figure=timings[1].median if meshes is not None else None,
            target=f"<= {TARGET_SECONDS} s at 100k" if near_target else "",
            met=timings[0].median <= TARGET_SECONDS if near_target else None,
        )
    ]
    if near_target:
        rows.append(
            row(
                f"Model.self_intersections, topology cached, {name}, {size}",
                timings[-1].median,
                "s",
                spread=timings[-1].spread,
            )
        )
    return rows


def _triangles_involved(model: Model, pairs: np.ndarray) -> np.ndarray:
    """(T,) bool the fan triangles in some intersecting triangle pair of ``pairs``."""
    tri, _ = fan_triangles(model.offsets)
    tri_vertex = model.corners[tri]
    tri_start = grouping.sizes_to_offsets(model.face_sizes - 2)
    _, ta, tb = intersect._triangle_pairs(tri_start, pairs[:, 0], pairs[:, 1])
    eps = intersect.length_tolerance(model.vertices, model.corners, intersect.DEFAULT_TOL)
    meet = intersect._triangles_intersect(model.vertices, tri_vertex, ta, tb, eps)
    out = np.zeros(len(tri), dtype=bool)
    out[ta[meet]] = out[tb[meet]] = True
    return out


def _recipe_rows() -> list[dict]:
    rows = []
    for name in recipes.names():
        try:
            model = build_recipe(name)
        except Exception as exc:  # a recipe being reworked must not stop the report
            rows.append(row(f"recipe {name}: build failed ({type(exc).__name__})", 0, ""))
            continue
        pairs = model.self_intersections()
        ours = _triangles_involved(model, pairs)
        groups = model.coincident_vertices()
        label = (
            f"recipe {name} ({model.num_faces} faces): faces in an intersection; "
            f"{len(pairs)} face pairs, {int(ours.sum())} triangles, "
            f"{len(groups)} coincident-vertex groups"
        )
        meshes = _meshlab(model)
        if meshes is None:
            rows.append(row(label, len(np.unique(pairs)), "faces", peer="pymeshlab absent"))
            continue
        theirs = _meshlab_selected(meshes)
        _, tri_face = fan_triangles(model.offsets)
        label += (
            f"; pymeshlab {int(theirs.sum())} triangles, both {int((ours & theirs).sum())}, "
            f"ours only {int((ours & ~theirs).sum())}, theirs only {int((theirs & ~ours).sum())}"
        )
        rows.append(
            row(
                label,
                len(np.unique(pairs)),
                "faces",
                peer="pymeshlab faces",
                peer_figure=float(len(np.unique(tri_face[theirs]))),
            )
        )
    return rows


def run(quick: bool = False) -> list[dict]:
    sizes = (10_000, 100_000) if quick else (10_000, 100_000, 1_000_000)
    rows = []
    for size in sizes:
        runs = {10_000: 15, 100_000: 7}.get(size, 3)
        rows += _timing_rows("cube sphere", cube_sphere(size), runs)
    rows += _timing_rows("flat box grid", flat_box(100_000), 7)
    return rows + _recipe_rows()


if __name__ == "__main__":
    print_rows(run())
