"""The human's shape measured on its own parts (issue 14 items 1–3): round sections at
every level of detail, ANSUR II proportions, joints and landmarks from outline curves.

Every figure is a property of the built mesh, found the way a tailor or a scanner
would: a *section* of a part is where the plane ``x[axis] = value`` cuts the edges of
the part's faces (interpolated along each edge, so it does not depend on where the
rings fall); a *girth* is the perimeter of that section's convex hull (a tape
measure); *squareness* is max(|x − cx|/hx + |y − cy|/hy) over the section's points,
with c and h the centre and half-extents of its box: √2 for an ellipse, 2 for a
rectangle. Stations are placed in metres from the parameters (crotch, knee, ankle,
shoulder, elbow, wrist, chin), never from ring counts.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.spatial import ConvexHull, cKDTree

from modellib import Model, recipes
from modellib.ops.intersect import self_intersections
from modellib.recipes.human import HumanParams

# ANSUR II (2012) adult male means, metres
ANSUR = {
    "upper arm": 0.32,
    "forearm": 0.28,
    "thigh": 0.58,
    "calf": 0.38,
    "neck": 0.38,
    "chest depth": 0.25,
}
PLAUSIBLE = 0.2  # each within 20 % of its mean
MAX_SQUARENESS = 1.5
LOD_TOLERANCE = 0.005  # of the body's diagonal, between 6 and 48 torso cells
DETAIL = (6, 24, 48)
SIDES = ("left", "right")
FOOT_PARTS = ("foot", "toe")  # faces of these parts are another issue's (item 3's feet)


@functools.cache
def human(**overrides) -> Model:
    return recipes.build("human", **overrides)


def params(**overrides) -> HumanParams:
    return recipes.get("human").params(overrides)


# ---- measuring ---------------------------------------------------------------------------


def part_mask(model: Model, name: str, exclude: tuple[str, ...] = ()) -> np.ndarray:
    """(F,) faces of part ``name`` (with its descendants) less the named parts ``exclude``."""
    mask = model.selection(name).face_mask().copy()
    for other in exclude:
        if other in model.selections:
            mask &= ~model.selection(other).face_mask()
    return mask


def section(model: Model, mask: np.ndarray, axis: int, value: float) -> np.ndarray:
    """(k, 2) points where the plane ``x[axis] = value`` cuts the edges of the faces in
    ``mask``, in the two other coordinates (ascending axis order)."""
    sizes = model.face_sizes
    face = np.repeat(np.arange(model.num_faces), sizes)
    following = np.arange(len(model.corners)) + 1
    following[model.offsets[1:] - 1] = model.offsets[:-1]
    keep = mask[face]
    a, b = model.corners[keep], model.corners[following[keep]]
    v = model.vertices
    da, db = v[a, axis] - value, v[b, axis] - value
    cut = (da < 0) != (db < 0)
    t = da[cut] / (da[cut] - db[cut])
    points = v[a[cut]] + t[:, None] * (v[b[cut]] - v[a[cut]])
    return points[:, [i for i in range(3) if i != axis]]


def squareness(points: np.ndarray) -> float:
    lo, hi = points.min(axis=0), points.max(axis=0)
    return float(np.max(np.abs(points - (lo + hi) / 2) @ (2 / (hi - lo))))


def girth(points: np.ndarray) -> float:
    """Perimeter of the convex hull of ``points`` (k, 2): a tape around the section."""
    hull = points[ConvexHull(points).vertices]
    return float(np.linalg.norm(hull - np.roll(hull, 1, axis=0), axis=1).sum())


@dataclass(frozen=True)
class Limb:
    """Where a limb segment lies: its part, axis and span in metres along that axis."""

    part: str
    axis: int
    start: float  # the span's ends along ``axis`` (either order)
    end: float
    exclude: tuple[str, ...] = ()

    def at(self, t: float) -> float:
        return self.start + t * (self.end - self.start)

    def sections(self, model: Model, ts) -> list[np.ndarray]:
        mask = part_mask(model, self.part, self.exclude)
        return [section(model, mask, self.axis, self.at(t)) for t in ts]

    def girths(self, model: Model, ts) -> np.ndarray:
        return np.array([girth(s) for s in self.sections(model, ts)])


def landmarks(p: HumanParams) -> dict[str, Limb]:
    """The left limbs' segments, from the parameters (T-pose; y up, x the model's left)."""
    h = p.head_unit
    crotch = p.height * p.leg_ratio
    knee = crotch * p.knee_ratio
    ankle = p.foot_height * h
    shoulder = p.torso_width * h / 2
    elbow = shoulder + p.upper_arm * h
    wrist = elbow + p.forearm * h
    chin = p.height - h
    neck_base = chin - p.neck_length * h
    face = ("nose", "chin", "left_ear", "right_ear", "ears")
    return {
        "thigh": Limb("left_leg", 1, crotch, knee),
        "shin": Limb("left_leg", 1, knee, ankle),
        "upper arm": Limb("left_arm", 0, shoulder, elbow),
        "forearm": Limb("left_arm", 0, elbow, wrist),
        "neck": Limb("neck", 1, neck_base, chin, exclude=face),
        "head": Limb("head", 1, chin, p.height, exclude=face),
    }


# where each segment is measured for squareness: clear of the blends at its root, and
# for the shin of the band above the ankle, whose ring keeps the footprint's section
# for the foot (the ankle is the feet's business)
ROUND_SPANS = {
    "thigh": (0.2, 0.85),
    "shin": (0.15, 0.8),
    "upper arm": (0.45, 0.9),
    "forearm": (0.1, 0.8),
    "neck": (0.45, 0.9),
    "head": (0.15, 0.8),
}


def max_squareness(model: Model, p: HumanParams, segment: str) -> float:
    ts = np.linspace(*ROUND_SPANS[segment], 8)
    return max(squareness(s) for s in landmarks(p)[segment].sections(model, ts))


def girth_profile(model: Model, limb: Limb, lo: float, hi: float, n: int = 40) -> np.ndarray:
    ts = np.linspace(lo, hi, n)
    return np.stack([ts, limb.girths(model, ts)], axis=1)


def measures(model: Model, p: HumanParams) -> dict[str, float]:
    """The ANSUR figures of the model: fullest girths and the chest's depth."""
    marks = landmarks(p)
    h = p.head_unit
    torso = torso_only(model)
    chest = section(model, torso, 1, p.height - 2 * h)  # the nipple line: the 2nd head mark
    return {
        "upper arm": girth_profile(model, marks["upper arm"], 0.4, 0.85)[:, 1].max(),
        "forearm": girth_profile(model, marks["forearm"], 0.0, 0.5)[:, 1].max(),
        "thigh": girth_profile(model, marks["thigh"], 0.05, 0.3)[:, 1].max(),
        "calf": girth_profile(model, marks["shin"], 0.05, 0.7)[:, 1].max(),
        "neck": girth_profile(model, marks["neck"], 0.4, 0.7)[:, 1].min(),
        "chest depth": float(np.ptp(chest[:, 1])),
    }


def torso_only(model: Model) -> np.ndarray:
    mask = model.selection("torso").face_mask().copy()
    for part in ("neck", *(f"{s}_{limb}" for s in SIDES for limb in ("arm", "leg"))):
        mask &= ~model.selection(part).face_mask()
    return mask


def dense_points(model: Model, spacing: float) -> np.ndarray:
    """Points on every triangle on a barycentric grid of at most ``spacing`` between
    neighbours, so any surface point is within ``spacing`` of one."""
    tri, _ = model.triangles()
    p = model.vertices[tri]
    edge = np.linalg.norm(p - np.roll(p, 1, axis=1), axis=2).max(axis=1)
    k = np.maximum(1, np.ceil(edge / spacing).astype(int))
    out = []
    for n in np.unique(k):
        i, j = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
        keep = i + j <= n
        a, b = i[keep] / n, j[keep] / n
        weights = np.stack([1 - a - b, a, b], axis=1)
        out.append(np.einsum("nk,tkd->tnd", weights, p[k == n]).reshape(-1, 3))
    return np.concatenate(out)


def surface_distances(a: Model, b: Model, spacing: float) -> tuple[float, float]:
    """Largest distance from a's surface to b's and from b's to a's (each within
    ``spacing`` of the exact one-sided Hausdorff distance, from above)."""
    pa, pb = dense_points(a, spacing), dense_points(b, spacing)
    return float(cKDTree(pb).query(pa)[0].max()), float(cKDTree(pa).query(pb)[0].max())


def self_intersections_outside(model: Model, parts: tuple[str, ...]) -> np.ndarray:
    """Intersecting face pairs of ``model`` with neither face in a part named with one
    of the substrings ``parts``."""
    pairs = self_intersections(model.vertices, model.corners, model.offsets)
    other = np.zeros(model.num_faces, dtype=bool)
    for name, sel in model.selections.items():
        if any(key in name for key in parts):
            other |= sel.face_mask()
    return pairs[~other[pairs].any(axis=1)]


# ---- 1. round at every level of detail ---------------------------------------------------


@pytest.mark.parametrize("cells", DETAIL)
@pytest.mark.parametrize("segment", list(ROUND_SPANS))
def test_limb_neck_and_head_sections_are_round_at_every_level_of_detail(cells, segment):
    model = human(torso_cells=cells)
    assert max_squareness(model, params(torso_cells=cells), segment) <= MAX_SQUARENESS


def test_a_box_section_scores_two_so_the_squareness_check_can_fail():
    box = Model.box((0.2, 1.0, 0.1), cells=(4, 4, 4))
    assert squareness(section(box, np.ones(box.num_faces, dtype=bool), 1, 0.1)) > 1.99


def test_the_finest_surface_lies_near_the_coarsest():
    """The same shape, finer (Experiment 5): 48 cells within 0.5 % of the body's diagonal
    of 6 cells, both ways, on the control surfaces (smooth_levels 0; √2 smoothing, an
    approximating scheme, draws coarse rings in further than fine ones). The feet and
    hands, the face and the ears are left out of the samples (their toes, fingers, nose,
    chin and ears refine by their own rules),
    not of the surfaces sampled against."""
    coarse, fine = human(smooth_levels=0), human(torso_cells=48, smooth_levels=0)
    diagonal = np.linalg.norm(np.ptp(coarse.vertices, axis=0))
    keep = ("foot", "toe", "hand", "finger", "face", "ear")
    far = [_distance_from(a, b, keep, spacing=0.004) for a, b in ((fine, coarse), (coarse, fine))]
    assert max(far) <= LOD_TOLERANCE * diagonal, (far, diagonal)


def _distance_from(a: Model, b: Model, skip: tuple[str, ...], spacing: float) -> float:
    """Largest distance from a's surface (less the parts named with ``skip``) to b's."""
    mask = np.ones(a.num_faces, dtype=bool)
    for name, sel in a.selections.items():
        if any(key in name for key in skip):
            mask &= ~sel.face_mask()
    faces = [a.faces[i] for i in np.flatnonzero(mask)]
    part = Model.from_arrays(a.vertices, faces) if len(faces) < a.num_faces else a
    return float(cKDTree(dense_points(b, spacing)).query(dense_points(part, spacing))[0].max())


# ---- 2. plausible proportions -------------------------------------------------------------


@pytest.mark.parametrize("figure", list(ANSUR))
def test_default_proportions_are_within_20_percent_of_ansur_ii_men(figure):
    value = measures(human(), params())[figure]
    assert abs(value / ANSUR[figure] - 1) <= PLAUSIBLE, value


@pytest.mark.parametrize(
    "overrides",
    [
        {"arm_thickness": 0.35},
        {"arm_thickness": 0.6},
        {"torso_depth": 0.8},
        {"torso_depth": 1.8},
        {"chest": 0.7},
        {"chest": 1.25},
        {"neck_width": 0.3},
        {"neck_width": 0.8},
        {"hips": 0.6},
        {"hips": 1.0},
        {"torso_width": 1.2},
        {"torso_width": 2.5},
    ],
)
def test_sliders_keep_every_proportion_plausible(overrides):
    """At a slider's end every figure stays within 50 % of its mean (a thin or heavy
    build, not a broken one), and the body stays a solid without self-intersection."""
    model = human(**overrides)
    for figure, value in measures(model, params(**overrides)).items():
        assert 0.5 <= value / ANSUR[figure] <= 1.5, (figure, value)
    assert len(self_intersections_outside(model, FOOT_PARTS)) == 0


def test_the_chest_slider_sets_the_chest_depth():
    deep = measures(human(chest=1.2), params(chest=1.2))["chest depth"]
    flat = measures(human(chest=0.8), params(chest=0.8))["chest depth"]
    assert deep > flat + 0.02


# ---- 3. joints and landmarks --------------------------------------------------------------


def test_a_knee_the_narrowest_between_thigh_and_calf():
    model, p = human(), params()
    marks = landmarks(p)
    thigh = marks["thigh"]
    leg = Limb("left_leg", 1, thigh.start, marks["shin"].end)  # crotch to ankle
    knee_t = (thigh.start - thigh.end) / (leg.start - leg.end)
    profile = girth_profile(model, leg, 0.1, 0.95, 60)
    near = np.abs(profile[:, 0] - knee_t) <= 0.12
    knee = profile[near][np.argmin(profile[near, 1])]
    assert abs(leg.at(knee[0]) - leg.at(knee_t)) <= 0.05, "the narrowest is at the knee"
    above = profile[(profile[:, 0] < knee[0] - 0.05), 1]
    calf = profile[(profile[:, 0] > knee[0]), 1].max()
    assert above.min() > knee[1], "the thigh is fuller than the knee"
    assert calf >= 1.05 * knee[1], "the calf is fuller than the knee by 5 %"


def test_an_elbow_and_a_forearm_fuller_near_the_elbow_than_at_the_wrist():
    model, p = human(), params()
    marks = landmarks(p)
    upper, fore = marks["upper arm"], marks["forearm"]
    arm = Limb("left_arm", 0, upper.start, fore.end)
    elbow_t = (upper.end - upper.start) / (fore.end - upper.start)
    profile = girth_profile(model, arm, 0.3, 0.97, 70)
    near = np.abs(profile[:, 0] - elbow_t) <= 0.08
    elbow = profile[near][np.argmin(profile[near, 1])]
    upper_arm = profile[profile[:, 0] < elbow[0], 1].max()
    forearm = profile[(profile[:, 0] > elbow[0]) & (profile[:, 0] < elbow_t + 0.2), 1].max()
    wrist = girth(fore.sections(model, [0.97])[0])
    assert upper_arm > 1.05 * elbow[1] and forearm > 1.03 * elbow[1], "an elbow"
    assert forearm > 1.3 * wrist, "the forearm is fuller near the elbow than at the wrist"


def top_outline(model: Model, x0: float, x1: float, step: float = 0.005) -> np.ndarray:
    """(n, 2) the front view's top outline: highest point of the surface in slabs of x."""
    points = dense_points(model, step)
    bins = np.floor((points[:, 0] - x0) / step).astype(int)
    keep = (bins >= 0) & (points[:, 0] < x1)
    top = np.full(bins[keep].max() + 1, -np.inf)
    np.maximum.at(top, bins[keep], points[keep, 1])
    return np.stack([x0 + (np.arange(len(top)) + 0.5) * step, top], axis=1)


def test_shoulders_slope_into_the_arm_over_a_deltoid_with_no_ledge():
    """From the neck's base out to the elbow the top outline only falls, and never
    steeper than 60°: the arm leaves the shoulder over a cap, not from under a ledge."""
    model, p = human(), params()
    h = p.head_unit
    neck = p.neck_width * h / 2
    elbow = landmarks(p)["upper arm"].end
    top = top_outline(model, 2 * neck, elbow)[:-1]  # whole slabs
    drop = -np.diff(top[:, 1])
    assert drop.min() >= -1e-3, "the top outline rises on the way out"
    assert drop.max() <= np.tan(np.radians(60)) * 0.005, "a ledge: a steep drop"
    shoulder = p.torso_width * h / 2
    cap = top[np.abs(top[:, 0] - shoulder) < 0.03, 1].max()
    assert cap - top[-1, 1] >= 0.02, "the shoulder's cap stands above the upper arm"


def test_chest_and_shoulder_blades_in_the_torso_outlines():
    model, p = human(), params()
    h = p.head_unit
    crotch = p.height * p.leg_ratio
    top = p.height - h - p.neck_length * h
    torso = torso_only(model)

    def reach(t: float) -> tuple[float, float]:
        cut = section(model, torso, 1, crotch + t * (top - crotch))
        return float(cut[:, 1].max()), float(-cut[:, 1].min())

    ts = np.linspace(0.3, 0.92, 30)
    front, back = np.array([reach(t) for t in ts]).T
    chest = front[(ts > 0.6) & (ts < 0.9)].max()
    assert chest >= front[np.argmin(np.abs(ts - 0.45))] + 0.015, "chest above the waist"
    assert chest >= front[-1] + 0.015, "chest below the collarbones"
    blades = back[(ts > 0.65) & (ts < 0.9)].max()
    assert blades >= back[np.argmin(np.abs(ts - 0.4))] + 0.01, "blades above the small of the back"


# ---- 6. budget and solidity ---------------------------------------------------------------


def test_default_human_stays_under_15k_faces_and_free_of_self_intersection():
    model = human()
    assert model.num_faces < 15_000
    assert model.is_closed() and model.is_manifold() and model.euler_characteristic() == 2
    assert len(self_intersections_outside(model, FOOT_PARTS)) == 0
