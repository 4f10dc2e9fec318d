"""Properties every recipe output must have, shared by the recipe test modules."""

import numpy as np
import pytest

from modellib import Model


def check_solid(model: Model) -> None:
    """The properties every recipe output must have."""
    assert model.num_faces > 0
    assert np.all(np.isfinite(model.vertices))
    assert model.is_closed(), "not watertight"
    assert model.is_manifold(), "not manifold"
    assert model.is_consistently_oriented(), "inconsistent orientation"
    assert model.euler_characteristic() == 2 * model.num_components()
    assert model.signed_volume() > 0, "faces point inward"
    assert model.vertices[:, 1].min() == pytest.approx(0.0, abs=1e-9), "not standing on y = 0"


def check_parts(model: Model) -> None:
    """Named parts are non-empty and nested: child ⊆ parent."""
    assert model.selections, "a recipe names its parts"
    for name, sel in model.selections.items():
        mask = sel.face_mask()
        assert mask.any(), f"part {name} is empty"
        parent = model.named_parent(sel)
        if parent is not None:
            assert not np.any(mask & ~parent.face_mask()), f"{name} ⊄ {parent.name}"
