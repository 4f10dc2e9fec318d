"""The Pose panel in headless Chromium: with "Rig" on, the viewer shows the skinned
model with its walk; a joint's slider bends that part in the page (no request), and
the play button runs the walk."""

from __future__ import annotations

import numpy as np
from harness import canvas_pixels, foreground, open_viewer, settled, viewer_url


def between_on_screen(page, a: str, b: str) -> tuple[float, float]:
    """Canvas pixel (x, y) of the point halfway between joints ``a`` and ``b``."""
    return tuple(
        page.evaluate(
            """async ([a, b]) => {
                const THREE = await import('three');
                const { viewer, pose } = window.procmod;
                const at = (n) => pose.joints.get(n).bone.getWorldPosition(new THREE.Vector3());
                const p = at(a).add(at(b)).multiplyScalar(0.5).project(viewer.camera);
                const canvas = viewer.renderer.domElement;
                return [(p.x + 1) / 2 * canvas.width, (1 - p.y) / 2 * canvas.height];
            }""",
            [a, b],
        )
    )


def test_a_joint_slider_bends_its_part_and_leaves_the_torso(page, server):
    assert open_viewer(page, viewer_url(server, "human")) == "ready"
    requests = []
    page.on("request", lambda r: requests.append(r.url) if "/api/" in r.url else None)
    page.check("#pose-rig")
    assert settled(page) == "ready"
    assert any("animation=walk" in url for url in requests)
    joints = page.locator("#pose-joints input").evaluate_all(
        "(xs) => xs.map((x) => x.dataset.joint)"
    )
    assert {"left_forearm", "left_shin", "neck"} <= set(joints)
    assert not page.locator("#pose-play").is_disabled()
    page.click("#view-front")  # the left side (+x) on the right, clear of the torso
    rest = canvas_pixels(page)
    upper_arm_x, _ = between_on_screen(page, "left_arm", "left_forearm")
    sent = len(requests)
    page.locator('input[data-joint="left_forearm"]').evaluate(
        "(input) => { input.value = '90'; input.dispatchEvent(new Event('input')); }"
    )
    bent = canvas_pixels(page)
    assert len(requests) == sent, "posing asks the server nothing"
    changed = np.abs(bent.astype(int) - rest.astype(int)).max(axis=2) > 24
    changed &= foreground(rest) | foreground(bent)
    columns = np.flatnonzero(changed.any(axis=0))
    assert changed.sum() > 200, "the forearm and hand moved"
    assert columns.min() >= upper_arm_x, "nothing of the torso, nor of the upper arm's half by it"


def test_the_walk_plays_and_pauses(page, server):
    assert open_viewer(page, viewer_url(server, "luggage")) == "ready"
    page.check("#pose-rig")
    assert settled(page) == "ready"
    rest = canvas_pixels(page)
    page.click("#pose-play")
    page.wait_for_timeout(400)
    page.click("#pose-play")  # pause: the frame stays
    assert page.locator("#pose-play").inner_text() == "Play walk"
    walked = canvas_pixels(page)
    assert (np.abs(walked.astype(int) - rest.astype(int)).max(axis=2) > 24).sum() > 50
