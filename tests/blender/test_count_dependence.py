"""Diffuse receivers near large flat clusters (issue 27): the bounce's energy does not depend on
the VSGL count.

A sunlit 10 × 10 m floor and a 4 m wall standing on it, both white and rough, seen at the wall's
foot; the sun shines along the wall's plane, so only the floor is lit and nothing is shadowed.
At 8 VSGLs a cluster is metres wide; the paper's ball at its centre lit the wall's foot by
that centre's 1/d² and grazing emission angle (the count dependence measured on Sponza's court:
0.28 of the brute force at 64 VSGLs, 0.90 at 1024). The planar model's box form factor near a
flat cluster (core/planar.box_diffuse) makes 8 and 256 VSGLs agree.
"""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_hard_scenes import indirect  # noqa: E402


def sunlit_floor_and_wall(width=64, height=36):
    from mathutils import Vector
    from bl_ext.user_default.vsgl.vsgl_addon.demo import _material, _plane, still_settings
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.data.scenes.new("Near field")
    col = scene.collection
    white = _material("White", (0.8, 0.8, 0.8), roughness=1.0)
    white.node_tree.nodes["Principled BSDF"].inputs["Specular IOR Level"].default_value = 0.0
    _plane("Floor", 10.0, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), white, col)
    _plane("Wall", 4.0, (2.0, 0.0, 2.0), (0.0, -math.pi / 2, 0.0), white, col)   # faces −x
    sun = bpy.data.lights.new("Sun", "SUN")
    sun.energy, sun.angle = 3.0, 0.0
    so = bpy.data.objects.new("Sun", sun)
    so.rotation_euler = Vector((0.0, 0.5, -1.0)).to_track_quat("-Z", "Y").to_euler()
    col.objects.link(so)
    cam = bpy.data.objects.new("Camera", bpy.data.cameras.new("Camera"))
    cam.location = (-3.0, -2.5, 1.6)
    cam.rotation_euler = (Vector((2.0, 0.0, 0.6)) - cam.location).to_track_quat("-Z", "Y").to_euler()
    col.objects.link(cam)
    scene.camera = cam
    world = bpy.data.worlds.new("Black")
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.0
    scene.world = world
    scene.render.engine = "VSGL"
    still_settings(scene, width, height)
    scene.vsgl.rsm_resolution = 64
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene


def test_the_bounce_energy_does_not_depend_on_the_vsgl_count(vsgl_module, tmp_path):
    """Shadows off: the image mean at 8 VSGLs within 3 % of 256's (measured: 0.155 and 0.154; the
    ball alone gave 0.030 and 0.142); GLSL and NumPy agree."""
    scene = sunlit_floor_and_wall()
    kw = dict(indirect_shadows=False)
    means = {k: float(indirect(scene, tmp_path / f"k{k}.exr", vsgl_count=k, backend="GLSL", **kw).mean())
             for k in (8, 256)}
    numpy_ = indirect(scene, tmp_path / "numpy.exr", vsgl_count=8, backend="NUMPY", **kw)
    print(means, float(numpy_.mean()))
    assert means[256] > 0
    assert abs(means[8] / means[256] - 1.0) < 0.03, means
    assert abs(float(numpy_.mean()) / means[8] - 1.0) < 1e-4
