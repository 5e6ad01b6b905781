"""Work a frame keeps for the next frame of the same scene cache (an F12 animation, viewport
redraws), by content: GPU textures (material images, the object table, the Principled LUT) and
the emitter measurements (emissive patches, near-field probes). A warm frame uploads and measures
only what changed, and equals the cold frame bit for bit."""
import os
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, os.path.join(ROOT, "bench"))
import area_scenes  # noqa: E402

PKG = "bl_ext.user_default.vsgl.vsgl_addon"


def _frames(scene, settings, edits, monkeypatch):
    """One scene cache through len(edits) + 1 frames (``edits`` applied between them); per frame
    the passes, the textures uploaded and the emissive patches measured."""
    import importlib
    raster = importlib.import_module(f"{PKG}.gpu.raster")
    emitters = importlib.import_module(f"{PKG}.frame.emitters")
    from bl_ext.user_default.vsgl.vsgl_addon.frame import run_frame
    from bl_ext.user_default.vsgl.vsgl_addon.gpu.context import call_with_gpu_context
    from bl_ext.user_default.vsgl.vsgl_addon.scene.cache import SceneCache
    from bl_ext.user_default.vsgl.vsgl_addon.scene.export import export_scene
    counts = {"upload": 0, "measure": 0}

    def counted(name, fn):
        def wrapper(*args, **kw):
            counts[name] += 1
            return fn(*args, **kw)
        return wrapper
    monkeypatch.setattr(raster, "upload", counted("upload", raster.upload))
    monkeypatch.setattr(emitters, "measure_patch", counted("measure", emitters.measure_patch))
    cache, out = SceneCache(), []
    for edit in [None, *edits]:
        if edit is not None:
            edit()
        with bpy.context.temp_override(scene=scene, view_layer=scene.view_layers[0]):
            snap = export_scene(bpy.context.evaluated_depsgraph_get(), 32, 18, cache=cache)
        counts.update(upload=0, measure=0)
        res = call_with_gpu_context(lambda: run_frame(snap, raster.rasterize, settings))
        out.append((res.passes["VSGL Indirect"].copy(), dict(counts)))
    return out


def test_warm_frames_upload_and_measure_only_what_changed(vsgl_module, monkeypatch):
    from bl_ext.user_default.vsgl.vsgl_addon.frame import FrameSettings
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = area_scenes.cornell(32, 18)                  # lit by its emissive panel alone
    settings = FrameSettings(rsm_resolution=32, vsgl_count=16, backend="glsl")
    cam = scene.camera

    def camera_moves():
        cam.location.x += 0.05

    def box_moves():
        next(o for o in scene.objects if o.type == "MESH" and "Panel" not in o.name).location.x += 0.05
    (cold, c0), (warm, c1), (cam_img, c2), (moved, c3) = _frames(
        scene, settings, [lambda: None, camera_moves, box_moves], monkeypatch)
    assert c0["upload"] > 0 and c0["measure"] > 0
    assert c1 == {"upload": 0, "measure": 0} and np.array_equal(warm, cold)    # nothing changed
    assert c2 == {"upload": 0, "measure": 0}                                  # the camera moved
    assert c3["upload"] == 1 and c3["measure"] > 0     # an object moved: its object table, the patches
