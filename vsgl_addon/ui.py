"""Panels: VSGL settings, the per-light toggle, and EEVEE's material/world/light panels made
available to the VSGL engine (the COMPAT_ENGINES pattern of Cycles, Hydra Storm and Malt)."""
from __future__ import annotations

import bpy

from . import eevee_twin

ENGINE = "VSGL"
# generic panels that make no sense for VSGL
EXCLUDE = {"RENDER_PT_stamp", "RENDER_PT_freestyle", "RENDER_PT_simplify", "SCENE_PT_audio"}
INCLUDE_PREFIXES = ("EEVEE_MATERIAL_PT_", "EEVEE_WORLD_PT_", "DATA_PT_EEVEE_light", "MATERIAL_PT_preview")


def _panels():
    seen, stack = [], list(bpy.types.Panel.__subclasses__())
    while stack:
        p = stack.pop()
        if p not in seen:
            seen.append(p)
            stack.extend(p.__subclasses__())
    return seen


def _compatible(panel):
    names = getattr(panel, "COMPAT_ENGINES", None)
    if names is None or panel.__name__ in EXCLUDE:
        return False
    return "BLENDER_RENDER" in names or panel.__name__.startswith(INCLUDE_PREFIXES) \
        or panel.__name__ in {"DATA_PT_light", "DATA_PT_spot"}


class VSGLPanel:
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    COMPAT_ENGINES = {ENGINE}

    @classmethod
    def poll(cls, context):
        return context.engine in cls.COMPAT_ENGINES


class RENDER_PT_vsgl(VSGLPanel, bpy.types.Panel):
    bl_label = "VSGL"
    bl_context = "render"

    def draw(self, context):
        s = context.scene.vsgl
        lay = self.layout
        lay.use_property_split = True
        lay.prop(s, "quality")
        if s.quality == "BUDGET":
            lay.prop(s, "time_budget_ms")
            lay.prop(s, "throughput")
        if s.quality == "CUSTOM":
            lay.prop(s, "rsm_resolution")
            lay.prop(s, "clustering")
            if s.clustering == "importance":
                lay.prop(s, "vsgl_count")
            elif s.clustering == "tiles":
                lay.prop(s, "level")
        lay.prop(s, "fit_rsm")
        row = lay.row()
        row.active = s.fit_rsm
        row.prop(s, "fit_sun_to_camera")
        lay.prop(s, "emitter_pieces")
        lay.prop(s, "world_bounce")
        row = lay.row()
        row.active = s.world_bounce
        row.prop(s, "world_samples")
        lay.prop(s, "rough_shortcut")
        lay.prop(s, "tile_culling")
        if s.tile_culling:
            lay.prop(s, "cull_tolerance")
        lay.prop(s, "indirect_shadows")
        if s.indirect_shadows:
            lay.prop(s, "shadow_scale")
            lay.prop(s, "shadow_resolution")
            lay.prop(s, "shadow_points")
            lay.prop(s, "shadow_maps")
        lay.prop(s, "model")
        lay.prop(s, "precision")
        lay.prop(s, "backend")
        lay.prop(s, "indirect")
        lay.prop(s, "direct_source")
        if s.direct_source == "EEVEE":
            problem = eevee_twin.twin_problem(context.scene)
            row = lay.row()
            row.operator("vsgl.setup_direct", icon="SCENE_DATA")
            row.operator("vsgl.remove_direct", icon="X")
            if problem in (eevee_twin.NOT_SET_UP, eevee_twin.NO_COMPOSITING):
                lay.label(text="Until then VSGL draws the direct light itself", icon="INFO")
            elif problem:
                lay.label(text=problem, icon="ERROR")
        if s.direct_source != "NONE":
            lay.prop(s, "area_samples")
        row = lay.row()
        row.operator("vsgl.export_buffers", icon="EXPORT")
        row.operator("vsgl.render_reference", icon="RENDER_STILL")


class RENDER_PT_vsgl_viewport(VSGLPanel, bpy.types.Panel):
    bl_label = "Viewport"
    bl_context = "render"
    bl_parent_id = "RENDER_PT_vsgl"

    def draw(self, context):
        s = context.scene.vsgl
        lay = self.layout
        lay.use_property_split = True
        lay.prop(s, "viewport_quality")
        lay.prop(s, "viewport_coarse")


class DATA_PT_vsgl_light(VSGLPanel, bpy.types.Panel):
    bl_label = "VSGL"
    bl_context = "data"

    @classmethod
    def poll(cls, context):
        return super().poll(context) and context.light is not None

    def draw(self, context):
        # every light type Blender 5 has casts VSGL light (scene/lights.SUPPORTED): no note needed
        self.layout.prop(context.light.vsgl, "cast_indirect")


CLASSES = (RENDER_PT_vsgl, RENDER_PT_vsgl_viewport, DATA_PT_vsgl_light)


def register():
    for p in _panels():
        if _compatible(p):
            p.COMPAT_ENGINES.add(ENGINE)
    for c in CLASSES:
        bpy.utils.register_class(c)


def unregister():
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
    for p in _panels():
        names = getattr(p, "COMPAT_ENGINES", None)
        if names is not None and p not in CLASSES:
            names.discard(ENGINE)
