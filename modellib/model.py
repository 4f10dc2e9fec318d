"""`Model`: the labeled polygon mesh that recipes script against.

A model holds flat arrays (vertices, CSR faces), its `LabelSet` (one packed
label bitset per face), a per-face ``diagonal`` flag used by flat √2
subdivision, and the root of the selection tree. Each tool method calls one
pure kernel from `modellib.ops`, swaps in the arrays it returns and carries the
labels across with the kernel's ``parents`` map, so selections never go stale.
"""

from __future__ import annotations

import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from . import grouping
from .checks import count
from .errors import (
    InvalidFaceError,
    InvalidMeshError,
    SelectionError,
    ThresholdNotReachedError,
    UnknownSelectionError,
)
from .labels import LabelSet
from .ops import intersect
from .ops.extrude import extrude_faces
from .ops.shape import ShapeReport, shape_to_curve, shape_to_section
from .ops.subdivide import subdivide
from .selection import Selection, check_name
from .topology import Topology, face_normals, fan_triangles, signed_volume

if TYPE_CHECKING:
    import trimesh


@dataclass(frozen=True)
class Faces:
    """CSR face list: ``corners`` (C,) int64 and ``offsets`` (F + 1,) int64.

    ``len(faces)`` is the face count, ``faces[i]`` the vertex indices of face i.
    """

    corners: np.ndarray
    offsets: np.ndarray

    def __len__(self) -> int:
        return len(self.offsets) - 1

    def __getitem__(self, i: int) -> np.ndarray:
        if not -len(self) <= i < len(self):
            raise IndexError(f"face index {i} out of range for {len(self)} faces")
        i %= len(self)
        return self.corners[self.offsets[i] : self.offsets[i + 1]]

    def __iter__(self) -> Iterator[np.ndarray]:
        return iter(np.split(self.corners, self.offsets[1:-1]))

    @property
    def sizes(self) -> np.ndarray:
        return np.diff(self.offsets)


class Extrusion(Selection):
    """The caps of an extrusion (a selection of ``parent``), plus what else it made.

    Attributes
    ----------
    sides : Selection of the new side quads, a child of ``parent``
    translated_components : number of closed components moved without side faces
    """

    def __init__(
        self, parent: Selection, caps: np.ndarray, sides: np.ndarray, translated_components: int
    ):
        super().__init__(parent, caps)
        self.sides = Selection(parent, sides)
        self.translated_components = translated_components


def _readonly(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


class Model:
    """A polygon mesh with labeled faces and hierarchical selections."""

    def __init__(self, vertices: np.ndarray, corners: np.ndarray, offsets: np.ndarray):
        """Wrap trusted arrays; use `from_arrays`, `box` or `block` for checked input."""
        self._labels = LabelSet(len(offsets) - 1)
        self._set_arrays(vertices, corners, offsets)
        self._diagonal = np.zeros(self.num_faces, dtype=bool)
        self.root = Selection.root_of(self)

    # ---- constructors ------------------------------------------------------------

    @classmethod
    def from_arrays(cls, vertices: Any, faces: Any) -> Model:
        """Build a model from vertices (V, 3) and faces.

        ``faces`` is a sequence of index sequences (any sizes >= 3), an (F, k)
        integer array, or a `Faces` CSR pair. Raises `InvalidMeshError` /
        `InvalidFaceError` (both ``ValueError``) naming the first bad face.
        """
        v = np.array(vertices, dtype=np.float64)
        if v.ndim != 2 or v.shape[1] != 3:
            raise InvalidMeshError(f"vertices: expected shape (V, 3), got {v.shape}")
        if isinstance(faces, Faces):
            corners, offsets = np.asarray(faces.corners), np.asarray(faces.offsets)
        elif isinstance(faces, np.ndarray) and faces.ndim == 2:
            corners = faces.ravel()
            offsets = np.arange(0, faces.size + 1, max(faces.shape[1], 1), dtype=np.int64)
            if faces.shape[1] == 0:
                offsets = np.zeros(len(faces) + 1, dtype=np.int64)
        else:
            seqs = [np.asarray(f).ravel() for f in faces]
            offsets = grouping.sizes_to_offsets(np.array([len(s) for s in seqs], dtype=np.int64))
            corners = np.concatenate(seqs) if seqs else np.zeros(0)
        if corners.size and not np.issubdtype(corners.dtype, np.integer):
            if not np.all(np.mod(corners, 1) == 0):
                raise InvalidFaceError("faces: vertex indices must be integers")
        corners = corners.astype(np.int64)
        offsets = offsets.astype(np.int64)
        if offsets.ndim != 1 or len(offsets) < 1 or offsets[0] != 0 or offsets[-1] != len(corners):
            raise InvalidFaceError("faces: offsets must start at 0 and end at the corner count")
        sizes = np.diff(offsets)
        _first_bad("faces", sizes < 3, "has fewer than 3 vertices")
        face = grouping.segment_ids(offsets)
        out_of_range = (corners < 0) | (corners >= len(v))
        _first_bad(
            "faces", grouping.segment_any(out_of_range, offsets), "has a vertex index out of range"
        )
        order, sorted_keys = grouping.stable_argsort(face * max(len(v), 1) + corners)
        repeated = np.zeros(len(corners), dtype=bool)
        repeated[order[1:][sorted_keys[1:] == sorted_keys[:-1]]] = True
        _first_bad("faces", grouping.segment_any(repeated, offsets), "repeats a vertex")
        bad_vertex = ~np.all(np.isfinite(v), axis=1)
        _first_bad(
            "faces",
            grouping.segment_any(bad_vertex[corners], offsets),
            "uses a vertex with non-finite coordinates",
        )
        return cls(v, corners, offsets)

    @classmethod
    def block(cls, xs: Any, ys: Any, zs: Any) -> Model:
        """The closed surface of a grid block with the given breakpoints.

        Parameters
        ----------
        xs, ys, zs : (n_i + 1,) strictly increasing breakpoints per axis

        Returns
        -------
        Model with ``2 (nx ny + ny nz + nz nx)`` outward quads.
        """
        axes = []
        for label, b in zip("xyz", (xs, ys, zs), strict=True):
            arr = np.asarray(b, dtype=np.float64)
            if (
                arr.ndim != 1
                or len(arr) < 2
                or not np.all(np.isfinite(arr))
                or np.any(np.diff(arr) <= 0)
            ):
                raise ValueError(f"{label}s: need >= 2 finite, strictly increasing breakpoints")
            axes.append(arr)
        n = np.array([len(a) - 1 for a in axes])
        shape = tuple(n + 1)
        lattice = np.arange(np.prod(shape), dtype=np.int64).reshape(shape)
        quads = []
        for a in range(3):
            b, c = (a + 1) % 3, (a + 2) % 3
            for end, flip in ((0, True), (n[a], False)):
                plane = np.moveaxis(lattice, (a, b, c), (0, 1, 2))[end]  # (nb+1, nc+1)
                q = np.stack(
                    [plane[:-1, :-1], plane[1:, :-1], plane[1:, 1:], plane[:-1, 1:]], axis=-1
                ).reshape(-1, 4)
                quads.append(q[:, ::-1] if flip else q)
        quads = np.concatenate(quads)
        used, inverse = np.unique(quads, return_inverse=True)
        ii, jj, kk = np.unravel_index(used, shape)
        vertices = np.stack([axes[0][ii], axes[1][jj], axes[2][kk]], axis=1)
        corners = inverse.reshape(-1).astype(np.int64)
        return cls(vertices, corners, np.arange(0, len(corners) + 1, 4, dtype=np.int64))

    @classmethod
    def box(
        cls,
        size: Sequence[float] = (1.0, 1.0, 1.0),
        cells: Sequence[int] = (1, 1, 1),
        center: Sequence[float] = (0.0, 0.0, 0.0),
    ) -> Model:
        """A closed all-quad box of ``size`` (w, h, d) with ``cells`` (nx, ny, nz) per axis."""
        size_a = np.asarray(size, dtype=np.float64)
        center_a = np.asarray(center, dtype=np.float64)
        if size_a.shape != (3,) or not np.all(np.isfinite(size_a)) or np.any(size_a <= 0):
            raise ValueError(f"size: expected three finite positive lengths, got {size!r}")
        if center_a.shape != (3,) or not np.all(np.isfinite(center_a)):
            raise ValueError(f"center: expected a finite 3-vector, got {center!r}")
        cells_t = tuple(cells)
        if len(cells_t) != 3:
            raise ValueError(f"cells: expected three integers >= 1, got {cells!r}")
        cells_t = tuple(count(c, "cells", 1) for c in cells_t)
        lo = center_a - size_a / 2
        return cls.block(
            *(lo[i] + size_a[i] * np.arange(cells_t[i] + 1) / cells_t[i] for i in range(3))
        )

    # ---- arrays --------------------------------------------------------------------

    def _set_arrays(
        self,
        vertices: np.ndarray,
        corners: np.ndarray | None = None,
        offsets: np.ndarray | None = None,
    ) -> None:
        self._vertices = _readonly(np.ascontiguousarray(vertices, dtype=np.float64))
        if corners is not None:
            self._corners = _readonly(np.ascontiguousarray(corners, dtype=np.int64))
            self._offsets = _readonly(np.ascontiguousarray(offsets, dtype=np.int64))
            self._sizes: np.ndarray | None = None
            self._topology: Topology | None = None
        self._normals: np.ndarray | None = None

    @property
    def vertices(self) -> np.ndarray:
        """(V, 3) float64 positions, read-only."""
        return self._vertices

    @property
    def corners(self) -> np.ndarray:
        """(C,) int64 vertex of each face corner, read-only."""
        return self._corners

    @property
    def offsets(self) -> np.ndarray:
        """(F + 1,) int64 CSR face offsets, read-only."""
        return self._offsets

    @property
    def faces(self) -> Faces:
        return Faces(self._corners, self._offsets)

    @property
    def num_vertices(self) -> int:
        return len(self._vertices)

    @property
    def num_faces(self) -> int:
        return len(self._offsets) - 1

    @property
    def face_sizes(self) -> np.ndarray:
        """(F,) int64 corners per face, read-only, cached until the faces change."""
        if self._sizes is None:
            self._sizes = _readonly(np.diff(self._offsets))
        return self._sizes

    @property
    def labels(self) -> LabelSet:
        """The per-face label store behind every selection."""
        return self._labels

    @property
    def diagonal(self) -> np.ndarray:
        """(F,) bool: the face is a √2 quad whose slots 0 and 2 are its parent edge."""
        return self._diagonal

    @property
    def topology(self) -> Topology:
        """Connectivity, cached until the faces change."""
        if self._topology is None:
            self._topology = Topology(self.num_vertices, self._corners, self._offsets)
        return self._topology

    def face_normals(self) -> np.ndarray:
        """(F, 3) unit Newell normals, cached until the geometry changes."""
        if self._normals is None:
            self._normals = _readonly(face_normals(self._vertices, self._corners, self._offsets))
        return self._normals

    def triangles(self) -> tuple[np.ndarray, np.ndarray]:
        """Fan triangulation: ``(triangles (T, 3) vertex ids, triangle_face (T,))``."""
        tri, tri_face = fan_triangles(self._offsets)
        return self._corners[tri], tri_face

    def to_trimesh(self) -> trimesh.Trimesh:
        import trimesh

        tri, _ = self.triangles()
        return trimesh.Trimesh(vertices=self._vertices.copy(), faces=tri, process=False)

    # ---- checks --------------------------------------------------------------------

    def is_closed(self) -> bool:
        return self.topology.is_closed()

    def is_manifold(self) -> bool:
        return self.topology.is_manifold()

    def is_consistently_oriented(self) -> bool:
        return self.topology.is_consistently_oriented()

    def euler_characteristic(self) -> int:
        return self.topology.euler_characteristic()

    def num_components(self) -> int:
        return self.topology.num_components()

    def signed_volume(self) -> float:
        return signed_volume(self._vertices, self._corners, self._offsets)

    def self_intersections(self, tol: float = intersect.DEFAULT_TOL) -> np.ndarray:
        """Pairs of faces that intersect other than along their shared edges and vertices.

        Faces are fan-triangulated from slot 0 (as exported); parts closer than
        about ``tol`` times the bounding-box diagonal count as touching, so a
        contact at a point, along an edge or over a face is an intersection.
        See `modellib.ops.intersect.self_intersections`.

        Returns
        -------
        (P, 2) int64 face pairs ``(f, g)``, ``f < g``, unique, sorted by ``f`` then ``g``.
        """
        return intersect.self_intersections(
            self._vertices, self._corners, self._offsets, tol, topology=self.topology
        )

    def coincident_vertices(self, tol: float = intersect.DEFAULT_TOL) -> intersect.VertexGroups:
        """Groups of distinct used vertices within ``tol`` times the bounding-box diagonal.

        Returns
        -------
        `VertexGroups`: CSR ``offsets`` (G + 1,) int64 and ``vertices`` (K,) int64,
        each group ascending, groups ordered by their smallest vertex id.
        """
        return intersect.coincident_vertices(self._vertices, self._corners, self._offsets, tol)

    # ---- labels and selections -------------------------------------------------------

    def _own(self, selection: Selection, param: str = "selection") -> Selection:
        if not isinstance(selection, Selection):
            raise TypeError(f"{param}: expected a Selection, got {type(selection).__name__}")
        if selection.model is not self:
            raise SelectionError(f"{param}: the selection belongs to another model")
        selection.check_alive()
        return selection

    def select(self, *args: Any, **kwargs: Any) -> Selection:
        """``model.root.select(...)``: see `Selection.select`."""
        return self.root.select(*args, **kwargs)

    def selection(self, name: str) -> Selection:
        """The named selection ``name``; `UnknownSelectionError` (a KeyError) if absent."""
        try:
            return self.root.named[name]
        except (KeyError, TypeError):
            known = ", ".join(self.root.named) or "none"
            raise UnknownSelectionError(
                f"name: no selection named {name!r} (known: {known})"
            ) from None

    @property
    def selections(self) -> dict[str, Selection]:
        """The named selections, in creation order."""
        return dict(self.root.named)

    def named_parent(self, selection: Selection) -> Selection | None:
        """The nearest named ancestor of ``selection`` (None at the top level)."""
        node = selection.parent
        while node is not None and node.name is None:
            node = node.parent
        return node

    def hierarchy(self) -> dict[str, dict]:
        """Nested dict of named selections, each under its nearest named ancestor."""
        tree: dict[str, dict] = {}
        nodes: dict[str, dict] = {}
        for name, sel in self.root.named.items():
            nodes[name] = {}
            parent = self.named_parent(sel)
            (tree if parent is None else nodes[parent.name])[name] = nodes[name]
        return tree

    # ---- tools -----------------------------------------------------------------------

    def _swap(self, result: Any, policy: str = "union") -> None:
        """Adopt a kernel result: its arrays, its √2 flags, and labels through its ``parents``."""
        self._set_arrays(result.vertices, result.corners, result.offsets)
        self._labels.carry(result.parents, policy)
        self._diagonal = result.diagonal

    def extrude(self, selection: Selection, vector: Any, label: str | None = None) -> Extrusion:
        """Extrude the selected faces by ``vector`` (3,), adding side quads (paper §3.2).

        Returns the caps as an `Extrusion` selection (child of ``selection``) with
        ``.sides``. New faces inherit the region's labels; with ``label`` the new
        faces (sides and caps) also form a named child selection of ``selection``.
        """
        sel = self._own(selection)
        if label is not None:
            check_name(label, self.root.named)
        result = extrude_faces(
            self._vertices,
            self._corners,
            self._offsets,
            sel.face_mask(),
            vector,
            topology=self.topology,
            diagonal=self._diagonal,
        )
        self._swap(result)
        if label is not None:  # face index arrays select the label rows as well as masks do
            Selection(sel, np.concatenate([result.caps, result.sides]), label)
        if result.translated_components:
            warnings.warn(
                f"extrude: {result.translated_components} closed component(s) had no boundary "
                "and were translated without side faces",
                stacklevel=2,
            )
        return Extrusion(sel, result.caps, result.sides, result.translated_components)

    def subdivide(
        self,
        selection: Selection | None = None,
        smoothness: float = 1.0,
        levels: int = 1,
        *,
        max_faces: int = 2_000_000,
        label_policy: str = "union",
        beta: dict[int, float] | None = None,
    ) -> None:
        """√2 subdivision (Li, Ma, Bao 2004), uniform or adaptive to ``selection``.

        ``smoothness`` in [0, 1] blends the flat rule (0: shape kept) with the
        smoothing masks (1). Each level refines the faces that carry the
        selection's label at that moment, i.e. the faces the previous level made.
        New faces take the union (or intersection) of their parents' labels.
        Raises `MeshTooLargeError` before any work when the final face count,
        predicted exactly by `predict_num_faces`, would exceed ``max_faces``.
        """
        sel = None if selection is None else self._own(selection)
        if label_policy not in ("union", "intersection"):
            raise ValueError(
                f"label_policy: must be 'union' or 'intersection', got {label_policy!r}"
            )
        region = None if sel is None or sel.is_root else sel.face_mask()
        steps = subdivide(
            self._vertices,
            self._corners,
            self._offsets,
            self._diagonal,
            region,
            levels,
            smoothness,
            beta,
            max_faces,
            self.topology,
        )
        for step in steps:
            self._swap(step, label_policy)

    def refine_until(self, selection: Selection, min_faces: int, max_levels: int = 8) -> int:
        """Flat-subdivide ``selection`` adaptively until it holds ``min_faces`` faces.

        Returns the number of levels applied. Raises `ThresholdNotReachedError`
        when ``max_levels`` levels are not enough.
        """
        sel = self._own(selection)
        min_faces = count(min_faces, "min_faces", 1)
        max_levels = count(max_levels, "max_levels", 0)
        for level in range(max_levels + 1):
            if sel.num_faces >= min_faces:
                return level
            if level < max_levels:
                self.subdivide(sel, smoothness=0.0)
        raise ThresholdNotReachedError(
            f"min_faces: selection holds {sel.num_faces} faces after {max_levels} levels, "
            f"fewer than {min_faces}"
        )

    def shape_to_curve(
        self, selection: Selection, curve: Any, projection: Any, displacement: Any, **options: Any
    ) -> ShapeReport:
        """Displace the selection onto the surface swept by ``curve`` along ``projection``.

        See `modellib.ops.shape.shape_to_curve` for the options. Topology and
        labels never change.
        """
        sel = self._own(selection)
        result = shape_to_curve(
            self._vertices,
            self._corners,
            self._offsets,
            sel.face_mask(),
            curve,
            projection,
            displacement,
            **options,
        )
        self._set_arrays(result.vertices)
        return result.report

    def shape_to_section(
        self,
        selection: Selection,
        section: Any,
        axis: int,
        only: Any = None,
        *,
        edges: Any = None,
    ) -> ShapeReport:
        """Displace the selection's vertices (those in the (V,) mask ``only``, if given)
        radially (or straight onto the section's edges ``edges`` (V,)) onto the prism
        swept by the convex ``section`` (k, 2) along coordinate ``axis``; see
        `modellib.ops.shape.shape_to_section`."""
        sel = self._own(selection)
        result = shape_to_section(
            self._vertices,
            self._corners,
            self._offsets,
            sel.face_mask(),
            section,
            axis,
            only,
            edges=edges,
        )
        self._set_arrays(result.vertices)
        return result.report

    def transform(self, matrix: Any, selection: Selection | None = None) -> None:
        """Apply an affine map (3, 3) or (4, 4) with positive determinant to the vertices
        of ``selection`` (default: all)."""
        m = np.asarray(matrix, dtype=np.float64)
        if m.shape == (3, 3):
            m = np.block([[m, np.zeros((3, 1))], [np.zeros((1, 3)), np.ones((1, 1))]])
        if m.shape != (4, 4) or not np.all(np.isfinite(m)) or not np.allclose(m[3], (0, 0, 0, 1)):
            raise ValueError("matrix: expected a finite (3, 3) or affine (4, 4) matrix")
        if np.linalg.det(m[:3, :3]) <= 0:
            raise ValueError(
                "matrix: determinant must be positive (a reflection would flip the faces)"
            )
        idx = slice(None) if selection is None else self._own(selection).vertex_indices()
        v = self._vertices.copy()
        v[idx] = v[idx] @ m[:3, :3].T + m[:3, 3]
        self._set_arrays(v)

    def translate(self, offset: Any, selection: Selection | None = None) -> None:
        """Move the vertices of ``selection`` (default: all) by ``offset`` (3,)."""
        t = np.asarray(offset, dtype=np.float64)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise ValueError(f"offset: expected a finite 3-vector, got {offset!r}")
        matrix = np.eye(4)
        matrix[:3, 3] = t
        self.transform(matrix, selection)

    def append(self, other: Model) -> Selection:
        """Add ``other``'s geometry and named selections; returns its faces as a selection.

        Named selections keep their names and hierarchy; a name clash raises
        `DuplicateSelectionNameError` before anything changes.
        """
        if not isinstance(other, Model) or other is self:
            raise TypeError("other: expected another Model")
        for name in other.root.named:
            check_name(name, self.root.named)
        nf = self.num_faces
        vertices = np.concatenate([self._vertices, other._vertices])
        corners = np.concatenate([self._corners, other._corners + self.num_vertices])
        offsets = np.concatenate([self._offsets, other._offsets[1:] + len(self._corners)])
        self._set_arrays(vertices, corners, offsets)
        self._labels.extend(other.num_faces)
        self._diagonal = np.concatenate([self._diagonal, other._diagonal])
        appended = np.zeros(self.num_faces, dtype=bool)
        appended[nf:] = True
        result = Selection(self.root, appended)
        for name, sel in other.root.named.items():
            mask = np.zeros(self.num_faces, dtype=bool)
            mask[nf:] = sel.face_mask()
            parent = other.named_parent(sel)
            Selection(self.root if parent is None else self.root.named[parent.name], mask, name)
        return result

    def copy(self) -> Model:
        """An independent copy with the same arrays and named selections.

        Anonymous selections belong to the original; in the copy each named
        selection hangs under its nearest named ancestor.
        """
        twin = Model(self._vertices.copy(), self._corners.copy(), self._offsets.copy())
        twin._diagonal = self._diagonal.copy()
        for name, sel in self.root.named.items():
            parent = self.named_parent(sel)
            Selection(
                twin.root if parent is None else twin.root.named[parent.name], sel.face_mask(), name
            )
        return twin

    def __repr__(self) -> str:
        return (
            f"<Model {self.num_vertices} vertices, {self.num_faces} faces, "
            f"{len(self.root.named)} named selections>"
        )


def _first_bad(param: str, bad: np.ndarray, reason: str) -> None:
    idx = np.flatnonzero(bad)
    if len(idx):
        raise InvalidFaceError(f"{param}: face {idx[0]} {reason}")
