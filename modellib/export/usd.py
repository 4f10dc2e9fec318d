"""USDZ export for AR viewers, written with Pixar's USD (``usd-core``), and its check.

The stage holds the part tree of `modellib.export.parts`, the same parts,
positions, normals and triangles as the glTF: the default prim is an ``Xform``
named after the root part, and every named selection is an ``Xform`` under its
nearest named ancestor's. A part with faces also has a child ``Mesh`` called
``mesh`` (points, triangles, ``primvars:normals`` with ``vertex`` interpolation,
extent, no subdivision) bound to a ``UsdPreviewSurface`` material of the same
colour as the glTF's (`part_material`), kept under the root's ``materials``
scope. The stage says ``metersPerUnit = 1`` and ``upAxis = Y``.

Prim names are USD identifiers: a selection name with ``.`` or ``-`` has them
replaced by ``_``, and a name already taken among its siblings (``mesh`` and
``materials`` are) gets a ``_2``, ``_3`` ... suffix. Each part prim keeps the
original in its ``customData["procmod"]``: ``name``, ``labels`` and ``faces``, as
the glTF node extras do; the ``metadata`` mapping is the root layer's
``customLayerData["procmod"]``, as JSON text.

`to_usdz` packages the stage with ``UsdUtils.CreateNewARKitUsdzPackage``;
`usdz_problems` runs every validator USD registers (stage metadata, shading,
geometry and the USDZ package rules) over a package.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from pxr import Gf, Kind, Sdf, Tf, Usd, UsdGeom, UsdShade, UsdUtils, UsdValidation, Vt

from ..errors import ExportError
from .parts import CREASE_ANGLE, PartMeshes, Parts, export_parts, part_material

if TYPE_CHECKING:
    from ..model import Model

#: Name of the ``Mesh`` prim under a part's ``Xform``.
MESH_NAME = "mesh"
#: Name of the ``Scope`` under the root that holds the materials.
MATERIALS_NAME = "materials"
#: Key of the procmod entries in prim ``customData`` and the layer's ``customLayerData``.
CUSTOM_KEY = "procmod"
#: Modification time given to the layer before packaging: 1980-01-01 00:00 local time,
#: the first date a zip entry can hold (USD writes the local time of the file's mtime).
_ZIP_EPOCH = time.mktime((1980, 1, 1, 0, 0, 0, 0, 1, -1))
_SEVERITY = {
    UsdValidation.ValidationErrorType.Error: "error",
    UsdValidation.ValidationErrorType.Warn: "warning",
    UsdValidation.ValidationErrorType.Info: "info",
}


def to_usdz(
    model: Model, *, metadata: Mapping[str, Any] | None = None, crease_angle: float = CREASE_ANGLE
) -> bytes:
    """The model as a USDZ package (a zip holding one binary ``.usdc`` layer).

    Parameters
    ----------
    model : Model
    metadata : JSON-serialisable mapping stored as the layer's
        ``customLayerData["procmod"]`` (JSON text), normally ``{"recipe",
        "recipe_version", "params", "key"}``; its ``recipe`` names the root prim
        (default ``"model"``)
    crease_angle : degrees; faces of a part meeting at a smaller angle share normals

    Returns
    -------
    bytes: the package, the same bytes for the same model and metadata.
    """
    extras, parts, meshes = export_parts(model, metadata, crease_angle)
    with tempfile.TemporaryDirectory(prefix="procmod-usd-") as folder:
        layer_path = str(Path(folder, f"{parts.names[0]}.usdc"))
        package_path = str(Path(folder, f"{parts.names[0]}.usdz"))
        stage = Usd.Stage.CreateNew(layer_path)
        write_stage(stage, parts, meshes, extras)
        stage.GetRootLayer().Save()
        del stage
        # the zip entry's date is the layer file's mtime: pin it for reproducible bytes
        os.utime(layer_path, (_ZIP_EPOCH, _ZIP_EPOCH))
        if not UsdUtils.CreateNewARKitUsdzPackage(Sdf.AssetPath(layer_path), package_path):
            raise ExportError("usdz: UsdUtils.CreateNewARKitUsdzPackage failed")
        return Path(package_path).read_bytes()


def write_stage(
    stage: Usd.Stage, parts: Parts, meshes: PartMeshes, extras: Mapping[str, Any] | None = None
) -> None:
    """Author the part tree of ``parts`` with the triangle meshes ``meshes`` on ``stage``.

    ``extras`` (already checked by `check_metadata`) goes to the root layer's
    ``customLayerData``. See the module docstring for the layout.
    """
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, UsdGeom.LinearUnits.meters)
    if extras is not None:
        layer = stage.GetRootLayer()
        text = json.dumps(extras, separators=(",", ":"), sort_keys=True)
        layer.customLayerData = {CUSTOM_KEY: text}
    paths = part_paths(parts)
    for p, path in enumerate(paths):
        prim = UsdGeom.Xform.Define(stage, path).GetPrim()
        prim.SetCustomDataByKey(
            CUSTOM_KEY,
            {
                "name": parts.names[p],
                "labels": Vt.StringArray(list(parts.labels[p])),
                "faces": int(parts.face_counts[p]),
            },
        )
    root = stage.GetPrimAtPath(paths[0])
    stage.SetDefaultPrim(root)
    Usd.ModelAPI(root).SetKind(Kind.Tokens.component)

    with_mesh = [int(p) for p in np.flatnonzero(np.diff(meshes.triangle_offsets))]
    scope = paths[0].AppendChild(MATERIALS_NAME)
    if with_mesh:
        UsdGeom.Scope.Define(stage, scope)
    material_names = unique_names((paths[p].name for p in with_mesh), ())
    for p, material_name in zip(with_mesh, material_names, strict=True):
        mesh = _define_mesh(stage, paths[p].AppendChild(MESH_NAME), *meshes.part(p))
        material = _define_material(stage, scope.AppendChild(material_name), p)
        UsdShade.MaterialBindingAPI.Apply(mesh.GetPrim()).Bind(material)


def part_paths(parts: Parts) -> list[Sdf.Path]:
    """The prim path of each part: ``/root``, then each part under its parent's path.

    Names come from `unique_names` among each part's siblings, which include the
    ``mesh`` prim (and, under the root, the ``materials`` scope).
    """
    paths = [Sdf.Path.absoluteRootPath.AppendChild(unique_names([parts.names[0]], ())[0])]
    paths += [Sdf.Path.emptyPath] * (parts.num_parts - 1)
    for p in range(parts.num_parts):  # parents come before their children
        children = parts.children(p)
        taken = (MESH_NAME, MATERIALS_NAME) if p == 0 else (MESH_NAME,)
        names = unique_names((parts.names[c] for c in children), taken)
        for child, name in zip(children, names, strict=True):
            paths[child] = paths[p].AppendChild(name)
    return paths


def unique_names(names: Iterable[str], taken: Iterable[str]) -> list[str]:
    """Distinct USD identifiers for ``names``, none of them in ``taken``.

    Each name goes through ``Tf.MakeValidIdentifier`` (invalid characters become
    ``_``); a result already used gets the first free suffix ``_2``, ``_3`` ...
    Valid, distinct names that are not taken come back unchanged.
    """
    used = set(taken)
    out = []
    for name in names:
        base = candidate = Tf.MakeValidIdentifier(name)
        k = 1
        while candidate in used:
            k += 1
            candidate = f"{base}_{k}"
        used.add(candidate)
        out.append(candidate)
    return out


def _define_mesh(
    stage: Usd.Stage,
    path: Sdf.Path,
    positions: np.ndarray,
    normals: np.ndarray,
    triangles: np.ndarray,
) -> UsdGeom.Mesh:
    """A polygonal (unsubdivided) triangle ``Mesh`` at ``path`` with per-vertex normals.

    ``positions`` and ``normals`` (n, 3) float64 and ``triangles`` (t, 3) local
    vertex ids, counter-clockwise from outside (USD's default right-handed
    orientation), are stored as float32 and int32.
    """
    points = np.ascontiguousarray(positions, dtype=np.float32)
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreatePointsAttr(Vt.Vec3fArray.FromNumpy(points))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray.FromNumpy(np.full(len(triangles), 3, np.int32)))
    indices = np.ascontiguousarray(triangles, dtype=np.int32).reshape(-1)
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray.FromNumpy(indices))
    extent = np.stack([points.min(axis=0), points.max(axis=0)])
    mesh.CreateExtentAttr(Vt.Vec3fArray.FromNumpy(extent))
    primvar = UsdGeom.PrimvarsAPI(mesh).CreatePrimvar(
        "normals", Sdf.ValueTypeNames.Normal3fArray, UsdGeom.Tokens.vertex
    )
    primvar.Set(Vt.Vec3fArray.FromNumpy(np.ascontiguousarray(normals, dtype=np.float32)))
    return mesh


def _define_material(stage: Usd.Stage, path: Sdf.Path, part: int) -> UsdShade.Material:
    """A ``Material`` at ``path`` whose surface is a ``UsdPreviewSurface`` of `part_material`."""
    look = part_material(part)
    material = UsdShade.Material.Define(stage, path)
    shader = UsdShade.Shader.Define(stage, path.AppendChild("surface"))
    shader.CreateIdAttr("UsdPreviewSurface")
    shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*look.color))
    shader.CreateInput("metallic", Sdf.ValueTypeNames.Float).Set(look.metallic)
    shader.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(look.roughness)
    material.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
    return material


def usdz_problems(data: bytes) -> list[tuple[str, str]]:
    """What USD's validation framework reports on the USDZ package ``data``.

    Runs a ``UsdValidation.ValidationContext`` over every registered validator
    (``ValidationRegistry().GetOrLoadAllValidators()``: core, geometry, shading,
    physics, skeleton and the USDZ package rules) on the stage opened from the
    package file.

    Returns
    -------
    list of ``(severity, message)``, severity one of "error", "warning", "info";
    empty when every validator passes.
    """
    validators = UsdValidation.ValidationRegistry().GetOrLoadAllValidators()
    context = UsdValidation.ValidationContext(validators)
    with tempfile.TemporaryDirectory(prefix="procmod-usd-") as folder:
        path = Path(folder, "check.usdz")
        path.write_bytes(data)
        try:
            stage = Usd.Stage.Open(str(path))
        except Tf.ErrorException as err:
            return [("error", f"the package does not open as a USD stage: {err}".strip())]
        errors = context.Validate(stage)
        problems = [
            (_SEVERITY.get(e.GetType(), "error"), e.GetErrorAsString())
            for e in errors
            if not e.HasNoError()
        ]
        del errors, stage
    return problems
