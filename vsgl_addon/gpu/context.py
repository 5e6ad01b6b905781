"""Run a callable inside a GPU context from the main thread (tests, benchmarks, operators).

In the UI the main thread already has the window's GPU context, so ``fn`` simply runs. Headless
Blender gives the ``gpu`` module a context only inside ``render()`` of an engine with
``bl_use_gpu_context = True`` (blender-5.md §2.8): there :func:`call_with_gpu_context` registers a
tiny private engine, renders a 4×4 frame of a throw-away scene with it and runs ``fn`` there. That
uses ``bpy.ops`` and writes ``bpy.data`` (removed again): main thread only, never from ``render()``.
"""
from __future__ import annotations

import bpy

_JOB = {}


class _GPUCallEngine(bpy.types.RenderEngine):
    bl_idname = "VSGL_GPU_CALL"
    bl_label = "VSGL GPU call (internal)"
    bl_use_gpu_context = True
    bl_use_preview = False

    def render(self, depsgraph):
        try:
            _JOB["result"] = _JOB["fn"]()
        except BaseException as exc:  # re-raised on the main thread
            _JOB["error"] = exc
        result = self.begin_result(0, 0, 4, 4)
        self.end_result(result)


def call_with_gpu_context(fn):
    """Return ``fn()`` evaluated with a GPU context; exceptions propagate."""
    if not bpy.app.background:
        return fn()
    registered = hasattr(bpy.types, _GPUCallEngine.__name__)
    if not registered:
        bpy.utils.register_class(_GPUCallEngine)
    scene = bpy.data.scenes.new("VSGL GPU call")
    cam_data = bpy.data.cameras.new("VSGL GPU call")
    cam = bpy.data.objects.new("VSGL GPU call", cam_data)
    try:
        scene.collection.objects.link(cam)
        scene.camera = cam  # Blender refuses to render a scene without one
        scene.render.engine = _GPUCallEngine.bl_idname
        scene.render.resolution_x = scene.render.resolution_y = 4
        scene.render.resolution_percentage = 100
        scene.render.use_compositing = False
        scene.render.use_sequencer = False
        _JOB.clear()
        _JOB["fn"] = fn
        bpy.ops.render.render(scene=scene.name)
        if "error" in _JOB:
            raise _JOB["error"]
        return _JOB.get("result")
    finally:
        _JOB.clear()
        bpy.data.scenes.remove(scene)
        bpy.data.objects.remove(cam)
        bpy.data.cameras.remove(cam_data)
        if not registered:
            bpy.utils.unregister_class(_GPUCallEngine)
