"""Set up / remove the EEVEE direct-light twin scene and its compositor group."""
import bpy

from ..vsgl_addon import eevee_twin


class VSGL_OT_setup_direct(bpy.types.Operator):
    """Create or refresh the EEVEE twin scene that supplies direct light, and the compositor group"""
    bl_idname = "vsgl.setup_direct"
    bl_label = "Set Up EEVEE Direct"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        twin = eevee_twin.setup(context.scene)
        self.report({"INFO"}, f"EEVEE direct pass from scene '{twin.name}'")
        return {"FINISHED"}


class VSGL_OT_remove_direct(bpy.types.Operator):
    """Remove the EEVEE twin scene and the VSGL compositor group"""
    bl_idname = "vsgl.remove_direct"
    bl_label = "Remove EEVEE Direct"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        eevee_twin.remove(context.scene)
        return {"FINISHED"}


CLASSES = (VSGL_OT_setup_direct, VSGL_OT_remove_direct)

