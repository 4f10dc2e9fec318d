"""Selections: hierarchical, named or anonymous views of labeled faces (paper §3.1).

A `Selection` is a label bit plus a parent. Its faces are always derived from
the model's per-face label bitset, so every operation that adds, removes or
reorders faces keeps it current. Named selections live with the model;
anonymous ones release their label when their Python object dies.
"""

from __future__ import annotations

import re
import weakref
from typing import TYPE_CHECKING

import numpy as np

from .errors import DuplicateSelectionNameError, SelectionError, ThresholdNotReachedError
from .ops import select as select_op

if TYPE_CHECKING:
    from .model import Model

NAME_PATTERN = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")
RESERVED_NAMES = frozenset({"all"})


class Selection:
    """A set of faces of one model, with a parent selection.

    Do not construct directly: use `Model.select`, `Selection.select` or the
    set operators ``|``, ``&`` and ``-``.
    """

    def __init__(self, model: Model, bit: int | None, name: str | None, parent: Selection | None):
        self._model = model
        self._bit = bit
        self.name = name
        self.parent = parent
        self._named_children: list[Selection] = []
        self._anonymous_children: weakref.WeakSet[Selection] = weakref.WeakSet()
        self._order = model._next_order()
        if parent is not None:
            if name is None:
                parent._anonymous_children.add(self)
                self._finalizer = weakref.finalize(self, model._release_bit, bit)
            else:
                parent._named_children.append(self)

    # ---- identity and hierarchy ------------------------------------------------

    @property
    def model(self) -> Model:
        return self._model

    @property
    def is_root(self) -> bool:
        return self.parent is None

    @property
    def children(self) -> list[Selection]:
        """Live child selections, named and anonymous, in creation order."""
        kids = [*self._named_children, *self._anonymous_children]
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

    def _check(self) -> None:
        if not self._alive:
            raise SelectionError(f"selection {self.name or 'anonymous'!s} has been released")

    def release(self) -> None:
        """Free an anonymous selection's label now instead of when it is garbage-collected."""
        if self.name is not None or self.is_root:
            raise SelectionError("only anonymous selections can be released")
        if self._bit is not None:
            self._finalizer()
            self._bit = None

    # ---- membership --------------------------------------------------------------

    def face_mask(self) -> np.ndarray:
        """(F,) bool membership of every face."""
        self._check()
        return self._model._label_mask(self._bit)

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
        self._check()
        ratios = select_op.check_ratios({"x": x, "y": y, "z": z})
        m = self._model
        normals = m.face_normals() if facing is not None else None
        mask = select_op.select_in_box(
            m.vertices, m.corners, m.offsets, self._mask_or_none(), ratios, tol, facing, normals
        )
        return m._new_selection(mask, name, self)

    def where(self, mask: np.ndarray, name: str | None = None) -> Selection:
        """The child selection of this selection's faces where ``mask`` (F,) bool is True.

        For selection rules beyond bounding boxes (the paper's "other geometric
        conditions"); faces outside this selection are never included.
        """
        self._check()
        m = self._model
        mask = np.asarray(mask)
        if mask.dtype != bool or mask.shape != (m.num_faces,):
            raise ValueError(
                f"mask: expected a ({m.num_faces},) bool array, got {mask.dtype} {mask.shape}"
            )
        return m._new_selection(mask & self.face_mask(), name, self)

    def refine_until(self, min_faces: int, max_levels: int = 8) -> int:
        """Flat-subdivide this selection adaptively until it holds ``min_faces`` faces.

        Returns the number of levels applied. Raises `ThresholdNotReachedError`
        when ``max_levels`` levels are not enough.
        """
        _check_count("min_faces", min_faces, 1)
        _check_count("max_levels", max_levels, 0)
        for level in range(max_levels + 1):
            if self.num_faces >= min_faces:
                return level
            if level < max_levels:
                self._model.subdivide(self, smoothness=0.0)
        raise ThresholdNotReachedError(
            f"min_faces: selection holds {self.num_faces} faces after {max_levels} levels, "
            f"fewer than {min_faces}"
        )

    # ---- set operations ----------------------------------------------------------

    def _other(self, other: object) -> Selection:
        if not isinstance(other, Selection):
            return NotImplemented  # type: ignore[return-value]
        if other._model is not self._model:
            raise SelectionError("cannot combine selections of different models")
        self._check()
        other._check()
        return other

    def __or__(self, other: Selection) -> Selection:
        other = self._other(other)
        if other is NotImplemented:
            return NotImplemented
        return self._model._new_selection(
            self.face_mask() | other.face_mask(), None, _common_ancestor(self, other)
        )

    def __and__(self, other: Selection) -> Selection:
        other = self._other(other)
        if other is NotImplemented:
            return NotImplemented
        return self._model._new_selection(self.face_mask() & other.face_mask(), None, self)

    def __sub__(self, other: Selection) -> Selection:
        other = self._other(other)
        if other is NotImplemented:
            return NotImplemented
        return self._model._new_selection(self.face_mask() & ~other.face_mask(), None, self)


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


def _check_count(param: str, value: int, minimum: int) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise ValueError(f"{param}: must be an integer >= {minimum}, got {value!r}")
