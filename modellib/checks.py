"""Argument checks shared by the tools: user input in, validated arrays out.

Each check names the parameter and the reason in its error, so every tool
reports bad input the same way.
"""

from __future__ import annotations

import numpy as np


def vector3(value: object, name: str, error: type[ValueError] = ValueError) -> np.ndarray:
    """``value`` as a finite, non-zero (3,) float64 array; else ``error`` naming ``name``."""
    try:
        v = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise error(f"{name}: expected a 3-vector of numbers, got {value!r}") from None
    if v.shape != (3,):
        raise error(f"{name}: expected shape (3,), got {v.shape}")
    if not np.all(np.isfinite(v)):
        raise error(f"{name}: must be finite, got {value!r}")
    if not np.any(v):
        raise error(f"{name}: must be non-zero")
    return v
