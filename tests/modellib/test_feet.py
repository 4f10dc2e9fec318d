"""The feet and toes (paper Algorithm 4; issue 13 item 3 and issue 14's feet).

Every recipe that grows the human's legs (`parts.create_leg`: the human, the egg
human, the Luggage and the quadruped), at its defaults and at both ends of each
slider that shapes the feet: no face of a foot meets another face except along the
edges and vertices they share, no vertex of a foot lies on another vertex, and every
toe is a disk grown from at least ``toe_threshold`` faces, apart from its
neighbours; `LegSpec.faces` bounds the faces each leg adds. The human and the egg
human stand on a heel behind the ankle and an arch, and their feet hold at most a
quarter of the faces.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from pydantic import ValidationError
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from modellib import Model, recipes
from modellib.errors import ThresholdNotReachedError
from modellib.recipes import egg, luggage, parts, quadruped
from modellib.recipes.foot import TOE_RINGS, foot_model, toe_cells

RECIPES = ("human", "egg_human", "luggage", "quadruped")
HUMANS = ("human", "egg_human")
# the sliders that shape a foot: its own, the leg's, and the egg's levels (odd levels
# leave diagonal cells under its legs, so pleated rings)
SLIDERS = (
    "num_toes", "toe_threshold", "foot_length", "toe_length", "foot_height",
    "leg_length", "leg_thickness", "levels", "smooth_levels",
)  # fmt: skip
MAX_FACES = 60_000  # slider ends estimated above this are left to tests/reliability


def slider_cases() -> list[tuple[str, dict]]:
    """Each recipe at its defaults, then each foot slider alone at its minimum and maximum
    (those the cross-field checks and the estimate allow)."""
    cases = []
    for name in RECIPES:
        recipe = recipes.get(name)
        props = recipe.Params.model_json_schema()["properties"]
        cases.append((name, {}))
        for field in SLIDERS:
            for end in ("minimum", "maximum") if field in props else ():
                values = {field: props[field][end]}
                try:
                    params = recipe.params(values)
                except ValidationError:  # the cross-field checks reject it
                    continue
                if params.estimate_faces() <= MAX_FACES:
                    cases.append((name, values))
    return cases


def descendants(tree: dict, name: str) -> dict:
    """The subtree under the part ``name`` of a `Model.hierarchy` tree."""
    for part, children in tree.items():
        if part == name:
            return children
        found = descendants(children, name)
        if found is not None:
            return found
    return None


def feet_and_toes(model: Model) -> dict[str, list[str]]:
    """Each foot part (``*foot``) and the toe parts under it."""
    tree = model.hierarchy()
    return {
        name: list(descendants(tree, name)) for name in model.selections if name.endswith("foot")
    }


def vertex_mask(model: Model, faces: np.ndarray) -> np.ndarray:
    """(V,) the vertices of the faces where ``faces`` (F,) is True."""
    mask = np.zeros(model.num_vertices, dtype=bool)
    mask[model.corners[np.repeat(faces, model.face_sizes)]] = True
    return mask


def threshold(name: str, values: dict) -> int:
    if name in ("luggage", "quadruped"):
        return {"luggage": luggage, "quadruped": quadruped}[name].TOE_THRESHOLD
    return recipes.get(name).params(values).toe_threshold


def part_boundary(model: Model, faces: np.ndarray) -> tuple[np.ndarray, int]:
    """The edges (E, 2) where a part (faces (F,) bool) meets the rest, and the number of
    pieces (edge-connected components) the part's faces make."""
    topo = model.topology
    inside = faces[topo.face_of_corner]
    twin = topo.twin
    across = np.where(twin >= 0, faces[topo.face_of_corner[np.maximum(twin, 0)]], False)
    corners = np.flatnonzero(inside)
    start, end = topo.corners[corners], topo.corners[topo.next_corner[corners]]
    rim = ~across[corners]
    ids = np.flatnonzero(faces)
    index = np.full(model.num_faces, -1)
    index[ids] = np.arange(len(ids))
    inner = corners[~rim]
    a = index[topo.face_of_corner[inner]]
    b = index[topo.face_of_corner[twin[inner]]]
    graph = coo_matrix((np.ones(len(a)), (a, b)), shape=(len(ids), len(ids)))
    pieces, _ = connected_components(graph, directed=False)
    return np.stack([start[rim], end[rim]], axis=1), pieces


def loops(edges: np.ndarray) -> tuple[int, int]:
    """(number of closed loops, largest vertex degree) of an edge set (E, 2)."""
    used, local = np.unique(edges, return_inverse=True)
    local = local.reshape(-1, 2)
    degree = np.bincount(local.ravel(), minlength=len(used))
    graph = coo_matrix((np.ones(len(local)), (local[:, 0], local[:, 1])), (len(used),) * 2)
    count, _ = connected_components(graph, directed=False)
    return count, int(degree.max())


# ---- solids ------------------------------------------------------------------------------


@pytest.mark.parametrize(("name", "values"), slider_cases())
def test_feet_meet_nothing_and_share_no_position(name, values):
    model = recipes.build(name, values)
    feet = np.zeros(model.num_faces, dtype=bool)
    for foot in feet_and_toes(model):
        feet |= model.selection(foot).face_mask()
    assert feet.any()
    pairs = model.self_intersections()
    hits = pairs[feet[pairs].any(axis=1)]
    assert len(hits) == 0, f"{len(hits)} face pairs of the feet intersect, the first {hits[:3]}"
    groups = model.coincident_vertices()
    touched = vertex_mask(model, feet)[groups.vertices]
    assert not touched.any(), f"{len(groups)} groups of coincident vertices, some in the feet"


@pytest.mark.parametrize(("name", "values"), slider_cases())
def test_every_toe_is_a_disk_of_threshold_faces_apart_from_the_others(name, values):
    """At the level of detail the toes are grown at (no smoothing): each toe part is
    one edge-connected piece whose rim on the foot is one simple loop (its footprint is
    a disk: no two faces touching at a vertex only), its tip holds at least the
    threshold's faces, and no two toes share a vertex (a gap cell lies between)."""
    smooth = "smooth_levels" in recipes.get(name).Params.model_fields
    model = recipes.build(name, {**values, **({"smooth_levels": 0} if smooth else {})})
    t = threshold(name, values)
    for foot, toes in feet_and_toes(model).items():
        assert toes, f"{foot} has no toes"
        used = np.zeros(model.num_vertices, dtype=int)
        for toe in toes:
            faces = model.selection(toe).face_mask()
            rim, pieces = part_boundary(model, faces)
            assert pieces == 1, f"{toe} is in {pieces} pieces"
            assert loops(rim) == (1, 2), f"{toe}'s rim is not one simple loop"
            # the toe is its tip and TOE_RINGS rings of side quads, one per rim edge
            tip = faces.sum() - TOE_RINGS * len(rim)
            assert tip >= t, f"{toe}: {tip} faces at its tip, fewer than {t}"
            used += vertex_mask(model, faces)
        assert used.max() == 1, f"two toes of {foot} share a vertex"


def test_the_toes_are_numbered_from_the_big_toe_and_graded():
    model = recipes.build("human", smooth_levels=0)
    p = recipes.get("human").params()
    toe_length = p.toe_length * p.head_unit
    for side, medial in (("left", -1), ("right", 1)):
        boxes = np.array([model.selection(f"{side}_toe_{i}").bounding_box() for i in range(1, 6)])
        centres, widths = boxes[:, :, 0].mean(axis=1), np.ptp(boxes[:, :, 0], axis=1)
        assert np.all(np.diff(centres) * medial < 0), "toe 1 is the medial one"
        assert widths[0] > 1.25 * widths[1] and np.all(np.diff(widths[1:]) < 0), widths
        lengths = boxes[:, 1, 2] - boxes[:, 0, 2]
        assert lengths[0] == pytest.approx(toe_length, rel=0.01)  # the big toe is longest
        assert np.all(np.diff(lengths[1:]) < 0) and lengths[-1] > 0.5 * toe_length
        foot_tip = model.selection(f"{side}_foot").bounding_box()[1][2]
        assert boxes[0, 1, 2] == pytest.approx(foot_tip)


def test_toe_tips_are_rounded_in_both_views():
    """A toe's middle reaches further than its rim at its tip: the tip is a dome, not a
    blade or a flat end."""
    model = recipes.build("human", smooth_levels=0)
    v = model.vertices
    for i in range(1, 6):
        ids = model.selection(f"left_toe_{i}").vertex_indices()
        lo, hi = v[ids].min(axis=0), v[ids].max(axis=0)
        tip = ids[v[ids, 2] >= hi[2] - 1e-12]
        middle = 0.5 * (lo + hi)
        assert np.all(np.abs(v[tip, :2] - middle[:2]) < 0.3 * (hi - lo)[:2])
        corners = ids[(np.abs(v[ids, 1] - lo[1]) < 1e-9) | (np.abs(v[ids, 1] - hi[1]) < 1e-9)]
        assert v[corners, 2].max() < hi[2] - 0.1 * (hi[2] - lo[2])


@settings(max_examples=6, deadline=None)
@given(num_toes=st.integers(1, 8), threshold=st.integers(1, 24), cells=st.integers(2, 12))
def test_drawn_humans_grow_every_toe_from_threshold_faces(num_toes, threshold, cells):
    values = dict(num_toes=num_toes, toe_threshold=threshold, torso_cells=cells)
    test_every_toe_is_a_disk_of_threshold_faces_apart_from_the_others("human", values)


@settings(max_examples=8, deadline=None)
@given(
    num_toes=st.integers(1, 10),
    threshold=st.integers(1, 64),
    cells=st.integers(2, 16),
    smooth=st.integers(0, 3),
    foot=st.floats(0.7, 1.5),
    toes=st.floats(0.05, 0.4),
)
def test_drawn_humans_have_solid_feet(num_toes, threshold, cells, smooth, foot, toes):
    values = dict(
        num_toes=num_toes,
        toe_threshold=threshold,
        torso_cells=cells,
        smooth_levels=smooth,
        foot_length=foot,
        toe_length=toes,
    )
    try:
        recipes.get("human").params(values)
    except ValueError:
        assume(False)  # a foot too short for its toes
    test_feet_meet_nothing_and_share_no_position("human", values)


@pytest.mark.parametrize(("num_toes", "smooth"), [(6, 1), (7, 1), (8, 1), (9, 0), (10, 0)])
def test_a_narrow_hoof_grows_many_toes_from_its_steps_front_faces(num_toes, smooth):
    """A narrow quadruped's hoof has a short ball ring, over which the instep falls so
    steeply that the top faces of the toe row's side steps face forwards too; every toe
    still grows from its step's front face alone, clear of the foot."""
    values = dict(body_width=0.24, num_toes=num_toes, smooth_levels=smooth)
    test_feet_meet_nothing_and_share_no_position("quadruped", values)
    test_every_toe_is_a_disk_of_threshold_faces_apart_from_the_others("quadruped", values)


@pytest.mark.parametrize(
    "values",
    [
        dict(num_toes=9, smooth_levels=1),
        dict(num_toes=10, smooth_levels=1),
        dict(num_toes=7, smooth_levels=0, body_width=0.24, leg_length=1.17),
    ],
)
def test_a_hoof_grows_its_toes_clear_of_each_other_and_the_sole(values):
    """A hoof's ball ring is several times shorter than its end is wide, so the end's
    edges, converging to the second toe, run far sideways over it: over a single ring
    a √2 smoothing step pulled the toe row's vertices past the gap into the big toe
    (24 folded pairs at 9-10 toes), and a tall hoof's outer toes folded unsmoothed."""
    test_feet_meet_nothing_and_share_no_position("quadruped", values)
    test_every_toe_is_a_disk_of_threshold_faces_apart_from_the_others("quadruped", values)


@pytest.mark.parametrize(
    "values",
    [
        dict(body_width=0.25, leg_length=1.1, num_toes=10, smooth_levels=0),
        dict(body_width=0.31, leg_length=1.19, num_toes=8, smooth_levels=1),
    ],
)
def test_a_tall_hoof_grows_its_toes_from_the_toe_row_under_the_instep(values):
    """A tall hoof's instep falls so steeply over its short midfoot and ball that their
    top faces face forwards: told after that fall, the ball's end took them in and ran
    up the hoof's front to the shin, its top at the ankle's front, and the top view
    (by z) fanned its outer toe cells into a zig-zag that folded (56 and 104 pairs).
    The end is the toe row told before the fall: the toes stand no higher than it."""
    test_feet_meet_nothing_and_share_no_position("quadruped", values)
    model = recipes.build("quadruped", values)
    for foot, toes in feet_and_toes(model).items():
        lo, hi = model.selection(foot).bounding_box()
        tops = [model.selection(toe).bounding_box()[1][1] for toe in toes]
        assert max(tops) < lo[1] + 0.5 * (hi[1] - lo[1]), (foot, max(tops), lo[1], hi[1])


@pytest.mark.parametrize("num_toes", [4, 5])
def test_the_second_toe_of_a_many_columned_ball_stays_clear_of_the_sole(num_toes):
    """A leg of many columns leaves the ball's end, narrowed to the second toe, with
    narrow edge columns; a √2 smoothing step pulls the toe's root corners towards the
    ball's back, sideways along the ball's edges, and over a single long ball ring that
    carried them past those columns (the sole folded under the toe's root)."""
    values = dict(torso_cells=36, num_toes=num_toes, smooth_levels=1)
    test_feet_meet_nothing_and_share_no_position("human", values)


def test_many_toes_leave_the_ball_about_as_wide_as_the_midfoot():
    """Each side's cells narrow towards the ball's back, and the ball's end is pinched
    to leave them room there; nine toes' cells at `WING_BACK` of their width pinched a
    long foot's end far inside the midfoot behind it, and that notch folded once
    smoothed (6 pairs). Their backs share at most `WING_MOST` of the end's width."""
    values = dict(num_toes=9, foot_length=1.3, toe_length=0.18, torso_cells=38, smooth_levels=1)
    test_feet_meet_nothing_and_share_no_position("human", values)


def test_a_big_ankle_rises_gently_into_the_rounded_shin():
    """The ankle ring keeps its footprint's box section, the shin above is rounded: the
    box's corners stand outside it, and over a fixed 25 mm band those of a tall, wide
    figure rose 0.7 of its length, a ledge that folded against the heel's top once
    smoothed (8 pairs). The band lengthens with the ankle (`ANKLE_SLOPE`)."""
    values = dict(
        height=2.214, heads_tall=6.287, leg_ratio=0.528, knee_ratio=0.546, torso_width=1.884,
        torso_depth=0.804, foot_length=1.397, foot_height=0.297, num_toes=2, toe_length=0.262,
        waist=0.928, hips=0.678, belly=0.198, buttocks=0.246, torso_cells=44, smooth_levels=1,
        smoothness=0.948,
    )  # fmt: skip
    test_feet_meet_nothing_and_share_no_position("human", values)


def test_a_narrow_tall_eggs_shin_stays_clear_of_its_heel():
    """A leg's footprint on the curve of a narrow egg's base is a square turned a little
    off its box; rounding stretched the corners beside the box's end lines far past
    it, ears down the whole leg, and the shin's back folded into the heel once
    smoothed (6 pairs)."""
    values = dict(
        egg_width=0.2047, egg_height=0.8141, egg_depth=0.3117, taper=0.472, levels=10,
        min_faces=12, leg_length=0.7416, leg_thickness=0.05724, foot_length=0.3453,
        num_toes=1, toe_threshold=55, toe_length=0.03592, smooth_levels=1,
    )  # fmt: skip
    test_feet_meet_nothing_and_share_no_position("egg_human", values)


@settings(max_examples=8, deadline=None)
@given(
    levels=st.integers(8, 11),
    thickness=st.floats(  # up to the slider's maximum and the egg's legs-fit bound
        0.04,
        min(
            egg.LEGS_SPAN * egg.EggParams().egg_width,
            egg.EggParams.model_json_schema()["properties"]["leg_thickness"]["maximum"],
        ),
    ),
    num_toes=st.integers(1, 10),
    threshold=st.integers(1, 64),
    smooth=st.integers(0, 2),
)
def test_drawn_egg_humans_have_solid_feet(levels, thickness, num_toes, threshold, smooth):
    values = dict(
        levels=levels,
        leg_thickness=thickness,
        num_toes=num_toes,
        toe_threshold=threshold,
        smooth_levels=smooth,
    )
    test_feet_meet_nothing_and_share_no_position("egg_human", values)


@pytest.mark.parametrize("name", HUMANS)
def test_the_toe_threshold_refines_only_the_toes(name):
    """The faces of the foot outside its toes are the same at every threshold."""
    props = recipes.get(name).Params.model_json_schema()["properties"]["toe_threshold"]
    rest, toes = [], []
    for value in (props["minimum"], props["maximum"]):
        model = recipes.build(name, toe_threshold=value, smooth_levels=0)
        toe = np.zeros(model.num_faces, dtype=bool)
        for part in feet_and_toes(model)["left_foot"]:
            toe |= model.selection(part).face_mask()
        rest.append(np.count_nonzero(model.selection("left_foot").face_mask() & ~toe))
        toes.append(np.count_nonzero(toe))
    assert rest[0] == rest[1] and toes[1] > toes[0]


# ---- the face estimate --------------------------------------------------------------------


@pytest.fixture
def leg_faces(monkeypatch):
    """Records, while a recipe estimates and builds, each `LegSpec.faces` bound and the
    faces each `create_leg` call adds: ``(bounds, added)``."""
    bounds, added = [], []
    faces, create_leg = parts.LegSpec.faces, parts.create_leg

    def bound(self, *args, **kwargs):
        bounds.append(faces(self, *args, **kwargs))
        return bounds[-1]

    def grow(model, *args, **kwargs):
        before = model.num_faces
        leg = create_leg(model, *args, **kwargs)
        added.append(model.num_faces - before)
        return leg

    monkeypatch.setattr(parts.LegSpec, "faces", bound)
    for module in (parts, luggage, quadruped):  # parts.create_limbs: the human's, the egg's
        monkeypatch.setattr(module, "create_leg", grow)
    return bounds, added


@pytest.mark.parametrize(("name", "values"), slider_cases())
def test_the_leg_estimate_bounds_every_leg(name, values, leg_faces):
    bounds, added = leg_faces
    recipe = recipes.get(name)
    params = recipe.params(values)
    params.estimate_faces()
    bound = max(bounds)
    recipe.build(params)
    assert max(added) <= bound
    if not values:  # and within twice the leg at the defaults
        assert bound <= 2 * min(added), (bound, added)


# ---- Algorithm 4 on a bare foot -----------------------------------------------------------


def bare_foot() -> tuple[Model, object]:
    model = Model.box((0.1, 0.05, 0.2), cells=(1, 1, 2))
    return model, model.select(name="foot")


def test_foot_model_refines_only_the_toe_cells():
    model, foot = bare_foot()
    toes = foot_model(model, foot, 3, 10, toe_length=0.02, prefix="f_")
    assert [t.name for t in toes] == ["f_toe_1", "f_toe_2", "f_toe_3"]
    assert model.is_closed() and model.is_manifold() and model.euler_characteristic() == 2
    toe_faces = np.zeros(model.num_faces, dtype=bool)
    for toe in toes:
        toe_faces |= toe.face_mask()
    # refinement made triangles, and only inside the toes: the rest is quads
    assert np.all(model.face_sizes[~toe_faces] == 4)
    assert np.any(model.face_sizes[toe_faces] == 3)


def test_foot_model_raises_when_refinement_runs_out():
    model, foot = bare_foot()
    with pytest.raises(ThresholdNotReachedError, match="toe_threshold"):
        foot_model(model, foot, 5, 8, toe_length=0.02, prefix="f_", max_refinements=1)


def test_toe_cells_grade_the_toes_with_gaps_between():
    cells, middle = toe_cells(5, 0.1)
    assert cells.sum() == pytest.approx(0.1) and len(cells) == 9 and middle == 2
    toes, gaps = cells[::2], cells[1::2]
    assert toes[0] == toes.max() and np.all(np.diff(toes[1:]) < 0)
    assert np.all(gaps > 0) and np.all(gaps < toes.min())
    assert toe_cells(1, 0.1)[1] == 0  # a single toe is the ball's end, the whole row
    assert len(toe_cells(1, 0.1)[0]) == 1 and len(toe_cells(3, 0.1)[0]) == 6  # a pad beside


# ---- the human's feet --------------------------------------------------------------------


def ankle_seam(model: Model, side: str) -> np.ndarray:
    """The vertices where the foot meets the rest of its shin."""
    foot = model.selection(f"{side}_foot").face_mask()
    shin = model.selection(f"{side}_shin").face_mask() & ~foot
    return np.flatnonzero(vertex_mask(model, foot) & vertex_mask(model, shin))


def sole(model: Model, side: str, bins: int = 20) -> np.ndarray:
    """(bins,) height above the ground of the foot's lowest point in each slice along it,
    heel first (NaN where a slice holds no vertex)."""
    foot = model.selection(f"{side}_foot")
    ids = foot.vertex_indices()
    lo, hi = foot.bounding_box()
    t = (model.vertices[ids, 2] - lo[2]) / (hi[2] - lo[2])
    slot = np.minimum((t * bins).astype(int), bins - 1)
    low = np.full(bins, np.inf)
    np.minimum.at(low, slot, model.vertices[ids, 1])
    return np.where(np.isfinite(low), low - model.vertices[:, 1].min(), np.nan)


@pytest.mark.parametrize("name", HUMANS)
def test_the_heel_reaches_3cm_behind_the_ankle(name):
    model = recipes.build(name)
    for side in ("left", "right"):
        ankle_back = model.vertices[ankle_seam(model, side), 2].min()
        heel = model.selection(f"{side}_foot").bounding_box()[0][2]
        assert ankle_back - heel >= 0.03


@pytest.mark.parametrize("name", HUMANS)
def test_the_sole_rises_into_an_arch_between_heel_and_ball(name):
    model = recipes.build(name)
    for side in ("left", "right"):
        height = sole(model, side)  # 5 % slices from the heel
        heel, arch, ball = height[:5], height[5:12], height[12:17]
        assert np.nanmin(heel) < 0.002 and np.nanmin(ball) < 0.002, "heel and ball stand"
        assert np.nanmax(arch) >= 0.005 + max(np.nanmin(heel), np.nanmin(ball))


@pytest.mark.parametrize("name", HUMANS)
def test_feet_hold_at_most_a_quarter_of_the_faces(name):
    model = recipes.build(name)
    feet = sum(model.selection(foot).num_faces for foot in feet_and_toes(model))
    assert feet <= 0.25 * model.num_faces, f"{feet} of {model.num_faces} faces"
