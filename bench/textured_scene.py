"""``textured_room``: bench/scenes.py's open room with materials as users build them — a wood
floor (an image through Mapping, a ColorRamp'd Noise mixed in, Bump from the same noise), a brick
wall (Brick Texture colours, Hue/Saturation, Bump from its mortar) and a worn gold wall (a Mix
Shader of metal and a rough dielectric by a Voronoi mask, roughness from a Noise through Map Range),
inside a node group. ``subdivide`` n splits every plane into 4ⁿ quads (the raster cost bench).

Used by bench/node_materials.py (accuracy against Cycles, compiled against the flat socket values
of before, and raster cost).
"""
import math

import numpy as np

import bpy
from node_harness import new_material
from node_suite import _by_id, _new as _node
from scenes import _camera, _spot

from vsgl_addon.demo import _plane, still_settings


def _wood_image():
    if "bench_wood" in bpy.data.images:
        return bpy.data.images["bench_wood"]
    n = 256
    y, x = np.mgrid[0:n, 0:n] / n
    rings = 0.5 + 0.5 * np.sin(40.0 * x + 6.0 * np.sin(3.0 * y * math.pi))
    rgb = np.stack([0.45 + 0.25 * rings, 0.28 + 0.15 * rings, 0.12 + 0.06 * rings], -1)
    img = bpy.data.images.new("bench_wood", n, n)
    img.pixels.foreach_set(np.concatenate([rgb, np.ones((n, n, 1))], -1).astype(np.float32).reshape(-1))
    img.pack()
    return img


def _new_material(name):
    m, tree, surface = new_material(name)
    return m, tree, surface.node


def wood():
    m, t, out = _new_material("Wood")
    tc = t.nodes.new("ShaderNodeTexCoord")
    mp = _node(t, "ShaderNodeMapping", Vector=tc.outputs["Generated"], Scale=(2.0, 2.0, 1.0))
    img = t.nodes.new("ShaderNodeTexImage")
    img.image = _wood_image()
    t.links.new(mp.outputs["Vector"], img.inputs["Vector"])
    noise = _node(t, "ShaderNodeTexNoise", Vector=tc.outputs["Object"], Scale=3.0, Detail=6.0)
    ramp = t.nodes.new("ShaderNodeValToRGB")
    t.links.new(noise.outputs["Fac"], ramp.inputs["Fac"])
    ramp.color_ramp.elements[0].color = (0.6, 0.6, 0.6, 1)
    ramp.color_ramp.elements[1].color = (1.0, 1.0, 1.0, 1)
    mix = t.nodes.new("ShaderNodeMix")
    mix.data_type, mix.blend_type = "RGBA", "MULTIPLY"
    _by_id(mix.inputs, "Factor_Float").default_value = 1.0
    t.links.new(img.outputs["Color"], _by_id(mix.inputs, "A_Color"))
    t.links.new(ramp.outputs["Color"], _by_id(mix.inputs, "B_Color"))
    bump = _node(t, "ShaderNodeBump", Height=noise.outputs["Fac"], Strength=0.3, Distance=0.05)
    bsdf = _node(t, "ShaderNodeBsdfPrincipled", **{"Base Color": _by_id(mix.outputs, "Result_Color"), "Roughness": 0.3,
                                                    "Normal": bump.outputs["Normal"]})
    t.links.new(bsdf.outputs[0], out.inputs["Surface"])
    return m


def brick():
    m, t, out = _new_material("Brick")
    tc = t.nodes.new("ShaderNodeTexCoord")
    br = _node(t, "ShaderNodeTexBrick", Vector=tc.outputs["Object"], Scale=2.0, Color1=(0.7, 0.15, 0.08, 1),
               Color2=(0.55, 0.2, 0.1, 1), Mortar=(0.7, 0.7, 0.65, 1))
    hs = _node(t, "ShaderNodeHueSaturation", Color=br.outputs["Color"], Saturation=1.2)
    bump = _node(t, "ShaderNodeBump", Height=br.outputs["Fac"], Strength=0.5, Distance=0.02)
    bsdf = _node(t, "ShaderNodeBsdfPrincipled", **{"Base Color": hs.outputs["Color"], "Roughness": 0.85,
                                                    "Normal": bump.outputs["Normal"]})
    t.links.new(bsdf.outputs[0], out.inputs["Surface"])
    return m


def worn_gold():
    """A node group 'Worn Metal' (metal and dielectric mixed by a Voronoi mask)."""
    g = bpy.data.node_groups.new("Worn Metal", "ShaderNodeTree")
    g.interface.new_socket("Metal", in_out="INPUT", socket_type="NodeSocketColor")
    g.interface.new_socket("Shader", in_out="OUTPUT", socket_type="NodeSocketShader")
    gi, go = g.nodes.new("NodeGroupInput"), g.nodes.new("NodeGroupOutput")
    tc = g.nodes.new("ShaderNodeTexCoord")
    vor = _node(g, "ShaderNodeTexVoronoi", Vector=tc.outputs["Object"], Scale=4.0)
    noise = _node(g, "ShaderNodeTexNoise", Vector=tc.outputs["Object"], Scale=8.0, Detail=3.0)
    rough = _node(g, "ShaderNodeMapRange", Value=noise.outputs["Fac"], **{"To Min": 0.2, "To Max": 0.45})
    metal = _node(g, "ShaderNodeBsdfPrincipled", **{"Metallic": 1.0, "Roughness": rough.outputs["Result"]})
    g.links.new(gi.outputs["Metal"], metal.inputs["Base Color"])
    dull = _node(g, "ShaderNodeBsdfPrincipled", **{"Base Color": (0.35, 0.3, 0.2, 1), "Roughness": 0.8})
    mix = g.nodes.new("ShaderNodeMixShader")
    g.links.new(vor.outputs["Distance"], mix.inputs["Fac"])
    g.links.new(metal.outputs[0], mix.inputs[1])
    g.links.new(dull.outputs[0], mix.inputs[2])
    g.links.new(mix.outputs[0], go.inputs["Shader"])
    m, t, out = _new_material("Worn Gold")
    node = t.nodes.new("ShaderNodeGroup")
    node.node_tree = g
    node.inputs["Metal"].default_value = (1.0, 0.78, 0.34, 1.0)
    t.links.new(node.outputs["Shader"], out.inputs["Surface"])
    return m


def build(width, height, subdivide=0):
    scene = bpy.data.scenes.new("bench textured_room")
    col = scene.collection
    world = bpy.data.worlds.new("Black")
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    obs = [_plane("Floor", 6.0, (0, 0, 0), (0, 0, 0), wood(), col),
           _plane("Red Wall", 6.0, (3.0, 0, 3.0), (0, -math.pi / 2, 0), brick(), col),
           _plane("Gold Wall", 6.0, (0, 3.0, 3.0), (math.pi / 2, 0, 0), worn_gold(), col)]
    if subdivide:
        for ob in obs:
            mod = ob.modifiers.new("Subdivide", "SUBSURF")
            mod.subdivision_type = "SIMPLE"
            mod.levels = mod.render_levels = subdivide
    _spot(col, "Spot", (-0.5, -1.0, 2.6), (3.0, 0.3, 1.3), 2500.0, 55.0)
    _camera(scene, (-2.6, -2.8, 1.9), (1.6, 1.2, 0.6))
    still_settings(scene, width, height)
    return scene
