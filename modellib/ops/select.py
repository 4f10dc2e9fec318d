"""Bounding-box-relative face selection (paper §3.1, §4.2; spec §3.3).

A face is selected when all of its vertices lie inside a sub-box given as
ratios of the candidate faces' axis-aligned bounding box, with one relative
tolerance shared by all axes so that flat selections still work.
"""

from __future__ import annotations

import numpy as np
from numba import types

from .. import grouping
from ..errors import EmptySelectionError, InvalidRatioError

AXES = ("x", "y", "z")


def check_ratios(ratios: dict[str, tuple[float, float] | None]) -> np.ndarray:
    """Validate per-axis ``(lo, hi)`` ratios; an omitted axis means (0, 1).

    Returns
    -------
    (3, 2) float64 array of ratios.
    """
    out = np.empty((3, 2), dtype=np.float64)
    for i, axis in enumerate(AXES):
        pair = ratios.get(axis)
        if pair is None:
            pair = (0.0, 1.0)
        try:
            lo, hi = (float(pair[0]), float(pair[1]))
            if len(pair) != 2:
                raise TypeError
        except (TypeError, ValueError, IndexError):
            raise InvalidRatioError(f"{axis}: expected a pair (lo, hi), got {pair!r}") from None
        if not (np.isfinite(lo) and np.isfinite(hi)):
            raise InvalidRatioError(f"{axis}: ratios must be finite, got ({lo}, {hi})")
        if not (0.0 <= lo <= 1.0 and 0.0 <= hi <= 1.0):
            raise InvalidRatioError(f"{axis}: ratios must lie in [0, 1], got ({lo}, {hi})")
        if lo > hi:
            raise InvalidRatioError(f"{axis}: lo must not exceed hi, got ({lo}, {hi})")
        out[i] = lo, hi
    return out


def bounding_box(
    vertices: np.ndarray, corners: np.ndarray, offsets: np.ndarray, faces: np.ndarray | None
) -> tuple[np.ndarray, np.ndarray]:
    """Axis-aligned bbox ``(lo (3,), hi (3,))`` of the vertices of ``faces`` (F,) bool.

    ``faces=None`` means every face. Raises `EmptySelectionError` when no face is given.
    """
    box = _bounding_box(
        np.ascontiguousarray(vertices, dtype=np.float64),
        np.ascontiguousarray(corners, dtype=np.int64),
        np.ascontiguousarray(offsets, dtype=np.int64),
        np.zeros(0, bool) if faces is None else np.ascontiguousarray(faces, dtype=bool),
    )
    if box is None:
        raise EmptySelectionError("selection has no faces, so its bounding box is undefined")
    return box


@grouping.kernel(
    types.Optional(types.UniTuple(types.float64[::1], 2))(
        grouping.POINTS, grouping.INDEX, grouping.INDEX, grouping.FLAGS
    )
)
def _bounding_box(vertices, corners, offsets, faces):  # pragma: no cover - compiled
    """`bounding_box` over the used vertices (min and max are exact in any order);
    None when ``faces`` (F,) bool, or every face when empty, holds no corner."""
    used = np.zeros(len(vertices), np.bool_)
    if len(faces) == 0:
        for c in range(len(corners)):
            used[corners[c]] = True
    else:
        for f in range(len(faces)):
            if faces[f]:
                for c in range(offsets[f], offsets[f + 1]):
                    used[corners[c]] = True
    lo0 = lo1 = lo2 = np.inf
    hi0 = hi1 = hi2 = -np.inf
    found = False
    for v in range(len(vertices)):
        if used[v]:
            x, y, z = vertices[v, 0], vertices[v, 1], vertices[v, 2]
            lo0, lo1, lo2 = min(lo0, x), min(lo1, y), min(lo2, z)
            hi0, hi1, hi2 = max(hi0, x), max(hi1, y), max(hi2, z)
            found = True
    if not found:
        return None
    return np.array([lo0, lo1, lo2]), np.array([hi0, hi1, hi2])


@grouping.kernel(
    types.boolean[::1](
        grouping.POINTS,
        grouping.INDEX,
        grouping.INDEX,
        grouping.FLAGS,
        types.Array(types.float64, 1, "C", readonly=True),
        types.Array(types.float64, 1, "C", readonly=True),
    )
)
def _faces_in_box(vertices, corners, offsets, candidates, box_lo, box_hi):  # pragma: no cover
    """(F,) the faces of ``candidates`` (all when empty) with every vertex in the box."""
    inside = np.empty(len(vertices), np.bool_)
    lo0, lo1, lo2 = box_lo[0], box_lo[1], box_lo[2]
    hi0, hi1, hi2 = box_hi[0], box_hi[1], box_hi[2]
    for v in range(len(vertices)):
        x, y, z = vertices[v, 0], vertices[v, 1], vertices[v, 2]
        inside[v] = (x >= lo0) & (x <= hi0) & (y >= lo1) & (y <= hi1) & (z >= lo2) & (z <= hi2)
    every = len(candidates) == 0
    selected = np.empty(len(offsets) - 1, np.bool_)
    for f in range(len(offsets) - 1):
        keep = every or candidates[f]
        for c in range(offsets[f], offsets[f + 1] if keep else offsets[f]):
            if not inside[corners[c]]:
                keep = False
                break
        selected[f] = keep
    return selected


def select_in_box(
    vertices: np.ndarray,
    corners: np.ndarray,
    offsets: np.ndarray,
    candidates: np.ndarray | None,
    ratios: np.ndarray,
    tol: float = 1e-6,
    facing: tuple[np.ndarray, float] | None = None,
    normals: np.ndarray | None = None,
) -> np.ndarray:
    """Faces of ``candidates`` whose vertices all lie in a ratio sub-box of their bbox.

    Parameters
    ----------
    vertices : (V, 3) float
    corners, offsets : CSR faces
    candidates : (F,) bool or None (all faces)
    ratios : (3, 2) float from `check_ratios`
    tol : relative tolerance, scaled by the bbox's largest extent
    facing : optional ``(direction (3,), min_cos)``; keep faces whose unit normal
        has ``n . d >= min_cos``
    normals : (F, 3) unit face normals, needed with ``facing``

    Returns
    -------
    (F,) bool selected faces.
    """
    if not (np.isfinite(tol) and tol >= 0):
        raise ValueError(f"tol: must be a finite number >= 0, got {tol}")
    lo, hi = bounding_box(vertices, corners, offsets, candidates)
    ext = hi - lo
    eps = tol * max(float(ext.max()), 1e-12)
    box_lo = lo + ratios[:, 0] * ext - eps
    box_hi = lo + ratios[:, 1] * ext + eps
    selected = _faces_in_box(
        np.ascontiguousarray(vertices, dtype=np.float64),
        np.ascontiguousarray(corners, dtype=np.int64),
        np.ascontiguousarray(offsets, dtype=np.int64),
        np.zeros(0, bool) if candidates is None else np.ascontiguousarray(candidates, dtype=bool),
        box_lo,
        box_hi,
    )
    if facing is not None:
        direction, min_cos = facing
        d = np.asarray(direction, dtype=np.float64)
        norm = np.linalg.norm(d)
        if d.shape != (3,) or not np.isfinite(norm) or norm == 0:
            raise ValueError(
                f"facing: direction must be a finite non-zero 3-vector, got {direction!r}"
            )
        selected &= normals @ (d / norm) >= float(min_cos)
    return selected
