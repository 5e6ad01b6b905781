"""The camera and the world as VSGL reads them (issue 26): a scaled camera renders as Blender and
Cycles render it (the object's scale is dropped); an 8-bit sRGB environment image is scene-linear
radiance, its Mapping node's Z rotation turns it as in Cycles; the world's suns are kept by
content between exports. Oracles: Cycles' Depth and background, the IEC 61966-2-1 sRGB decode,
the same image saved as a float EXR, and a fresh computation of the suns."""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_render_settings import NO_HIT, depth_normal, render_layer, vsgl_only  # noqa: E402


# ------------------------------------------------------------------ scaled camera

@pytest.mark.parametrize("case", ["perspective", "orthographic", "non-uniform"])
def test_scaled_camera_renders_as_unscaled(demo_scene, tmp_path, case):
    """Blender and Cycles place the camera by its rotation and location only (Cycles
    blender/camera.cpp: transform_clear_scale): a scale of 2 (or 0.5, 2, 3) changes no pass, and
    the Depth pass is Cycles' Depth of the scaled camera."""
    scene = vsgl_only(demo_scene)
    cam = scene.camera
    if case == "orthographic":
        cam.data.type, cam.data.ortho_scale = "ORTHO", 9.0
    plain = render_layer(scene, tmp_path / "plain.exr")
    cam.scale = (0.5, 2.0, 3.0) if case == "non-uniform" else (2.0, 2.0, 2.0)
    scaled = render_layer(scene, tmp_path / "scaled.exr")
    assert plain["VSGL Indirect"].max() > 0
    for name in ("Depth", "Normal", "VSGL Indirect", "VSGL Diffuse", "VSGL Glossy"):
        assert np.allclose(scaled[name], plain[name], rtol=1e-3, atol=1e-5), name
    cz, _ = depth_normal(scene, "CYCLES", tmp_path)
    vz = scaled["Depth"][..., 0]
    hit_v, hit_c = vz < NO_HIT, cz < NO_HIT
    assert 0 < hit_c.sum() < hit_c.size
    assert np.sum(hit_v != hit_c) <= 1           # a silhouette pixel centre may graze an edge
    both = hit_v & hit_c
    assert np.all(np.abs(vz[both] - cz[both]) <= 1e-3 * cz[both])
