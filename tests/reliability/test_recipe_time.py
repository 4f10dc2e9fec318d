"""Every recipe builds in under 5 s (CPU) at its most expensive parameter set in the schema.

The worst case is found by the face estimate (`worst.worst_case`), within the
served face budget (the service refuses the sets above it up front); its build
must take under `LIMIT` CPU seconds here (2 cores; CPU time, so other load on
the machine does not count), and the service's cost estimate
(`service.builds.estimate_seconds`) must not be below it, or a CPU budget could
let through what it means to refuse. The human's face estimate stays near its
real count at the top of its range. Figures: bench/REPORT.md.
"""

import time

import pytest
from worst import worst_case

from modellib import recipes
from modellib.errors import ParameterError
from service.builds import estimate_seconds

LIMIT = 5.0
#: the human's most detailed set, also built when its estimate's worst case is refused
HUMAN_TOP = {"torso_cells": 48, "smooth_levels": 4, "num_toes": 10}


def timed(name: str, values: dict) -> tuple[float, object]:
    recipe = recipes.get(name)
    start = time.process_time()
    try:
        model = recipe.build(values)
    except ParameterError as error:  # refused by the recipe at build time: an answer too
        model = error
    return time.process_time() - start, model


@pytest.mark.parametrize("name", recipes.names())
def test_the_worst_case_builds_in_under_5_s_registry(name):
    values = worst_case(name)
    seconds, model = timed(name, values)
    recipe = recipes.get(name)
    print(f"{name} worst case {values}: {seconds:.2f} s CPU, {getattr(model, 'num_faces', model)}")
    assert seconds < LIMIT, (values, seconds)
    if not isinstance(model, Exception):
        assert estimate_seconds(recipe, recipe.params(values)) >= seconds


def test_the_human_at_the_top_of_its_range():
    recipe = recipes.get("human")
    seconds, model = timed("human", HUMAN_TOP)
    estimate = recipe.estimate_faces(recipe.params(HUMAN_TOP))
    print(f"human top: {seconds:.2f} s CPU, {model.num_faces} faces, estimate {estimate}")
    assert seconds < LIMIT
    assert model.num_faces <= estimate <= 1.6 * model.num_faces  # 2.5x in the issue
    assert estimate_seconds(recipe, recipe.params(HUMAN_TOP)) >= seconds
