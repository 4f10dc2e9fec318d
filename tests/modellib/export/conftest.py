"""Hand-built models with named hierarchies for the export tests."""

from __future__ import annotations

from collections.abc import Callable

import pytest

from modellib import Model


def build_figure() -> Model:
    """A closed figure: torso › left_leg › left_shin › left_foot › left_toe_1/2 (and right).

    Also ``front › badge`` on the torso, a late ``lower`` selection that ties with
    the legs in depth (and wins, being newer), and an appended unnamed cube whose
    faces belong to no named selection.
    """
    m = Model.box(size=(0.4, 0.6, 0.2), cells=(8, 2, 2), center=(0, 1.2, 0))
    torso = m.select(name="torso")
    front = torso.select(z=(0.99, 1), name="front")
    # legs, and toes, apart from each other: the union of the parts is a clean solid
    hips = {
        "left": torso.select(x=(5 / 8, 1), y=(0, 0.01)),
        "right": torso.select(x=(0, 3 / 8), y=(0, 0.01)),
    }
    for side, hip in hips.items():
        m.extrude(hip, (0, -0.4, 0), label=f"{side}_leg")
        knee = m.selection(f"{side}_leg").select(y=(0, 0.01))
        m.extrude(knee, (0, -0.4, 0), label=f"{side}_shin")
        ankle = m.selection(f"{side}_shin").select(y=(0, 0.01))
        m.extrude(ankle, (0, -0.1, 0), label=f"{side}_foot")
        foot = m.selection(f"{side}_foot")
        toes = [foot.select(x=x, z=(0.99, 1)) for x in ((0, 1 / 3), (2 / 3, 1))]
        for i, toe in enumerate(toes, start=1):
            m.extrude(toe, (0, 0, 0.08), label=f"{side}_toe_{i}")
    torso.select(y=(0, 0.62), name="lower")
    front.select(x=(0, 0.5), name="badge")
    m.append(Model.box(size=(0.1, 0.1, 0.1), center=(0, 2, 0)))
    return m


def build_blob(levels: int = 4) -> Model:
    """A smooth closed surface: a cube after ``levels`` smoothing √2 steps, one part."""
    m = Model.box(size=(1, 1, 1), cells=(2, 2, 2))
    m.select(name="body")
    m.subdivide(levels=levels)
    return m


@pytest.fixture
def figure() -> Model:
    return build_figure()


@pytest.fixture
def blob() -> Model:
    return build_blob()


@pytest.fixture
def make_figure() -> Callable[[], Model]:
    return build_figure
