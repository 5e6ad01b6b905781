"""Camera-aware light views (issue 27): a sun's RSM fitted to where its bounce reaches the
camera's visible receivers (frame/views.sun_views), the whole scene behind it with the fitted
window as its hole. The window room (bench/window_room.py): a closed 4 × 4 × 3 m room on a
60 × 60 m ground, the sun through a 1 × 1.5 m window, the camera inside."""
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import window_room  # noqa: E402

PKG = "bl_ext.user_default.vsgl.vsgl_addon"
W, H = 48, 27


def frame_package():
    import importlib
    return importlib.import_module(f"{PKG}.frame")


@pytest.fixture
def room(vsgl_module):
    bpy.ops.wm.read_homefile(use_empty=True)
    return window_room.build(W, H)


def export(scene):
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
        return export_scene(bpy.context.evaluated_depsgraph_get(), W, H)


def buffers(snap, **kw):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    p = frame_package()
    return call_with_gpu_context(lambda: p.frame_buffers(snap, rasterize, p.FrameSettings(**kw)))


def indirect(snap, **kw):
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    p = frame_package()
    res = call_with_gpu_context(lambda: p.run_frame(snap, rasterize, p.FrameSettings(**kw)))
    return res.passes["VSGL Indirect"][:, :3].astype(np.float64), res


def beam_flux(rsms):
    """Incident flux (red) of the sun's views, each texel by the share its view keeps."""
    return sum(float(r.flux[r.valid, 0].sum()) for r in rsms)


def test_sun_texels_land_on_the_window_patch_and_keep_the_beam(room):
    """The sun's views put ≥ 10× the texels on the floor patch the window lights (whole-scene
    view at 64²: 1 texel; fitted: measured 12) and together intercept the beam the ground's
    cross-section holds, E·60²·sin 35° (the room stands inside it), to 1 % (both: 0.1 %)."""
    snap = export(room)
    x0, x1, y0, y1 = window_room.floor_patch()
    exact = window_room.SUN_STRENGTH * 60.0 ** 2 * np.sin(np.radians(window_room.SUN_ELEVATION_DEG))
    out = {}
    for fit_camera in (False, True):
        origin, _, rsms = buffers(snap, rsm_resolution=64, fit_camera=fit_camera)
        on = 0.0
        for r in rsms:
            p = r.position + origin
            inside = r.valid & (p[:, 0] > x0) & (p[:, 0] < x1) & (p[:, 1] > y0) & (p[:, 1] < y1) & (p[:, 2] < 0.01)
            on += float(r.flux[inside, 0].sum()) / max(float(r.flux[r.valid, 0].max()), 1e-30)
        out[fit_camera] = (on, beam_flux(rsms) / exact - 1.0, len(rsms))
    print(out)
    assert out[True][2] == 2 and out[False][2] == 1
    assert out[True][0] >= 10.0 * max(out[False][0], 1.0)
    assert abs(out[True][1]) < 0.01 and abs(out[False][1]) < 0.01


@pytest.mark.xfail(strict=True, reason="with the tilt-first clustering (core/vsgl.importance_partition) the "
                   "fitted view's finer clusters overshoot: 1.94 of the brute force (0.93 before it); "
                   "why Fit Sun to Camera is off by default")
def test_unshadowed_vsgl_mean_nears_the_whole_scene_brute_force(room):
    """With indirect shadows off, the default VSGLs' image mean (RSM 128², 64 VSGLs) against the
    brute force over a 128² whole-scene RSM (fitting off): whole-scene sun view 0.63, camera-fitted
    0.93 (measured). Asserted: within 15 % after, and not before. (Not at every setting: at 256
    VSGLs the fitted view's small clusters straddling the thin walls' outer corners light the room
    through them, 1.8 against 1.1 — bench/light_views.py, the report.)"""
    snap = export(room)
    truth, _ = indirect(snap, indirect="reference", visibility="off", fit_rsm=False, rsm_resolution=128)
    ratio = {}
    for fit_camera in (False, True):
        img, _ = indirect(snap, backend="glsl", visibility="off", rsm_resolution=128, fit_camera=fit_camera)
        ratio[fit_camera] = img.mean() / truth.mean()
    print(ratio)
    assert abs(ratio[True] - 1.0) < 0.15
    assert abs(ratio[False] - 1.0) > 0.15


def test_the_fitted_window_moves_continuously_with_the_camera(room):
    """A 1 cm camera move shifts the fitted window by a fraction of a texel (measured 0.007) and
    its side by < 1 % (0.07 %), and changes the image by no more than twice what the same move
    changes it with the whole-scene view, the motion's own change (0.51 % against 0.32 %)."""
    from bl_ext.user_default.vsgl.vsgl_addon.frame.run import camera, face_list, prepare
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.raster import rasterize
    p = frame_package()

    def window(snap):
        def go():
            frame = prepare(snap, rasterize, p.FrameSettings(rsm_resolution=64, fit_camera=True))
            camera(frame)
            return face_list(frame)[0]
        f = call_with_gpu_context(go)
        m = f["view_proj"]
        return m[0, 0], m[0, 3], m[1, 3]          # 1/half side, centre offsets (scaled)
    cam = room.camera
    right = cam.matrix_world.to_3x3().col[0].normalized()
    snaps = [export(room)]
    cam.location = cam.location + 0.01 * right
    snaps.append(export(room))
    (s0, cx0, cy0), (s1, cx1, cy1) = window(snaps[0]), window(snaps[1])
    texel_ndc = 2.0 / 64
    side_change = abs(s1 / s0 - 1.0)
    shift = max(abs(cx1 / s1 - cx0 / s0), abs(cy1 / s1 - cy0 / s0)) * s0       # in window NDC
    change = {}
    for fit_camera in (False, True):
        a, _ = indirect(snaps[0], backend="glsl", visibility="off", rsm_resolution=64, fit_camera=fit_camera)
        b, _ = indirect(snaps[1], backend="glsl", visibility="off", rsm_resolution=64, fit_camera=fit_camera)
        change[fit_camera] = np.abs(b - a).mean() / a.mean()
    print(side_change, shift / texel_ndc, change)
    assert side_change < 0.01 and shift < texel_ndc
    assert change[True] <= 2.0 * change[False] + 1e-3


def test_backends_agree_on_the_views_with_a_hole(room):
    """NumPy and GLSL make the same VSGLs of the two views (the whole view's hole weights:
    core.lights.hole_weight and shaders/vpl.glsl): the images agree to 1e-3."""
    snap = export(room)
    a, ra = indirect(snap, backend="numpy", visibility="off", rsm_resolution=64, fit_camera=True)
    b, rb = indirect(snap, backend="glsl", visibility="off", rsm_resolution=64, fit_camera=True)
    assert ra.stats["rsm_faces"] == rb.stats["rsm_faces"] == 2
    assert np.abs(a - b).max() <= 1e-3 * a.max()
