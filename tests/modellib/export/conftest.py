"""Hand-built models with named hierarchies for the export tests, and GLB parsing."""

from __future__ import annotations

import json
import struct
from collections.abc import Callable

import numpy as np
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


def parse_glb(data: bytes) -> tuple[dict, bytes, dict]:
    """``(document, bin chunk, layout)``; layout holds the header fields and chunk offsets."""
    magic, version, total = struct.unpack_from("<4sII", data, 0)
    json_len, json_type = struct.unpack_from("<II", data, 12)
    bin_start = 20 + json_len
    bin_len, bin_type = struct.unpack_from("<II", data, bin_start)
    layout = {
        "magic": magic,
        "version": version,
        "total": total,
        "json_length": json_len,
        "json_type": json_type,
        "bin_offset": bin_start + 8,
        "bin_length": bin_len,
        "bin_type": bin_type,
    }
    document = json.loads(data[20:bin_start])
    return document, data[bin_start + 8 : bin_start + 8 + bin_len], layout


_DTYPES = {5121: np.uint8, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC3": 3}


def read_accessor(document: dict, blob: bytes, index: int) -> np.ndarray:
    """The data of accessor ``index``: (count,) or (count, 3)."""
    acc = document["accessors"][index]
    view = document["bufferViews"][acc["bufferView"]]
    dtype = np.dtype(_DTYPES[acc["componentType"]])
    width = _WIDTH[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    data = np.frombuffer(blob, dtype=dtype, count=acc["count"] * width, offset=start)
    return data.reshape(-1, width) if width > 1 else data


@pytest.fixture
def glb() -> Callable[[bytes], tuple[dict, bytes, dict]]:
    return parse_glb


@pytest.fixture
def accessor() -> Callable[[dict, bytes, int], np.ndarray]:
    return read_accessor
