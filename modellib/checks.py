"""Argument checks shared by the tools: user input in, validated arrays out.

Each check names the parameter and the reason in its error, so every tool
reports bad input the same way.
"""

from __future__ import annotations

import math

import numpy as np

from .errors import EmptySelectionError


def vector3(value: object, name: str, error: type[ValueError] = ValueError) -> np.ndarray:
    """``value`` as a finite, non-zero (3,) float64 array; else ``error`` naming ``name``."""
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise error(f"{name}: expected a 3-vector of numbers, got {value!r}") from None
    if v.shape != (3,):
        raise error(f"{name}: expected shape (3,), got {v.shape}")
    x, y, z = v.tolist()  # three floats: Python's checks cost less than numpy's reductions
    if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):
        raise error(f"{name}: must be finite, got {value!r}")
    if x == 0.0 and y == 0.0 and z == 0.0:
        raise error(f"{name}: must be non-zero")
    return v


def count(value: object, name: str, minimum: int = 0, error: type[ValueError] = ValueError) -> int:
    """``value`` as an int if it is an integer >= ``minimum``; else ``error`` naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < minimum:
        raise error(f"{name}: must be an integer >= {minimum}, got {value!r}")
    return int(value)


def region_mask(region: object, num_faces: int, name: str = "region") -> np.ndarray:
    """``region`` ((F,) bool mask or (k,) int face indices) as an (F,) bool mask.

    Raises ``ValueError`` for a malformed region and `EmptySelectionError` for one
    with no face.
    """
    r = np.asarray(region)
    if r.dtype == bool:
        if r.shape != (num_faces,):
            raise ValueError(f"{name}: bool mask must have shape ({num_faces},), got {r.shape}")
        mask = r
    elif r.ndim == 1 and (r.size == 0 or np.issubdtype(r.dtype, np.integer)):
        if r.size and (r.min() < -num_faces or r.max() >= num_faces):
            raise ValueError(f"{name}: face index out of range for {num_faces} faces")
        mask = np.zeros(num_faces, dtype=bool)
        mask[r.astype(np.int64)] = True
    else:
        raise ValueError(f"{name}: expected an (F,) bool mask or (k,) integer face indices")
    if not mask.any():
        raise EmptySelectionError(f"{name}: the selection has no faces")
    return mask
