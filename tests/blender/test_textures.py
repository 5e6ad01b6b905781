"""Image Texture nodes on Base Color and Roughness are sampled in the raster shader."""
import math

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from test_operators import exported  # noqa: E402


def half_image(name, left, right, colorspace):
    img = bpy.data.images.new(name, 64, 64, alpha=True)
    img.colorspace_settings.name = colorspace
    px = np.zeros((64, 64, 4), np.float32)
    px[:, :32] = (*left, 1.0)
    px[:, 32:] = (*right, 1.0)
    img.pixels.foreach_set(px.reshape(-1))
    return img


def textured_scene():
    bpy.ops.wm.read_homefile(use_empty=True)
    scene = bpy.data.scenes.new("tex")
    scene.render.resolution_x = scene.render.resolution_y = 16
    scene.render.engine = "VSGL"
    me = bpy.data.meshes.new("Plane")
    me.from_pydata([(-1, -1, 0), (1, -1, 0), (1, 1, 0), (-1, 1, 0)], [], [(0, 1, 2, 3)])
    uv = me.uv_layers.new(name="UVMap")
    for loop, co in zip(uv.data, ((0, 0), (1, 0), (1, 1), (0, 1))):
        loop.uv = co
    mat = bpy.data.materials.new("Tex")
    tree = mat.node_tree
    bsdf = tree.nodes["Principled BSDF"]
    base = tree.nodes.new("ShaderNodeTexImage")
    base.image = half_image("base", (1.0, 0.0, 0.0), (0.0, 0.0, 1.0), "sRGB")
    tree.links.new(base.outputs["Color"], bsdf.inputs["Base Color"])
    rough = tree.nodes.new("ShaderNodeTexImage")
    rough.image = half_image("rough", (0.2, 0.2, 0.2), (0.8, 0.8, 0.8), "Non-Color")
    tree.links.new(rough.outputs["Color"], bsdf.inputs["Roughness"])
    me.materials.append(mat)
    ob = bpy.data.objects.new("Plane", me)
    scene.collection.objects.link(ob)
    cam = bpy.data.objects.new("Cam", bpy.data.cameras.new("Cam"))
    cam.data.type = "ORTHO"
    cam.data.ortho_scale = 1.9
    cam.location = (0, 0, 3)
    scene.collection.objects.link(cam)
    scene.camera = cam
    light = bpy.data.objects.new("Spot", bpy.data.lights.new("Spot", "SPOT"))
    light.location = (0, 0, 2)
    light.data.spot_size = math.radians(120)
    scene.collection.objects.link(light)
    if bpy.context.window is not None:
        bpy.context.window.scene = scene
    return scene


def test_base_color_and_roughness_textures(vsgl_module, tmp_path):
    scene = textured_scene()
    _, gbuf, rsms = exported(scene, tmp_path)
    a = gbuf.material.base.reshape(16, 16, 3)
    alpha = gbuf.alpha.reshape(16, 16)
    # left half red, right half blue (1.0 and 0.0 decode to themselves): the base colour input
    # (the G-buffer albedo also holds the layer weights, checked against Cycles elsewhere)
    np.testing.assert_allclose(a[:, 2], np.tile([1.0, 0.0, 0.0], (16, 1)), atol=1e-5)
    np.testing.assert_allclose(a[:, 13], np.tile([0.0, 0.0, 1.0], (16, 1)), atol=1e-5)
    # roughness 0.2 / 0.8 (Non-Color, luminance of a grey = the grey) → α = r²
    np.testing.assert_allclose(alpha[:, 2], 0.04, rtol=1e-4)
    np.testing.assert_allclose(alpha[:, 13], 0.64, rtol=1e-4)
    np.testing.assert_allclose(gbuf.material.roughness.reshape(16, 16)[:, 13], 0.8, rtol=1e-5)
    # the RSM sees the same texture
    ra = rsms[0].material.base[rsms[0].valid]
    assert (ra[:, 0] > 0.99).any() and (ra[:, 2] > 0.99).any()


def test_srgb_byte_texture_is_decoded(vsgl_module, tmp_path):
    scene = textured_scene()
    img = bpy.data.images["base"]
    px = np.zeros((64, 64, 4), np.float32)
    px[..., :3] = 0.5
    px[..., 3] = 1.0
    img.pixels.foreach_set(px.reshape(-1))
    _, gbuf, _ = exported(scene, tmp_path)
    want = ((0.5 + 0.055) / 1.055) ** 2.4          # sRGB 0.5 → linear 0.214
    assert np.allclose(gbuf.material.base[gbuf.valid], want, atol=3e-3)
