"""The VSGL direct path (Direct Light: VSGL, and the Rendered viewport's image): against Cycles'
direct light, the numpy twin, EEVEE's direct pass, and as a new user's first F12."""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_engine import read_exr, render_exr, rgb  # noqa: E402
from test_light_units import plane, principled  # noqa: E402

W, H = 64, 40


def lit_scene(occluder=False, world_strength=0.0):
    """A floor and a wall lit by a point, a spot, a sun and an area light; optionally a box
    casting shadows; a black (or grey) world."""
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.data.scenes.new("direct")
    scene.render.resolution_x, scene.render.resolution_y = W, H
    scene.render.resolution_percentage = 100
    world = bpy.data.worlds.new("world")
    bg = world.node_tree.nodes["Background"]
    bg.inputs["Color"].default_value = (0.4, 0.5, 0.7, 1.0)
    bg.inputs["Strength"].default_value = world_strength
    scene.world = world
    glossy = principled("glossy", (0.7, 0.7, 0.7))
    bsdf = glossy.node_tree.nodes["Principled BSDF"]
    bsdf.inputs["Roughness"].default_value = 0.35
    bsdf.inputs["Specular IOR Level"].default_value = 0.5
    plane("Floor", 6.0, (0, 0, 0), (0, 0, 0), glossy, scene)
    plane("Wall", 6.0, (2.5, 0, 3.0), (0, math.radians(-90), 0), principled("red", (0.8, 0.2, 0.1)), scene)
    if occluder:
        plane("Roof", 1.2, (0.3, 0.2, 1.2), (0, 0, 0), principled("grey", (0.5, 0.5, 0.5)), scene)

    def light(kind, location, rotation, energy, **attrs):
        data = bpy.data.lights.new(kind, kind)
        data.energy = energy
        for k, v in attrs.items():
            setattr(data, k, v)
        if hasattr(data, "shadow_soft_size"):
            data.shadow_soft_size = 0.0
        obj = bpy.data.objects.new(kind, data)
        obj.location, obj.rotation_euler = location, rotation
        scene.collection.objects.link(obj)
    light("POINT", (-0.5, -1.0, 2.0), (0, 0, 0), 300.0)
    light("SPOT", (0.0, 1.2, 2.6), (math.radians(20), 0, 0), 500.0, spot_size=math.radians(60), spot_blend=0.2)
    light("SUN", (0, 0, 5), (math.radians(40), 0, math.radians(30)), 1.5, angle=0.0)
    light("AREA", (-1.5, 1.0, 1.8), (math.radians(-30), 0, 0), 150.0, size=0.8)
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    cam.location = (-3.2, -3.6, 3.0)
    cam.rotation_euler = (math.radians(60), 0, math.radians(-42))
    scene.collection.objects.link(cam)
    scene.camera = cam
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene


def vsgl_direct(scene, tmp_path, backend="GLSL", name="vsgl"):
    scene.render.engine = "VSGL"
    s = scene.vsgl
    s.direct_source, s.backend, s.rsm_resolution, s.vsgl_count = "VSGL", backend, 128, 32
    render_exr(scene, tmp_path / f"{name}.exr")
    return read_exr(tmp_path / f"{name}.exr")


def test_demo_direct_path_renders_on_both_backends(demo_scene, tmp_path):
    out = {b: vsgl_direct(demo_scene, tmp_path, b, b) for b in ("GLSL", "NUMPY")}
    for exr in out.values():
        d = rgb(exr, "ViewLayer.VSGL Direct")
        c = rgb(exr, "ViewLayer.Combined")
        assert np.all(np.isfinite(c)) and d.max() > 0
        assert np.all(c >= rgb(exr, "ViewLayer.VSGL Indirect") - 1e-4)
    g, n = (rgb(out[b], "ViewLayer.Combined") for b in ("GLSL", "NUMPY"))
    assert np.abs(g - n).mean() < 0.02 * n.mean()
