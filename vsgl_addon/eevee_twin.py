"""EEVEE direct-light twin scene and the compositor group that adds it to the VSGL passes.

Main thread only (operators and handlers), except the read-only :func:`state`, which the engine
calls in its data phase (``RenderEngine.update``). The twin links the main scene's collections
(edits propagate), shares camera, world, frame range and resolution, renders with EEVEE with ray
tracing off (so EEVEE contributes direct light, world and emission, and no indirect of its own),
and is rendered by Blender itself as part of the main scene's compositing. A compositor group the
user already had is kept and nested inside ours. The group adds EEVEE's image only while Direct
Light is "EEVEE twin scene" (:func:`_gate`).
"""
from __future__ import annotations

from dataclasses import dataclass

import bpy

TWIN_SUFFIX = " EEVEE Direct"
GROUP_NAME = "VSGL Composite"


def twin_name(scene):
    return scene.name + TWIN_SUFFIX


def get_twin(scene):
    return bpy.data.scenes.get(twin_name(scene))


def _sync(scene, twin):
    """Copy what must match between the two scenes; write only on change (handler-safe)."""
    r, tr = scene.render, twin.render
    for attr in ("resolution_x", "resolution_y", "resolution_percentage", "pixel_aspect_x",
                 "pixel_aspect_y", "film_transparent"):
        if getattr(tr, attr) != getattr(r, attr):
            setattr(tr, attr, getattr(r, attr))
    # frame_current is not copied: Blender renders the twin at the main scene's frame itself
    for attr in ("frame_start", "frame_end", "frame_step", "camera", "world"):
        if getattr(twin, attr) != getattr(scene, attr):
            setattr(twin, attr, getattr(scene, attr))
    if twin.eevee.use_raytracing:
        twin.eevee.use_raytracing = False
    if twin.eevee.taa_render_samples != scene.eevee.taa_render_samples:
        twin.eevee.taa_render_samples = scene.eevee.taa_render_samples
    children = {c.name for c in twin.collection.children}
    for c in scene.collection.children:
        if c.name not in children:
            twin.collection.children.link(c)
    objs = {o.name for o in twin.collection.objects}
    for o in scene.collection.objects:
        if o.name not in objs:
            twin.collection.objects.link(o)
    names = {vl.name for vl in twin.view_layers}
    for vl in scene.view_layers:
        if vl.name not in names:
            twin.view_layers.new(vl.name)


def setup(scene):
    """Create (or refresh) the twin and the compositor group. Returns the twin."""
    twin = get_twin(scene)
    if twin is None:
        twin = bpy.data.scenes.new(twin_name(scene))
        twin.render.engine = "BLENDER_EEVEE"
    _sync(scene, twin)
    tree = scene.compositing_node_group
    if tree is None or tree.get("vsgl_group") is None:
        user_tree = tree
        tree = bpy.data.node_groups.new(GROUP_NAME, "CompositorNodeTree")
        tree["vsgl_group"] = True
        tree.interface.new_socket("Image", in_out="OUTPUT", socket_type="NodeSocketColor")
        out = tree.nodes.new("NodeGroupOutput")
        rl_twin = tree.nodes.new("CompositorNodeRLayers")
        rl_twin.scene = twin
        rl_twin.name = rl_twin.label = "EEVEE Direct"
        rl = tree.nodes.new("CompositorNodeRLayers")
        rl.scene = scene
        rl.name = rl.label = "VSGL"
        src = rl.outputs["Image"]
        if user_tree is not None:
            # keep the user's compositing: it processes the VSGL image, EEVEE's is added after
            grp = tree.nodes.new("CompositorNodeGroup")
            grp.node_tree = user_tree
            grp.name = grp.label = "User Compositing"
            if len(grp.outputs):
                src = grp.outputs[0]
            tree["vsgl_user_group"] = user_tree.name
        mix = tree.nodes.new("ShaderNodeMix")
        mix.name = mix.label = "Add EEVEE Direct"
        mix.data_type = "RGBA"
        mix.blend_type = "ADD"
        mix.inputs["Factor"].default_value = 1.0
        tree.links.new(src, mix.inputs["A_Color"] if "A_Color" in mix.inputs else mix.inputs[6])
        tree.links.new(rl_twin.outputs["Image"], mix.inputs[7])
        tree.links.new(mix.outputs[2], out.inputs[0])
        scene.compositing_node_group = tree
    _gate(tree, scene)      # also on a group an older VSGL set up without it
    scene.render.use_compositing = True
    return twin


def _mix(tree):
    """The group's node that adds the twin's image (named "Mix" in groups of older VSGLs)."""
    return next((n for n in tree.nodes if n.bl_idname == "ShaderNodeMix"), None)


def _gate(tree, scene):
    """Drive the adding node's Factor by the scene's Direct Light: 1 for the EEVEE twin, else 0, so
    Direct Light = VSGL or None never composites EEVEE's light on top. A driver, not a value the
    engine sets: Blender evaluates it in the render's own copy of the tree, and ``render()`` must not
    write ``bpy.data``. A simple expression, so it runs with Python scripts' auto-run off."""
    mix = _mix(tree)
    if mix is None or gated(tree):
        return
    driver = mix.inputs[0].driver_add("default_value").driver
    driver.type = "SCRIPTED"
    var = driver.variables.new()
    var.name, var.type = "source", "SINGLE_PROP"
    var.targets[0].id_type = "SCENE"
    var.targets[0].id = scene
    var.targets[0].data_path = "vsgl.direct_source"
    # an enum reads as its item's value in a driver
    eevee = scene.vsgl.bl_rna.properties["direct_source"].enum_items["EEVEE"].value
    driver.expression = f"source == {eevee}"


def gated(tree):
    """Whether the group's adding node is driven by Direct Light (:func:`_gate`)."""
    mix = _mix(tree)
    if mix is None or tree.animation_data is None:
        return False
    return tree.animation_data.drivers.find(mix.inputs[0].path_from_id("default_value")) is not None


def remove(scene):
    """Remove the twin and our compositor group, restoring the user's own group if there was one."""
    tree = scene.compositing_node_group
    if tree is not None and tree.get("vsgl_group"):
        user = tree.get("vsgl_user_group")
        scene.compositing_node_group = bpy.data.node_groups.get(user) if user else None
        bpy.data.node_groups.remove(tree)
    twin = get_twin(scene)
    if twin is not None:
        bpy.data.scenes.remove(twin)


NOT_SET_UP = "EEVEE direct pass is not set up (Render Properties > VSGL > Set Up EEVEE Direct)"
NO_COMPOSITING = "Compositing is off: the EEVEE direct pass is not added"
FALLBACK = ("VSGL drew the direct light itself: the EEVEE twin is not set up or compositing is off "
            "(Render Properties > VSGL > Set Up EEVEE Direct for EEVEE's)")


_OLD_GROUP_FIX = (" The group was set up by an older VSGL: run Set Up EEVEE Direct again (it then adds "
                  "EEVEE's light only with Direct Light = EEVEE twin scene), or Remove EEVEE Direct")
#: by Direct Light, while a group without the gate (an older VSGL's) is active
ADDED_ANYWAY = {
    "VSGL": "The composite holds the direct light twice: the VSGL Composite group adds the EEVEE twin's "
            "on top of VSGL's own." + _OLD_GROUP_FIX,
    "NONE": "The composite is not the indirect term alone: the VSGL Composite group adds the EEVEE "
            "twin's direct light." + _OLD_GROUP_FIX,
}
NOT_ADDED = ("Direct Light is not the EEVEE twin scene: the composite leaves the twin's light out, but "
             "Blender still renders the twin (Remove EEVEE Direct to skip it)")


@dataclass(frozen=True)
class TwinState:
    """What compositing does with the twin, read by :func:`state`: ``problem`` (:func:`twin_problem`),
    ``active`` (our group is the scene's compositing and compositing is on: Blender renders the
    twin) and ``ungated`` (it is active and adds EEVEE's light whatever Direct Light says)."""
    problem: str | None = NOT_SET_UP
    active: bool = False
    ungated: bool = False


def state(scene):
    """The :class:`TwinState` of a scene (read-only: original data, so read where Blender allows it)."""
    tree = scene.compositing_node_group
    active = tree is not None and bool(tree.get("vsgl_group")) and scene.render.use_compositing
    return TwinState(twin_problem(scene), active, active and not gated(tree))


def twin_problem(scene):
    """None if the EEVEE direct pass is set up and in sync, else a message (read-only check):
    :data:`NOT_SET_UP` and :data:`NO_COMPOSITING` mean nothing adds EEVEE's light."""
    twin = get_twin(scene)
    tree = scene.compositing_node_group
    if twin is None or tree is None or not tree.get("vsgl_group"):
        return NOT_SET_UP
    r, tr = scene.render, twin.render
    if (r.resolution_x, r.resolution_y, r.resolution_percentage) != (tr.resolution_x, tr.resolution_y,
                                                                       tr.resolution_percentage) \
            or twin.camera != scene.camera:
        return "EEVEE direct twin is out of sync with the scene: run Set Up EEVEE Direct again"
    if not scene.render.use_compositing:
        return NO_COMPOSITING
    return None


@bpy.app.handlers.persistent
def _sync_handler(scene, depsgraph=None):
    for sc in list(bpy.data.scenes):
        if sc.name.endswith(TWIN_SUFFIX):
            continue
        twin = get_twin(sc)
        if twin is not None:
            _sync(sc, twin)


# Only main-thread handlers: edits in the UI keep the twin in sync; nothing runs during a render.
HANDLERS = (bpy.app.handlers.depsgraph_update_post, bpy.app.handlers.load_post)


def register():
    for h in HANDLERS:
        if _sync_handler not in h:
            h.append(_sync_handler)


def unregister():
    for h in HANDLERS:
        while _sync_handler in h:
            h.remove(_sync_handler)
