"""Settings the UI allows render, and the UI says what the settings do (issue 26, defects 4 and 9)."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402


def _high_point_light(scene, shadow_maps):
    """Quality High, the demo's spot turned into a point light (6 RSM faces × 256 VSGLs), Shadow Map
    Size 256 and ``shadow_maps`` maps: the UI's largest Shadow Maps do not fit the atlas."""
    scene.vsgl.quality = "HIGH"
    scene.vsgl.direct_source = "NONE"
    scene.vsgl.shadow_resolution = 256
    scene.vsgl.shadow_maps = shadow_maps
    bpy.data.objects["Spot"].data.type = "POINT"
    return scene


def test_shadow_maps_beyond_the_atlas_render_with_a_message(demo_scene, tmp_path, capfd):
    fit = (16384 // (6 * 256)) * (16384 // 256)    # 640: 10 maps of six 256² faces a row, 64 rows
    scene = _high_point_light(demo_scene, 1024)
    render_exr(scene, tmp_path / "clamped.exr")       # 16384² atlas: ~15 s on llvmpipe
    out = capfd.readouterr().out
    assert "VSGL render failed" not in out
    assert f"{fit} maps, shared by more VSGLs" in out
    ind = rgb(read_exr(tmp_path / "clamped.exr"), "ViewLayer.VSGL Indirect")
    assert np.all(np.isfinite(ind)) and ind.max() > 0
