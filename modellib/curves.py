"""Bézier and B-spline space curves for the curve-shaping tool (paper §4.2; spec §4.2).

A curve maps a parameter ``u`` in [0, 1] to a point in R³, and evaluates many
parameters at once: ``curve(u) -> (n, 3)``. Evaluation is delegated to SciPy
(`scipy.interpolate.BPoly` for Bézier's Bernstein basis, `scipy.interpolate.BSpline`
for de Boor). Both kinds are affine-invariant, so projecting the control points
equals projecting the curve. Each curve also exposes its derivatives (``nu``) and
the interior parameters where its polynomial piece changes (``breaks``), which
`modellib.ops.shape` uses to refine intersections on the exact curve.
"""

from __future__ import annotations

import numpy as np
import scipy.interpolate as si

from .checks import count
from .errors import DegenerateCurveError

__all__ = ["BSpline", "Bezier", "Curve"]


class Curve:
    """Base of the parametric curves ``C(u)``, ``u`` in [0, 1].

    Attributes
    ----------
    points : (n, 3) float64 control points, read-only
    degree : int polynomial degree of every piece
    breaks : (b,) float64 ascending parameters in (0, 1) where the polynomial piece
        changes (empty for a Bézier curve); between breaks ``C`` is one polynomial
    """

    points: np.ndarray
    degree: int
    breaks: np.ndarray

    def _evaluate(self, u: np.ndarray, nu: int) -> np.ndarray:
        raise NotImplementedError

    def __call__(self, u: object, nu: int = 0) -> np.ndarray:
        """Evaluate the curve, or its ``nu``-th derivative, at parameters ``u``.

        Parameters
        ----------
        u : (n,) float parameters in [0, 1] (any shape; a scalar gives (3,))
        nu : int >= 0 derivative order; at a break the right-hand piece is used

        Returns
        -------
        (n, 3) float64 points (or derivative vectors)
        """
        uu = np.asarray(u, dtype=np.float64)
        lo, hi = (np.minimum.reduce(uu, None), np.maximum.reduce(uu, None)) if uu.size else (0, 0)
        if not (lo >= 0.0 and hi <= 1.0):  # also rejects NaN
            raise ValueError("u: curve parameters must be finite and lie in [0, 1]")
        count(nu, "nu", 0)
        if nu > self.degree:
            return np.zeros((*uu.shape, 3))
        return self._evaluate(uu, int(nu))

    def sample(self, n: int) -> np.ndarray:
        """Return (n, 3) points at ``n >= 2`` uniformly spaced parameters from 0 to 1."""
        count(n, "n", 2)
        return self._evaluate(np.linspace(0.0, 1.0, int(n)), 0)

    def __repr__(self) -> str:
        return f"{type(self).__name__}(degree={self.degree}, points={len(self.points)})"


def _control_points(points: object, minimum: int, why: str) -> np.ndarray:
    try:
        p = np.array(points, dtype=np.float64)
    except (TypeError, ValueError):
        raise DegenerateCurveError("points: expected an (n, 3) array of numbers") from None
    if p.ndim != 2 or p.shape[1] != 3:
        raise DegenerateCurveError(f"points: expected shape (n, 3), got {p.shape}")
    if len(p) < minimum:
        raise DegenerateCurveError(f"points: {why} needs at least {minimum}, got {len(p)}")
    if not np.isfinite(p).all():
        bad = int(np.flatnonzero(~np.isfinite(p).all(axis=1))[0])
        raise DegenerateCurveError(f"points: control point {bad} is not finite: {p[bad]}")
    p.flags.writeable = False
    return p


class Bezier(Curve):
    """Bézier curve of degree ``len(points) - 1`` (3 points: quadratic, 4: cubic).

    Parameters
    ----------
    points : (n, 3) float control points, n >= 2, finite

    Raises
    ------
    DegenerateCurveError
        Fewer than 2 points, a wrong shape, or a non-finite point.
    """

    def __init__(self, points: object):
        self.points = _control_points(points, 2, "a Bézier curve")
        self.degree = len(self.points) - 1
        self.breaks = np.empty(0)
        self._poly = si.BPoly(self.points[:, None, :], [0.0, 1.0])

    def _evaluate(self, u: np.ndarray, nu: int) -> np.ndarray:
        return self._poly(u, nu)


class BSpline(Curve):
    """B-spline curve of ``degree`` k on ``n`` control points.

    Parameters
    ----------
    points : (n, 3) float control points, n >= degree + 1, finite
    degree : int >= 1
    knots : (n + k + 1,) float nondecreasing knot vector, or None for the clamped
        uniform vector (k + 1 equal knots at each end, interior knots evenly spaced),
        which makes the curve start at ``points[0]`` and end at ``points[-1]``.
        The base interval ``knots[k]..knots[n]`` is mapped to ``u`` in [0, 1].

    Attributes
    ----------
    knots : (n + k + 1,) float64 the knot vector rescaled so the base interval is [0, 1]

    Raises
    ------
    DegenerateCurveError
        Too few points for the degree, a non-finite point, a bad degree, or bad knots
        (wrong length, non-finite, decreasing, an empty base interval, or an interior
        knot repeated more than ``degree`` times, which would break the curve).
    """

    def __init__(self, points: object, degree: int = 3, knots: object = None):
        count(degree, "degree", 1, DegenerateCurveError)
        k = int(degree)
        self.points = _control_points(points, k + 1, f"a degree-{k} B-spline")
        n = len(self.points)
        if knots is None:
            inner = np.linspace(0.0, 1.0, n - k + 1)
            t = np.concatenate([np.zeros(k), inner, np.ones(k)])
            self.breaks = inner[1:-1]
        else:
            t = _check_knots(knots, n, k)
            self.breaks = np.unique(t[(t > 0.0) & (t < 1.0)])
        self.degree = k
        self.knots = t
        self.knots.flags.writeable = False
        # the checks above are SciPy's and more, so its unchecked constructor is safe
        self._spline = si.BSpline.construct_fast(t, self.points, k)

    def _evaluate(self, u: np.ndarray, nu: int) -> np.ndarray:
        return self._spline(u, nu)


def _check_knots(knots: object, n: int, k: int) -> np.ndarray:
    """Validate a knot vector and rescale its base interval to [0, 1]."""
    try:
        t = np.array(knots, dtype=np.float64)
    except (TypeError, ValueError):
        raise DegenerateCurveError("knots: expected a 1-D array of numbers") from None
    if t.shape != (n + k + 1,):
        raise DegenerateCurveError(
            f"knots: {n} points of degree {k} need {n + k + 1} knots, got shape {t.shape}"
        )
    if not np.all(np.isfinite(t)):
        raise DegenerateCurveError("knots: must be finite")
    if np.any(np.diff(t) < 0):
        raise DegenerateCurveError("knots: must be nondecreasing")
    lo, hi = t[k], t[n]
    if not hi > lo:
        raise DegenerateCurveError(f"knots: base interval knots[{k}]..knots[{n}] is empty")
    _, counts = np.unique(t[(t > lo) & (t < hi)], return_counts=True)
    if np.any(counts > k):
        raise DegenerateCurveError(
            f"knots: an interior knot is repeated {counts.max()} times, more than the "
            f"degree {k}, so the curve would break apart"
        )
    return (t - lo) / (hi - lo)
