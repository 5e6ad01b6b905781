"""The third-party scenes (``../shared/scenes``, bench/real_shots.py) at a quarter of the standard
shots' size (48×27) against Cycles: each guards a cause of the real-scene scoreboard's gaps
(docs/real_scenes.md). They skip, naming the folder, where the scenes are absent (a user's clone)."""
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import real_shots  # noqa: E402
from real_scenes import LUMA, cycles_render, read_pass, render  # noqa: E402

pytestmark = pytest.mark.skipif(not real_shots.available(), reason=f"no scenes at {real_shots.SCENES}")


def shot(name, percentage=25):
    scene = real_shots.build(name)
    scene.render.resolution_percentage = percentage
    return scene


def cycles(scene, tmp_path, samples):
    """Cycles one bounce: (indirect, direct), each DiffX·DiffCol + GlossX·GlossCol."""
    return cycles_render(scene, samples, str(tmp_path / "cycles.exr"))[:2]


def vsgl(scene, tmp_path, name="VSGL Indirect", **settings):
    scene.render.engine = "VSGL"
    scene.vsgl.direct_source = "NONE"
    for k, v in settings.items():
        setattr(scene.vsgl, k, v)
    exr = str(tmp_path / "vsgl.exr")
    render(scene, exr)
    return read_pass(exr, name)


def compare(img, ref):
    """(luminance-mean ratio, luminance correlation)."""
    a, b = (img @ LUMA).ravel(), (ref @ LUMA).ravel()
    return float(a.mean() / b.mean()), float(np.corrcoef(a, b)[0, 1])


def test_washitsu_direct_light_matches_cycles(vsgl_module, tmp_path):
    """washitsu's ten lights as Cycles has them — constant Emission node trees (spots ×5 with a
    colour, the lantern's point ×2, the three points behind the shoji muted: black), soft-falloff
    disks of their radius, and the lights whose radius reaches out of their fixture cut on their
    extent: VSGL's own direct light against Cycles' (0.154 of its mean, correlation 0.78, before)."""
    scene = shot("washitsu")
    _, ref = cycles(scene, tmp_path, 64)
    ours = vsgl(scene, tmp_path, "VSGL Direct", direct_source="VSGL")
    ratio, corr = compare(ours, ref)
    print(f"washitsu direct: VSGL / Cycles {ratio:.3f}, correlation {corr:.3f}")
    assert 0.8 < ratio < 1.25 and corr > 0.8


@pytest.mark.parametrize("name", ["cornell_emissive", "cornell_spot"])
def test_cornell_bounce_matches_cycles(vsgl_module, tmp_path, name):
    """McGuire's Cornell box lit by its emissive quad or a spot: the default VSGL bounce against
    Cycles one bounce (the issue's ±10 % and correlation ≥ 0.9)."""
    scene = shot(name)
    ref, _ = cycles(scene, tmp_path, 512)
    ratio, corr = compare(vsgl(scene, tmp_path), ref)
    print(f"{name}: VSGL / Cycles {ratio:.3f}, correlation {corr:.3f}")
    assert abs(ratio - 1.0) < 0.1 and corr > 0.9


def test_sponza_court_bounce_near_its_clusters(vsgl_module, tmp_path):
    """Sponza's sunlit court, indirect shadows off: its metres-wide clusters light the pillar feet
    and walls beside them by their rectangle's form factor (flat ones) and by the clamped
    cosine's expectation over their spread along the axis (stepped ones), and no cluster straddles
    the roof and the court floor 15 m below it (core/vsgl.importance_partition's layer cut).
    Unshadowed, VSGL sits at or below the engine's brute force (1.25× Cycles' shadowed mean at
    192×108). Measured at 48×27: 0.47 before the near-field terms, 0.79 (correlation 0.39) before
    the layer cut, 1.09 (0.75) after (docs/real_scenes.md)."""
    scene = shot("sponza_sun")
    ref, _ = cycles(scene, tmp_path, 256)
    ratio, corr = compare(vsgl(scene, tmp_path, indirect_shadows=False), ref)
    print(f"sponza_sun, shadows off: VSGL / Cycles {ratio:.3f}, correlation {corr:.3f}")
    assert 0.95 < ratio < 1.3 and corr > 0.65


@pytest.mark.parametrize("name,blocks", [("veach_ajar", 0.8), ("veach_point", 0.5)])
def test_veach_light_stays_in_its_room(vsgl_module, tmp_path, name, blocks):
    """Veach Ajar lit from the room behind the door (its emitter, or a point light there): the
    lit room's metres-wide clusters, each seen from one point, sent light through the 0.2 m wall
    and the door (1.89 and 1.92× Cycles' mean at 192×108); seen from Shadow Points of each, one
    lookup along the direction to the receiver, the bounce stays where Cycles has it
    (core/visibility.py). The mean within 25 %; the luminance correlation over 4×4 blocks (Cycles
    at 256 spp is noisy at 48×27) at least ``blocks``. Measured at 48×27: 0.780 and 0.977, block
    correlation 0.890 and 0.621 — 0.794 and 0.389 before the closed-room rules (folded clusters
    cut, nothing lit behind a cluster's or its shared map's plane), when the glossy floor kept 8×
    the ray cast's share of its reflection of the other room (docs/visibility.md)."""
    scene = shot(name)
    ref, _ = cycles(scene, tmp_path, 256)
    img = vsgl(scene, tmp_path)
    ratio, _ = compare(img, ref)
    corr = compare(*(a[:24, :48].reshape(6, 4, 12, 4, 3).mean((1, 3)) for a in (img, ref)))[1]
    print(f"{name}: VSGL / Cycles {ratio:.3f}, correlation over 4×4 blocks {corr:.3f}")
    assert abs(ratio - 1.0) < 0.25 and corr > blocks
