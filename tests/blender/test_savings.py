"""Savings of issue 6 that change what is computed: RSM fitting and face culling, quality presets
and the time-budget rule. Each must cost little error (stated) and be deterministic."""
import numpy as np
import pytest

bpy = pytest.importorskip("bpy")


def frame_package():
    import importlib
    return importlib.import_module("bl_ext.user_default.vsgl.vsgl_addon.frame")


def test_fitted_rsm_texels_land_on_lit_geometry(demo_scene):
    """A 170° spot 6 m above an 8 m floor (nothing else): the floor fills 1/300 of the frustum.
    The RSM's total incident flux must be I·Ω of the floor, Ω = 4 asin(ab/√((a²+h²)(b²+h²))).
    Fitted, 128² gives it to 0.7 % (measured) with every texel on the floor; the full frustum puts
    64 texels on it and is 10.6 % off. Asserted: fitted < 1.5 %, and at least 10× the texels."""
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    for name in ("Wall", "Metal Sphere", "Diffuse Box"):
        bpy.data.objects.remove(bpy.data.objects[name])
    spot = bpy.data.objects["Spot"]
    spot.data.spot_size, spot.data.spot_blend = np.radians(170.0), 0.0
    spot.location, spot.rotation_euler = (0.0, 0.0, 6.0), (0.0, 0.0, 0.0)
    with bpy.context.temp_override(scene=demo_scene):
        snap = export_scene(bpy.context.evaluated_depsgraph_get(), 32, 18)
    exact = snap.lights[0]["intensity"][0] * 4.0 * np.arcsin(16.0 / 52.0)
    p = frame_package()
    out = {}
    for fit in (False, True):
        _, _, rsms = call_with_gpu_context(
            lambda: p.frame_buffers(snap, rasterize, p.FrameSettings(rsm_resolution=128, fit_rsm=fit)))
        out[fit] = (rsms[0].flux[rsms[0].valid, 0].sum(), int(rsms[0].valid.sum()))
    print({k: (v[0] / exact - 1.0, v[1]) for k, v in out.items()})
    assert abs(out[True][0] / exact - 1.0) < 0.015
    assert out[True][1] >= 10 * out[False][1]


def test_point_light_faces_that_see_nothing_are_culled(demo_scene):
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    light = bpy.data.objects["Spot"]
    light.data.type = "POINT"
    light.location = (0.0, 0.0, 9.0)                      # above everything
    with bpy.context.temp_override(scene=demo_scene):
        snap = export_scene(bpy.context.evaluated_depsgraph_get(), 32, 18)
    lo, hi = snap.bounds()
    from bl_ext.user_default.vsgl.vsgl_addon.frame.views import rsm_faces
    assert len(rsm_faces(snap, 0.5 * (lo + hi), 32, fit=False)) == 6
    fitted = rsm_faces(snap, 0.5 * (lo + hi), 32, fit=True)
    assert len(fitted) < 6                                 # nothing above the light: +Z culled
    assert all(0.0 < f["window"] <= 1.0 for f in fitted)


def test_budget_rule_is_deterministic_and_monotone():
    p = frame_package()
    ks = [p.budget_vsgl_count(1920 * 1080, b, 100.0) for b in (1, 10, 100, 1000, 1e5)]
    assert ks == sorted(ks) and ks[0] == 2 and ks[-1] == 4096
    assert all(k & (k - 1) == 0 for k in ks)                # powers of two
    assert p.budget_vsgl_count(480 * 270, 100, 100.0) == p.budget_vsgl_count(480 * 270, 100, 100.0)


def _frame_stats(scene, settings, w=32, h=18):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    from bl_ext.user_default.vsgl.vsgl_addon.properties import world_samples
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    with bpy.context.temp_override(scene=scene):
        snap = export_scene(bpy.context.evaluated_depsgraph_get(), w, h, None, world_samples(scene))
    return call_with_gpu_context(lambda: frame_package().run_frame(snap, rasterize, settings)).stats


@pytest.mark.parametrize("kind", ["POINT", "AREA", "SPOT"])
def test_vsgl_count_is_per_light(demo_scene, kind):
    """"VSGL Count" is what one light gets in all: a point light's six faces and an area light's
    hemicube share it (they got it each: 6× and 5×). Rounding gives each face at least one and
    zero-power clusters are dropped, so the frame holds between a half and count + faces."""
    light = bpy.data.objects["Spot"]
    if kind != "SPOT":
        light.data.type = kind
    light.location = (0.0, 0.0, 2.0)
    demo_scene.vsgl.world_bounce = False                  # the light alone
    p = frame_package()
    st = _frame_stats(demo_scene, p.FrameSettings(rsm_resolution=32, vsgl_count=64, visibility="off"))
    assert st["rsm_faces"] >= (1 if kind == "SPOT" else 4)
    assert 32 <= st["vsgls"] <= 64 + st["rsm_faces"], st


def test_budget_rule_meets_its_budget(demo_scene):
    """Time Budget: the frame's pixel × VSGL pairs stay within budget × throughput — with a point
    light (six faces), an emissive patch and the world's suns as sources — and use at least an
    eighth of it: K is a power of two (½), a cluster is counted as two lobes where some have one
    (½), and clusters without power are dropped."""
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    light = bpy.data.objects["Spot"]
    light.data.type = "POINT"
    light.location = (0.0, 0.0, 2.0)
    mat = bpy.data.materials.new("Glow")
    bsdf = mat.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Emission Color"].default_value = (1.0, 0.9, 0.8, 1.0)
    bsdf.inputs["Emission Strength"].default_value = 50.0
    bpy.data.objects["Wall"].data.materials.clear()
    bpy.data.objects["Wall"].data.materials.append(mat)
    s = demo_scene.vsgl
    s.quality, s.time_budget_ms, s.throughput = "BUDGET", 50.0, 10.0
    s.world_bounce, s.world_samples = True, 4
    demo_scene.world.color = (0.5, 0.6, 0.8)
    st = _frame_stats(demo_scene, frame_settings(demo_scene), 64, 36)
    pairs, budget = st["vsgls"] * 64 * 36, 50.0e-3 * 10.0e6
    print(st["vsgls"], pairs / budget)
    assert 0.125 * budget <= pairs <= budget


def test_quality_presets_resolve_in_frame_settings(demo_scene):
    from bl_ext.user_default.vsgl.vsgl_addon.properties import frame_settings
    s = demo_scene.vsgl
    s.quality = "HIGH"
    fs = frame_settings(demo_scene)
    assert (fs.rsm_resolution, fs.vsgl_count, fs.clustering) == (256, 256, "importance")
    s.quality = "BUDGET"
    s.time_budget_ms, s.throughput = 10.0, 1.0
    assert frame_settings(demo_scene).budget == (10.0, 1.0)     # K follows in the frame (its sources)
    s.quality = "CUSTOM"
    s.vsgl_count = 7
    assert frame_settings(demo_scene).vsgl_count == 7
    assert frame_settings(demo_scene).cull_tolerance == pytest.approx(0.01)   # on by default
    s.cull_tolerance = 0.03
    assert frame_settings(demo_scene).cull_tolerance == pytest.approx(0.03)
    s.tile_culling = False
    assert frame_settings(demo_scene).cull_tolerance is None


@pytest.mark.parametrize("backend", ["numpy", "glsl"])
def test_tile_culling_in_the_pipeline(demo_scene, backend):
    """The demo scene at 160×96, 64 VSGLs, where every VSGL lights most of the room. At ε = 0.05
    culling would shade 92 % of the pairs — not worth the mask walk (culling.WORTH_IT), so the
    frame is the full one exactly. At a loose ε = 1 it shades 60 %, stays within ε·L_ref of the
    full indirect pass at every pixel and gives the same image every frame."""
    from bl_ext.user_default.vsgl.vsgl_addon.core import culling
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    with bpy.context.temp_override(scene=demo_scene):
        snap = export_scene(bpy.context.evaluated_depsgraph_get(), 160, 96)
    p = frame_package()
    settings = [p.FrameSettings(backend=backend, cull_tolerance=tol) for tol in (None, 1.0, 1.0, 0.05)]
    full, a, b, c = call_with_gpu_context(lambda: [p.run_frame(snap, rasterize, s) for s in settings])
    ind = {k: np.asarray(r.passes["VSGL Indirect"]) for k, r in (("full", full), ("a", a), ("b", b), ("c", c))}
    assert np.array_equal(ind["a"], ind["b"])
    assert np.isfinite(ind["a"]).all()
    assert 0.0 < a.stats["kept_pairs"] <= culling.WORTH_IT
    ref = a.stats["cull_reference"]
    assert ref > 0 and a.stats["cull_error_bound"] <= 1.0 * ref * 1.001
    err = np.abs(ind["a"][..., :3] - ind["full"][..., :3]).max()
    assert 0 < err <= 1.0 * ref * 1.001 + 1e-6 * np.abs(ind["full"]).max()
    assert "cull" in a.timings
    assert c.stats["kept_pairs"] == 1.0 and c.stats["cull_would_keep"] > culling.WORTH_IT
    assert np.array_equal(ind["c"], ind["full"])
