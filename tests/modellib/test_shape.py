"""Curve shaping: the kernel on box arrays, the Model wrapper, and the paper's LOD experiment.

Crossings are checked against an independent oracle: SciPy's `brentq` on the
exact curve inside brackets found by dense sampling.
"""

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

from modellib.curves import Bezier, BSpline
from modellib.errors import (
    CurveError,
    CurveMissError,
    DegenerateCurveError,
    EmptySelectionError,
    OrientationError,
)
from modellib.model import Model
from modellib.ops import shape as shape_op
from modellib.ops.shape import ShapeReport, shape_to_curve

Z, X, Y = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)
WAIST = Bezier([[0.5, 1, 0], [0.1, 0, 0], [0.45, -1, 0]])


def box(cells=(2, 4, 3)) -> Model:
    """Box x in [-0.5, 0.5], y in [-1, 1], z in [-0.5, 0.5]."""
    return Model.box(size=(1, 2, 1), cells=cells)


def run(m: Model, curve, projection=Z, displacement=X, points=None, **options):
    mask = np.ones(m.num_faces, dtype=bool)
    v = m.vertices if points is None else points
    return shape_to_curve(v, m.corners, m.offsets, mask, curve, projection, displacement, **options)


def crossings(curve, e1, e2, height, n=4001):
    """All ê1 coordinates where the exact projected curve reaches ``height``."""
    u = np.linspace(0, 1, n)
    g = curve(u) @ e2 - height
    g[np.abs(g) <= 1e-12] = 0.0  # a height at a sample (e.g. a curve end) is a crossing
    out = [curve(np.array([u[i]]))[0] @ e1 for i in np.flatnonzero(g == 0)]
    for i in np.flatnonzero(g[:-1] * g[1:] < 0):
        root = brentq(lambda t: curve(np.array([t]))[0] @ e2 - height, u[i], u[i + 1], xtol=1e-15)
        out.append(curve(np.array([root]))[0] @ e1)
    return np.array(out)


@st.composite
def monotone_curves(draw):
    """Curves in the plane z = 0 from height 1 down to -1, strictly monotone in height,
    with x in [0.2, 0.8]: monotone control heights make a monotone curve."""
    kind = draw(st.sampled_from(["bezier", "bspline"]))
    degree = draw(st.integers(1, 4))
    n = degree + 1 if kind == "bezier" else draw(st.integers(degree + 1, degree + 5))
    steps = np.array(draw(st.lists(st.floats(0.2, 1.0), min_size=n - 1, max_size=n - 1)))
    heights = 1 - 2 * np.concatenate([[0], np.cumsum(steps)]) / steps.sum()
    xs = np.array(draw(st.lists(st.floats(0.2, 0.8), min_size=n, max_size=n)))
    zs = np.array(draw(st.lists(st.floats(-1, 1), min_size=n, max_size=n)))
    pts = np.stack([xs, heights, zs], axis=1)
    return Bezier(pts) if kind == "bezier" else BSpline(pts, degree=degree)


def moved_mask(before, after):
    return np.any(before != after, axis=1)


# ---- geometry ----------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(monotone_curves(), st.sampled_from([4, 32, 512]))
def test_moved_vertices_lie_on_the_swept_surface(curve, samples):
    m = box()
    result = run(m, curve, samples=samples)
    v = result.vertices
    side = np.isclose(m.vertices[:, 0], 0.5)  # the +x faces' vertices face the curve
    assert result.report == ShapeReport(
        moved=int(side.sum()),
        missed=0,
        max_displacement=pytest.approx(np.abs(v[:, 0] - m.vertices[:, 0]).max(), abs=0),
    )
    for i in np.flatnonzero(side):
        (exact,) = crossings(curve, np.array(X), np.array(Y), v[i, 1])
        assert abs(v[i, 0] - exact) <= 1e-9
    np.testing.assert_array_equal(v[~side], m.vertices[~side])


@settings(max_examples=20, deadline=None)
@given(monotone_curves(), st.integers(0, 2**32 - 1))
def test_shaping_is_equivariant_under_rotation(curve, seed):
    """An oblique frame (ê1 not an axis) gives the rotated result of the axis-aligned one."""
    m = box()
    rot = Rotation.random(random_state=seed).as_matrix()
    turned = type(curve)(
        curve.points @ rot.T, **({} if isinstance(curve, Bezier) else {"degree": curve.degree})
    )
    plain = run(m, curve)
    oblique = run(m, turned, rot @ Z, rot @ X, points=m.vertices @ rot.T)
    np.testing.assert_allclose(oblique.vertices, plain.vertices @ rot.T, atol=1e-9)
    assert oblique.report.moved == plain.report.moved
    # only the displacement component changed
    k, e2 = rot @ Z, rot @ Y
    before = m.vertices @ rot.T
    np.testing.assert_allclose(oblique.vertices @ k, before @ k, atol=1e-12)
    np.testing.assert_allclose(oblique.vertices @ e2, before @ e2, atol=1e-12)


def test_only_the_displacement_coordinate_changes_exactly():
    m = box()
    v = run(m, WAIST).vertices
    np.testing.assert_array_equal(v[:, 1:], m.vertices[:, 1:])
    # a displacement component along the projection is ignored; the sign of ê1 does not matter
    np.testing.assert_array_equal(run(m, WAIST, displacement=(2.0, 0.0, 0.7)).vertices, v)
    np.testing.assert_array_equal(run(m, WAIST, displacement=(-1.0, 0.0, 0.0)).vertices, v)


@pytest.mark.parametrize("rule", ["facing", "extreme"])
def test_a_straight_line_gives_an_exactly_planar_side(rule):
    m = box()
    line = Bezier([[0.3, 1.0, 0.0], [0.3, -1.0, 0.0]])
    r = run(m, line, vertices=rule)
    moved = np.isclose(m.vertices[:, 0], 0.5)
    assert r.report.moved == moved.sum()
    np.testing.assert_array_equal(r.vertices[moved, 0], 0.3)
    # a slanted straight line: moved vertices are coplanar, x = 0.4 + 0.05 y
    slanted = Bezier([[0.45, 1.0, 0.0], [0.35, -1.0, 0.0]])
    v = run(m, slanted, vertices=rule).vertices[moved]
    np.testing.assert_allclose(v[:, 0], 0.4 + 0.05 * v[:, 1], atol=1e-15)


@pytest.mark.parametrize("rule", ["facing", "extreme"])
@pytest.mark.parametrize("method", ["polyline", "recursive"])
def test_shaping_twice_is_idempotent(rule, method):
    m = box()
    first = run(m, WAIST, vertices=rule, method=method)
    second = run(m, WAIST, points=first.vertices, vertices=rule, method=method)
    assert second.report.max_displacement <= 1e-12
    np.testing.assert_allclose(second.vertices, first.vertices, atol=1e-12, rtol=0)


@settings(max_examples=30, deadline=None)
@given(monotone_curves())
def test_recursive_and_polyline_agree_on_monotone_curves(curve):
    m = box()
    poly = run(m, curve)
    rec = run(m, curve, method="recursive")
    assert rec.report.moved == poly.report.moved
    # both claim the exact crossing to within tol * extent / 100 (extent < 2.2 here)
    np.testing.assert_allclose(rec.vertices, poly.vertices, atol=1e-9, rtol=0)


def test_polyline_takes_the_nearest_of_several_crossings():
    """A cubic that rises, falls and rises again crosses heights in [-0.5, 0.5] three
    times; each vertex goes to the crossing nearest to it. The recursive method is
    greedy, so it only promises to land on some crossing."""
    zigzag = Bezier([[0.0, -1.2, 0.0], [0.4, 3.5, 0.0], [0.8, -3.5, 0.0], [1.2, 1.2, 0.0]])
    m = box()  # +x side at x = 0.5, rows at y = -1, -0.5, 0, 0.5, 1
    poly = run(m, zigzag)
    rec = run(m, zigzag, method="recursive")
    side = np.flatnonzero(np.isclose(m.vertices[:, 0], 0.5))
    assert poly.report.moved == rec.report.moved == len(side)
    counts = []
    for i in side:
        found = crossings(zigzag, np.array(X), np.array(Y), m.vertices[i, 1])
        counts.append(len(found))
        assert abs(poly.vertices[i, 0] - found[np.argmin(np.abs(found - 0.5))]) <= 1e-9
        assert np.abs(rec.vertices[i, 0] - found).min() <= 1e-9
    assert sorted(set(counts)) == [1, 3]


# ---- which vertices move -----------------------------------------------------------------


def test_facing_moves_the_vertices_of_faces_on_the_curve_side():
    m = box(cells=(2, 4, 3))
    r = run(m, WAIST)
    assert r.report.moved == 5 * 4  # (ny + 1)(nz + 1) vertices on the +x side
    left = Bezier(WAIST.points * [-1, 1, 1])
    r_left = run(m, left)  # the curve lies at x < 0: the automatic side is -x
    changed = moved_mask(m.vertices, r_left.vertices)
    assert np.all(m.vertices[changed, 0] == -0.5)
    np.testing.assert_array_equal(run(m, left, side=(-3, 1, 0)).vertices, r_left.vertices)


@pytest.mark.parametrize("method", ["polyline", "recursive"])
def test_a_region_with_no_face_toward_the_curve_moves_nothing(method):
    m = box()
    top = np.isclose(m.face_normals()[:, 1], 1.0)  # faces +y, perpendicular to ê1 = x
    r = shape_to_curve(m.vertices, m.corners, m.offsets, top, WAIST, Z, X, method=method)
    assert r.report == ShapeReport(moved=0, missed=0, max_displacement=0.0)
    np.testing.assert_array_equal(r.vertices, m.vertices)


def test_extreme_moves_only_the_outermost_plane():
    m = box(cells=(2, 4, 3))
    rot = Rotation.from_euler("y", 20, degrees=True).as_matrix()
    v = m.vertices @ rot.T
    s = v[:, 0]
    outer = s >= s.max() - 1e-12  # one vertical edge of the rotated box
    line = Bezier([[0.9, 1.0, 0.0], [0.9, -1.0, 0.0]])
    r = run(m, line, points=v, vertices="extreme")
    assert r.report.moved == outer.sum() == 5
    np.testing.assert_array_equal(r.vertices[outer, 0], 0.9)
    np.testing.assert_array_equal(r.vertices[~outer], v[~outer])
    # 'facing' takes the whole face turned 20° from +x (the one at 70° is not facing)
    normals = m.face_normals() @ rot.T
    facing_faces = normals[:, 0] >= 0.5
    expected = np.unique(np.concatenate([m.faces[f] for f in np.flatnonzero(facing_faces)]))
    r = run(m, line, points=v)
    np.testing.assert_array_equal(np.flatnonzero(moved_mask(v, r.vertices)), expected)


def test_proportional_scales_from_the_centre_without_folding():
    m = box(cells=(4, 4, 2))
    r = run(m, WAIST, vertices="proportional")
    v0, v = m.vertices, r.vertices
    right = v0[:, 0] > 0
    assert r.report.moved == right.sum()
    np.testing.assert_array_equal(v[~right], v0[~right])
    for i in np.flatnonzero(right):
        (s_curve,) = crossings(WAIST, np.array(X), np.array(Y), v0[i, 1])
        assert abs(v[i, 0] - v0[i, 0] * s_curve / 0.5) <= 1e-9
    # the map is increasing in x at every height, so nothing folds over
    for y in np.unique(v0[:, 1]):
        row = np.flatnonzero(v0[:, 1] == y)
        order = np.argsort(v0[row, 0], kind="stable")
        assert np.all(np.diff(v[row[order], 0]) >= 0)


# ---- misses ------------------------------------------------------------------------------

UPPER = Bezier([[0.3, 1.0, 0.0], [0.4, 0.0, 0.0]])  # covers heights 0..1 only


def test_misses_are_kept_clamped_or_raised():
    m = box(cells=(2, 4, 2))  # rows at y = -1, -0.5, 0, 0.5, 1; 3 vertices per row on +x
    below = np.isclose(m.vertices[:, 0], 0.5) & (m.vertices[:, 1] < 0)
    kept = run(m, UPPER)
    assert (kept.report.moved, kept.report.missed) == (9, 6)
    np.testing.assert_array_equal(kept.vertices[below], m.vertices[below])
    clamped = run(m, UPPER, on_miss="clamp")
    assert (clamped.report.moved, clamped.report.missed) == (15, 6)
    np.testing.assert_array_equal(clamped.vertices[below, 0], 0.4)
    np.testing.assert_array_equal(clamped.vertices[~below], kept.vertices[~below])
    with pytest.raises(CurveMissError, match=r"6 of 15 vertex lines miss"):
        run(m, UPPER, on_miss="raise")
    with pytest.raises(CurveMissError):
        run(m, UPPER, on_miss="raise", method="recursive")
    rec = run(m, UPPER, method="recursive")
    assert (rec.report.moved, rec.report.missed) == (9, 6)


def test_curve_end_heights_are_inclusive_within_tolerance():
    m = box()
    shrink = 1 - 1e-12  # ends 1e-12 inside the box's top and bottom rows
    inside = Bezier(WAIST.points * [1, shrink, 1])
    for method in ("polyline", "recursive"):
        r = run(m, inside, method=method, on_miss="raise")
        assert r.report.missed == 0


def nearest_crossings_by_brute_force(cs, ch, height, query, eps):
    """Every (line, segment) pair at once: the spec of `_polyline_crossings`' segments."""
    h0, h1 = ch[:-1], ch[1:]
    spans = (np.minimum(h0, h1) - eps <= height[:, None]) & (
        height[:, None] <= np.maximum(h0, h1) + eps
    )
    spans &= h0 != h1
    with np.errstate(divide="ignore", invalid="ignore"):
        tau = (height[:, None] - h0) / (h1 - h0)
    inside = (tau >= 0) & (tau <= 1)
    at = cs[:-1] + np.clip(tau, 0, 1) * (cs[1:] - cs[:-1])
    penalty = 1.0 + 2.0 * (max(query.max(), cs.max()) - min(query.min(), cs.min()))
    dist = np.where(spans, np.abs(at - query[:, None]) + penalty * ~inside, np.inf)
    return np.where(spans.any(axis=1), np.argmin(dist, axis=1), -1)


@settings(max_examples=60, deadline=None)
@given(
    polyline=st.lists(st.tuples(st.integers(-4, 4), st.integers(-4, 4)), min_size=2, max_size=9),
    lines=st.lists(st.tuples(st.integers(-10, 10), st.integers(-10, 10)), min_size=1, max_size=30),
)
def test_polyline_crossings_match_every_pair_tried(polyline, lines):
    # integer grids (heights on the polyline's vertices, horizontal segments, ties) are
    # the hard cases; halves put lines between the vertices too
    cs, ch = np.array(polyline, dtype=float).T.copy()
    height, query = np.array(lines, dtype=float).T.copy() / 2
    eps = 1e-9
    linear = [np.stack([c[:-1], np.diff(c)]) for c in (cs, ch)]  # the polyline itself
    segments, _ = shape_op._polyline_crossings(cs, ch, *linear, height, query, eps)
    np.testing.assert_array_equal(
        segments, nearest_crossings_by_brute_force(cs, ch, height, query, eps)
    )


def test_shaping_is_deterministic_and_leaves_inputs_alone():
    m = box()
    before = m.vertices.copy()
    a, b = run(m, WAIST), run(m, WAIST)
    np.testing.assert_array_equal(a.vertices, b.vertices)
    assert a.report == b.report
    np.testing.assert_array_equal(m.vertices, before)


# ---- Model wrapper -----------------------------------------------------------------------


def test_model_shape_to_curve_keeps_topology_and_labels():
    m = box(cells=(2, 4, 2))
    upper = m.select(y=(0.5, 1.0), name="upper")
    corners, offsets = m.corners.copy(), m.offsets.copy()
    faces_before = upper.face_indices().copy()
    report = m.shape_to_curve(upper, WAIST, Z, X)
    assert isinstance(report, ShapeReport)
    assert report.moved == 3 * 3  # +x vertices at y = 0, 0.5, 1
    np.testing.assert_array_equal(m.corners, corners)
    np.testing.assert_array_equal(m.offsets, offsets)
    np.testing.assert_array_equal(m.selection("upper").face_indices(), faces_before)
    assert m.is_closed() and m.is_manifold() and m.is_consistently_oriented()
    assert m.euler_characteristic() == 2
    assert m.signed_volume() < 2.0  # the waist curve moves the side inward
    lower = m.vertices[:, 1] < -1e-12
    np.testing.assert_array_equal(m.vertices[lower], box(cells=(2, 4, 2)).vertices[lower])


def test_model_shape_to_curve_passes_options():
    m = box(cells=(2, 4, 2))
    r = m.shape_to_curve(m.root, UPPER, Z, X, on_miss="clamp", vertices="extreme")
    assert (r.moved, r.missed) == (15, 6)
    with pytest.raises(ValueError, match="vertices"):
        m.shape_to_curve(m.root, UPPER, Z, X, vertices="boundary")


def silhouette_gap(model: Model, curve, heights: np.ndarray) -> float:
    """Largest horizontal gap between the curve and the mesh's +x outline seen along z.

    The outline at height y is the largest x where the plane y cuts a triangle edge.
    """
    tris, _ = model.triangles()
    edges = np.concatenate([tris[:, [0, 1]], tris[:, [1, 2]], tris[:, [2, 0]]])
    a, b = model.vertices[edges[:, 0]], model.vertices[edges[:, 1]]
    ya, yb, y = a[:, 1:2], b[:, 1:2], heights[None, :]
    dy = yb - ya
    tau = np.divide(y - ya, dy, out=np.zeros((len(a), len(heights))), where=dy != 0)
    x = a[:, :1] + tau * (b[:, :1] - a[:, :1])
    outline = np.where((ya - y) * (yb - y) <= 0, x, -np.inf).max(axis=0)
    dense = curve(np.linspace(0, 1, 200_001))
    order = np.argsort(dense[:, 1])
    return float(np.abs(outline - np.interp(heights, dense[order, 1], dense[order, 0])).max())


@pytest.mark.parametrize("curve", [WAIST, Bezier([[0.45, 1, 0], [0.9, 0, 0], [0.5, -1, 0]])])
def test_level_of_detail_improves_the_fit(curve):
    """Paper §6.5, Fig. 8: the same box flat-subdivided 0..3 times and shaped to one curve.

    These quadratics have x quadratic in y, so the chord error is spacing² · |x''| / 8.
    Every two √2 levels halve the vertex spacing along the outline, so the gap must
    fall by exactly 4 over two levels and never grow in between.
    """
    heights = np.linspace(-1, 1, 2001)
    gaps = []
    for levels in range(4):
        m = box(cells=(1, 2, 1))
        m.subdivide(smoothness=0.0, levels=levels)
        report = m.shape_to_curve(m.root, curve, Z, X)
        assert report.missed == 0 and report.moved > 0
        assert m.is_closed() and m.is_manifold()
        gaps.append(silhouette_gap(m, curve, heights))
    assert all(later <= earlier + 1e-12 for earlier, later in itertools.pairwise(gaps))
    assert gaps[2] == pytest.approx(gaps[0] / 4, rel=1e-3)
    assert gaps[3] == pytest.approx(gaps[1] / 4, rel=1e-3)


# ---- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("options", "error", "match"),
    [
        ({"projection": (0, 0, 0)}, CurveError, "projection: must be non-zero"),
        ({"projection": (0, np.nan, 1)}, CurveError, "projection: must be finite"),
        ({"projection": (0, 0, np.inf)}, CurveError, "projection: must be finite"),
        ({"projection": (0, 1)}, CurveError, r"projection: expected shape \(3,\)"),
        ({"projection": "z"}, CurveError, "projection"),
        ({"displacement": (0, 0, 0)}, CurveError, "displacement: must be non-zero"),
        ({"displacement": (np.nan, 0, 0)}, CurveError, "displacement: must be finite"),
        ({"displacement": (0, 0, -2)}, CurveError, "displacement: must not be parallel"),
        ({"side": (0, 1, 0)}, CurveError, "side: must not be perpendicular"),
        ({"side": (np.inf, 0, 0)}, CurveError, "side: must be finite"),
        ({"vertices": "boundary"}, ValueError, "vertices: expected one of"),
        ({"on_miss": "skip"}, ValueError, "on_miss: expected one of"),
        ({"method": "newton"}, ValueError, "method: expected one of"),
        ({"samples": 1}, ValueError, "samples"),
        ({"samples": 2.5}, ValueError, "samples"),
        ({"samples": True}, ValueError, "samples"),
        ({"tol": 0.0}, ValueError, "tol"),
        ({"tol": float("nan")}, ValueError, "tol"),
        ({"curve": [[0, 0, 0], [1, 1, 0]]}, CurveError, "curve: expected"),
    ],
)
def test_bad_requests_name_the_parameter(options, error, match):
    m = box()
    args = {"curve": WAIST, "projection": Z, "displacement": X}
    args.update(options)
    curve, projection, displacement = (
        args.pop("curve"),
        args.pop("projection"),
        args.pop("displacement"),
    )
    with pytest.raises(error, match=match) as info:
        run(m, curve, projection, displacement, **args)
    assert isinstance(info.value, ValueError)


def test_bad_regions_and_degenerate_geometry():
    m = box()
    mask = np.zeros(m.num_faces, dtype=bool)
    with pytest.raises(EmptySelectionError, match="region"):
        shape_to_curve(m.vertices, m.corners, m.offsets, mask, WAIST, Z, X)
    with pytest.raises(ValueError, match="region"):
        shape_to_curve(m.vertices, m.corners, m.offsets, mask[:-1] | True, WAIST, Z, X)
    with pytest.raises(DegenerateCurveError, match="single point"):
        run(m, Bezier([[0.3, 0.2, -1.0], [0.3, 0.2, 1.0]]))  # along the projection
    centred = Bezier([[-0.5, 1.0, 0.0], [0.5, -1.0, 0.0]])
    with pytest.raises(CurveError, match="side: ambiguous"):
        run(m, centred)
    assert run(m, centred, side=X).report.moved > 0
    with pytest.raises(CurveError, match="fold"):
        run(m, Bezier([[0.5, 1.0, 0.0], [-0.3, -1.0, 0.0]]), vertices="proportional", side=X)
    side_faces = np.isclose(m.face_normals()[:, 0], 1.0)
    with pytest.raises(CurveError, match="no extent"):
        shape_to_curve(
            m.vertices, m.corners, m.offsets, side_faces, WAIST, Z, X, vertices="proportional"
        )


def test_inverted_mesh_with_facing_raises_orientation_error():
    m = box()
    flipped = m.corners.reshape(-1, 4)[:, ::-1].ravel()
    mask = np.ones(m.num_faces, dtype=bool)
    with pytest.raises(OrientationError, match="inverted"):
        shape_to_curve(m.vertices, flipped, m.offsets, mask, WAIST, Z, X)
    # the other rules do not use normals
    r = shape_to_curve(m.vertices, flipped, m.offsets, mask, WAIST, Z, X, vertices="extreme")
    assert r.report.moved == run(m, WAIST).report.moved


def test_inward_facing_region_of_a_valid_shell_is_not_called_inverted():
    """A closed shell with a cavity: its inner walls face inward, yet the mesh is fine."""
    outer = Model.box(size=(2, 4, 2))
    inner = box(cells=(2, 4, 3))
    quads = inner.corners.reshape(-1, 4)[:, ::-1] + outer.num_vertices
    shell = Model.from_arrays(
        np.concatenate([outer.vertices, inner.vertices]),
        np.concatenate([outer.corners.reshape(-1, 4), quads]),
    )
    assert shell.is_closed() and shell.signed_volume() == pytest.approx(16 - 2)
    cavity = np.arange(shell.num_faces) >= outer.num_faces
    r = shape_to_curve(shell.vertices, shell.corners, shell.offsets, cavity, WAIST, Z, X)
    # side σ = +x; the cavity faces with normal +x form its x = -0.5 wall: 5 x 4 vertices
    changed = moved_mask(shell.vertices, r.vertices)
    assert r.report.moved == changed.sum() == 5 * 4
    assert np.all(shell.vertices[changed, 0] == -0.5)


@pytest.mark.parametrize("levels", range(5))
@pytest.mark.parametrize("cells", [(1, 2, 1), (2, 3, 2)])
def test_both_sides_shaped_in_turn_stay_mirror_symmetric(levels, cells):
    """Fig. 8: a box flat-subdivided ``levels`` times, each side shaped to mirrored curves.

    The result is mirror symmetric at every level, and every vertex that was on a
    side plane (the silhouette along the projection) ends on its curve.
    """
    from scipy.spatial import cKDTree

    w, h, d = 0.398, 0.611, 0.288
    right = Bezier([[w / 2, h / 2, 0], [w / 2 - 0.35 * w, 0, 0], [w / 2 - 0.1 * w, -h / 2, 0]])
    left = Bezier(right.points * [-1, 1, 1])
    m = Model.box((w, h, d), cells=cells)
    m.subdivide(smoothness=0.0, levels=levels)
    on_side = np.abs(np.abs(m.vertices[:, 0]) - w / 2) < 1e-12
    for curve in (right, left):
        m.shape_to_curve(m.root, curve, (0, 0, 1), (1, 0, 0))
    v = m.vertices
    distance, _ = cKDTree(v).query(v * [-1, 1, 1])
    assert distance.max() < 1e-9
    ts = np.linspace(0, 1, 20001)
    outline = right(ts)
    x_at = np.interp(v[on_side, 1], outline[::-1, 1], outline[::-1, 0])
    np.testing.assert_allclose(np.abs(v[on_side, 0]), x_at, atol=1e-6)


# ---- shaping to a closed section ----------------------------------------------------------

SQUARE = np.array([[-1.0, -1.0], [1.0, -1.0], [1.0, 1.0], [-1.0, 1.0]])  # (x, z), in order


def pleated_prism() -> Model:
    """A prism along y (y in [0, 1]) over a star: the corners of ``SQUARE`` alternating
    with its edges' midpoints pulled halfway to the centre (pleats)."""
    ring = [(-1, -1), (0, -0.5), (1, -1), (0.5, 0), (1, 1), (0, 0.5), (-1, 1), (-0.5, 0)]
    bottom = np.insert(np.array(ring, dtype=float), 1, 0.0, axis=1)
    top = bottom + (0.0, 1.0, 0.0)
    quads = [[i, (i + 1) % 8, 8 + (i + 1) % 8, 8 + i] for i in range(8)]
    return Model.from_arrays(np.concatenate([bottom, top]), quads)


def test_shape_to_section_puts_every_vertex_on_the_section_along_its_ray():
    m = pleated_prism()
    before = m.vertices.copy()
    report = m.shape_to_section(m.root, SQUARE, 1)
    a, b = before[:, [0, 2]], m.vertices[:, [0, 2]]
    assert np.allclose(np.abs(b).max(axis=1), 1.0)  # on the square
    assert np.array_equal(m.vertices[:, 1], before[:, 1])  # nothing moves along the axis
    assert np.allclose(a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0], 0.0)  # along its ray
    assert np.all(np.linalg.norm(b, axis=1) >= np.linalg.norm(a, axis=1))  # outwards
    assert report.moved == 16 and report.max_displacement == pytest.approx(0.5)


def test_shape_to_section_moves_only_the_chosen_vertices():
    m = pleated_prism()
    before = m.vertices.copy()
    only = np.zeros(m.num_vertices, dtype=bool)
    only[8:] = True
    m.shape_to_section(m.root, SQUARE, 1, only)
    assert np.array_equal(m.vertices[:8], before[:8])
    assert np.allclose(np.abs(m.vertices[8:, [0, 2]]).max(axis=1), 1.0)


def test_shape_to_section_moves_straight_onto_the_given_edges():
    m = pleated_prism()
    before = m.vertices.copy()
    only = np.zeros(m.num_vertices, dtype=bool)
    only[[1, 9]] = True  # the pleat (0, -0.5) under the square's edge 0, at both ends
    edges = np.zeros(m.num_vertices, dtype=np.int64)
    edges[[1, 9]] = 0
    report = m.shape_to_section(m.root, SQUARE, 1, only, edges=edges)
    assert np.allclose(m.vertices[[1, 9]][:, [0, 2]], [[0.0, -1.0], [0.0, -1.0]])
    assert np.array_equal(m.vertices[~only], before[~only])
    assert report.moved == 2 and report.max_displacement == pytest.approx(0.5)


def test_shape_to_section_clamps_a_foot_to_its_edge():
    m = pleated_prism()
    edges = np.ones(m.num_vertices, dtype=np.int64)  # edge 1: x = 1, z from -1 to 1
    m.shape_to_section(m.root, SQUARE, 1, edges=edges)
    assert np.allclose(m.vertices[:, 0], 1.0)
    assert np.all(np.abs(m.vertices[:, 2]) <= 1.0 + 1e-12)


@pytest.mark.parametrize(
    "section", [np.zeros((2, 2)), np.zeros((4, 3)), np.array([[0, 0], [1, 0], [np.nan, 1]])]
)
def test_shape_to_section_rejects_a_malformed_section(section):
    m = pleated_prism()
    with pytest.raises(ValueError, match="section"):
        m.shape_to_section(m.root, section, 1)
