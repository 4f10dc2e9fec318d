"""A result is built once: every format comes from it, and the disk keeps what memory cannot.

Real service processes: a build answers one format and freezes the model, and
every other format of the key is encoded from it (one build in ``/metrics``); a
result larger than the in-process cache is served from the persistent store on
every GET, never rebuilt; a restart keeps the content address. In process: a
frozen model encodes to the same bytes as the model itself, every recipe and
format. (Two ``--workers`` answering each other's addresses: tests/scaleout.)
"""

import httpx
import pytest
from processes import metric

from modellib import export, recipes
from service.builds import Built, export_model, freeze, thaw

FORMATS = list(export.FORMATS)


def query(fmt: str) -> dict:
    """The build query asking for ``fmt``: a rigged format is its plain one with ``rig``."""
    form = export.FORMATS[fmt]
    if form.rig_of is None:
        return {"format": fmt}
    return {
        "format": form.rig_of,
        "rig": "true",
        **({"animation": form.animation} if form.animation else {}),
    }


def builds(service) -> float:
    return metric(service.metrics(), "procmod_builds_total")


def test_one_build_serves_every_format(server):
    service = server(build_pool="process")
    made = httpx.post(f"{service.base}/api/recipes/human/model", json={"height": 1.7}, timeout=60)
    assert made.status_code == 200
    address = made.headers["content-location"].removesuffix(".glb")
    for fmt in FORMATS:
        ext = export.FORMATS[fmt].extension
        reply = httpx.get(f"{service.base}{address}{ext}", timeout=60)
        assert (
            reply.status_code == 200
            and reply.headers["x-face-count"] == made.headers["x-face-count"]
        )
        other = httpx.post(
            f"{service.base}/api/recipes/human/model",
            json={"height": 1.7},
            params=query(fmt),
            timeout=60,
        )
        assert other.content == reply.content
    assert builds(service) == 1


def test_a_result_larger_than_the_cache_is_stored_once_and_outlives_a_restart(server):
    service = server(build_pool="process", cache_bytes=1024)
    body = {"num_legs": 24}
    made = httpx.post(f"{service.base}/api/recipes/luggage/model", json=body, timeout=60)
    assert made.status_code == 200 and len(made.content) > 1024
    url = service.base + made.headers["content-location"]
    for _ in range(3):
        again = httpx.get(url, timeout=60)
        assert again.status_code == 200 and again.content == made.content
    assert builds(service) == 1
    assert metric(service.metrics(), "procmod_cache_hits_total") >= 3  # from the disk
    service.stop()
    service.start()  # the same data folder
    after = httpx.get(url, timeout=60)
    assert after.status_code == 200 and after.content == made.content
    assert after.headers["cache-control"].endswith("immutable")
    assert builds(service) == 0


@pytest.mark.parametrize("name", recipes.names())
def test_a_frozen_model_encodes_to_the_same_bytes(name):
    recipe = recipes.get(name)
    model = recipe.build({})
    metadata = {"recipe": name, "key": "k", "params": {}}
    frozen = freeze(model, metadata)
    twin, again = thaw(frozen)
    assert again == metadata and list(twin.selections) == list(model.selections)
    assert twin.hierarchy() == model.hierarchy()
    packed = Built(frozen, model.num_faces, 0, model.num_vertices, 0.0, 0.0)
    for fmt in FORMATS:
        direct = export.export(model, fmt, metadata=metadata)
        assert export_model(packed, fmt).body == direct, fmt


def test_two_uvicorn_workers_answer_each_others_addresses(server):
    """``--workers 2`` share the persistent store: 50 of 50 GETs of addresses built by
    either worker answer 200 on fresh connections (each lands on either worker)."""
    service = server(build_pool="process", workers=2, build_workers=1)
    urls = []
    for i in range(10):
        with httpx.Client(base_url=service.base, timeout=60) as http:  # a new connection
            made = http.post("/api/recipes/table/model", json={"height": 0.6 + 0.01 * i})
            assert made.status_code == 200
            urls.append((made.headers["content-location"], made.content))
    answered = 0
    for i in range(50):
        url, content = urls[i % len(urls)]
        with httpx.Client(base_url=service.base, timeout=60) as http:
            reply = http.get(url)
        answered += reply.status_code == 200 and reply.content == content
    assert answered == 50
