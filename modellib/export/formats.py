"""OBJ, STL and PLY export through trimesh.

OBJ keeps the part tree flat but named: each part (see `modellib.export.parts`)
is an ``o``/``g`` block of its own with crease-angle vertex normals, so Blender
and three.js import separately selectable, named parts. STL and PLY carry one
triangle mesh of the whole model (PLY with shared vertices, so it stays
watertight) and no part names, which those formats cannot hold.
"""

from __future__ import annotations

import json
import re
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

from .._version import __version__
from .parts import CREASE_ANGLE, check_metadata, export_parts

if TYPE_CHECKING:
    from ..model import Model

_OBJECT_LINE = re.compile(r"^o (\S+)$", flags=re.MULTILINE)


def to_obj(
    model: Model, *, metadata: Mapping[str, Any] | None = None, crease_angle: float = CREASE_ANGLE
) -> bytes:
    """The model as Wavefront OBJ text (UTF-8): one named object and group per part.

    Parts without faces are left out. ``metadata`` (JSON) goes into the header
    comment; its ``recipe`` names the root part, as in `to_glb`.
    """
    import trimesh
    from trimesh.exchange.obj import export_obj

    extras, parts, meshes = export_parts(model, metadata, crease_angle)
    scene = trimesh.Scene()
    for p, name in enumerate(parts.names):
        if parts.face_counts[p] == 0:
            continue
        positions, normals, triangles = meshes.part(p)
        mesh = trimesh.Trimesh(
            vertices=positions, faces=triangles, vertex_normals=normals, process=False
        )
        scene.add_geometry(mesh, geom_name=name, node_name=name)
    header = f"procmod {__version__}"
    if extras is not None:
        header += " " + json.dumps(extras, separators=(",", ":"))
    text = export_obj(scene, include_normals=True, include_color=False, header=header)
    # trimesh names objects ("o"); importers that split by group read "g"
    return _OBJECT_LINE.sub(r"o \1\ng \1", text).encode()


def to_stl(model: Model, *, metadata: Mapping[str, Any] | None = None) -> bytes:
    """The model as binary STL: its fan triangles with facet normals (no part names).

    ``metadata`` is accepted for a uniform writer signature; STL has no room for it.
    """
    from trimesh.exchange.stl import export_stl

    check_metadata(metadata)
    return export_stl(model.to_trimesh())


def to_ply(model: Model, *, metadata: Mapping[str, Any] | None = None) -> bytes:
    """The model as binary little-endian PLY with shared vertices (no part names).

    ``metadata`` is accepted for a uniform writer signature and not stored.
    """
    from trimesh.exchange.ply import export_ply

    check_metadata(metadata)
    return export_ply(model.to_trimesh(), encoding="binary")
