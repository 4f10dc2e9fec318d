"""Properties every recipe output must have, shared by the recipe test modules."""

import numpy as np
import pytest
import trimesh

from modellib import Model


def check_solid(model: Model) -> None:
    """The properties every recipe output must have: a closed, oriented, manifold
    surface standing on y = 0."""
    assert model.num_faces > 0
    assert np.all(np.isfinite(model.vertices))
    assert model.is_closed(), "not watertight"
    assert model.is_manifold(), "not manifold"
    assert model.is_consistently_oriented(), "inconsistent orientation"
    assert model.euler_characteristic() == 2 * model.num_components()
    assert model.signed_volume() > 0, "faces point inward"
    assert model.vertices[:, 1].min() == pytest.approx(0.0, abs=1e-9), "not standing on y = 0"


def check_no_self_intersection(model: Model) -> None:
    """No two faces meet beyond their shared edges and vertices, and no two distinct
    vertices share a position, so the surface bounds a solid and stays manifold when
    welded by position (as trimesh, Blender and STL readers weld it)."""
    pairs = model.self_intersections()
    assert len(pairs) == 0, f"{len(pairs)} intersecting face pairs, first {pairs[:3].tolist()}"
    groups = model.coincident_vertices()
    assert len(groups) == 0, f"{len(groups)} groups of distinct vertices at one position"
    triangles, _ = model.triangles()
    welded = trimesh.Trimesh(model.vertices, triangles, process=True)  # merged by position
    assert welded.is_watertight and welded.is_winding_consistent, "not manifold once welded"


def check_parts(model: Model) -> None:
    """Named parts are non-empty and nested: child ⊆ parent."""
    assert model.selections, "a recipe names its parts"
    for name, sel in model.selections.items():
        mask = sel.face_mask()
        assert mask.any(), f"part {name} is empty"
        parent = model.named_parent(sel)
        if parent is not None:
            assert not np.any(mask & ~parent.face_mask()), f"{name} ⊄ {parent.name}"
