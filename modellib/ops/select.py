"""Bounding-box-relative face selection (paper §3.1, §4.2; spec §3.3).

A face is selected when all of its vertices lie inside a sub-box given as
ratios of the candidate faces' axis-aligned bounding box, with one relative
tolerance shared by all axes so that flat selections still work.
"""

from __future__ import annotations

import numpy as np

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
    if faces is None:
        used = corners
    else:
        used = corners[np.repeat(faces, np.diff(offsets))]
    if len(used) == 0:
        raise EmptySelectionError("selection has no faces, so its bounding box is undefined")
    vmask = np.zeros(len(vertices), dtype=bool)
    vmask[used] = True
    pts = vertices if vmask.all() else np.compress(vmask, vertices, axis=0)
    # per-column reductions are several times faster than min(axis=0) on (n, 3)
    lo = np.array([pts[:, i].min() for i in range(3)])
    hi = np.array([pts[:, i].max() for i in range(3)])
    return lo, hi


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
    inside = np.ones(len(vertices), dtype=bool)
    for i in range(3):  # per column: avoids (V, 3) temporaries
        column = vertices[:, i]
        inside &= (column >= box_lo[i]) & (column <= box_hi[i])
    selected = grouping.segment_all(inside[corners], offsets)
    if candidates is not None:
        selected &= candidates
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
