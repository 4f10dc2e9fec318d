"""Model export: the table of file formats and one `export` entry point.

`FORMATS` is the single place that names a format, its media type, its file
extension and its writer; the service, the command line and the tests read it.
Every writer is ``writer(model, *, metadata=None) -> bytes``. The rigged glTF
forms (`modellib.rig`: a skeleton in the part tree and a skinned mesh), with or
without a walk cycle, are formats of their own (``glb_rig``, ``glb_walk``, and
the same for gltf), so that every store and cache key that names a format tells
them apart; `rigged` finds them.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import partial
from typing import TYPE_CHECKING, Any

from ..errors import ExportError
from .formats import to_obj, to_ply, to_stl
from .gltf import ANIMATIONS, to_glb, to_gltf
from .parts import CREASE_ANGLE, PartMeshes, Parts, assign_parts, split_parts
from .usd import to_usdz

if TYPE_CHECKING:
    from ..model import Model


@dataclass(frozen=True)
class Format:
    """A file format: its name, media type, file extension (with the dot) and writer.

    ``rig_of`` names the plain format a rigged format is the skinned form of, and
    ``animation`` the animation it carries (`modellib.export.gltf.ANIMATIONS`).
    """

    name: str
    media_type: str
    extension: str
    writer: Callable[..., bytes]
    rig_of: str | None = None
    animation: str | None = None


FORMATS: dict[str, Format] = {
    f.name: f
    for f in (
        Format("glb", "model/gltf-binary", ".glb", to_glb),
        Format("gltf", "model/gltf+json", ".gltf", to_gltf),
        Format("obj", "model/obj", ".obj", to_obj),
        Format("stl", "model/stl", ".stl", to_stl),
        Format("ply", "application/ply", ".ply", to_ply),
        Format("usdz", "model/vnd.usdz+zip", ".usdz", to_usdz),
        Format("glb_rig", "model/gltf-binary", ".rig.glb", partial(to_glb, rig=True), "glb"),
        Format("gltf_rig", "model/gltf+json", ".rig.gltf", partial(to_gltf, rig=True), "gltf"),
        Format(
            "glb_walk",
            "model/gltf-binary",
            ".walk.glb",
            partial(to_glb, animation="walk"),
            "glb",
            "walk",
        ),
        Format(
            "gltf_walk",
            "model/gltf+json",
            ".walk.gltf",
            partial(to_gltf, animation="walk"),
            "gltf",
            "walk",
        ),
    )
}
#: The formats a user chooses from (the rigged ones are reached by `rigged`).
PLAIN_FORMATS: dict[str, Format] = {n: f for n, f in FORMATS.items() if f.rig_of is None}


def get_format(format: str | Format) -> Format:
    """The `Format` named ``format`` (a `Format` passes through); `ExportError` if unknown."""
    if isinstance(format, Format):
        return format
    found = FORMATS.get(format) if isinstance(format, str) else None
    if found is None:
        raise ExportError(f"format: unknown format {format!r}; choose one of {', '.join(FORMATS)}")
    return found


def rigged(format: str | Format, animation: str | None = None) -> Format:
    """The rigged form of plain ``format``, carrying ``animation`` (None: no animation).

    `ExportError` (naming ``rig``, or ``animation``) when there is no such form.
    """
    fmt = get_format(format)
    plain = fmt.rig_of or fmt.name
    found = [f for f in FORMATS.values() if f.rig_of == plain]
    if not found:
        choices = ", ".join(sorted({f.rig_of for f in FORMATS.values() if f.rig_of}))
        raise ExportError(f"rig: the {fmt.name} format has no skin; choose one of {choices}")
    match = next((f for f in found if f.animation == animation), None)
    if match is None:
        names = ", ".join(f.animation for f in found if f.animation)
        raise ExportError(f"animation: unknown {animation!r}; choose one of {names}")
    return match


def export(
    model: Model, format: str | Format, *, metadata: Mapping[str, Any] | None = None
) -> bytes:
    """Encode ``model`` in ``format`` (a name in `FORMATS` or a `Format`)."""
    return get_format(format).writer(model, metadata=metadata)


__all__ = [
    "ANIMATIONS",
    "CREASE_ANGLE",
    "FORMATS",
    "PLAIN_FORMATS",
    "Format",
    "PartMeshes",
    "Parts",
    "assign_parts",
    "export",
    "get_format",
    "rigged",
    "split_parts",
    "to_glb",
    "to_gltf",
    "to_obj",
    "to_ply",
    "to_stl",
    "to_usdz",
]
