"""The format table, `export`, and the OBJ / STL / PLY writers (read back by trimesh)."""

from __future__ import annotations

import io

import numpy as np
import pytest
import trimesh

from modellib import recipes
from modellib.errors import ExportError
from modellib.export import FORMATS, PLAIN_FORMATS, Format, assign_parts, export, rigged, to_glb

EXPECTED = {
    "glb": ("model/gltf-binary", ".glb"),
    "gltf": ("model/gltf+json", ".gltf"),
    "obj": ("model/obj", ".obj"),
    "stl": ("model/stl", ".stl"),
    "ply": ("application/ply", ".ply"),
    "usdz": ("model/vnd.usdz+zip", ".usdz"),
    "glb_rig": ("model/gltf-binary", ".rig.glb"),
    "gltf_rig": ("model/gltf+json", ".rig.gltf"),
    "glb_walk": ("model/gltf-binary", ".walk.glb"),
    "gltf_walk": ("model/gltf+json", ".walk.gltf"),
}


def test_table_names_media_types_and_extensions():
    assert {n: (f.media_type, f.extension) for n, f in FORMATS.items()} == EXPECTED
    assert all(f.name == n for n, f in FORMATS.items())


@pytest.mark.parametrize("name", list(FORMATS))
def test_export_dispatches_by_name_and_by_format(figure, name):
    meta = {"recipe": "figure", "recipe_version": 1, "params": {"a": 1}, "key": "k"}
    by_name = export(figure, name, metadata=meta)
    assert by_name == FORMATS[name].writer(figure, metadata=meta)
    assert export(figure, FORMATS[name], metadata=meta) == by_name
    assert export(figure, name, metadata=meta) == by_name  # deterministic
    assert len(by_name) > 0


def test_rigged_forms_of_the_gltf_formats():
    assert rigged("glb") is FORMATS["glb_rig"] and rigged("gltf") is FORMATS["gltf_rig"]
    assert rigged(FORMATS["glb_rig"]) is FORMATS["glb_rig"]
    assert rigged("glb", "walk") is FORMATS["glb_walk"] is rigged("glb_rig", "walk")
    with pytest.raises(ExportError, match="animation: unknown 'dance'"):
        rigged("glb", "dance")
    assert set(PLAIN_FORMATS) == {n for n, f in FORMATS.items() if f.rig_of is None}
    for plain in ("obj", "stl", "ply", "usdz"):
        with pytest.raises(ExportError, match=r"rig: the \w+ format has no skin"):
            rigged(plain)


def test_glb_writer_is_to_glb(figure):
    assert FORMATS["glb"].writer is to_glb
    assert isinstance(FORMATS["glb"], Format)


@pytest.mark.parametrize("bad", ["fbx", "", None, "GLB"])
def test_unknown_format(figure, bad):
    with pytest.raises(ExportError, match="format"):
        export(figure, bad)


def test_obj_keeps_part_names_as_groups(figure):
    text = export(figure, "obj", metadata={"recipe": "figure"}).decode()
    parts = assign_parts(figure, "figure")
    meshed = [n for p, n in enumerate(parts.names) if parts.face_counts[p]]
    assert [line[2:] for line in text.splitlines() if line.startswith("g ")] == meshed
    assert [line[2:] for line in text.splitlines() if line.startswith("o ")] == meshed
    assert text.startswith("# procmod ") and '"recipe":"figure"' in text.splitlines()[0]
    scene = trimesh.load(
        io.BytesIO(text.encode()), file_type="obj", split_groups=True, group_material=False
    )
    counts = {name: len(g.faces) for name, g in scene.geometry.items()}
    tri_counts = np.bincount(
        parts.face_part, weights=figure.face_sizes - 2, minlength=parts.num_parts
    )
    assert counts == {n: int(tri_counts[parts.names.index(n)]) for n in meshed}
    union = trimesh.util.concatenate(list(scene.geometry.values()))
    union.merge_vertices(merge_tex=True, merge_norm=True)
    assert union.is_watertight
    assert union.volume == pytest.approx(figure.signed_volume(), rel=1e-6)


@pytest.mark.parametrize("name", ["stl", "ply"])
def test_stl_and_ply_are_the_closed_model(figure, name):
    mesh = trimesh.load(io.BytesIO(export(figure, name)), file_type=name)
    assert len(mesh.faces) == len(figure.triangles()[0])
    if name == "ply":  # shared vertices: closed as written
        assert len(mesh.vertices) == figure.num_vertices
    else:
        mesh.merge_vertices()
    assert mesh.is_watertight
    assert mesh.volume == pytest.approx(figure.signed_volume(), rel=1e-6)


def test_writers_check_metadata(figure):
    for name in FORMATS:
        with pytest.raises(ExportError, match="metadata"):
            export(figure, name, metadata={"bad": float("inf")})


@pytest.mark.parametrize("name", recipes.names())
def test_every_recipe_exports_in_every_format(name):
    model = recipes.build(name)
    for fmt in FORMATS:
        assert export(model, fmt, metadata={"recipe": name})
