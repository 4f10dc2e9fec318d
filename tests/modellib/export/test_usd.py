"""USDZ export as a USD reader sees it: prims, geometry equal to the glTF's, stage metadata,
materials, reproducible bytes, and USD's own validators."""

from __future__ import annotations

import io
import json
import zipfile
from pathlib import Path

import numpy as np
import pygltflib as gl
import pytest
from pxr import Tf, Usd, UsdGeom, UsdShade

from modellib import Model, recipes
from modellib.export import FORMATS, export, to_glb, to_usdz
from modellib.export.parts import part_material
from modellib.export.usd import CUSTOM_KEY, MESH_NAME, unique_names, usdz_problems

NAMES = recipes.names()
_DTYPES = {
    gl.UNSIGNED_BYTE: np.uint8,
    gl.UNSIGNED_SHORT: np.uint16,
    gl.UNSIGNED_INT: np.uint32,
    gl.FLOAT: np.float32,
}


def metadata(name: str) -> dict:
    return {"recipe": name, "params": {"note": "test"}}


@pytest.fixture(scope="module")
def built(tmp_path_factory) -> dict[str, tuple[Model, bytes, Path]]:
    """Each recipe at its defaults: ``(model, usdz bytes, path of the written package)``."""
    folder = tmp_path_factory.mktemp("usdz")
    out = {}
    for name in NAMES:
        model = recipes.build(name)
        data = to_usdz(model, metadata=metadata(name))
        path = folder / f"{name}.usdz"
        path.write_bytes(data)
        out[name] = (model, data, path)
    return out


def open_stage(path: Path) -> Usd.Stage:
    stage = Usd.Stage.Open(str(path))
    assert stage, path
    return stage


def part_prims(stage: Usd.Stage) -> list[Usd.Prim]:
    """The Xform prims that stand for parts (they carry procmod customData), in tree order."""
    return [
        p for p in stage.Traverse() if p.IsA(UsdGeom.Xform) and p.GetCustomDataByKey(CUSTOM_KEY)
    ]


def part_tree(prim: Usd.Prim) -> dict[str, dict]:
    """``{original part name: subtree}`` below ``prim``, read from the part prims' customData."""
    return {
        child.GetCustomDataByKey(CUSTOM_KEY)["name"]: part_tree(child)
        for child in prim.GetChildren()
        if child.IsA(UsdGeom.Xform) and child.GetCustomDataByKey(CUSTOM_KEY)
    }


def glb_parts(model: Model, name: str) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``{node name: (positions, normals, triangles)}`` of the GLB of the same model."""
    gltf = gl.GLTF2.load_from_bytes(to_glb(model, metadata=metadata(name)))
    blob = gltf.binary_blob()

    def read(index: int) -> np.ndarray:
        acc = gltf.accessors[index]
        offset = gltf.bufferViews[acc.bufferView].byteOffset + (acc.byteOffset or 0)
        count = acc.count * (3 if acc.type == gl.VEC3 else 1)
        return np.frombuffer(blob, _DTYPES[acc.componentType], count, offset).reshape(-1, 3)

    out = {}
    for node in gltf.nodes:
        if node.mesh is not None:
            prim = gltf.meshes[node.mesh].primitives[0]
            out[node.name] = (
                read(prim.attributes.POSITION),
                read(prim.attributes.NORMAL),
                read(prim.indices),
            )
    return out


def usd_parts(stage: Usd.Stage) -> dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """``{part name: (points, normals, triangles)}`` of the part prims that have a mesh."""
    out = {}
    for prim in part_prims(stage):
        mesh = UsdGeom.Mesh(prim.GetChild(MESH_NAME))
        if not mesh:
            continue
        counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get())
        assert np.all(counts == 3)
        normals = UsdGeom.PrimvarsAPI(mesh).GetPrimvar("normals")
        assert normals.GetInterpolation() == UsdGeom.Tokens.vertex
        out[prim.GetCustomDataByKey(CUSTOM_KEY)["name"]] = (
            np.asarray(mesh.GetPointsAttr().Get()),
            np.asarray(normals.Get()),
            np.asarray(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, 3),
        )
    return out


@pytest.mark.parametrize("name", NAMES)
def test_prims_follow_the_part_tree(built, name):
    model, _, path = built[name]
    stage = open_stage(path)
    root = stage.GetDefaultPrim()
    assert root.IsA(UsdGeom.Xform) and root.GetPath().pathString == f"/{name}"
    assert {name: part_tree(root)} == {name: model.hierarchy()}
    prims = part_prims(stage)
    assert len(prims) == 1 + len(model.selections)  # one prim per named part, and the root
    for prim in prims[1:]:  # recipe part names are valid identifiers, kept as they are
        assert prim.GetName() == prim.GetCustomDataByKey(CUSTOM_KEY)["name"]
    assert sum(p.GetCustomDataByKey(CUSTOM_KEY)["faces"] for p in prims) == model.num_faces


@pytest.mark.parametrize("name", NAMES)
def test_geometry_is_the_gltfs(built, name):
    """Same parts, and in each the same float32 positions, normals and triangles."""
    model, _, path = built[name]
    ours, theirs = usd_parts(open_stage(path)), glb_parts(model, name)
    assert ours.keys() == theirs.keys()
    for part, (points, normals, triangles) in ours.items():
        gltf_points, gltf_normals, gltf_triangles = theirs[part]
        np.testing.assert_array_equal(points, gltf_points)
        np.testing.assert_array_equal(normals, gltf_normals)
        np.testing.assert_array_equal(triangles, gltf_triangles)
    for total, k in (("points", 0), ("triangles", 2)):
        assert sum(len(v[k]) for v in ours.values()) == sum(len(v[k]) for v in theirs.values()), (
            total
        )


@pytest.mark.parametrize("name", NAMES)
def test_stage_metadata_normals_and_extent(built, name):
    _, _, path = built[name]
    stage = open_stage(path)
    assert UsdGeom.GetStageMetersPerUnit(stage) == 1.0
    assert UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.y
    assert json.loads(stage.GetRootLayer().customLayerData[CUSTOM_KEY]) == metadata(name)
    for points, normals, triangles in usd_parts(stage).values():
        assert len(normals) == len(points) and len(triangles)
        np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, atol=1e-6)
        assert triangles.min() >= 0 and triangles.max() < len(points)
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Mesh):
            mesh = UsdGeom.Mesh(prim)
            points = np.asarray(mesh.GetPointsAttr().Get())
            extent = np.asarray(mesh.GetExtentAttr().Get())
            np.testing.assert_array_equal(extent, [points.min(axis=0), points.max(axis=0)])
            assert mesh.GetSubdivisionSchemeAttr().Get() == UsdGeom.Tokens.none


@pytest.mark.parametrize("name", NAMES)
def test_usd_validators_report_no_error(built, name):
    _, data, _ = built[name]
    problems = usdz_problems(data)
    assert [p for p in problems if p[0] == "error"] == []


def test_materials_have_the_gltf_colours(built):
    _, _, path = built["human"]
    stage = open_stage(path)
    for p, prim in enumerate(part_prims(stage)):
        mesh = prim.GetChild(MESH_NAME)
        if not mesh:
            continue
        material, _ = UsdShade.MaterialBindingAPI(mesh).ComputeBoundMaterial()
        shader = material.ComputeSurfaceSource()[0]
        assert shader.GetIdAttr().Get() == "UsdPreviewSurface"
        look = part_material(p)
        color = shader.GetInput("diffuseColor").Get()
        np.testing.assert_allclose(tuple(color), look.color, rtol=1e-6)
        assert shader.GetInput("roughness").Get() == pytest.approx(look.roughness)
        assert shader.GetInput("metallic").Get() == look.metallic


def test_package_is_one_stored_aligned_usdc_and_reproducible(built):
    model, data, _ = built["chair"]
    entries = zipfile.ZipFile(io.BytesIO(data)).infolist()
    assert [e.filename for e in entries] == ["chair.usdc"]
    assert entries[0].compress_type == zipfile.ZIP_STORED
    assert entries[0].date_time == (1980, 1, 1, 0, 0, 0)  # pinned, not the time of the build
    assert to_usdz(model, metadata=metadata("chair")) == data
    assert export(model, "usdz", metadata=metadata("chair")) == data


def test_format_table_lists_usdz():
    fmt = FORMATS["usdz"]
    assert (fmt.media_type, fmt.extension, fmt.writer) == ("model/vnd.usdz+zip", ".usdz", to_usdz)


def test_awkward_names_become_distinct_identifiers(figure, tmp_path):
    """Names with '.' and '-', and names the layout itself uses, still give one prim per part."""
    for name, sel in (("a.b", "left_leg"), ("a-b", "left_leg"), ("mesh", "torso")):
        figure.selection(sel).select(name=name)
    figure.select(y=(0, 0.01), name="materials")  # top level, beside the materials scope
    data = to_usdz(figure)
    path = tmp_path / "figure.usdz"
    path.write_bytes(data)
    stage = open_stage(path)
    assert stage.GetDefaultPrim().GetName() == "model"
    assert part_tree(stage.GetDefaultPrim()) == figure.hierarchy()
    prims = {p.GetCustomDataByKey(CUSTOM_KEY)["name"]: p for p in part_prims(stage)}
    assert len(prims) == 1 + len(figure.selections)
    prims = {name: prim.GetName() for name, prim in prims.items()}
    assert (prims["a.b"], prims["a-b"], prims["mesh"]) == ("a_b", "a_b_2", "mesh_2")
    assert prims["materials"] == "materials_2"
    assert stage.GetPrimAtPath("/model/mesh").IsA(UsdGeom.Mesh)  # the unnamed cube's faces
    assert [p for p in usdz_problems(data) if p[0] == "error"] == []


def test_unique_names():
    assert unique_names(["a.b", "a_b", "x", "mesh"], ["mesh"]) == ["a_b", "a_b_2", "x", "mesh_2"]
    assert unique_names(["leg_1"], []) == ["leg_1"] == [Tf.MakeValidIdentifier("leg_1")]


def test_validators_catch_a_broken_package(built):
    """Re-zipped without 64-byte alignment, the package rules of USD's validators object."""
    _, data, _ = built["table"]
    source = zipfile.ZipFile(io.BytesIO(data))
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w", zipfile.ZIP_STORED) as zipped:
        for entry in source.infolist():
            zipped.writestr(entry.filename, source.read(entry))
    problems = usdz_problems(out.getvalue())
    assert any(s == "error" and "UsdzPackageValidator" in m for s, m in problems), problems
    assert usdz_problems(b"not a zip")[0][0] == "error"
