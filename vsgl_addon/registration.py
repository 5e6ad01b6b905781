"""Register the extension's classes, properties and handlers in a fixed order (reverse on exit)."""
from . import direct, engine, properties, ui
from .scene import cache
from .. import operators


class _EngineRegistration:
    @staticmethod
    def register():
        import bpy
        bpy.utils.register_class(engine.VSGLRenderEngine)
        bpy.app.handlers.render_cancel.append(_release_caches)

    @staticmethod
    def unregister():
        import bpy
        if _release_caches in bpy.app.handlers.render_cancel:
            bpy.app.handlers.render_cancel.remove(_release_caches)
        bpy.utils.unregister_class(engine.VSGLRenderEngine)
        cache.release_all()


def _release_caches(*args):
    cache.release_all(*args)


ORDER = (properties, operators, direct, _EngineRegistration, ui)

def register():
    for m in ORDER:
        m.register()

def unregister():
    for m in reversed(ORDER):
        m.unregister()
