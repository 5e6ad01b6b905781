"""Lights as Cycles has them: light node trees, the point light's sphere and the spot's disk,
soft falloff — the exported light and VSGL's own direct light against Cycles' direct light."""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_direct_light import cycles_direct, vsgl_direct  # noqa: E402
from test_engine import rgb  # noqa: E402
from test_light_units import add_camera, plane, principled  # noqa: E402

W, H = 48, 32


def emission_tree(data, strength, color):
    """Give light ``data`` a node tree: an Emission node of ``strength`` and ``color`` into its
    Light Output (what ``use_nodes = True`` makes, with those values)."""
    data.use_nodes = True
    em = next(n for n in data.node_tree.nodes if n.bl_idname == "ShaderNodeEmission")
    em.inputs["Strength"].default_value = strength
    em.inputs["Color"].default_value = (*color, 1.0)
    return data.node_tree, em


def light_over_floor(kind="POINT", height=1.0, radius=0.0, soft=False, energy=20.0, wall=None):
    """A white Lambert floor (4 m) under a point or spot light at ``height`` (the spot aimed straight
    down, 120°), an orthographic camera looking straight down at it from 5 m, a black world;
    ``wall`` = x of a wall (a plane facing −X, 4 m) beside the light. Returns (scene, light data)."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.data.scenes.new("shapes")
    scene.render.resolution_x, scene.render.resolution_y = W, H
    scene.render.resolution_percentage = 100
    world = bpy.data.worlds.new("black")
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    plane("Floor", 4.0, (0, 0, 0), (0, 0, 0), principled("white", (0.8, 0.8, 0.8)), scene)
    if wall is not None:
        plane("Wall", 4.0, (wall, 0, 2.0), (0, math.radians(-90), 0), principled("grey", (0.6, 0.6, 0.6)), scene)
    data = bpy.data.lights.new(kind, kind)
    data.energy = energy
    data.shadow_soft_size = radius
    data.use_soft_falloff = soft
    if kind == "SPOT":
        data.spot_size, data.spot_blend = math.radians(120), 0.15
    obj = bpy.data.objects.new(kind, data)
    obj.location = (0.0, 0.0, height)
    scene.collection.objects.link(obj)
    scene = add_camera(scene, (0.0, 0.0, 5.0), (0.0, 0.0, 0.0))
    scene.camera.data.type = "ORTHO"
    scene.camera.data.ortho_scale = 4.0
    return scene, data


def exported(scene):
    from bl_ext.user_default.vsgl.vsgl_addon.scene.lights import export_lights
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return export_lights(bpy.context.evaluated_depsgraph_get())


def test_light_node_tree_scales_the_exported_light(vsgl_module):
    """An Emission node of Strength 5 and colour (1, 0.5, 0.25) multiplies the light's intensity
    (Cycles ``blender/shader.cpp`` sync_lights); ``use_nodes`` off ignores the tree; a Light Output
    fed by nothing is black (the light dropped); a linked Strength keeps the light as if without
    nodes and warns, naming the light; a Light Output fed by nothing drops the light (black)."""
    scene, data = light_over_floor(energy=20.0)
    plain = 20.0 / (4.0 * np.pi)
    tree, em = emission_tree(data, 5.0, (1.0, 0.5, 0.25))
    lights, warnings = exported(scene)
    assert np.allclose(lights[0]["intensity"], plain * 5.0 * np.array([1.0, 0.5, 0.25])) and not warnings
    data.use_nodes = False
    lights, _ = exported(scene)
    assert np.allclose(lights[0]["intensity"], plain)
    data.use_nodes = True
    value = tree.nodes.new("ShaderNodeValue")
    tree.links.new(value.outputs[0], em.inputs["Strength"])
    lights, warnings = exported(scene)
    assert np.allclose(lights[0]["intensity"], plain)
    assert len(warnings) == 1 and data.name in warnings[0]
    for link in list(tree.links):
        tree.links.remove(link)
    lights, warnings = exported(scene)
    assert lights == [] and not warnings


def test_muted_emission_is_black_as_in_cycles(vsgl_module, tmp_path):
    """washitsu's three lights behind the shoji have their Emission node muted: Cycles renders
    them black (a muted Emission passes nothing to the Light Output), and so does the export."""
    scene, data = light_over_floor(energy=20.0)
    _, em = emission_tree(data, 2.0, (1.0, 0.84, 0.61))
    em.mute = True
    assert exported(scene) == ([], [])
    assert cycles_direct(scene, tmp_path, samples=4).max() == 0.0


def test_eevee_direct_with_light_nodes_is_named(vsgl_module):
    """EEVEE ignores light node trees: a frame whose direct light is the twin's says which lights
    it will not match; a tree that scales nothing says nothing."""
    from bl_ext.user_default.vsgl.vsgl_addon.scene.lights import eevee_node_mismatch
    scene, data = light_over_floor()
    emission_tree(data, 5.0, (1.0, 0.5, 0.25))
    msg = eevee_node_mismatch(exported(scene)[0])
    assert msg and data.name in msg and "EEVEE" in msg
    emission_tree(data, 1.0, (1.0, 1.0, 1.0))
    assert eevee_node_mismatch(exported(scene)[0]) is None


def test_light_node_tree_direct_matches_cycles(vsgl_module, tmp_path):
    """A plane 1 m under a point light whose Emission node has Strength 5 and colour
    (1, 0.5, 0.25): VSGL's direct light against Cycles' (64 spp), per channel."""
    scene, data = light_over_floor(energy=20.0)
    emission_tree(data, 5.0, (1.0, 0.5, 0.25))
    ref = cycles_direct(scene, tmp_path)
    ours = rgb(vsgl_direct(scene, tmp_path), "ViewLayer.VSGL Direct")
    ratio = ours.reshape(-1, 3).mean(0) / ref.reshape(-1, 3).mean(0)
    print("VSGL / Cycles direct per channel:", np.round(ratio, 3))
    assert np.all(np.abs(ratio - 1.0) < 0.03)
