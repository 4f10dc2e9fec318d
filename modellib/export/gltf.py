"""glTF 2.0 export, binary (GLB) and JSON, with the model's part hierarchy.

The document is built with pygltflib. Its node tree is the part tree of
`modellib.export.parts`: a root node named after the model, then one node per
named selection under its nearest named ancestor, each node named after its
selection. Every part with faces has a mesh of its own (one triangle primitive
with ``POSITION``, ``NORMAL`` and the smallest index type that fits) and a PBR
material from a fixed palette, so viewers show named, separately selectable
parts. All bytes are a function of the model and the metadata: no timestamps,
no unordered containers.

Extras (free JSON the viewer and other tools read):

- ``asset.extras``: the ``metadata`` mapping (recipe, recipe_version, params, key);
- node ``extras``: ``name`` (the selection name, which loaders may sanitise in
  the node name), ``labels`` (named selections holding faces of the part) and
  ``faces`` (the part's face count).
"""

from __future__ import annotations

import base64
import json
import struct
from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np
import pygltflib as gl

from .. import grouping
from .._version import __version__
from ..errors import ExportError
from ..rig import Clip, Rig, build_rig, walk
from .parts import CREASE_ANGLE, PartMeshes, Parts, export_parts, part_material

if TYPE_CHECKING:
    from ..model import Model

#: Animations a rigged file can carry, by name: each makes a `Clip` from the rig.
ANIMATIONS = {"walk": walk}
_GLB_MAGIC = b"glTF"
_GLB_VERSION = 2
_CHUNK_JSON = 0x4E4F534A
_CHUNK_BIN = 0x004E4942
_ALIGN = 4
#: (largest vertex count, numpy dtype, glTF componentType); the largest value of a
#: type is reserved for primitive restart, so n vertices need n - 1 < max.
_INDEX_TYPES = (
    (0xFF, np.uint8, gl.UNSIGNED_BYTE),
    (0xFFFF, np.uint16, gl.UNSIGNED_SHORT),
    (0xFFFFFFFF, np.uint32, gl.UNSIGNED_INT),
)


def to_glb(
    model: Model,
    *,
    metadata: Mapping[str, Any] | None = None,
    crease_angle: float = CREASE_ANGLE,
    rig: bool = False,
    animation: str | None = None,
) -> bytes:
    """The model as a binary glTF (GLB) file.

    Parameters
    ----------
    model : Model
    metadata : JSON-serialisable mapping stored as ``asset.extras``, normally
        ``{"recipe", "recipe_version", "params", "key"}``; its ``recipe`` names the
        root node (default ``"model"``)
    crease_angle : degrees; faces of a part meeting at a smaller angle share normals
    rig : write the skinned form (`modellib.rig`): the part nodes are the joints
        of a skin, and one skinned mesh at the scene root holds a primitive per part
    animation : the name of a looping animation of the joints (`ANIMATIONS`:
        ``"walk"``); implies ``rig``

    Returns
    -------
    bytes: a 12-byte header, a JSON chunk and a BIN chunk, each 4-byte aligned.
    """
    document, blob = _document(model, metadata, crease_angle, rig, animation)
    text = _json(document)
    text += b" " * (-len(text) % _ALIGN)
    total = 12 + 8 + len(text) + 8 + len(blob)
    return b"".join(
        [
            struct.pack("<4sII", _GLB_MAGIC, _GLB_VERSION, total),
            struct.pack("<II", len(text), _CHUNK_JSON),
            text,
            struct.pack("<II", len(blob), _CHUNK_BIN),
            memoryview(blob),
        ]
    )


def to_gltf(
    model: Model,
    *,
    metadata: Mapping[str, Any] | None = None,
    crease_angle: float = CREASE_ANGLE,
    rig: bool = False,
    animation: str | None = None,
) -> bytes:
    """The model as a JSON glTF file (UTF-8) with its buffer embedded as a base64 data URI.

    Same document as `to_glb`; see there for the parameters.
    """
    document, blob = _document(model, metadata, crease_angle, rig, animation)
    uri = "data:application/octet-stream;base64," + base64.b64encode(memoryview(blob)).decode()
    document["buffers"][0]["uri"] = uri
    return _json(document)


def _json(document: dict[str, Any]) -> bytes:
    return json.dumps(document, separators=(",", ":"), allow_nan=False).encode()


def _document(
    model: Model,
    metadata: Mapping[str, Any] | None,
    crease_angle: float,
    rig: bool = False,
    animation: str | None = None,
) -> tuple[dict[str, Any], np.ndarray]:
    """The glTF JSON document (as a dict) and its binary buffer (uint8, 4-byte padded)."""
    if animation is not None and animation not in ANIMATIONS:
        raise ExportError(
            f"animation: unknown {animation!r}; choose one of {', '.join(ANIMATIONS)}"
        )
    extras, parts, meshes = export_parts(model, metadata, crease_angle)
    rig = rig or animation is not None
    if rig:
        skeleton = build_rig(model, parts.names[0])
        gltf, blob = _build_skinned(parts, meshes, skeleton)
        if animation is not None:
            blob = _add_clip(gltf, blob, ANIMATIONS[animation](skeleton))
    else:
        gltf, blob = _build(parts, meshes)
    document = json.loads(gltf.gltf_to_json(separators=(",", ":"), indent=None))
    # extras go in after pygltflib's serialisation, which drops empty lists and dicts
    if extras is not None:
        document["asset"]["extras"] = extras
    for part in range(parts.num_parts):
        document["nodes"][part]["extras"] = _part_extras(parts, part)
    if rig:
        primitives = document["meshes"][0]["primitives"]
        for primitive, part in zip(primitives, np.flatnonzero(parts.face_counts), strict=True):
            primitive["extras"] = _part_extras(parts, int(part))
    return document, blob


def _part_extras(parts: Parts, part: int) -> dict[str, Any]:
    """What a part's node (and its primitive in the skinned form) carries as extras."""
    return {
        "name": parts.names[part],
        "labels": list(parts.labels[part]),
        "faces": int(parts.face_counts[part]),
    }


def _build(parts: Parts, meshes: PartMeshes) -> tuple[gl.GLTF2, np.ndarray]:
    """The pygltflib document (without extras) and the buffer it points into.

    Buffer layout: all positions (float32, part after part), all normals, then
    each part's indices, every block padded to 4 bytes.
    """
    n = len(meshes.positions)
    counts = np.diff(meshes.triangle_offsets)
    vcounts = np.diff(meshes.vertex_offsets)
    index_types = [_index_type(int(v)) for v in vcounts]
    index_bytes = [
        _padded(3 * int(t) * np.dtype(dtype).itemsize)
        for t, (dtype, _) in zip(counts, index_types, strict=True)
    ]
    blob = grouping.empty(24 * n + sum(index_bytes), np.uint8)  # every byte written below
    positions = blob[: 12 * n].view(np.float32).reshape(n, 3)
    positions[:] = meshes.positions
    blob[12 * n : 24 * n].view(np.float32).reshape(n, 3)[:] = meshes.normals

    gltf = gl.GLTF2(
        asset=gl.Asset(version="2.0", generator=f"procmod {__version__}"),
        scene=0,
        scenes=[gl.Scene(nodes=[0])],
    )
    offset = 24 * n
    for p in range(parts.num_parts):
        node = gl.Node(name=parts.names[p], children=parts.children(p))
        if counts[p]:
            node.mesh = len(gltf.meshes)
            v0, v1 = int(meshes.vertex_offsets[p]), int(meshes.vertex_offsets[p + 1])
            t0, t1 = int(meshes.triangle_offsets[p]), int(meshes.triangle_offsets[p + 1])
            dtype, component = index_types[p]
            size = 3 * (t1 - t0) * np.dtype(dtype).itemsize
            np.subtract(
                meshes.triangles[t0:t1],
                v0,
                out=blob[offset : offset + size].view(dtype).reshape(-1, 3),
                casting="unsafe",
            )
            blob[offset + size : offset + index_bytes[p]] = 0
            part_positions = positions[v0:v1]
            first = len(gltf.accessors)
            gltf.bufferViews += [
                _view(12 * v0, 12 * (v1 - v0), gl.ARRAY_BUFFER),
                _view(12 * (n + v0), 12 * (v1 - v0), gl.ARRAY_BUFFER),
                _view(offset, size, gl.ELEMENT_ARRAY_BUFFER),
            ]
            gltf.accessors += [
                gl.Accessor(
                    bufferView=first,
                    componentType=gl.FLOAT,
                    count=v1 - v0,
                    type=gl.VEC3,
                    # per column: an axis-0 reduction of (n, 3) float32 is several times slower
                    min=[float(part_positions[:, k].min()) for k in range(3)],
                    max=[float(part_positions[:, k].max()) for k in range(3)],
                ),
                gl.Accessor(
                    bufferView=first + 1, componentType=gl.FLOAT, count=v1 - v0, type=gl.VEC3
                ),
                gl.Accessor(
                    bufferView=first + 2,
                    componentType=component,
                    count=3 * (t1 - t0),
                    type=gl.SCALAR,
                ),
            ]
            gltf.materials.append(_material(parts.names[p], p))
            gltf.meshes.append(
                gl.Mesh(
                    name=parts.names[p],
                    primitives=[
                        gl.Primitive(
                            attributes=gl.Attributes(POSITION=first, NORMAL=first + 1),
                            indices=first + 2,
                            material=len(gltf.materials) - 1,
                            mode=gl.TRIANGLES,
                        )
                    ],
                )
            )
            offset += index_bytes[p]
        gltf.nodes.append(node)
    gltf.buffers.append(gl.Buffer(byteLength=len(blob)))
    return gltf, blob


def _build_skinned(parts: Parts, meshes: PartMeshes, rig: Rig) -> tuple[gl.GLTF2, np.ndarray]:
    """The skinned document (without extras): joint nodes in the part tree and one mesh.

    Node ``p`` is part ``p``'s joint, translated from its parent's joint (the root
    from the origin); node ``P`` holds the skinned mesh, at the scene root with no
    transform. The mesh has one primitive per part with faces, all sharing one
    vertex buffer. Buffer layout: positions, normals, ``JOINTS_0`` (unsigned bytes
    up to 256 joints, else shorts), ``WEIGHTS_0`` (float32), the inverse bind
    matrices (translations by minus each joint), then each part's indices.
    """
    n, num = len(meshes.positions), parts.num_parts
    counts = np.diff(meshes.triangle_offsets)
    joint_dtype, joint_component = (
        (np.uint8, gl.UNSIGNED_BYTE) if num <= 256 else (np.uint16, gl.UNSIGNED_SHORT)
    )
    dtype, component = _index_type(n)
    sizes = [12 * n, 12 * n, 4 * np.dtype(joint_dtype).itemsize * n, 16 * n, 64 * num]
    sizes += [_padded(3 * int(t) * np.dtype(dtype).itemsize) for t in counts]
    starts = np.concatenate([[0], np.cumsum(sizes)]).tolist()
    blob = np.zeros(starts[-1], dtype=np.uint8)
    arrays = [
        (meshes.positions, np.float32),
        (meshes.normals, np.float32),
        (rig.indices[meshes.source_vertex], joint_dtype),
        (rig.weights[meshes.source_vertex], np.float32),
        (_inverse_binds(rig.joints), np.float32),
    ]
    for (values, kind), start, size in zip(arrays, starts, sizes, strict=False):
        blob[start : start + size].view(kind).reshape(values.shape)[:] = values
    positions = arrays[0][0].astype(np.float32)
    gltf = gl.GLTF2(
        asset=gl.Asset(version="2.0", generator=f"procmod {__version__}"),
        scene=0,
        scenes=[gl.Scene(nodes=[0, num])],
        bufferViews=[
            *(_view(starts[k], sizes[k], gl.ARRAY_BUFFER) for k in range(4)),
            gl.BufferView(buffer=0, byteOffset=starts[4], byteLength=sizes[4]),
        ],
        accessors=[
            gl.Accessor(
                bufferView=0, componentType=gl.FLOAT, count=n, type=gl.VEC3,
                min=[float(positions[:, k].min()) for k in range(3)],
                max=[float(positions[:, k].max()) for k in range(3)],
            ),
            gl.Accessor(bufferView=1, componentType=gl.FLOAT, count=n, type=gl.VEC3),
            gl.Accessor(bufferView=2, componentType=joint_component, count=n, type=gl.VEC4),
            gl.Accessor(bufferView=3, componentType=gl.FLOAT, count=n, type=gl.VEC4),
            gl.Accessor(bufferView=4, componentType=gl.FLOAT, count=num, type=gl.MAT4),
        ],
        skins=[gl.Skin(name=parts.names[0], joints=list(range(num)), inverseBindMatrices=4,
                       skeleton=0)],
    )  # fmt: skip
    attributes = gl.Attributes(POSITION=0, NORMAL=1, JOINTS_0=2, WEIGHTS_0=3)
    primitives = []
    for p in np.flatnonzero(counts).tolist():
        t0, t1 = int(meshes.triangle_offsets[p]), int(meshes.triangle_offsets[p + 1])
        start = starts[5 + p]
        out = blob[start : start + 3 * (t1 - t0) * np.dtype(dtype).itemsize]
        out.view(dtype).reshape(-1, 3)[:] = meshes.triangles[t0:t1]
        gltf.bufferViews.append(_view(start, len(out), gl.ELEMENT_ARRAY_BUFFER))
        gltf.accessors.append(
            gl.Accessor(
                bufferView=len(gltf.bufferViews) - 1,
                componentType=component,
                count=3 * (t1 - t0),
                type=gl.SCALAR,
            )
        )
        gltf.materials.append(_material(parts.names[p], p))
        primitives.append(
            gl.Primitive(
                attributes=attributes,
                indices=len(gltf.accessors) - 1,
                material=len(gltf.materials) - 1,
                mode=gl.TRIANGLES,
            )
        )
    gltf.meshes.append(gl.Mesh(name=parts.names[0], primitives=primitives))
    local = rig.joints - np.where(rig.parents[:, None] >= 0, rig.joints[rig.parents], 0.0)
    gltf.nodes = [
        gl.Node(name=parts.names[p], children=parts.children(p), translation=local[p].tolist())
        for p in range(num)
    ]
    gltf.nodes.append(gl.Node(name=f"{parts.names[0]}_skin", mesh=0, skin=0))
    gltf.buffers.append(gl.Buffer(byteLength=len(blob)))
    return gltf, blob


def _add_clip(gltf: gl.GLTF2, blob: np.ndarray, clip: Clip) -> np.ndarray:
    """Append ``clip`` to the document as a LINEAR rotation animation; the longer buffer.

    One input accessor (the key times, with min and max) serves every channel;
    each animated joint's node gets one channel and sampler. A clip without
    channels (no limbs) adds nothing: glTF has no empty animation.
    """
    if not len(clip.joints):
        return blob
    times = clip.times.astype(np.float32)
    rotations = clip.rotations.astype(np.float32)
    start = len(blob)
    blob = np.concatenate(
        [blob, np.frombuffer(times.tobytes() + rotations.tobytes(), dtype=np.uint8)]
    )
    blob = np.concatenate([blob, np.zeros(-len(blob) % _ALIGN, dtype=np.uint8)])
    gltf.bufferViews.append(gl.BufferView(buffer=0, byteOffset=start, byteLength=times.nbytes))
    gltf.accessors.append(
        gl.Accessor(
            bufferView=len(gltf.bufferViews) - 1,
            componentType=gl.FLOAT,
            count=len(times),
            type=gl.SCALAR,
            min=[float(times.min())],
            max=[float(times.max())],
        )
    )
    source = len(gltf.accessors) - 1
    per = rotations[0].nbytes if len(rotations) else 0
    gltf.bufferViews.append(
        gl.BufferView(buffer=0, byteOffset=start + times.nbytes, byteLength=rotations.nbytes)
    )
    animation = gl.Animation(name=clip.name)
    for c, joint in enumerate(clip.joints.tolist()):
        gltf.accessors.append(
            gl.Accessor(
                bufferView=len(gltf.bufferViews) - 1,
                byteOffset=c * per,
                componentType=gl.FLOAT,
                count=len(times),
                type=gl.VEC4,
            )
        )
        animation.samplers.append(
            gl.AnimationSampler(
                input=source, output=len(gltf.accessors) - 1, interpolation="LINEAR"
            )
        )
        animation.channels.append(
            gl.AnimationChannel(
                sampler=c, target=gl.AnimationChannelTarget(node=joint, path="rotation")
            )
        )
    gltf.animations.append(animation)
    gltf.buffers[0].byteLength = len(blob)
    return blob


def _inverse_binds(joints: np.ndarray) -> np.ndarray:
    """Column-major inverse bind matrices (J, 16): translations by ``-joints`` (J, 3)."""
    out = np.tile(np.eye(4).ravel(), (len(joints), 1))
    out[:, 12:15] = -joints
    return out


def _index_type(num_vertices: int) -> tuple[type, int]:
    """The smallest (numpy dtype, glTF componentType) that indexes ``num_vertices``."""
    return next((dtype, comp) for limit, dtype, comp in _INDEX_TYPES if num_vertices <= limit)


def _padded(nbytes: int) -> int:
    return nbytes + (-nbytes % _ALIGN)


def _view(offset: int, length: int, target: int) -> gl.BufferView:
    return gl.BufferView(buffer=0, byteOffset=offset, byteLength=length, target=target)


def _material(name: str, part: int) -> gl.Material:
    """The glTF form of `part_material`: a matte PBR material with its colour."""
    look = part_material(part)
    return gl.Material(
        name=name,
        pbrMetallicRoughness=gl.PbrMetallicRoughness(
            baseColorFactor=[*look.color, 1.0],
            metallicFactor=look.metallic,
            roughnessFactor=look.roughness,
        ),
    )
