"""Savings of issue 6 that change what is computed: RSM fitting and face culling, quality presets
and the time-budget rule. Each must cost little error (stated) and be deterministic."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402


def pipeline():
    import importlib
    return importlib.import_module("bl_ext.user_default.vsgl.vsgl_addon.pipeline")


def reference_image(scene, path, fit):
    s = scene.vsgl
    s.direct_source, s.indirect, s.fit_rsm = "NONE", "REFERENCE", fit
    render_exr(scene, path)
    return rgb(read_exr(path), "ViewLayer.VSGL Indirect")


def test_fitted_rsm_carries_the_same_light(demo_scene, tmp_path):
    """Fitting only re-distributes the N² texels over the lit geometry: the brute-force sum over
    the fitted RSM equals the one over the full frustum to RSM-discretisation error (measured
    1.6 % relative L2 at RSM 32²), and its total energy to 1 %."""
    full = reference_image(demo_scene, tmp_path / "full.exr", False)
    fit = reference_image(demo_scene, tmp_path / "fit.exr", True)
    assert np.linalg.norm(fit - full) / np.linalg.norm(full) < 0.05
    assert abs(fit.sum() / full.sum() - 1.0) < 0.01


def test_point_light_faces_that_see_nothing_are_culled(demo_scene):
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    light = bpy.data.objects["Spot"]
    light.data.type = "POINT"
    light.location = (0.0, 0.0, 9.0)                      # above everything
    with bpy.context.temp_override(scene=demo_scene):
        snap = export_scene(bpy.context.evaluated_depsgraph_get(), 32, 18)
    lo, hi = snap.bounds()
    p = pipeline()
    assert len(p.rsm_faces(snap, 0.5 * (lo + hi), 32, fit=False)) == 6
    fitted = p.rsm_faces(snap, 0.5 * (lo + hi), 32, fit=True)
    assert len(fitted) < 6                                 # nothing above the light: +Z culled
    assert all(0.0 < f["window"] <= 1.0 for f in fitted)


def test_budget_rule_is_deterministic_and_monotone():
    p = pipeline()
    ks = [p.budget_vsgl_count(1920 * 1080, b, 100.0) for b in (1, 10, 100, 1000, 1e5)]
    assert ks == sorted(ks) and ks[0] == 2 and ks[-1] == 4096
    assert all(k & (k - 1) == 0 for k in ks)                # powers of two
    assert p.budget_vsgl_count(480 * 270, 100, 100.0) == p.budget_vsgl_count(480 * 270, 100, 100.0)


def test_quality_presets_resolve_in_frame_settings(demo_scene):
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    s = demo_scene.vsgl
    s.quality = "HIGH"
    fs = frame_settings(demo_scene)
    assert (fs.rsm_resolution, fs.vsgl_count, fs.clustering) == (256, 256, "importance")
    s.quality = "BUDGET"
    s.time_budget_ms, s.throughput = 10.0, 1.0
    assert frame_settings(demo_scene).vsgl_count == pipeline().budget_vsgl_count(32 * 18, 10.0, 1.0, 1)
    s.quality = "CUSTOM"
    s.vsgl_count = 7
    assert frame_settings(demo_scene).vsgl_count == 7
