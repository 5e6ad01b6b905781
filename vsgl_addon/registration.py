"""Register the extension's classes, properties and handlers in a fixed order (reverse on exit)."""
import bpy

from . import eevee_twin, engine, properties, ui
from .gpu import release_shaders
from .scene import cache
from .. import operators


class _EngineRegistration:
    @staticmethod
    def register():
        bpy.utils.register_class(engine.VSGLRenderEngine)
        for handlers in (bpy.app.handlers.render_complete, bpy.app.handlers.render_cancel):
            handlers.append(_release_caches)

    @staticmethod
    def unregister():
        for handlers in (bpy.app.handlers.render_complete, bpy.app.handlers.render_cancel):
            if _release_caches in handlers:
                handlers.remove(_release_caches)
        bpy.utils.unregister_class(engine.VSGLRenderEngine)
        cache.release_all()
        cache.free_released()     # the module goes: nothing would free them later
        release_shaders()


@bpy.app.handlers.persistent          # kept across file loads, as eevee_twin.py's handlers
def _release_caches(*_):
    """A render job that ended without its last frame (cancelled, or its last frame skipped as
    already written) leaves its F12 cache behind: let it go. Blender runs these handlers at the end
    of RE_RenderFrame / RE_RenderAnim (render/intern/pipeline.cc): on the render job's thread in the
    UI (wm_jobs.cc), after the render's GPU context is disabled — so nothing is freed on the GPU
    here; the next render() or viewport draw frees it (cache.free_released)."""
    cache.release_all()


ORDER = (properties, operators, eevee_twin, _EngineRegistration, ui)

def register():
    for m in ORDER:
        m.register()

def unregister():
    for m in reversed(ORDER):
        m.unregister()
