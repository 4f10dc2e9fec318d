"""Bézier and B-spline curves: evaluation against independent formulas, and bad input."""

from math import comb

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from modellib.curves import Bezier, BSpline, Curve
from modellib.errors import DegenerateCurveError

coords = st.floats(-10, 10, allow_nan=False, allow_infinity=False)


def control_points(min_n: int, max_n: int):
    return st.integers(min_n, max_n).flatmap(lambda n: arrays(np.float64, (n, 3), elements=coords))


def de_casteljau(points: np.ndarray, u: float) -> np.ndarray:
    p = points.copy()
    while len(p) > 1:
        p = (1 - u) * p[:-1] + u * p[1:]
    return p[0]


U = np.linspace(0.0, 1.0, 17)


# ---- Bézier ------------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(control_points(2, 8))
def test_bezier_matches_de_casteljau(points):
    curve = Bezier(points)
    assert curve.degree == len(points) - 1
    expected = np.array([de_casteljau(points, u) for u in U])
    scale = 1 + np.abs(points).max()
    np.testing.assert_allclose(curve(U), expected, atol=1e-12 * scale)
    np.testing.assert_array_equal(curve(np.array([0.0, 1.0])), points[[0, -1]])


def test_bezier_quadratic_closed_form_and_derivatives():
    p = np.array([[0.0, 0, 0], [1, 2, 0], [3, 0, 1]])
    c = Bezier(p)
    u = U[:, None]
    np.testing.assert_allclose(c(U), (1 - u) ** 2 * p[0] + 2 * u * (1 - u) * p[1] + u**2 * p[2])
    np.testing.assert_allclose(c(U, nu=1), 2 * (1 - u) * (p[1] - p[0]) + 2 * u * (p[2] - p[1]))
    np.testing.assert_allclose(c(U, nu=2), np.broadcast_to(2 * (p[2] - 2 * p[1] + p[0]), (17, 3)))
    np.testing.assert_array_equal(c(U, nu=3), np.zeros((17, 3)))
    np.testing.assert_array_equal(c(U, nu=9), np.zeros((17, 3)))
    assert c.breaks.shape == (0,)


def test_bezier_bernstein_basis_sums_to_one():
    # a curve whose control points are the unit basis of R^n reproduces the Bernstein basis
    n = 3
    pts = np.eye(3)
    c = Bezier(pts)
    u = U[:, None]
    basis = np.hstack([comb(n - 1, i) * u**i * (1 - u) ** (n - 1 - i) for i in range(n)])
    np.testing.assert_allclose(c(U), basis, atol=1e-15)
    np.testing.assert_allclose(c(U).sum(axis=1), 1.0)


# ---- B-spline ----------------------------------------------------------------------------


@settings(max_examples=30, deadline=None)
@given(control_points(2, 9))
def test_clamped_bspline_of_full_degree_is_the_bezier_curve(points):
    spline = BSpline(points, degree=len(points) - 1)
    scale = 1 + np.abs(points).max()
    np.testing.assert_allclose(spline(U), Bezier(points)(U), atol=1e-11 * scale)
    assert spline.breaks.shape == (0,)


@settings(max_examples=30, deadline=None)
@given(st.integers(1, 4).flatmap(lambda k: st.tuples(st.just(k), control_points(k + 1, k + 6))))
def test_clamped_uniform_bspline(case):
    k, points = case
    n = len(points)
    c = BSpline(points, degree=k)
    t = c.knots
    assert t.shape == (n + k + 1,)
    np.testing.assert_array_equal(t[: k + 1], 0.0)
    np.testing.assert_array_equal(t[n:], 1.0)
    np.testing.assert_allclose(np.diff(t[k : n + 1]), 1.0 / (n - k))
    np.testing.assert_allclose(c.breaks, np.arange(1, n - k) / (n - k))
    ends = c(np.array([0.0, 1.0]))
    np.testing.assert_allclose(ends, points[[0, -1]], atol=1e-12 * (1 + np.abs(points).max()))
    # convex hull property (weights are non-negative and sum to one)
    inside = c(U)
    slack = 1e-9 * (1 + np.abs(points).max())
    assert np.all(inside >= points.min(axis=0) - slack)
    assert np.all(inside <= points.max(axis=0) + slack)


@settings(max_examples=25, deadline=None)
@given(control_points(4, 8), arrays(np.float64, (3, 3), elements=st.floats(-2, 2)))
def test_curves_are_affine_invariant(points, matrix):
    shift = np.array([1.0, -2.0, 0.5])
    for make in (Bezier, lambda p: BSpline(p, degree=3)):
        image = make(points @ matrix.T + shift)(U)
        expected = make(points)(U) @ matrix.T + shift
        np.testing.assert_allclose(image, expected, atol=1e-9 * (1 + np.abs(points).max()))


def test_custom_knots_are_rescaled_to_the_unit_base_interval():
    pts = np.array([[0.0, 0, 0], [1, 2, 0], [2, -1, 0], [3, 1, 0], [4, 0, 2]])
    t = np.array([0, 0, 0, 0, 0.3, 1, 1, 1, 1])
    c1 = BSpline(pts, degree=3, knots=t)
    c2 = BSpline(pts, degree=3, knots=5 + 7 * t)
    np.testing.assert_allclose(c1.knots, t)
    np.testing.assert_allclose(c2.knots, t)
    np.testing.assert_allclose(c1(U), c2(U), atol=1e-14)
    np.testing.assert_allclose(c1.breaks, [0.3])


def test_derivatives_are_right_handed_at_breaks():
    pts = np.array([[0.0, 0, 0], [1, 3, 0], [2, -1, 0], [3, 2, 0], [4, 0, 1], [5, 1, 0]])
    c = BSpline(pts, degree=3)
    b = c.breaks[0]
    right = c(np.array([b + 1e-7]), nu=3)[0]
    np.testing.assert_allclose(c(np.array([b]), nu=3)[0], right, rtol=1e-6)
    h = 1e-6
    fd = (c(np.array([0.5 + h])) - c(np.array([0.5 - h]))) / (2 * h)
    np.testing.assert_allclose(c(np.array([0.5]), nu=1), fd, rtol=1e-6, atol=1e-8)


def test_evaluation_is_vectorised_and_sample_is_uniform():
    c = BSpline(np.random.default_rng(1).normal(size=(7, 3)), degree=2)
    assert isinstance(c, Curve)
    assert c(np.linspace(0, 1, 1000)).shape == (1000, 3)
    assert c(0.25).shape == (3,)
    np.testing.assert_array_equal(c.sample(11), c(np.linspace(0, 1, 11)))
    assert not c.points.flags.writeable
    assert "BSpline(degree=2, points=7)" == repr(c)


# ---- bad input ---------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Bezier([[0, 0, 0]]), "points: .*at least 2"),
        (lambda: Bezier([]), "points"),
        (lambda: Bezier([[0, 0], [1, 1]]), r"points: expected shape \(n, 3\)"),
        (lambda: Bezier([[0, 0, 0], [np.nan, 1, 1]]), "points: control point 1 is not finite"),
        (lambda: Bezier([[0, 0, 0], [np.inf, 1, 1]]), "not finite"),
        (lambda: Bezier("abc"), "points"),
        (lambda: BSpline(np.zeros((3, 3))), "points: a degree-3 B-spline needs at least 4"),
        (lambda: BSpline(np.zeros((3, 3)), degree=0), "degree"),
        (lambda: BSpline(np.zeros((3, 3)), degree=1.5), "degree"),
        (lambda: BSpline(np.zeros((3, 3)), degree=True), "degree"),
        (lambda: BSpline(np.zeros((4, 3)), knots=np.linspace(0, 1, 7)), "knots: .*need 8"),
        (lambda: BSpline(np.zeros((4, 3)), knots=[0, 0, 0, 0, 1, 1, 1, np.nan]), "finite"),
        (lambda: BSpline(np.zeros((4, 3)), knots=[0, 0, 0, 1, 0, 1, 1, 1]), "nondecreasing"),
        (lambda: BSpline(np.zeros((4, 3)), knots=[0, 0, 0, 1, 1, 2, 2, 2]), "base interval"),
        (
            lambda: BSpline(np.zeros((6, 3)), degree=2, knots=[0, 0, 0, 0.5, 0.5, 0.5, 1, 1, 1]),
            "repeated 3 times",
        ),
        (lambda: BSpline(np.zeros((4, 3)), knots="abcdefgh"), "knots"),
    ],
)
def test_bad_curves_raise_degenerate_curve_error(make, match):
    with pytest.raises(DegenerateCurveError, match=match):
        make()


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda c: c(np.array([-0.1, 0.5])), "u: "),
        (lambda c: c(1.5), "u: "),
        (lambda c: c(np.array([np.nan])), "u: "),
        (lambda c: c(0.5, nu=-1), "nu: "),
        (lambda c: c(0.5, nu=1.0), "nu: "),
        (lambda c: c.sample(1), "n: "),
        (lambda c: c.sample(2.0), "n: "),
    ],
)
def test_bad_evaluation_arguments(call, match):
    c = Bezier([[0, 0, 0], [1, 1, 1]])
    with pytest.raises(ValueError, match=match):
        call(c)


def test_degenerate_curve_error_is_a_value_error():
    with pytest.raises(ValueError):
        Bezier([[0, 0, 0]])
