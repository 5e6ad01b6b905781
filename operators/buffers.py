"""Export the frame's VSGL inputs to EXR; render the brute-force VPL reference."""
import bpy
from bpy.props import StringProperty

from ..vsgl_addon import buffers_exr, frame
from ..vsgl_addon.properties import frame_settings, world_samples
from ..vsgl_addon.scene.export import export_scene


def render_size(scene):
    pct = scene.render.resolution_percentage / 100.0
    return max(1, int(scene.render.resolution_x * pct)), max(1, int(scene.render.resolution_y * pct))


class VSGL_OT_export_buffers(bpy.types.Operator):
    """Write the camera G-buffer and the RSM of every VSGL-casting light of this frame to a
    multi-part EXR (for inspection and offline experiments)"""
    bl_idname = "vsgl.export_buffers"
    bl_label = "Export RSM and G-buffer (EXR)"
    filepath: StringProperty(subtype="FILE_PATH", default="//vsgl_buffers.exr")

    def invoke(self, context, event):
        context.window_manager.fileselect_add(self)
        return {"RUNNING_MODAL"}

    def execute(self, context):
        from ..vsgl_addon.gpu.context import call_with_gpu_context
        from ..vsgl_addon.gpu.raster import rasterize
        scene = context.scene
        w, h = render_size(scene)
        snapshot = export_scene(context.evaluated_depsgraph_get(), w, h, world_samples=world_samples(scene))
        origin, gbuf, rsms = call_with_gpu_context(
            lambda: frame.frame_buffers(snapshot, rasterize, frame_settings(scene)))
        if gbuf is None and not rsms:
            self.report({"ERROR"}, "Nothing to export: the scene has no camera and no VSGL-casting light")
            return {"CANCELLED"}
        path = bpy.path.abspath(self.filepath)
        buffers_exr.write(path, origin, gbuf, rsms, w, h)
        self.report({"INFO"}, f"Wrote {len(rsms)} RSM face(s){' and the camera G-buffer' if gbuf else ''} to {path}")
        return {"FINISHED"}


class VSGL_OT_render_reference(bpy.types.Operator):
    """Render this frame with the brute-force VPL sum over the same RSMs instead of VSGLs
    (slow; the reference the VSGL error is measured against)"""
    bl_idname = "vsgl.render_reference"
    bl_label = "Render Brute-Force Reference"

    def execute(self, context):
        s = context.scene.vsgl
        old = s.indirect
        s.indirect = "REFERENCE"
        try:
            bpy.ops.render.render(scene=context.scene.name)
        finally:
            s.indirect = old  # the user's setting is left as it was
        self.report({"INFO"}, "Brute-force VPL reference in the Render Result")
        return {"FINISHED"}


CLASSES = (VSGL_OT_export_buffers, VSGL_OT_render_reference)

