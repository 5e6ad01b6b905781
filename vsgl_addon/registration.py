"""Register the extension's classes, properties and handlers in a fixed order (reverse on exit)."""
from . import direct, engine, properties, ui
from .. import operators


class _EngineRegistration:
    @staticmethod
    def register():
        import bpy
        bpy.utils.register_class(engine.VSGLRenderEngine)

    @staticmethod
    def unregister():
        import bpy
        bpy.utils.unregister_class(engine.VSGLRenderEngine)

ORDER = (properties, operators, direct, _EngineRegistration, ui)

def register():
    for m in ORDER:
        m.register()

def unregister():
    for m in reversed(ORDER):
        m.unregister()
