"""Selections: hierarchical, named or anonymous views of labeled faces (paper §3.1).

A `Selection` is a label bit of the mesh's `LabelSet` plus a parent. Its faces
are always derived from the labels, so every operation that adds, removes or
reorders faces keeps it current. The root selection (all faces) keeps the
index of named selections; anonymous ones release their bit when their Python
object dies.
"""

from __future__ import annotations

import itertools
import re
import weakref
from typing import Protocol

import numpy as np

from .errors import DuplicateSelectionNameError, SelectionError
from .labels import LabelSet
from .ops import select as select_op

NAME_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")
RESERVED_NAMES = frozenset({"all"})

_creation_order = itertools.count()


class LabeledMesh(Protocol):
    """What a selection reads of its mesh (`Model` is one)."""

    @property
    def vertices(self) -> np.ndarray: ...
    @property
    def corners(self) -> np.ndarray: ...
    @property
    def offsets(self) -> np.ndarray: ...
    @property
    def face_sizes(self) -> np.ndarray: ...
    @property
    def num_vertices(self) -> int: ...
    @property
    def labels(self) -> LabelSet: ...
    def face_normals(self) -> np.ndarray: ...


class Selection:
    """A set of faces of one mesh, with a parent selection.

    Do not construct directly: use `Model.select`, `Selection.select`, `Selection.where`
    or the set operators ``|``, ``&`` and ``-``.

    Parameters
    ----------
    parent : the selection this one refines
    faces : (F,) bool mask or (k,) int indices of the faces that get the new label
    name : a unique selection name, or None for an anonymous selection
    """

    def __init__(self, parent: Selection, faces: np.ndarray, name: str | None = None):
        root = parent._root
        if name is not None:
            check_name(name, root._named)
        self._init(parent._model, name, parent, root)
        labels = self._model.labels
        self._bit: int | None = labels.allocate(faces)
        if name is None:
            if parent._anonymous_children is None:
                parent._anonymous_children = weakref.WeakSet()
            parent._anonymous_children.add(self)
        else:
            parent._named_children.append(self)
            root._named[name] = self

    @classmethod
    def root_of(cls, model: LabeledMesh) -> Selection:
        """The root selection of ``model``: every face, holding the index of named selections."""
        root = cls.__new__(cls)
        root._init(model, None, None, root)
        root._bit = None
        root._named = {}
        return root

    def _init(
        self, model: LabeledMesh, name: str | None, parent: Selection | None, root: Selection
    ) -> None:
        self._model = model
        self.name = name
        self.parent = parent
        self._root = root
        self._named_children: list[Selection] = []
        self._anonymous_children: weakref.WeakSet[Selection] | None = None  # made on first use
        self._order = next(_creation_order)

    # ---- identity and hierarchy ------------------------------------------------

    @property
    def model(self) -> LabeledMesh:
        return self._model

    @property
    def named(self) -> dict[str, Selection]:
        """The named selections of the whole tree, in creation order."""
        return self._root._named

    @property
    def is_root(self) -> bool:
        return self.parent is None

    @property
    def children(self) -> list[Selection]:
        """Live child selections, named and anonymous, in creation order."""
        kids = [*self._named_children, *(self._anonymous_children or ())]
        return sorted(kids, key=lambda s: s._order)

    def __repr__(self) -> str:
        label = "root" if self.is_root else (self.name or "anonymous")
        return (
            f"<Selection {label}: {self.num_faces} faces>"
            if self._alive
            else f"<Selection {label}: released>"
        )

    @property
    def _alive(self) -> bool:
        return self.is_root or self._bit is not None

    def check_alive(self) -> None:
        """Raise `SelectionError` if this selection has been released."""
        if not self._alive:
            raise SelectionError(f"selection {self.name or 'anonymous'!s} has been released")

    def release(self) -> None:
        """Free an anonymous selection's label now instead of when it is garbage-collected."""
        if self.name is not None or self.is_root:
            raise SelectionError("only anonymous selections can be released")
        if self._bit is not None:
            self._model.labels.release(self._bit)
            self._bit = None

    def __del__(self) -> None:
        """An anonymous selection's label bit returns to the store when the selection dies."""
        if getattr(self, "_bit", None) is not None and self.name is None:
            self._model.labels.release(self._bit)

    # ---- membership --------------------------------------------------------------

    def face_mask(self) -> np.ndarray:
        """(F,) bool membership of every face."""
        self.check_alive()
        return self._model.labels.mask(self._bit)

    def face_indices(self) -> np.ndarray:
        """(k,) int64 indices of the selected faces, ascending."""
        return np.flatnonzero(self.face_mask())

    @property
    def num_faces(self) -> int:
        return int(np.count_nonzero(self.face_mask()))

    def __len__(self) -> int:
        return self.num_faces

    def vertex_indices(self) -> np.ndarray:
        """(k,) int64 distinct vertices of the selected faces, ascending."""
        m = self._model
        corners = m.corners[np.repeat(self.face_mask(), m.face_sizes)]
        used = np.zeros(m.num_vertices, dtype=bool)
        used[corners] = True
        return np.flatnonzero(used)

    def bounding_box(self) -> tuple[np.ndarray, np.ndarray]:
        """``(min (3,), max (3,))`` of the selected faces' vertices."""
        m = self._model
        return select_op.bounding_box(m.vertices, m.corners, m.offsets, self._mask_or_none())

    def _mask_or_none(self) -> np.ndarray | None:
        return None if self.is_root else self.face_mask()

    # ---- the selection tool ------------------------------------------------------

    def select(
        self,
        x: tuple[float, float] | None = None,
        y: tuple[float, float] | None = None,
        z: tuple[float, float] | None = None,
        name: str | None = None,
        *,
        facing: tuple[tuple[float, float, float], float] | None = None,
        tol: float = 1e-6,
    ) -> Selection:
        """Select the faces of this selection inside a sub-box of its bounding box.

        Parameters
        ----------
        x, y, z : (lo, hi) ratios in [0, 1] of this selection's bbox; None means (0, 1)
        name : a unique name makes the selection named (kept by the model)
        facing : optional ``(direction, min_cos)``: also require n . d >= min_cos
        tol : relative tolerance of the box test

        Returns
        -------
        Selection, a child of this one; possibly empty.
        """
        self.check_alive()
        ratios = select_op.check_ratios({"x": x, "y": y, "z": z})
        m = self._model
        normals = m.face_normals() if facing is not None else None
        mask = select_op.select_in_box(
            m.vertices, m.corners, m.offsets, self._mask_or_none(), ratios, tol, facing, normals
        )
        return Selection(self, mask, name)

    def where(self, mask: np.ndarray, name: str | None = None) -> Selection:
        """The child selection of this selection's faces where ``mask`` (F,) bool is True.

        For selection rules beyond bounding boxes (the paper's "other geometric
        conditions"); faces outside this selection are never included.
        """
        self.check_alive()
        m = self._model
        mask = np.asarray(mask)
        if mask.dtype != bool or mask.shape != (m.num_faces,):
            raise ValueError(
                f"mask: expected a ({m.num_faces},) bool array, got {mask.dtype} {mask.shape}"
            )
        return Selection(self, mask & self.face_mask(), name)

    # ---- set operations ----------------------------------------------------------

    def _other(self, other: object) -> Selection:
        if not isinstance(other, Selection):
            return NotImplemented  # type: ignore[return-value]
        if other._model is not self._model:
            raise SelectionError("cannot combine selections of different models")
        self.check_alive()
        other.check_alive()
        return other

    def __or__(self, other: Selection) -> Selection:
        other = self._other(other)
        if other is NotImplemented:
            return NotImplemented
        return Selection(_common_ancestor(self, other), self.face_mask() | other.face_mask())

    def __and__(self, other: Selection) -> Selection:
        other = self._other(other)
        if other is NotImplemented:
            return NotImplemented
        return Selection(self, self.face_mask() & other.face_mask())

    def __sub__(self, other: Selection) -> Selection:
        other = self._other(other)
        if other is NotImplemented:
            return NotImplemented
        return Selection(self, self.face_mask() & ~other.face_mask())


def _ancestors(sel: Selection) -> list[Selection]:
    chain = []
    node: Selection | None = sel
    while node is not None:
        chain.append(node)
        node = node.parent
    return chain


def _common_ancestor(a: Selection, b: Selection) -> Selection:
    """The nearest selection that contains both (a's chain is searched for b's ancestors)."""
    b_chain = {id(s) for s in _ancestors(b)}
    return next(s for s in _ancestors(a) if id(s) in b_chain)


def check_name(name: str, existing: dict[str, Selection]) -> None:
    """Raise unless ``name`` is a valid, unused selection name."""
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name) or name in RESERVED_NAMES:
        raise ValueError(
            f"name: {name!r} is not a valid selection name "
            "(letters, digits, '_', '.', '-', starting with a letter; 'all' is reserved)"
        )
    if name in existing:
        raise DuplicateSelectionNameError(f"name: a selection named {name!r} already exists")
