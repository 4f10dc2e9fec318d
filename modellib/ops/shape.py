"""Curve shaping (paper §3.3, §4.2 "Curve Shaping Tool"; spec §4.4): the kernel behind
`Model.shape_to_curve`.

The selected region is displaced onto the surface swept by a curve along a
projection vector. In the plane perpendicular to the projection, with in-plane
axes ê1 (the displacement) and ê2 (the "height"), every vertex's displacement
line is horizontal, so meeting the projected curve is a 1-D problem: find where
the curve's height equals the vertex's. The default method crosses the lines
with a dense polyline of the curve (vertex heights are sorted and each segment
takes the contiguous run of heights it spans, so no vertex × segment matrix is
built) and refines each crossing by bisection on the exact polynomial piece.
The paper's recursive two-chord method is kept for fidelity and comparison.
Only the ê1 coordinate of a vertex changes; topology and labels never do.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import types

from .. import grouping
from ..checks import count, region_mask, vector3
from ..curves import Curve
from ..errors import (
    CurveError,
    CurveMissError,
    DegenerateCurveError,
    OrientationError,
)
from ..topology import face_area_vectors

VERTEX_RULES = ("facing", "extreme", "proportional")
MISS_RULES = ("keep", "clamp", "raise")
METHODS = ("polyline", "recursive")
FACING_MIN_COS = 0.5  # a face faces the side when its normal is within 60° of it
_MAX_HALVINGS = 60
_BLOCK = 16384  # lines bisected together


@dataclass(frozen=True)
class ShapeReport:
    """What one shaping did.

    Attributes
    ----------
    moved : int
        Vertices given a position on the curve (or, with ``on_miss="clamp"``, on its
        vertical extension); one already there counts, with distance 0.
    missed : int
        Chosen vertices whose line does not meet the curve (clamped ones included).
    max_displacement : float
        Largest distance a vertex moved; 0.0 when none moved.
    """

    moved: int
    missed: int
    max_displacement: float


class ShapeResult(NamedTuple):
    """Output of `shape_to_curve`: new ``vertices`` (V, 3) float64 and the `ShapeReport`."""

    vertices: np.ndarray
    report: ShapeReport


def shape_to_curve(
    points: np.ndarray,
    corners: np.ndarray,
    offsets: np.ndarray,
    region: np.ndarray,
    curve: Curve,
    projection: object,
    displacement: object,
    /,
    *,
    vertices: str = "facing",
    on_miss: str = "keep",
    method: str = "polyline",
    side: object = None,
    samples: int = 512,
    tol: float = 1e-9,
    centre: float | None = None,
) -> ShapeResult:
    """Displace the region's vertices onto the surface swept by ``curve`` along ``projection``.

    Frame: k̂ = projection/|projection|, ê1 = the unit part of ``displacement``
    perpendicular to k̂ (any component along k̂ is ignored), ê2 = k̂ × ê1. A vertex
    at (s, h) = (x·ê1, x·ê2) moves along ê1 to the crossing of its line with the
    projected curve that is nearest to it; its coordinates along k̂ and ê2 are kept
    (exactly, when ê1 is a coordinate axis).

    Parameters
    ----------
    points : (V, 3) float64 vertex positions (positional; the keyword ``vertices``
        is the vertex rule)
    corners : (C,) int64 vertex of each face corner
    offsets : (F + 1,) int64 CSR face offsets
    region : (F,) bool mask of the selected faces
    curve : `modellib.curves.Curve` (`Bezier` or `BSpline`)
    projection : (3,) finite non-zero sweep direction
    displacement : (3,) finite non-zero direction of motion, not parallel to ``projection``
    vertices : {"facing", "extreme", "proportional"}
        Which vertices move, on side σ of the selection (see ``side``):
        "facing" - vertices of region faces whose unit normal n has σ n·ê1 >= 0.5
        (the paper's boundary primitives); "extreme" - vertices with
        σ s >= max(σ s) - ε, the outermost plane; "proportional" - every vertex with
        σ (s - c) > 0, mapped by s' = c + (s - c)(s_curve(h) - c)/(s_ext - c), where c
        is the centre and s_ext the σ-extreme of the region along ê1, so extreme
        vertices land on the curve and inner ones scale without folding over.
    on_miss : {"keep", "clamp", "raise"}
        A vertex whose line misses the curve is left in place, moved to the ê1
        coordinate of the curve end nearest in height, or raises `CurveMissError`.
    method : {"polyline", "recursive"}
        "polyline" crosses a polyline of ``samples`` segments (plus the curve's
        breaks) and bisects on the exact piece; "recursive" is the paper's greedy
        two-chord descent in lockstep, which can take a far crossing on curves that
        are not monotone in height.
    side : (3,) or None
        The region side to shape: σ = sign(side·ê1). None picks the side the curve
        lies on: σ = sign(mean curve s - c).
    samples : int >= 2 polyline segments
    tol : float in (0, 1), relative to the extent ``L`` of the curve and region in
        the plane; ε = tol·L is the height tolerance (curve ends included) and
        crossings are refined to well within ε.
    centre : float or None
        The ê1 coordinate c of the centre line (used by "proportional", "facing" and
        the automatic side); None takes the middle of the region's extent. Passing
        the same c to the calls for both sides of a region scales both about one line.

    Returns
    -------
    ShapeResult
        New vertices (V, 3) and the `ShapeReport`.

    Raises
    ------
    ValueError
        An unknown option value, bad ``samples``/``tol`` or a malformed ``region``.
    CurveError
        A zero or non-finite vector, a displacement parallel to the projection, an
        ambiguous side, or a "proportional" request the curve would fold.
    DegenerateCurveError
        The curve projects to a single point.
    EmptySelectionError
        ``region`` holds no face.
    OrientationError
        "facing" on an inverted mesh: the area-weighted flux Σ (A_f·ê1)(s_f - c) over
        all faces (the volume, for a closed mesh) is negative.
    CurveMissError
        ``on_miss="raise"`` and some chosen vertex misses the curve.
    """
    _check_options(vertices, on_miss, method, samples, tol, curve)
    e1, e2 = _frame(projection, displacement)
    mask = region_mask(region, len(offsets) - 1)

    used = np.zeros(len(points), dtype=bool)
    used[corners[np.repeat(mask, np.diff(offsets))]] = True
    vids = np.flatnonzero(used)
    s, h = np.stack([e1, e2]) @ points[vids].T  # (2, n): contiguous rows

    u = _parameters(int(samples), curve.breaks)
    polyline = curve(u)
    cs, ch = polyline @ e1, polyline @ e2
    (s_lo, h_lo, cs_lo, ch_lo), (s_hi, h_hi, cs_hi, ch_hi) = _extremes(s, h, cs, ch)
    if max(cs_hi - cs_lo, ch_hi - ch_lo) <= 1e-12 * np.abs(polyline).max():
        raise DegenerateCurveError(
            "curve: projects to a single point on the plane perpendicular to projection"
        )
    extent = max(max(s_hi, cs_hi) - min(s_lo, cs_lo), max(h_hi, ch_hi) - min(h_lo, ch_lo))
    eps = tol * extent
    if centre is None:
        centre = 0.5 * (s_lo + s_hi)
    elif not (isinstance(centre, (int, float, np.floating)) and math.isfinite(centre)):
        raise ValueError(f"centre: expected a finite number or None, got {centre!r}")
    sigma = _side(side, e1, cs, centre, extent)

    s_ext = s_hi if sigma > 0 else s_lo
    if vertices == "facing":
        chosen = _facing(points, corners, offsets, mask, vids, centre, sigma, e1, eps)
    elif vertices == "extreme":
        chosen = np.flatnonzero(sigma * s >= sigma * s_ext - eps)
    else:
        if abs(s_ext - centre) <= eps:
            raise CurveError(
                "region: has no extent along displacement, so 'proportional' cannot scale it"
            )
        chosen = np.flatnonzero(sigma * (s - centre) > 0)
    # 'proportional' maps each height by one crossing: the one nearest the σ-extreme
    query = np.full(len(chosen), s_ext) if vertices == "proportional" else s[chosen]

    height = h[chosen]
    if method == "polyline":
        coef_s, coef_h = _coefficients(curve, u, cs, ch, e1, e2)
        seg, target = _polyline_crossings(cs, ch, coef_s, coef_h, height, query, float(eps))
        hit = seg >= 0
    else:
        hit, target = _recursive(curve, e1, e2, height, query, eps)

    chosen, target, missed = _settle_misses(
        hit, target, chosen, on_miss, vids[chosen], height, ch, cs
    )
    if vertices == "proportional":
        target = _proportional(target, s[chosen], h[chosen], centre, s_ext, sigma)
    report = ShapeReport(
        moved=len(chosen),
        missed=missed,
        max_displacement=float(np.abs(target - s[chosen]).max()) if len(chosen) else 0.0,
    )
    return ShapeResult(_moved(points, vids[chosen], target, s[chosen], e1), report)


@functools.lru_cache(maxsize=64)
def _grid(samples: int) -> np.ndarray:
    """(samples + 1,) read-only equally spaced parameters from 0 to 1."""
    grid = np.linspace(0.0, 1.0, samples + 1)
    grid.flags.writeable = False
    return grid


def _parameters(samples: int, breaks: np.ndarray) -> np.ndarray:
    """(M + 1,) ascending polyline parameters: the grid of ``samples`` and the ``breaks``."""
    grid = _grid(samples)
    return np.unique(np.concatenate([grid, breaks])) if len(breaks) else grid


def _extremes(*rows: np.ndarray) -> tuple[list[float], list[float]]:
    """The minimum and maximum of each of the 1-D ``rows``, as floats."""
    return [float(np.minimum.reduce(r)) for r in rows], [float(np.maximum.reduce(r)) for r in rows]


def _check_options(
    vertices: str, on_miss: str, method: str, samples: int, tol: float, curve: Curve
) -> None:
    """Raise naming the first of `shape_to_curve`'s options that is not allowed."""
    for name, value, allowed in (
        ("vertices", vertices, VERTEX_RULES),
        ("on_miss", on_miss, MISS_RULES),
        ("method", method, METHODS),
    ):
        if value not in allowed:
            raise ValueError(f"{name}: expected one of {allowed}, got {value!r}")
    count(samples, "samples", 2)
    if not isinstance(tol, (int, float, np.floating)) or not 0.0 < tol < 1.0:
        raise ValueError(f"tol: expected a number in (0, 1), got {tol!r}")
    if not isinstance(curve, Curve):
        raise CurveError(f"curve: expected a modellib.curves Bezier or BSpline, got {curve!r}")


def _settle_misses(
    hit: np.ndarray,
    target: np.ndarray,
    chosen: np.ndarray,
    on_miss: str,
    ids: np.ndarray,
    height: np.ndarray,
    ch: np.ndarray,
    cs: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, int]:
    """Apply ``on_miss`` to the chosen vertices (K,) whose line missed the curve.

    Returns the vertices that move, their targets along ê1 and the number of misses.
    """
    miss = ~hit
    if miss.any() and on_miss == "raise":
        first = int(np.argmax(miss))
        raise CurveMissError(
            f"curve: {int(miss.sum())} of {len(chosen)} vertex lines miss it; the first is "
            f"vertex {ids[first]} at height {height[first]:.6g} (the curve spans "
            f"heights {ch.min():.6g} to {ch.max():.6g})"
        )
    if on_miss == "clamp":
        nearer_end = np.abs(height[miss] - ch[0]) <= np.abs(height[miss] - ch[-1])
        target[miss] = np.where(nearer_end, cs[0], cs[-1])
        move = np.ones(len(chosen), dtype=bool)
    else:
        move = hit
    return chosen[move], target[move], int(miss.sum())


def _proportional(
    target: np.ndarray, s: np.ndarray, h: np.ndarray, centre: float, s_ext: float, sigma: float
) -> np.ndarray:
    """Scale positions ``s`` (K,) about ``centre`` so the σ-extreme lands on ``target``."""
    folded = sigma * (target - centre) <= 0
    if folded.any():
        first = int(np.argmax(folded))
        raise CurveError(
            f"curve: reaches the region's centre line at height {h[first]:.6g}, "
            "so 'proportional' would fold the region over; keep the curve on one side"
        )
    return centre + (s - centre) * (target - centre) / (s_ext - centre)


def _moved(
    points: np.ndarray, ids: np.ndarray, target: np.ndarray, s: np.ndarray, e1: np.ndarray
) -> np.ndarray:
    """A copy of ``points`` (V, 3) with vertices ``ids`` (K,) moved along ê1 from ``s`` to
    ``target``."""
    out = np.array(points, dtype=np.float64)
    axis = np.flatnonzero(e1)
    if len(axis) == 1:  # ê1 = ±e_i: assign the coordinate, so the result is exact
        out[ids, axis[0]] = target * e1[axis[0]]
    else:
        out[ids] += (target - s)[:, None] * e1
    return out


def _frame(projection: object, displacement: object) -> tuple[np.ndarray, np.ndarray]:
    """In-plane unit axes ê1 (displacement) and ê2 = k̂ × ê1 (height), each (3,)."""
    k = vector3(projection, "projection", CurveError)
    k = k / math.sqrt(k @ k)
    d = vector3(displacement, "displacement", CurveError)
    d_plane = d - (d @ k) * k
    norm = math.sqrt(d_plane @ d_plane)
    if norm < 1e-9 * math.sqrt(d @ d):
        raise CurveError("displacement: must not be parallel to projection")
    e1 = d_plane / norm
    return e1, _cross(k, e1)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two (3,) vectors, as `np.cross` computes it, without its overhead."""
    return np.array(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def _side(side: object, e1: np.ndarray, cs: np.ndarray, centre: float, extent: float) -> float:
    """σ = ±1, the side of the region being shaped."""
    if side is not None:
        v = vector3(side, "side", CurveError)
        along = float(v @ e1)
        if abs(along) <= 1e-9 * math.hypot(*v.tolist()):
            raise CurveError("side: must not be perpendicular to displacement")
        return math.copysign(1.0, along)
    offset = float(cs.mean() - centre)
    if abs(offset) <= 1e-9 * extent:
        raise CurveError(
            "side: ambiguous, the curve is centred on the region along displacement; pass side="
        )
    return math.copysign(1.0, offset)


def _facing(
    points: np.ndarray,
    corners: np.ndarray,
    offsets: np.ndarray,
    mask: np.ndarray,
    vids: np.ndarray,
    centre: float,
    sigma: float,
    e1: np.ndarray,
    eps: float,
) -> np.ndarray:
    """Indices into the region's vertices ``vids`` of those on a region face facing side σ.

    A facing face that crosses the centre line gives only its corners on side σ, so
    the two sides of a region, shaped in turn, stay independent (and symmetric for
    mirrored curves).

    The orientation check uses the whole mesh: by the divergence theorem the flux
    Σ_f (A_f·ê1)(s_f - c) of a closed mesh with outward faces is its volume (> 0)
    for any c, so a negative flux means inverted faces.
    """
    area = face_area_vectors(points, corners, offsets)
    along = area @ e1
    sizes = np.diff(offsets)
    corner_s = (points @ e1)[corners]  # (C,)
    face_s = grouping.segment_sum(corner_s, offsets) / sizes
    flux = float(along @ (face_s - centre))
    if flux < -eps * np.abs(along).sum():
        raise OrientationError(
            "mesh: its faces point inward (negative volume flux along displacement), so "
            "'facing' would shape the wrong side; the mesh looks inverted"
        )
    size = np.linalg.norm(area, axis=1)
    facing = mask & (sigma * along >= FACING_MIN_COS * size) & (size > 0)
    on_side = sigma * (corner_s - centre) > eps  # (C,)
    reaches_side = np.repeat(grouping.segment_any(on_side, offsets), sizes)
    take = np.repeat(facing, sizes) & (on_side | ~reaches_side)
    on = np.zeros(len(points), dtype=bool)
    on[corners[take]] = True
    return np.flatnonzero(on[vids])


_LINE = types.Array(types.float64, 1, "C", readonly=True)


@grouping.kernel(
    grouping.OUT_INDEX(_LINE, _LINE, _LINE, _LINE, grouping.INDEX, types.float64, types.float64)
)
def _nearest_crossings(cs, ch, height, query, order, eps, penalty):  # pragma: no cover
    """For each horizontal line, the crossed polyline segment nearest its query point.

    cs, ch (M + 1,) are the polyline's coordinates along ê1 and ê2; height (N,) the
    lines' heights, query (N,) the ê1 coordinate each crossing should be nearest to,
    ``order`` (N,) the lines sorted by height. A segment spans [min h - eps, max h +
    eps]; horizontal segments are skipped (their ends are shared with crossing
    neighbours). Each segment visits the run of heights it spans (binary search), so
    the work is the crossings' count. Returns (N,) int64 segment index, -1 where the
    line crosses no segment; a segment that truly spans the height beats one within ε
    of it (by ``penalty``); ties go to the lowest index."""
    n = len(height)
    sorted_h = np.empty(n)
    for i in range(n):
        sorted_h[i] = height[order[i]]
    best = np.full(n, np.inf)
    seg = np.full(n, -1, np.int64)
    for j in range(len(ch) - 1):
        h0, h1 = ch[j], ch[j + 1]
        if h0 == h1:
            continue
        start = np.searchsorted(sorted_h, min(h0, h1) - eps, "left")
        stop = np.searchsorted(sorted_h, max(h0, h1) + eps, "right")
        for i in range(start, stop):
            q = order[i]
            tau = (height[q] - h0) / (h1 - h0)
            inside = tau >= 0 and tau <= 1
            tau = min(max(tau, 0.0), 1.0)
            dist = abs(cs[j] + tau * (cs[j + 1] - cs[j]) - query[q])
            if not inside:
                dist += penalty  # a true crossing beats one within ε of a segment
            if dist < best[q]:  # strict: a lower segment keeps a tie
                best[q] = dist
                seg[q] = j
    return seg


def _coefficients(
    curve: Curve, u: np.ndarray, cs: np.ndarray, ch: np.ndarray, e1: np.ndarray, e2: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Each polyline segment's polynomial along ê1 and ê2: two (d + 1, M) arrays whose
    row m holds the coefficients of t^m, t = (u - u_j)/(u_{j+1} - u_j) in [0, 1].

    No segment straddles a break, so on segment j the curve is one polynomial and its
    Taylor expansion at u_j is exact and well conditioned.
    """
    width = np.diff(u)
    coef_s = np.empty((curve.degree + 1, len(width)))
    coef_h = np.empty_like(coef_s)
    coef_s[0], coef_h[0] = cs[:-1], ch[:-1]
    for m in range(1, curve.degree + 1):
        derivative = curve(u[:-1], nu=m) * (width**m / math.factorial(m))[:, None]
        coef_s[m], coef_h[m] = derivative @ e1, derivative @ e2
    return coef_s, coef_h


_COEFFICIENTS = types.Array(types.float64, 2, "C", readonly=True)


@grouping.kernel(types.float64[::1](_COEFFICIENTS, _LINE, grouping.INDEX, _LINE, types.float64))
def _crossing_parameters(coef, ch, seg, height, goal):  # pragma: no cover - compiled
    """t in [0, 1] where the polynomial of segment ``seg`` (N,) reaches ``height`` (N,).

    coef (d + 1, M) holds each segment's coefficients of t^m in row m; ``ch`` (M + 1,)
    the polyline heights. Lines whose segment ends do not bracket their height take
    the nearer end. The others are bisected in lockstep, in blocks of `_BLOCK` that
    stay in cache, until every bracket of the block is straight: g at its midpoint
    within ``goal`` of the chord through its ends; the last bracket is interpolated.
    """
    n = len(seg)
    degree = coef.shape[0] - 1
    t = np.empty(n)
    g_lo = np.empty(n)
    g_hi = np.empty(n)
    for i in range(n):
        g_lo[i] = ch[seg[i]] - height[i]
        g_hi[i] = ch[seg[i] + 1] - height[i]
        t[i] = 0.0 if g_lo[i] ** 2 <= g_hi[i] ** 2 else 1.0
    idx = np.flatnonzero(g_lo * g_hi <= 0)
    lo = np.empty(_BLOCK)
    for first in range(0, len(idx), _BLOCK):
        block = idx[first : first + _BLOCK]
        lo[:] = 0.0
        w = 1.0
        for _ in range(_MAX_HALVINGS):
            w *= 0.5
            bend = 0.0
            for k in range(len(block)):
                i = block[k]
                mid = lo[k] + w
                g = coef[degree, seg[i]]
                for m in range(degree - 1, -1, -1):
                    g = g * mid + coef[m, seg[i]]
                g -= height[i]
                bend = max(bend, abs(g - 0.5 * (g_lo[i] + g_hi[i])))
                if g * g_lo[i] > 0:  # the root is in the upper half
                    lo[k] += w
                    g_lo[i] += g - g_lo[i]
                else:
                    g_hi[i] += g - g_hi[i]
            if bend <= goal:
                break
        for k in range(len(block)):
            i = block[k]
            span = g_hi[i] - g_lo[i]
            frac = -g_lo[i] / span if span != 0 else 0.5
            t[i] = lo[k] + w * min(max(frac, 0.0), 1.0)
    return t


@grouping.kernel(
    types.Tuple((grouping.OUT_INDEX, types.float64[::1]))(
        _LINE, _LINE, _COEFFICIENTS, _COEFFICIENTS, _LINE, _LINE, types.float64
    )
)
def _polyline_crossings(cs, ch, coef_s, coef_h, height, query, eps):  # pragma: no cover
    """Where horizontal lines cross the curve: ``(seg (N,), target (N,))``.

    ``seg`` is each line's polyline segment (`_nearest_crossings`, for the lines'
    heights (N,) and query points (N,); -1 where it crosses none) and ``target`` the
    ê1 coordinate where the exact curve reaches the height inside it (NaN where
    ``seg`` is -1). The sign change of g(t) = h(t) - height is bisected on the
    segment's polynomial, ``coef_h`` (d + 1, M) from `_coefficients`, until every
    bracket is straight (`_crossing_parameters`, to ε/100 of the chord), which leaves
    the moved point about that close to the curve; ``coef_s`` gives its ê1 coordinate.
    A line within ε of the segment but not truly crossing it takes the nearer end.
    """
    order = np.argsort(height, kind="mergesort")  # stable, as numpy's "stable"
    reach_hi, reach_lo = cs.max(), cs.min()
    for x in query:
        reach_hi, reach_lo = max(reach_hi, x), min(reach_lo, x)
    seg = _nearest_crossings(cs, ch, height, query, order, eps, 1.0 + 2.0 * (reach_hi - reach_lo))
    hits = np.flatnonzero(seg >= 0)
    on = seg[hits]
    t = _crossing_parameters(coef_h, ch, on, height[hits], 0.01 * eps)
    degree = coef_s.shape[0] - 1
    target = np.full(len(seg), np.nan)
    for k in range(len(hits)):
        value = coef_s[degree, on[k]]
        for m in range(degree - 1, -1, -1):
            value = value * t[k] + coef_s[m, on[k]]
        target[hits[k]] = value
    return seg, target


def _chord(
    sa: np.ndarray,
    ha: np.ndarray,
    sb: np.ndarray,
    hb: np.ndarray,
    height: np.ndarray,
    eps: float,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Cross horizontal lines with chords (sa, ha)-(sb, hb), all (N,).

    Returns ``(hit, s, gap)``: whether the height lies within ε of the chord's span,
    the ê1 coordinate of the crossing (clamped to the chord), and the height gap.
    """
    gap = np.maximum(np.maximum(np.minimum(ha, hb) - height, height - np.maximum(ha, hb)), 0.0)
    dh = hb - ha
    tau = np.clip((height - ha) / np.where(dh != 0, dh, 1.0), 0.0, 1.0)
    tau[dh == 0] = 0.5
    return gap <= eps, sa + tau * (sb - sa), gap


def _recursive(
    curve: Curve,
    e1: np.ndarray,
    e2: np.ndarray,
    height: np.ndarray,
    query: np.ndarray,
    eps: float,
) -> tuple[np.ndarray, np.ndarray]:
    """The paper's method: halve [u0, u1], keep the chord hit nearest the query point
    (or, if neither spans the height, the one nearer in height), in lockstep for all
    lines, until every chord is shorter than ε/100. Only the final chord is tested
    with the tolerance ε.

    Returns ``(hit (N,) bool, s (N,))`` from the final chord.
    """
    n = len(height)
    ends = curve(np.array([0.0, 1.0]))
    u0, u1 = np.zeros(n), np.ones(n)
    s0, h0 = np.full(n, ends[0] @ e1), np.full(n, ends[0] @ e2)
    s1, h1 = np.full(n, ends[1] @ e1), np.full(n, ends[1] @ e2)
    for _ in range(_MAX_HALVINGS):
        if not n or np.hypot(s1 - s0, h1 - h0).max() <= 0.01 * eps:
            break
        um = 0.5 * (u0 + u1)
        p = curve(um)
        sm, hm = p @ e1, p @ e2
        _, at_a, gap_a = _chord(s0, h0, sm, hm, height, eps)
        _, at_b, gap_b = _chord(sm, hm, s1, h1, height, eps)
        near_a = np.abs(at_a - query) <= np.abs(at_b - query)
        take_a = np.where((gap_a == 0) & (gap_b == 0), near_a, gap_a <= gap_b)
        u1 = np.where(take_a, um, u1)
        s1, h1 = np.where(take_a, sm, s1), np.where(take_a, hm, h1)
        u0 = np.where(take_a, u0, um)
        s0, h0 = np.where(take_a, s0, sm), np.where(take_a, h0, hm)
    hit, at, _ = _chord(s0, h0, s1, h1, height, eps)
    return hit, at


def shape_to_section(
    points: np.ndarray,
    corners: np.ndarray,
    offsets: np.ndarray,
    region: np.ndarray,
    section: object,
    axis: int,
    /,
    only: np.ndarray | None = None,
    edges: np.ndarray | None = None,
) -> ShapeResult:
    """Displace the region's vertices radially onto the prism swept by a closed convex
    ``section`` along coordinate ``axis``.

    Each vertex moves in the plane across the axis, along the ray from the section's
    centre (the mean of its points) through it, to where the ray leaves the section;
    its coordinate along the axis is kept. A vertex at the centre stays. A prism grown
    from a pleated footprint (a staircase of diagonal cells) becomes one of its
    convex hull, with every vertex moved outwards only. With ``edges``, each vertex
    moves instead straight onto the edge given for it (its foot, clamped to the edge):
    a vertex in a deep, narrow pocket onto the pocket's lid, where its ray would carry
    it along the lid, past its neighbours.

    Parameters
    ----------
    points : (V, 3) float64 vertex positions
    corners : (C,) int64 vertex of each face corner
    offsets : (F + 1,) int64 CSR face offsets
    region : (F,) bool mask of the faces whose vertices move
    section : (k, 2) float, k >= 3, a convex polygon in order, in the cross
        coordinates (the two axes other than ``axis``, ascending)
    axis : int in {0, 1, 2}
    only : (V,) bool or None, the vertices that may move (None: all of the region's)
    edges : (V,) int or None, for each moving vertex the edge (from point i to i + 1)
        it moves straight onto (None: along the rays)

    Returns
    -------
    ShapeResult
        New vertices (V, 3) and the `ShapeReport` (``missed`` is always 0).
    """
    polygon = np.asarray(section, dtype=np.float64)
    if polygon.ndim != 2 or polygon.shape[1] != 2 or len(polygon) < 3:
        raise ValueError(f"section: expected (k, 2) points with k >= 3, got {polygon.shape}")
    if not np.all(np.isfinite(polygon)):
        raise ValueError("section: points must be finite")
    if axis not in (0, 1, 2):
        raise ValueError(f"axis: expected 0, 1 or 2, got {axis!r}")
    mask = region_mask(region, len(offsets) - 1)
    used = np.zeros(len(points), dtype=bool)
    used[corners[np.repeat(mask, np.diff(offsets))]] = True
    ids = np.flatnonzero(used if only is None else used & np.asarray(only, dtype=bool))
    cross = [i for i in range(3) if i != axis]
    out = np.array(points, dtype=np.float64)
    p = points[ids][:, cross]
    if edges is None:
        out[np.ix_(ids, cross)] = _along_rays(p, polygon)
    else:
        out[np.ix_(ids, cross)] = _onto_edges(p, polygon, np.asarray(edges)[ids])
    shift = np.linalg.norm(out[ids] - points[ids], axis=1)
    report = ShapeReport(len(ids), 0, float(shift.max()) if len(ids) else 0.0)
    return ShapeResult(out, report)


def _along_rays(p: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """(n, 2) where the rays from the convex ``polygon``'s centre through ``p`` (n, 2)
    leave it (``p`` itself at the centre)."""
    centre = polygon.mean(axis=0)
    d = p - centre  # (n, 2) rays
    a = polygon - centre  # (k, 2) edges a -> b
    e = np.roll(polygon, -1, axis=0) - polygon
    # centre + t d = a + s e: t = (a × e) / (d × e), s = (a × d) / (d × e)
    den = d[:, :1] * e[:, 1] - d[:, 1:] * e[:, 0]  # (n, k)
    safe = np.where(den == 0, 1.0, den)
    t = (a[:, 0] * e[:, 1] - a[:, 1] * e[:, 0]) / safe
    s = (a[:, 0] * d[:, 1:] - a[:, 1] * d[:, :1]) / safe
    hit = (den != 0) & (t > 0) & (s >= -1e-12) & (s <= 1 + 1e-12)
    scale = np.where(hit, t, np.inf).min(axis=1)
    scale = np.where(np.isfinite(scale), scale, 1.0)
    return centre + scale[:, None] * d


def _onto_edges(p: np.ndarray, polygon: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(n, 2) the feet of ``p`` (n, 2) on the ``polygon``'s edges ``edges`` (n,),
    clamped to them."""
    a = polygon[edges]
    e = np.roll(polygon, -1, axis=0)[edges] - a
    t = np.clip(np.einsum("nj,nj->n", p - a, e) / np.einsum("nj,nj->n", e, e), 0.0, 1.0)
    return a + t[:, None] * e
